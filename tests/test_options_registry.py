"""One registry of option lists and point statuses (``gearing_opt/options.py``, issue 18).

Guards against: an option list defined again in some module and drifting from the registry (the te/le,
``[[surface]]`` and wing files each had their own ``OBJECTIVES``, three modules their own ``SOLVERS``, two
different ``HINGE_SOURCES``); a ``Literal`` type that no longer matches its tuple; a status written by some
path that is not in :class:`~gearing_opt.options.Status`; an error message that lists values of its own.
"""

from __future__ import annotations

import ast
import csv
import importlib
import json
import tomllib
import typing
from pathlib import Path

import pytest

import gearing_opt as go
from gearing_opt import options as O
from gearing_opt.files.schema import ProblemError

ROOT = Path(__file__).resolve().parent.parent
PKG = ROOT / "gearing_opt"
SUFFIXES = ("OBJECTIVES", "SOLVERS", "BACKENDS", "HINGE_SOURCES", "STATUSES")


def _string_list(node: ast.expr | None) -> bool:
    return (isinstance(node, (ast.Tuple, ast.List)) and bool(node.elts)
            and all(isinstance(e, ast.Constant) and isinstance(e.value, str) for e in node.elts))


def test_no_option_list_outside_the_registry() -> None:
    bad = []
    for path in sorted(PKG.rglob("*.py")):
        if path == PKG / "options.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, (ast.Assign, ast.AnnAssign)):
                continue
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            value = node.value
            names = [t.id for t in targets if isinstance(t, ast.Name)]
            if _string_list(value) and any(n.endswith(SUFFIXES) for n in names):
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno} {names}")
    assert not bad, "option lists defined outside gearing_opt/options.py: " + "; ".join(bad)


def test_the_meta_test_sees_a_definition() -> None:
    """The check above fires on what it is meant to catch (a plain and an annotated definition)."""
    for src in ('X_OBJECTIVES = ("a", "b")', '_HINGE_SOURCES: tuple[str, ...] = ["a"]'):
        node = ast.parse(src).body[0]
        assert _string_list(node.value)  # type: ignore[attr-defined]


LITERALS = [
    (O.SectionObjective, O.SECTION_OBJECTIVES), (O.SystemObjective, O.SYSTEM_LP_OBJECTIVES), (O.Solver, O.SOLVERS),
    (O.Backend, O.BACKENDS), (O.WarmStart, O.WARM_STARTS), (O.PaperSource, O.PAPER_SOURCES),
    (O.AeroMethod, O.AERO_METHODS), (O.SectionHingeSource, O.SECTION_HINGE_SOURCES),
    (O.AeroHingeSource, O.AERO_HINGE_SOURCES), (O.LiftModelKind, O.LIFT_MODELS),
    (O.DeflectionModel, O.DEFLECTION_MODELS), (O.TrailingEdge, O.TRAILING_EDGES), (O.SurfaceEdge, O.SURFACE_EDGES),
    (O.DynamicsAeroModel, O.DYNAMICS_AERO_MODELS), (O.TieBreak, O.TIE_BREAKS),
]


@pytest.mark.parametrize("lit, values", LITERALS, ids=[str(v[0]) for _, v in LITERALS])
def test_each_literal_matches_its_tuple(lit: object, values: tuple[str, ...]) -> None:
    assert typing.get_args(lit) == values


def test_every_literal_of_the_registry_is_checked() -> None:
    lits = {n for n, v in vars(O).items() if typing.get_origin(v) is typing.Literal}
    assert lits == {n for n, v in vars(O).items() if any(v is lit for lit, _ in LITERALS)}


def test_old_names_are_the_registry_objects() -> None:
    from gearing_opt.shell import api
    from gearing_opt.files import spec, surfaces as surfaces_problem
    from gearing_opt.aero import provider
    from gearing_opt.model import margin
    from gearing_opt.optimise import pointwise as system_lp
    from gearing_opt.wing import geometry
    from gearing_opt.files import wing as problem

    assert spec.OBJECTIVES is O.SECTION_OBJECTIVES and spec.HINGE_SOURCES is O.SECTION_HINGE_SOURCES
    assert surfaces_problem.OBJECTIVES is O.SURFACES_OBJECTIVES
    assert surfaces_problem.FREE_OBJECTIVES is O.SURFACES_FREE_OBJECTIVES
    assert problem.OBJECTIVES is O.WING_OBJECTIVES and geometry.AERODYNAMICS is O.WING_AERODYNAMICS
    assert system_lp.OBJECTIVES is O.SYSTEM_LP_OBJECTIVES and system_lp.Status is O.Status
    assert api.SOLVERS is O.SOLVERS and importlib.import_module("gearing_opt.optimise.solve").SOLVERS is O.SOLVERS and spec.SOLVERS is O.SOLVERS
    assert provider.HINGE_SOURCES is O.AERO_HINGE_SOURCES and margin.EXCLUDED is O.EXCLUDED_STATUSES


def test_hinge_sources_differ_only_as_documented() -> None:
    """te/le: panel, no none; [[surface]] and wing: none, no panel; the aero provider takes all three."""
    assert set(O.AERO_HINGE_SOURCES) == set(O.SECTION_HINGE_SOURCES) | set(O.SURFACES_HINGE_SOURCES)
    assert "none" not in O.SECTION_HINGE_SOURCES and "panel" not in O.SURFACES_HINGE_SOURCES
    assert O.WING_HINGE_SOURCES == O.SURFACES_HINGE_SOURCES


def test_status_is_its_plain_string() -> None:
    s = O.Status.TARGET_UNREACHABLE
    assert str(s) == f"{s}" == "target-unreachable" and json.dumps([s]) == '["target-unreachable"]'
    assert s == "target-unreachable" and len({v.value for v in O.Status}) == len(O.Status)


# ---- every status a solved problem writes is a Status value ------------------------------------------

def _small(name: str, edit: dict[str, dict[str, object]], drop: dict[str, tuple[str, ...]]) -> object:
    """A shipped problem with a few points, solved pointwise (no rate rows)."""
    from gearing_opt.files.section import problem_from_dict
    from gearing_opt.files.surfaces import surfaces_problem_from_dict

    path = ROOT / "problems" / f"{name}.toml"
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    for table, keys in drop.items():
        for k in keys:
            data[table].pop(k)
    for table, kv in edit.items():
        data[table].update(kv)
    load = surfaces_problem_from_dict if "surface" in data else problem_from_dict
    return load(data, file=str(path), path=path)


def _written_statuses(out: Path) -> set[str]:
    found: set[str] = set()
    for f in out.rglob("*.csv"):
        with f.open(newline="", encoding="utf-8") as fh:
            for row in csv.DictReader(fh):
                found |= {v for k, v in row.items() if k == "status"}
    for f in out.rglob("summary.json"):
        found |= set(json.loads(f.read_text(encoding="utf-8")).get("status_counts", {}))
    return found


@pytest.mark.parametrize("name, edit, drop", [
    # te/le: without flutter_lambda the points past lambda ~1.1 cannot reach the target (its description)
    ("objective-min-effort", {"schedule": {"points": 7}}, {"limits": ("flutter_lambda",), "schedule": ("rate_limit",)}),
    # [[surface]]: flutter_lambda 1.145 excludes the points above 0.973
    ("three-surfaces", {"schedule": {"points": 6, "between_points": False}}, {"schedule": ("deflection_rate_deg",)}),
])
def test_every_written_status_is_a_status(tmp_path: Path, name: str, edit: dict[str, dict[str, object]],
                                          drop: dict[str, tuple[str, ...]]) -> None:
    res = go.solve(_small(name, edit, drop))  # type: ignore[call-overload]
    res.write(tmp_path / "out")
    found = _written_statuses(tmp_path / "out")
    assert len(found) >= 2, found  # the edits above give more than one kind of point
    assert found <= {s.value for s in O.Status}, found - {s.value for s in O.Status}


# ---- error messages list the registry's values ---------------------------------------------------

@pytest.mark.parametrize("name, allowed", [
    ("objective-min-effort", O.SECTION_OBJECTIVES), ("three-surfaces", O.SURFACES_OBJECTIVES),
    ("wing-uniform-aileron-le", O.WING_OBJECTIVES),
])
def test_unknown_objective_names_the_registry(tmp_path: Path, name: str, allowed: tuple[str, ...]) -> None:
    data = tomllib.loads((ROOT / "problems" / f"{name}.toml").read_text(encoding="utf-8"))
    text = (ROOT / "problems" / f"{name}.toml").read_text(encoding="utf-8")
    old = f'objective = "{data["schedule"]["objective"]}"'
    assert old in text
    path = tmp_path / f"{name}.toml"
    path.write_text(text.replace(old, 'objective = "max-fun"'), encoding="utf-8")
    for f in (ROOT / "problems").iterdir():  # relative table paths of the wing files
        if f.suffix == ".csv":
            (tmp_path / f.name).write_bytes(f.read_bytes())
    with pytest.raises(ProblemError) as exc:
        go.load(path)
    msg = str(exc.value)
    assert "max-fun" in msg and f"must be one of {', '.join(allowed)}" in msg


def test_unknown_backend_names_the_registry(paper_m: go.Problem) -> None:
    with pytest.raises(ValueError, match=", ".join(repr(b) for b in O.BACKENDS)):
        go.solve(paper_m, backend="highs")  # type: ignore[call-overload]
