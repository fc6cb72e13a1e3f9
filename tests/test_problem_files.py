"""Problem files (contract.md): the shipped ones load; malformed ones raise ProblemError naming the
file and the key, with the value and what is allowed; nothing is clipped or defaulted silently."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import gearing_opt as go
from gearing_opt.files.section import problem_from_dict

from .conftest import PROBLEMS

GOOD = """
name = "good"
[section]
chord = 0.3810
span = 0.5945
k_alpha = 7.445
k_h = 2844.0
e_over_c = -0.08595
[limits]
te_deflection_deg = 10.0
le_deflection_deg = 20.0
[schedule]
lambda = [0.1, 1.2]
points = 5
"""


def write(tmp_path: Path, text: str, name: str = "p.toml") -> Path:
    f = tmp_path / name
    f.write_text(text)
    return f


def error_of(tmp_path: Path, text: str) -> go.ProblemError:
    f = write(tmp_path, text)
    with pytest.raises(go.ProblemError) as info:
        go.load_problem(f)
    msg = str(info.value)
    assert str(f) in msg, msg
    assert "\n" not in msg, "one fault, one line"
    assert info.value.errors == [msg]
    return info.value


@pytest.mark.parametrize("path", sorted(PROBLEMS.glob("paper-*.toml")), ids=lambda p: p.stem)
def test_shipped_paper_problems_load(path):
    p = go.load_problem(path)
    assert p.name == path.stem and p.description
    assert p.derivatives.source == "paper-numerical" and p.derivatives.has_hinge


def test_good_file_defaults_are_the_documented_ones(tmp_path):
    p = go.load_problem(write(tmp_path, GOOD))
    assert p.section.air_density == 1.225 and p.section.le_chord_fraction == 0.15
    assert p.actuators.te_torque_limit is None and math.isinf(p.actuators.te_stiffness)  # not limited, rigid
    assert p.limits.divergence_margin == 0.2 and p.limits.torque is True
    assert p.limits.te_deflection == pytest.approx(math.radians(10.0))  # degrees at the edge, radians inside
    assert p.schedule.objective == "max-lift" and p.schedule.solver == "convex"
    assert p.compare.gearing == (0.0, "reversal-free", "rigid")


def test_velocity_schedule_is_even_in_velocity(tmp_path):
    p = go.load_problem(write(tmp_path, GOOD.replace("lambda = [0.1, 1.2]", "velocity_m_s = [5.0, 13.0]")))
    lam = p.lambdas()
    u = go.velocity_from_lambda(p.section, lam)
    assert u[0] == pytest.approx(5.0) and u[-1] == pytest.approx(13.0)
    assert u[2] - u[1] == pytest.approx(u[1] - u[0])


@pytest.mark.parametrize(
    "edit, key, fragment",
    [
        (("k_alpha = 7.445", "k_alpah = 7.445"), "k_alpah", "did you mean 'k_alpha'"),
        (("chord = 0.3810", 'chord = "wide"'), "chord", "must be a number"),
        (("chord = 0.3810", "chord = -1.0"), "chord", "[0.01, 100] m"),
        (("chord = 0.3810", "chord = nan"), "chord", "NaN and inf"),
        (("span = 0.5945", "span = inf"), "span", "NaN and inf"),
        (("points = 5", "points = 1"), "points", ">= 2"),
        (("points = 5", "points = 2.5"), "points", "whole number"),
        (("te_deflection_deg = 10.0", "te_deflection_deg = 120.0"), "te_deflection_deg", "[0.01, 90] deg"),
        (("lambda = [0.1, 1.2]", "lambda = [1.2, 0.1]"), "lambda", "low < high"),
        (("[limits]", "[limits]\ntorque = 1"), "torque", "true or false"),
        (("name = \"good\"", "name = \"bad name!\""), "name", "letters, digits"),
        (("[schedule]", "[schedule]\nobjective = \"max-drag\""), "objective", "max-lift"),
        (("[schedule]", "[schedule]\nsolver = \"gurobi\""), "solver", "convex, nonlinear"),
    ],
)
def test_bad_values_name_file_key_value_and_allowed(tmp_path, edit, key, fragment):
    err = error_of(tmp_path, GOOD.replace(*edit))
    assert err.key == key
    assert key in str(err) and fragment in str(err)


def test_unknown_key_reported_before_missing_key(tmp_path):
    """contract: a misspelt key is reported as unknown, with the nearest valid name, before any missing key."""
    err = error_of(tmp_path, GOOD.replace("k_alpha = 7.445", "kalpha = 7.445"))
    assert "unknown key 'kalpha'" in str(err) and "k_alpha" in str(err)


def test_unknown_table(tmp_path):
    err = error_of(tmp_path, GOOD + "\n[sectoin]\nchord = 1.0\n")
    assert err.key == "sectoin" and "did you mean 'section'" in str(err)


def test_missing_table_and_missing_key(tmp_path):
    head, _, _ = GOOD.partition("[schedule]")
    assert "missing table [schedule]" in str(error_of(tmp_path, head))
    err = error_of(tmp_path, GOOD.replace("k_h = 2844.0\n", ""))
    assert err.key == "k_h" and "missing required key 'k_h'" in str(err)


def test_unreadable_and_empty_files(tmp_path):
    assert "not valid TOML" in str(error_of(tmp_path, "[section\nchord = 1"))
    assert "empty" in str(error_of(tmp_path, "   \n"))
    missing = tmp_path / "nope.toml"
    with pytest.raises(go.ProblemError, match="cannot read"):
        go.load_problem(missing)


def test_both_or_neither_schedule_variable(tmp_path):
    err = error_of(tmp_path, GOOD.replace("points = 5", "points = 5\nvelocity_m_s = [5.0, 10.0]"))
    assert "exactly one of" in str(err) and "both" in str(err)


def test_unbounded_lift_names_missing_limit(tmp_path):
    """Only the TE deflection limited and no servo torque limit: the LE is free, the lift unbounded."""
    text = GOOD.replace("le_deflection_deg = 20.0\n", "torque = false\n")
    err = error_of(tmp_path, text)
    assert "unbounded" in str(err) and "le_deflection_deg" in str(err) and err.table == "limits"
    # no torque limit is assumed: without one the LE is free again; the servo's torque limit, stated, or the
    # separation limits bound it: accepted
    err = error_of(tmp_path, GOOD.replace("le_deflection_deg = 20.0\n", ""))
    assert "unbounded" in str(err) and "le_deflection_deg" in str(err)
    go.load_problem(write(tmp_path, GOOD.replace("le_deflection_deg = 20.0\n", "") + "[actuators]\n"
                          "le_torque_limit = 0.654\n"))
    go.load_problem(write(tmp_path, GOOD.replace("te_deflection_deg = 10.0\nle_deflection_deg = 20.0\n",
                                                 "alpha_deg = 8.0\nle_incidence_deg = 12.0\ntorque = false\n")))


def test_rate_limit_with_free_te_on_convex_points_to_nonlinear(tmp_path):
    err = error_of(tmp_path, GOOD.replace("points = 5", "points = 5\nrate_limit = 5.0"))
    assert err.key == "rate_limit" and 'solver = "nonlinear"' in str(err)


def test_nonlinear_lift_model_needs_nonlinear_solver(tmp_path):
    text = GOOD.replace("[limits]", "[aero]\nlift_model = \"saturating\"\ncl_saturation = 1.0\n[limits]")
    err = error_of(tmp_path, text)
    assert err.key == "lift_model" and "nonlinear" in str(err)


def test_objective_specific_keys(tmp_path):
    err = error_of(tmp_path, GOOD.replace("points = 5", "points = 5\nobjective = \"min-effort\""))
    assert err.key == "te_deflection_deg"
    err = error_of(tmp_path, GOOD.replace("points = 5", "points = 5\nobjective = \"robust-max-lift\""))
    assert err.key == "scenarios"
    err = error_of(tmp_path, GOOD.replace("points = 5", "points = 5\nscenarios = [\"paper-numerical\"]"))
    assert err.key == "scenarios" and "robust-max-lift" in str(err)
    err = error_of(tmp_path, GOOD.replace("points = 5", "points = 5\nobjective = \"robust-max-lift\"\nscenarios = [\"wind\"]"))
    assert err.key == "scenarios" and '"wind"' in str(err)


def test_stiffness_inf_string_and_overrides(tmp_path):
    text = GOOD.replace("[limits]", "[actuators]\nte_stiffness = \"inf\"\nle_stiffness = 2.5\n"
                                    "[aero]\ncm_gamma = -0.2\nch_le_gamma = 1.0\n[limits]")
    p = go.load_problem(write(tmp_path, text))
    assert math.isinf(p.actuators.te_stiffness) and p.actuators.le_stiffness == 2.5
    assert p.derivatives.cm_gamma == -0.2 and p.derivatives.ch_le_gamma == 1.0
    assert p.derivatives.cl_beta == 3.774  # the rest from the paper table
    err = error_of(tmp_path, GOOD.replace("[limits]", "[actuators]\nte_stiffness = \"soft\"\n[limits]"))
    assert err.key == "te_stiffness" and '"inf"' in str(err)


def test_table_source_requires_all_five_derivatives():
    data = {"section": {"chord": 0.3, "span": 0.5, "k_alpha": 7.0, "k_h": 2000.0, "e_over_c": 0.0},
            "aero": {"source": "table", "cl_alpha": 6.0, "cl_beta": 3.0, "cm_beta": -0.6, "cl_gamma": -0.1},
            "limits": {"te_deflection_deg": 10.0, "le_deflection_deg": 20.0},
            "schedule": {"lambda": [0.1, 1.0], "points": 3}}
    with pytest.raises(go.ProblemError, match="cm_gamma"):
        problem_from_dict(data, file="inline")
    data["aero"]["cm_gamma"] = -0.1
    p = problem_from_dict(data, file="inline")
    assert p.derivatives.cm_gamma == -0.1 and p.derivatives.source == "table"


def test_box_scenarios_are_the_32_vertices(tmp_path):
    text = GOOD.replace("points = 5", 'points = 5\nobjective = "robust-max-lift"\nscenarios = "box"\nbox_sigma = 2.0')
    p = go.load_problem(write(tmp_path, text))
    assert len(p.scenario_derivatives) == 32
    cl_alpha = sorted({d.cl_alpha for _, d in p.scenario_derivatives})
    assert cl_alpha == pytest.approx([6.441 - 2 * 0.03290, 6.441 + 2 * 0.03290])
    assert all(d.ch_le_gamma == p.derivatives.ch_le_gamma for _, d in p.scenario_derivatives)


def test_panel_source_at_the_table2_setting(tmp_path):
    """[aero] source = "panel" with the documented Table 2 setting (shear, open TE, 160 panels, docs/aero.md)
    gives the paper's numerical column within 3 % (Table 2), from a problem file."""
    text = GOOD.replace("[limits]", '[aero]\nsource = "panel"\npanels = 160\ndeflection_model = "shear"\n'
                                    'trailing_edge = "open"\nhinge_source = "panel"\n[limits]')
    p = go.load_problem(write(tmp_path, text))
    d = p.derivatives
    assert d.source == "panel" and d.hinge_source == "panel" and d.has_hinge
    for name, paper in (("cl_alpha", 6.757), ("cl_beta", 3.774), ("cm_beta", -0.6719), ("cl_gamma", -0.1566),
                        ("cm_gamma", -0.1005)):
        assert getattr(d, name) == pytest.approx(paper, rel=0.03), name
    err = error_of(tmp_path, text.replace('trailing_edge = "open"', 'trailing_edge = "blunt"'))
    assert err.key == "trailing_edge" and "closed, open" in str(err)


def test_bad_lift_table_is_caught_at_load(tmp_path):
    """`check` must catch a broken [aero] table (not only `solve`): a truncated copy of the shipped table."""
    src = (PROBLEMS.parent / "data" / "naca0012-le15-te20-re3e5.csv").read_text().splitlines()
    (tmp_path / "t.csv").write_text("\n".join(src[:40]) + "\n1,2\n")
    text = GOOD.replace("[limits]", '[aero]\nlift_model = "table"\ntable = "t.csv"\n[limits]').replace(
        "points = 5", 'points = 5\nsolver = "nonlinear"')
    err = error_of(tmp_path, text)
    assert err.key == "table" and "t.csv" in str(err) and "line" in str(err)


def test_keys_the_objective_or_lift_model_would_ignore_are_errors(tmp_path):
    err = error_of(tmp_path, GOOD.replace("points = 5", "points = 5\ntarget = 0.8"))
    assert err.key == "target" and "min-effort" in str(err)
    err = error_of(tmp_path, GOOD.replace("[limits]", "[aero]\ncl_saturation = 1.0\n[limits]"))
    assert err.key == "cl_saturation" and "saturating" in str(err)


@pytest.mark.parametrize("name", [".", "..", ".hidden", "index.md", "index.csv"])
def test_names_that_would_clash_with_the_results_folder(tmp_path, name):
    err = error_of(tmp_path, GOOD.replace('name = "good"', f'name = "{name}"'))
    assert err.key == "name"


def test_physically_meaningless_values(tmp_path):
    err = error_of(tmp_path, GOOD.replace("[limits]", "[aero]\ncl_alpha = 0.0\n[limits]"))
    assert err.key == "cl_alpha" and "> 0" in str(err)
    err = error_of(tmp_path, GOOD.replace("lambda = [0.1, 1.2]", "lambda = [0.1, 1e9]"))
    assert err.key == "lambda" and "1000" in str(err)
    err = error_of(tmp_path, GOOD.replace("[limits]", "[compare]\ngearing = [0.0, 1e6]\n[limits]"))
    assert err.key == "gearing" and "entry 2" in str(err)


def test_lift_table_must_be_from_the_zero_lift_line(tmp_path):
    """A cambered section's table written from the chord line (cl != 0 at alpha = beta = gamma = 0) would
    count camber lift as control lift: refused, naming the value."""
    import pandas as pd

    from gearing_opt.aero.paper import paper_derivatives
    from gearing_opt.aero.table_generator import write_linear_table

    grid = [-8.0, -4.0, 0.0, 4.0, 8.0]
    write_linear_table(tmp_path / "lin.csv", paper_derivatives("paper-numerical"), grid, grid, grid)
    text = GOOD.replace("[limits]", '[aero]\nlift_model = "table"\ntable = "lin.csv"\n[limits]').replace(
        "points = 5", 'points = 5\nsolver = "nonlinear"')
    go.load_problem(write(tmp_path, text))  # the linear table passes through the origin
    df = pd.read_csv(tmp_path / "lin.csv", comment="#")
    df["cl"] += 0.288  # NACA 2412-like camber lift at zero chord-line incidence
    df.to_csv(tmp_path / "lin.csv", index=False)
    err = error_of(tmp_path, text)
    assert err.key == "table" and "zero-lift line" in str(err) and "0.288" in str(err)
