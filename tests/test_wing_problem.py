"""Wing problem files, the shipped wing problems and the result folder (issue 12)."""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from gearing_opt.optimise.wing.schedule import solve_wing
from gearing_opt.report import wing as wing_report
from gearing_opt.report.wing import SCHEDULE_FIRST_COLUMNS, write_wing_result
from gearing_opt.files.schema import ProblemError
from gearing_opt.wing.analysis import control_effectiveness, divergence_pressure, reversal_free_gearing
from gearing_opt.wing.builder import wing_system
from gearing_opt.files.wing import is_wing_file, load_wing_problem, wing_problem_from_dict

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted((ROOT / "problems").glob("wing-*.toml"))

BASE: dict[str, Any] = {
    "wing": {"semi_span": 1.5, "chord": 0.3, "elastic_axis": 0.35, "gj": 400.0, "ei": 2000.0, "stations": 12},
    "surface": [{"name": "ail", "edge": "trailing", "chord_fraction": 0.2, "span": [0.5, 1.0], "deflection_deg": 15.0},
                {"name": "lef", "edge": "leading", "chord_fraction": 0.15, "span": [0.5, 1.0],
                 "deflection_deg": 20.0}],
    "schedule": {"dynamic_pressure_Pa": [100.0, 5000.0], "points": 6},
}


def make(**changes: Any) -> dict[str, Any]:
    data = copy.deepcopy(BASE)
    for table, values in changes.items():
        if isinstance(values, dict):
            data.setdefault(table, {}).update(values)
        else:
            data[table] = values
    return data


def test_three_shipped_wing_problems() -> None:
    assert [p.name for p in SHIPPED] == ["wing-csv-stiffness.toml", "wing-goland.toml",
                                         "wing-tapered-swept-5-surfaces.toml", "wing-uniform-aileron-le.toml"]


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_problem_solves_and_writes(path: Path, tmp_path: Path) -> None:
    """Every point optimal and certified (but those past a wing's flutter margin: excluded-flutter); schedule.csv has
    the contract's columns; the folder is whole."""
    problem = load_wing_problem(path)
    res = solve_wing(problem)
    assert set(res.schedule.status_values()) == ({"optimal", "excluded-flutter"} if problem.inertia else {"optimal"})
    out = write_wing_result(res, tmp_path / problem.name)
    df = pd.read_csv(out / "schedule.csv")
    assert tuple(df.columns[: len(SCHEDULE_FIRST_COLUMNS)]) == SCHEDULE_FIRST_COLUMNS
    for n in problem.model.names:
        assert {f"{n}_deg", f"{n}_gearing", f"{n}_hinge_moment_Nm"} <= set(df.columns)
    np.testing.assert_allclose(df["dynamic_pressure_Pa"], problem.q, rtol=1e-9)
    np.testing.assert_allclose(df["velocity_m_s"], np.sqrt(2 * problem.q / 1.225), rtol=1e-9)
    for f in ("baselines.csv", "gains.csv", "summary.json", "report.md", "figures/roll_effectiveness.png",
              "figures/gearing.png", "figures/spanwise.png", "figures/hinge_moments.png", "figures/roll.png"):
        assert (out / f).is_file(), f
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    if problem.objective == "min-effort":  # the target is met, with the reference held
        assert np.all(df["roll_moment_Nm"] >= df["roll_target_Nm"] * (1 - 1e-7))
        np.testing.assert_allclose(df[f"{problem.reference}_deg"], math.degrees(problem.held or 0.0), rtol=1e-7)
        return
    # max-roll: the pointwise schedule (no rate, no limits between points; the baselines are scaled point by
    # point) beats or equals every fixed gearing at every point; the continuous one may not, where a baseline's
    # stick flips in one step and the rate keeps the schedule from following (problems/*.toml descriptions)
    pointwise = solve_wing(dataclasses.replace(problem, between_points=False, deflection_rate=None))
    roll = pointwise.schedule.output("roll_moment")
    base = pd.read_csv(out / "baselines.csv")
    ok = np.isfinite(roll)
    for b, grp in base.groupby("baseline"):
        assert np.all(roll[ok] >= grp["roll_moment_Nm"].to_numpy()[ok] * (1 - 1e-7) - 1e-9), b


def test_uniform_problem_is_the_closed_form_wing() -> None:
    """The shipped uniform wing diverges at x = pi/2 (q_div = (pi/2)^2 GJ / (l^2 c e a)) within 1e-3."""
    problem = load_wing_problem(ROOT / "problems" / "wing-uniform-aileron-le.toml")
    q_div = (math.pi / 2) ** 2 * 400.0 / (1.5**2 * 0.3 * 0.1 * 0.3 * 2 * math.pi)
    assert divergence_pressure(problem) == pytest.approx(q_div, rel=1e-3)


def test_thin_airfoil_surface_derivatives() -> None:
    """Without overrides a TE surface gets Glauert's cl = 2 (pi - th) + 2 sin th, cm = sin th (cos th - 1)/2,
    cos th = 2 f - 1 (Anderson Sec. 4.8); overrides replace them."""
    p = wing_problem_from_dict(make())
    th = math.acos(2 * 0.2 - 1)
    ail = p.model.surface("ail").surface
    assert ail.cl == pytest.approx(2 * (math.pi - th) + 2 * math.sin(th), rel=1e-12)
    assert ail.cm == pytest.approx(0.5 * math.sin(th) * (math.cos(th) - 1), rel=1e-12)
    assert math.isfinite(ail.ch_cross["lef"])  # the LE surface shares its strips
    data = make()
    data["surface"][0].update(cl=3.0, cm=-0.5, ch_lef=0.01)
    ail = wing_problem_from_dict(data).model.surface("ail").surface
    assert (ail.cl, ail.cm, ail.ch_cross["lef"]) == (3.0, -0.5, 0.01)


def test_csv_stiffness_constant_table_equals_scalars(tmp_path: Path) -> None:
    """A CSV with constant GJ and EI gives the same system as the scalars (to rounding)."""
    (tmp_path / "k.csv").write_text("# test\ny_over_semi_span,gj,ei\n0,400,2000\n0.3,400,2000\n1,400,2000\n")
    data = make(wing={"gj": None, "ei": None})
    del data["wing"]["gj"], data["wing"]["ei"]
    data["wing"]["stiffness_csv"] = "k.csv"
    p_csv = wing_problem_from_dict(data, file=str(tmp_path / "w.toml"), path=tmp_path / "w.toml")
    p_num = wing_problem_from_dict(make())
    s1, s2 = wing_system(p_csv.model), wing_system(p_num.model)
    np.testing.assert_allclose(s1.response(np.array([2000.0]), np.array([1.0, 0.5])),
                               s2.response(np.array([2000.0]), np.array([1.0, 0.5])), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("changes, message", [
    ({"wing": {"semi_spam": 1.0}}, "[wing] unknown key 'semi_spam' (did you mean 'semi_span'?)"),
    ({"wing": {"aerodynamics": "panel"}}, '[wing] aerodynamics = "panel": must be one of strip, vlm'),
    ({"wing": {"stations": 0}}, "[wing] stations = 0: must be a whole number >= 1"),
    ({"wing": {"stiffness_csv": "k.csv"}}, "[wing] gj and stiffness_csv: give one or the other"),
    ({"schedule": {"reference": "rudder"}}, '[schedule] reference = "rudder": must be one of ail, lef'),
    ({"schedule": {"objective": "max-yaw"}}, '[schedule] objective = "max-yaw": must be one of max-roll, max-lift'),
    ({"schedule": {"velocity_m_s": [10.0, 50.0]}}, "[schedule] give exactly one of dynamic_pressure_Pa"),
    ({"compare": {"gearing": [{"rudder": 1.0}]}}, "[compare] gearing entry 1 names unknown surfaces rudder"),
    ({"aero": {"source": "table"}}, "[aero] missing 'cl_alpha'"),
    ({"aero": {"source": "table", "cl_alpha": 6.0}}, "[surface[1]] missing 'cl'"),
    ({"limits": {"tip_twist_deg": -1.0}}, "[limits] tip_twist_deg = -1.0: must be a number in [0.01, 90] deg"),
    ({"schedule": {"objective": "min-effort", "reference": "ail"}}, None),
])
def test_problem_errors_name_file_table_key(changes: dict[str, Any], message: str | None) -> None:
    data = make(**changes)
    if message is None:
        assert wing_problem_from_dict(data, file="w.toml").held == pytest.approx(math.radians(15.0))
        return
    with pytest.raises(ProblemError) as exc:
        wing_problem_from_dict(data, file="w.toml")
    assert str(exc.value).startswith("w.toml: ")
    assert message in exc.value.errors[0]
    # one line per fault: a table source without cl is one fault of each surface (both lack cl)
    assert len(exc.value.errors) == (2 if message.startswith("[surface[1]] missing") else 1), exc.value.errors


@pytest.mark.parametrize("surface, message", [
    ({"span": [0.6, 0.4]}, "[surface[1]] span = [0.6, 0.4]: must be [eta0, eta1]"),
    ({"edge": "middle"}, '[surface[1]] edge = "middle": must be one of trailing, leading'),
    ({"name": "Ail"}, '[surface[1]] name = "Ail": must be a name of lower-case letters'),
    ({"ch_rudder": 0.1}, "[surface[1]] unknown key 'ch_rudder'"),
    ({"name": "lef"}, "surface names must be unique"),
    ({"name": "roll_moment"}, "is reserved"),
])
def test_surface_errors(surface: dict[str, Any], message: str) -> None:
    data = make()
    data["surface"][0].update(surface)
    with pytest.raises(ProblemError) as exc:
        wing_problem_from_dict(data, file="w.toml")
    assert message in str(exc.value)


def test_same_edge_surfaces_may_not_overlap() -> None:
    data = make()
    data["surface"][1].update(edge="trailing")
    with pytest.raises(ProblemError, match="both on the trailing edge and overlap"):
        wing_problem_from_dict(data, file="w.toml")


def test_is_wing_file_and_analysis_on_a_problem() -> None:
    assert is_wing_file(make()) and not is_wing_file({"section": {}})
    p = wing_problem_from_dict(make())
    g = reversal_free_gearing(p)
    assert set(g) == {"ail", "lef"} and g["ail"] == 1.0
    assert float(control_effectiveness(p, 0.0, {"ail": 1.0}, "lift")) == pytest.approx(1.0, rel=1e-12)


def test_writer_is_all_or_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A failure while writing leaves the old folder complete and no temporary folder behind."""
    res = solve_wing(wing_problem_from_dict(make()))
    out = write_wing_result(res, tmp_path / "w", figures=False)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    calls = {"n": 0}
    real = Path.write_bytes

    def failing(self: Path, data: bytes) -> int:  # type: ignore[override]
        calls["n"] += 1
        if calls["n"] == 3:
            raise OSError("disk full")
        return real(self, data)

    monkeypatch.setattr(Path, "write_bytes", failing)
    with pytest.raises(OSError, match="disk full"):
        wing_report.write_wing_result(res, tmp_path / "w", figures=False)
    monkeypatch.undo()
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["w"]


@pytest.mark.parametrize("objective, symmetry", [("max-roll", "antisymmetric"), ("max-lift", "symmetric")])
def test_vlm_problem_solves(objective: str, symmetry: str, tmp_path: Path) -> None:
    """aerodynamics = "vlm": the lattice's mirror wing follows the objective; the schedule is certified and
    its roll is below strip theory's (the induced downwash unloads the wing)."""
    data = make(wing={"aerodynamics": "vlm", "chordwise_panels": 4}, schedule={"objective": objective},
                limits={"incidence_deg": 12.0})
    p = wing_problem_from_dict(data)
    assert p.model.symmetry == symmetry
    res = solve_wing(p)
    assert set(res.schedule.status_values()) == {"optimal"}
    write_wing_result(res, tmp_path / "vlm", figures=False)
    strip = solve_wing(wing_problem_from_dict(make(schedule={"objective": objective}, limits={"incidence_deg": 12.0})))
    out = "roll_moment" if objective == "max-roll" else "lift"
    assert res.schedule.output(out)[0] < strip.schedule.output(out)[0]


@pytest.mark.parametrize("objective", ["min-load", "min-effort", "max-lift"])
def test_other_objectives_from_a_file(objective: str) -> None:
    """min-load and min-effort reach the default target (the rigid roll of the reference at its deflection
    limit) where they are optimal; min-load's root bending is no larger than max-roll's at those points."""
    p = wing_problem_from_dict(make(schedule={"objective": objective}, limits={"incidence_deg": 12.0}))
    res = solve_wing(p)
    ok = np.array([s == "optimal" for s in res.schedule.status_values()])
    assert ok.any()
    if objective == "max-lift":
        return
    assert res.target is not None
    roll = res.schedule.output("roll_moment")
    assert np.all(roll[ok] >= res.target[ok] * (1 - 1e-7))
    np.testing.assert_allclose(res.target, p.q * res.rigid_roll[0] * math.radians(15.0), rtol=1e-12)
    if objective == "min-load":
        free = solve_wing(wing_problem_from_dict(make(limits={"incidence_deg": 12.0})))
        bend, bend_max = np.abs(res.schedule.output("root_bending")), np.abs(free.schedule.output("root_bending"))
        reached = ok & (free.schedule.output("roll_moment") >= res.target)
        assert np.all(bend[reached] <= bend_max[reached] * (1 + 1e-7))
