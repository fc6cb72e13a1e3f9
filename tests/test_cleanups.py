"""Small cleanups flagged by the engineers after the merge: one definition per constant, no private names
imported across modules, escaped echoes of scenario entries, docstrings citing files that exist."""

from __future__ import annotations

import ast
import functools
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "gearing_opt"


@functools.cache  # parsed once for every test here (read only)
def _sources() -> dict[Path, ast.Module]:
    return {p: ast.parse(p.read_text(encoding="utf-8")) for p in sorted(PKG.rglob("*.py"))}


@pytest.mark.parametrize("name", ["DEFLECTION_NOISE", "TABLE_MULTISTART", "BETA_AT_REST"])
def test_constant_defined_once(name: str) -> None:
    where = [p.relative_to(ROOT).as_posix() for p, tree in _sources().items() for node in tree.body
             if isinstance(node, (ast.Assign, ast.AnnAssign))
             and any(isinstance(t, ast.Name) and t.id == name
                     for t in (node.targets if isinstance(node, ast.Assign) else [node.target]))]
    assert len(where) == 1, where


def test_no_private_name_imported_from_another_module() -> None:
    found = []
    for path, tree in _sources().items():
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module != "__future__":
                found += [f"{path.relative_to(ROOT)}: {a.name} from {'.' * node.level}{node.module or ''}"
                          for a in node.names if a.name.startswith("_") and not a.name.startswith("__")]
    assert not found, found


def test_docstrings_cite_physics_md_by_its_path() -> None:
    assert (ROOT / "docs" / "physics.md").is_file()
    bare = [f"{p.relative_to(ROOT)}:{i}" for p in sorted(PKG.rglob("*.py"))
            for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
            if re.search(r"(?<![\w/])physics\.md", line)]
    assert not bare, bare


def test_multistart_default_is_the_nonlinear_solvers() -> None:
    from gearing_opt.optimise.section import nonlinear
    from gearing_opt.files.spec import default_multistart

    assert default_multistart("table") == nonlinear.TABLE_MULTISTART >= 1
    assert default_multistart("linear") == default_multistart("saturating") == 0


def test_scenario_entries_are_escaped_in_messages(tmp_path: Path) -> None:
    from ._cli_helpers import good_toml, run_cli, write

    text = re.sub(r'( *)objective = "max-lift"',
                  lambda m: f'{m[1]}objective = "robust-max-lift"\n{m[1]}scenarios = ["panel", "pan\\u001b[2Jel"]',
                  good_toml("esc"))
    assert "scenarios" in text
    f = write(tmp_path / "esc.toml", text)
    p = run_cli("check", str(f))
    assert p.returncode == 1
    assert "\x1b" not in p.stderr
    assert 'entry "pan\\u001b[2Jel" must be one of' in p.stderr, p.stderr
