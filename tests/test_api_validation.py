"""The Python API holds a problem to the file's rules (issue 13 items 2, 3, 14; issue 14 items 2, 4).

Guards against: a problem changed with ``dataclasses.replace`` that skips validation (chord = -1 solved
to "optimal"); a changed surface geometry that keeps the old derivatives; radians confused with
degrees in ``static_response`` (5.0 taken as 286 deg); the paper's derivatives used for other
surfaces; tiny values that reach a division (1e-300) or a solver that cannot scale them; work that
does not fit one process (1e5 points x 32 scenarios grew to 24 GB).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import gearing_opt as go
from gearing_opt.files import schema, spec
from gearing_opt.aero.thin_airfoil import thin_airfoil_derivatives
from gearing_opt.files.section import (
    MAX_CONVEX_POINT_SCENARIOS,
    problem_from_dict,
    problem_to_dict,
    replace_problem,
)
from gearing_opt.files.surfaces import problem_kind

from .conftest import BASE, PROBLEMS, make_problem


@pytest.fixture(scope="module")
def p() -> go.Problem:
    return make_problem()


def test_dataclasses_replace_is_validated(p: go.Problem) -> None:
    """issue 13.3: chord = -1 through dataclasses.replace is refused by Section itself, with the range."""
    with pytest.raises(ValueError, match=r"Section\.chord = -1\.0: must be a number in \[0\.01, 100\] m"):
        dataclasses.replace(p, section=dataclasses.replace(p.section, chord=-1.0))
    with pytest.raises(ValueError, match=r"Actuators\.le_torque_limit = 1e-12: .*\[1e-06, 10000\] N m"):
        dataclasses.replace(p.actuators, le_torque_limit=1e-12)
    with pytest.raises(ValueError, match=r"Limits\.te_deflection = 5\.0 rad .*\[0\.01, 90\] deg"):
        dataclasses.replace(p.limits, te_deflection=5.0)
    with pytest.raises(ValueError, match=r"Schedule\.points = 1"):
        dataclasses.replace(p.schedule, points=1)
    with pytest.raises(ValueError, match=r"Schedule\.low = 2, high = 1"):
        dataclasses.replace(p.schedule, low=2.0, high=1.0)
    with pytest.raises(ValueError, match="AeroSpec.source = 'magic'"):
        dataclasses.replace(p.aero, source="magic")


def test_changed_geometry_cannot_keep_old_derivatives(p: go.Problem) -> None:
    """issue 13.3: a new te_chord_fraction with the old derivatives is refused and names the fix."""
    with pytest.raises(ValueError, match=r"0\.15/0\.25.*resolved for 0\.15/0\.2.*replace_problem"):
        dataclasses.replace(p, section=dataclasses.replace(p.section, te_chord_fraction=0.25))
    # other replacements the optimisers do (a scenario's derivatives, e/c) stay allowed
    dataclasses.replace(p, derivatives=p.derivatives.replace(cl_beta=3.0))
    dataclasses.replace(p, section=dataclasses.replace(p.section, e_over_c=0.0))


def test_replace_problem_rederives_the_derivatives() -> None:
    """replace_problem re-resolves: thin-airfoil at TE 0.25 equals the closed forms at 0.25, not 0.20."""
    p = make_problem(aero={"source": "thin-airfoil"})
    q = replace_problem(p, section={"te_chord_fraction": 0.25, "chord": 0.4})
    want = thin_airfoil_derivatives(0.15, 0.25)
    assert q.section.chord == 0.4 and q.section.te_chord_fraction == 0.25
    assert q.derivatives.cl_beta == pytest.approx(want.cl_beta, rel=1e-12)
    assert q.derivatives.cl_beta != pytest.approx(p.derivatives.cl_beta, rel=1e-3)
    assert q.derived_for == (0.15, 0.25)
    with pytest.raises(go.ProblemError, match=r"\[section\] chord = -1\.0: must be a number in \[0\.01, 100\] m"):
        replace_problem(p, section={"chord": -1.0})
    # None removes a key: its default applies again
    assert replace_problem(p, limits={"te_deflection_deg": None}).limits.te_deflection is None


@pytest.mark.parametrize("path", sorted(f for f in PROBLEMS.glob("*.toml") if problem_kind(f) == "section"),
                         ids=lambda f: f.stem)
def test_problem_to_dict_round_trips(path) -> None:  # te/le files ([[surface]] and wing files have other loaders)
    p = go.load_problem(path)
    q = problem_from_dict(problem_to_dict(p), file="<round trip>", path=p.path)
    assert (q.section, q.aero, q.actuators, q.schedule.points, q.compare, q.derivatives, q.inertia) == (
        p.section, p.aero, p.actuators, p.schedule.points, p.compare, p.derivatives, p.inertia)
    for f in dataclasses.fields(p.limits):  # degrees -> radians -> degrees: one rounding at most
        a, b = getattr(p.limits, f.name), getattr(q.limits, f.name)
        assert a == b or a == pytest.approx(b, rel=1e-15, abs=0)


def test_static_response_rejects_deflections_beyond_pi_over_2(p: go.Problem) -> None:
    """issue 13.3: go.static_response(p, 0.5, 5.0, -5.0) took 5 rad without a word."""
    with pytest.raises(ValueError, match=r"beta_cmd = 5 rad \(286\.5 deg\).*pi/2"):
        go.static_response(p, 0.5, 5.0, -5.0)
    with pytest.raises(ValueError, match="gamma_cmd"):
        go.static_response(p, 0.5, 0.1, np.array([0.0, -1.6]))
    r = go.static_response(p, 0.5, math.pi / 2, -math.pi / 2)  # the bound itself is allowed
    assert np.isfinite(r.lift)


def test_paper_derivatives_need_the_paper_geometry() -> None:
    """issue 13.2: paper-numerical with LE/TE 0.10/0.25 is refused naming both geometries."""
    with pytest.raises(go.ProblemError) as info:
        make_problem(section={"le_chord_fraction": 0.10, "te_chord_fraction": 0.25})
    msg = str(info.value)
    assert 'source = "paper-numerical"' in msg and "0.15/0.2" in msg and "le_chord_fraction = 0.1" in msg
    assert "te_chord_fraction = 0.25" in msg and "allow_geometry_mismatch" in msg
    ok = make_problem(section={"le_chord_fraction": 0.10, "te_chord_fraction": 0.25},
                      aero={"allow_geometry_mismatch": True})
    assert ok.aero.allow_geometry_mismatch and ok.derivatives.source == "paper-numerical"
    with pytest.raises(go.ProblemError, match="allow_geometry_mismatch = true: only used when"):
        make_problem(aero={"source": "thin-airfoil", "allow_geometry_mismatch": True})
    with pytest.raises(go.ProblemError, match=r"\[schedule\] scenarios paper-experimental"):
        make_problem(section={"te_chord_fraction": 0.25}, aero={"source": "thin-airfoil"},
                     schedule={"objective": "robust-max-lift", "scenarios": ["thin-airfoil", "paper-experimental"]})


@pytest.mark.parametrize("table, key, value, allowed", [
    ("section", "te_chord_fraction", 1e-300, "[0.01, 0.5)"),
    ("section", "le_chord_fraction", 1e-300, "[0.01, 0.5)"),
    ("section", "k_alpha", 1e-30, "[0.001, 1e+08] N m/rad"),
    ("section", "air_density", 1000.0, "[0.01, 5] kg/m^3"),
    ("actuators", "le_torque_limit", 1e-12, "[1e-06, 10000] N m"),
    ("actuators", "te_stiffness", 1e-30, '[0.001, 1e+09] N m/rad or "inf"'),
    ("limits", "te_deflection_deg", 1e-300, "[0.01, 90] deg"),
    ("limits", "le_command_deg", 0.001, "[0.01, 90] deg"),
    ("limits", "cl_max", 1e-9, "[0.01, 10]"),
])
def test_tiny_values_are_refused_with_their_range(table: str, key: str, value: float, allowed: str) -> None:
    """issue 14.2 / 14.4: values that reached a division (1e-300) or stalled Clarabel (1e-12 N m) are refused
    at load, naming the key, the value and the physical range."""
    with pytest.raises(go.ProblemError) as info:
        make_problem(**{table: {key: value}})
    assert str(info.value) == f"<test>: [{table}] {key} = {schema.fmt_value(value)}: must be a number in {allowed}"


def test_one_definition_of_each_range() -> None:
    """The file schema and the dataclasses use the same Range objects."""
    from gearing_opt.files.section import SCHEMA

    for key, rng in spec.SECTION_RANGES.items():
        assert SCHEMA["section"][key].check is rng
    for key, rng in spec.ACTUATOR_RANGES.items():
        assert SCHEMA["actuators"][key].check is rng
    for key, rng in spec.LIMIT_RANGES.items():
        assert SCHEMA["limits"][key + ("_deg" if isinstance(rng, schema.DegRange) else "")].check is rng


def test_work_budget_names_points_and_the_largest_that_fits() -> None:
    """issue 13.14: 1e5 points x 32 box scenarios is refused at load with the largest points that fits."""
    box = go.load_problem(PROBLEMS / "robust-box.toml")
    with pytest.raises(go.ProblemError, match=r"\[schedule\] points = 100000: 3200000 LP points x scenarios "
                                              r"exceeds the budget of 100000 .* the largest points that fits is 3125"):
        replace_problem(box, schedule={"points": 100_000})
    # below the count budget, the one time-and-memory estimate of every kind of file (gearing_opt.files.work) decides
    with pytest.raises(go.ProblemError, match=r"points = 3125: the work asked for .* is estimated at"):
        replace_problem(box, schedule={"points": MAX_CONVEX_POINT_SCENARIOS // 32})
    assert replace_problem(box, schedule={"points": 200}).schedule.points == 200
    table = go.load_problem(PROBLEMS / "nonlinear-table.toml")
    with pytest.raises(go.ProblemError, match=r"200000 nonlinear solves .* largest points that fits is 1000"):
        replace_problem(table, schedule={"points": 100_000})
    # a plain convex problem: the estimate refuses 1e5 points (about 1,600 s), 2,000 points fit
    with pytest.raises(go.ProblemError, match=r"points = 100000: the work asked for .* is estimated at"):
        make_problem(schedule={"points": 100_000})
    assert make_problem(schedule={"points": 2_000}).schedule.points == 2_000
    data = dict(BASE)
    assert data["schedule"]["points"] == 5  # BASE untouched
