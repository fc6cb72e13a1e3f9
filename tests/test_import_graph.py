"""The package's import graph has no cycles (issue 10, item 5).

Every import counts: module level, deferred inside a function, and under ``if TYPE_CHECKING:``
(a type-only cycle still knots the layers). A package ``__init__`` importing its own submodules is
the facade, not a knot. The layers run one way: problem -> model -> optimise -> report -> shell.
"""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parent.parent / "gearing_opt"


def _module(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _graph() -> dict[str, set[str]]:
    files = {_module(p): p for p in PKG.rglob("*.py")}
    graph: dict[str, set[str]] = {m: set() for m in files}
    for mod, path in files.items():
        pkg = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                    prefix = ".".join(base + ([node.module] if node.module else []))
                else:
                    prefix = node.module or ""
                targets = [prefix] + [f"{prefix}.{a.name}" for a in node.names]
            else:
                continue
            for t in targets:
                while t and t not in files:
                    t = t.rpartition(".")[0]
                if t and t != mod and not (path.name == "__init__.py" and t.startswith(mod + ".")):
                    graph[mod].add(t)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on: set[str] = set()
    stack: list[str] = []
    out: list[list[str]] = []
    counter = 0
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


def test_the_cycle_finder_finds_a_planted_cycle() -> None:
    """Guards the test itself: a two-module cycle and a three-module cycle are found."""
    g = {"a": {"b"}, "b": {"a"}, "c": {"d"}, "d": {"e"}, "e": {"c"}, "f": {"a"}}
    assert sorted(map(tuple, _cycles(g))) == [("a", "b"), ("c", "d", "e")]


def test_no_import_cycles() -> None:
    cycles = _cycles(_graph())
    assert not cycles, "import cycles (deferred and TYPE_CHECKING imports included): " + "; ".join(
        " <-> ".join(c) for c in cycles)


def test_lower_layers_do_not_import_the_shell() -> None:
    """Nothing below the shell imports the command line, the batch or the output writer."""
    shell = {"gearing_opt.shell.cli", "gearing_opt.shell.batch", "gearing_opt.shell.output", "gearing_opt.shell.api", "gearing_opt.__main__",
             "gearing_opt.shell.dispatch", "gearing_opt.shell.flutter"}
    g = _graph()
    bad = [(m, t) for m, ts in g.items() if m not in shell and m != "gearing_opt" for t in ts if t in shell]
    assert not bad, f"lower layers importing the shell: {bad}"
