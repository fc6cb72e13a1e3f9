"""The package's import graph has no cycles (issue 10, item 5).

Every import counts: module level, deferred inside a function, and under ``if TYPE_CHECKING:``
(a type-only cycle still knots the layers). A package ``__init__`` importing its own submodules is
the facade, not a knot. The layers run one way, folder by folder: files -> (aero, model, system, wing, dynamics) -> optimise ->
report -> shell (``LAYERS``).
"""

from __future__ import annotations

import ast
import functools
import os
from pathlib import Path

PKG = Path(__file__).resolve().parent.parent / "gearing_opt"


def _module(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _graph() -> dict[str, set[str]]:
    """module -> the gearing_opt modules it imports (a new copy each call: tests plant edges in it)."""
    return {m: set(t) for m, t in _parsed_graph().items()}


@functools.cache  # the sources are parsed once for every test here
def _parsed_graph() -> dict[str, frozenset[str]]:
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
    return {m: frozenset(t) for m, t in graph.items()}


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


#: the folders of gearing_opt by layer: a module imports nothing of a higher layer. The input files and the
#: physics share a layer: the loaders (files.section, files.surfaces, files.wing) build derivatives, sections and
#: systems, and the physics reads the files' foundation (PHYSICS_READS); optimisers over both, reports over the
#: optimisers, the shell (cli, batch, api, output) on top. Top-level modules (options, _paths, jsonutil, blas) are
#: under everything; the package facade and __main__ are outside the layers.
LAYERS = {"files": 1, "aero": 1, "model": 1, "system": 1, "wing": 1, "dynamics": 1, "optimise": 2, "report": 3,
          "shell": 4}
PHYSICS = {"aero", "model", "system", "wing", "dynamics"}
#: the only input-file modules the physics folders import: the value ranges and options (spec), the guarded file
#: reader (safe_read) and the wing's problem dataclass (files.wing)
PHYSICS_READS = {"gearing_opt.files.spec", "gearing_opt.files.safe_read", "gearing_opt.files.wing"}


def _folder(mod: str) -> str | None:
    """The layer folder of a module, "" for a top-level module, None for the facade and __main__."""
    parts = mod.split(".")
    if len(parts) == 1 or mod == "gearing_opt.__main__":
        return None
    return parts[1] if parts[1] in LAYERS else ""


def test_every_folder_has_a_layer() -> None:
    """Each subpackage of gearing_opt is in LAYERS (a new folder must be placed)."""
    folders = {p.name for p in PKG.iterdir() if (p / "__init__.py").is_file()}
    assert folders == set(LAYERS)


def _violations(graph: dict[str, set[str]]) -> list[str]:
    bad = []
    for mod, targets in graph.items():
        folder = _folder(mod)
        if folder is None:
            continue
        for t in targets:
            tf = _folder(t)
            if tf is None:  # the package facade (``from .. import __version__``)
                continue
            if (tf and (not folder or LAYERS[tf] > LAYERS[folder])) or (
                    folder in PHYSICS and tf == "files" and t not in PHYSICS_READS):
                bad.append(f"{mod} -> {t}")
    return sorted(bad)


def test_imports_run_one_way() -> None:
    """files -> (aero, model, system, wing, dynamics) -> optimise -> report -> shell: no module imports a higher
    layer; top-level modules import no folder; the physics imports only PHYSICS_READS of the input files."""
    bad = _violations(_graph())
    assert not bad, "imports against the layers: " + "; ".join(bad)


def test_the_layer_rule_sees_planted_violations() -> None:
    """Guards the layer test: a model module importing an optimiser, a report importing the shell, the physics
    importing a loader and a top-level module importing a folder are all reported."""
    g = _graph()
    planted = {"gearing_opt.model.margin": "gearing_opt.optimise.lp",
               "gearing_opt.report.tables": "gearing_opt.shell.api",
               "gearing_opt.system.section": "gearing_opt.files.section",
               "gearing_opt.options": "gearing_opt.files.spec"}
    for mod, target in planted.items():
        g[mod] = g[mod] | {target}
    assert _violations(g) == sorted(f"{m} -> {t}" for m, t in planted.items())


def test_lower_layers_do_not_import_the_shell() -> None:
    """Nothing below the shell imports the command line, the batch or the output writer."""
    g = _graph()
    shell = {m for m in g if m.startswith("gearing_opt.shell.") or m == "gearing_opt.__main__"}
    assert {"gearing_opt.shell.cli", "gearing_opt.shell.batch", "gearing_opt.shell.output", "gearing_opt.shell.api",
            "gearing_opt.shell.dispatch", "gearing_opt.shell.flutter"} <= shell
    bad = [(m, t) for m, ts in g.items() if m not in shell and m != "gearing_opt" for t in ts if t in shell]
    assert not bad, f"lower layers importing the shell: {bad}"


def test_every_module_imports_first(tmp_path: Path) -> None:
    """Each module imports as the first gearing_opt module of a process. A package ``__init__`` runs before its
    submodules, so a package re-exporting a module that imports one of the package's submodules (``wing`` and
    ``files.wing``) knots at run time although the module graph above has no cycle; the lazy re-exports
    (PEP 562) keep that from happening.

    The modules are byte-compiled once, into a folder of the test (``sys.pycache_prefix``), not once per import:
    with ``PYTHONDONTWRITEBYTECODE`` set, compiling the sources again for each of the ~130 imports was more than
    half of this test's time. The prefix is set after one warm-up import of every module, so the third-party
    packages are already loaded (from their own bytecode) and only gearing_opt is compiled into the folder."""
    import subprocess
    import sys

    modules = sorted(m for m in _graph() if m != "gearing_opt.__main__")
    code = (
        "import importlib, sys\n"
        f"for m in {modules!r}:\n"
        "    try:\n"
        "        importlib.import_module(m)\n"
        "    except Exception:\n"
        "        pass  # reported by the checked loop below\n"
        f"sys.pycache_prefix, sys.dont_write_bytecode = {str(tmp_path / 'pycache')!r}, False\n"
        "bad = []\n"
        f"for m in {modules!r}:\n"
        "    for k in [k for k in sys.modules if k == 'gearing_opt' or k.startswith('gearing_opt.')]:\n"
        "        del sys.modules[k]\n"
        "    try:\n"
        "        importlib.import_module(m)\n"
        "    except Exception as exc:\n"
        "        bad.append(f'{m}: {exc!r}')\n"
        "print('\\n'.join(bad))\n")
    env = {**os.environ, "PYTHONPATH": str(PKG.parent), "MPLBACKEND": "Agg"}
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600, env=env,
                       cwd=PKG.parent)
    assert p.returncode == 0, p.stderr
    assert not p.stdout.strip(), "modules that fail to import first:\n" + p.stdout
