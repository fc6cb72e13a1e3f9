"""Issue 18 (parts 4, 5, 7): no silent physical defaults, ``gearing-opt init``, the index's Pa columns."""

from __future__ import annotations

import copy
import csv
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import gearing_opt as go
from gearing_opt.shell.api import load, solve
from gearing_opt.shell.batch import run_batch
from gearing_opt.optimise.surfaces.check import surfaces_warnings
from gearing_opt.optimise.wing.schedule import wing_warnings
from gearing_opt.files.section import SCHEMA, problem_from_dict, problem_warnings
from gearing_opt.files.spec import SECTION_RANGES, TORQUE_LIMIT
from gearing_opt.files.surfaces import surfaces_problem_from_dict
from gearing_opt.files.wing import wing_problem_from_dict

from ._cli_helpers import run_cli
from .conftest import PROBLEMS

#: a section scaled to a 1 m chord: its hinge moments are far above the paper's 0.654 N m hobby servo
_BIG: dict[str, Any] = {
    "section": {"chord": 1.0, "span": 1.0, "k_alpha": 200.0, "k_h": 2.0e4, "e_over_c": -0.08},
    "aero": {"source": "thin-airfoil"},
    "limits": {"te_deflection_deg": 10.0, "le_deflection_deg": 20.0, "alpha_deg": 8.0},
    "schedule": {"lambda": [0.1, 1.0], "points": 4, "between_points": False},
}


def _lift(data: dict[str, Any]) -> np.ndarray:
    return np.asarray(go.solve(problem_from_dict(data, file="big.toml")).schedule["lift_N"], float)


def test_a_file_without_a_torque_limit_has_none() -> None:
    """Without [actuators] the schedule is the one with the torque limits switched off ([limits] torque =
    false), and its hinge moments exceed 0.654 N m somewhere, so the paper's servo (the old silent default),
    stated, binds and lowers the lift."""
    p = problem_from_dict(copy.deepcopy(_BIG), file="big.toml")
    assert p.actuators.te_torque_limit is None and p.actuators.le_torque_limit is None
    free = go.solve(p).schedule
    off = copy.deepcopy(_BIG)
    off["limits"]["torque"] = False
    np.testing.assert_allclose(free["lift_N"], _lift(off), rtol=1e-9)
    moments = np.abs(free[["te_hinge_moment_Nm", "le_hinge_moment_Nm"]].to_numpy(float))
    assert moments.max() > 0.654
    servo = copy.deepcopy(_BIG)
    servo["actuators"] = {"te_torque_limit": 0.654, "le_torque_limit": 0.654}
    bound = _lift(servo)
    assert np.all(bound <= free["lift_N"].to_numpy(float) * (1 + 1e-9))
    assert np.any(bound < free["lift_N"].to_numpy(float) * (1 - 1e-3))


def test_check_names_every_physical_key_left_out() -> None:
    """te/le: each servo stiffness and torque limit not given, and the flutter point of a rigid section,
    is one warning line naming the key and its meaning; stating them (stiffness "inf" too) silences them."""
    warn = problem_warnings(problem_from_dict(copy.deepcopy(_BIG), file="big.toml"))
    for key, meaning in (("te_stiffness", "taken as rigid"), ("le_stiffness", "taken as rigid"),
                         ("te_torque_limit", "hinge moments are not limited"),
                         ("le_torque_limit", "hinge moments are not limited")):
        (line,) = [w for w in warn if f"no [actuators] {key}:" in w]
        assert line.startswith("problem: warning: ") and meaning in line and "\n" not in line
    assert any("no [limits] flutter_lambda" in w and "not limited by flutter" in w for w in warn)
    stated = copy.deepcopy(_BIG)
    stated["actuators"] = {"te_stiffness": "inf", "le_stiffness": "inf", "te_torque_limit": 50.0,
                           "le_torque_limit": 50.0}
    stated["limits"]["flutter_lambda"] = 2.0
    stated["section"].update({"le_chord_fraction": 0.15, "te_chord_fraction": 0.20})  # the paper's, stated
    stated.setdefault("aero", {}).setdefault("source", "paper-numerical")
    assert problem_warnings(problem_from_dict(stated, file="big.toml")) == []
    # replace_problem keeps what the file left out (a stiffness not given stays unstated)
    p = go.replace_problem(problem_from_dict(copy.deepcopy(_BIG), file="big.toml"), limits={"cl_max": 1.5})
    assert p.unstated_stiffness == ("te", "le")


def _surfaces() -> dict[str, Any]:
    return {"section": dict(_BIG["section"]), "aero": {"source": "thin-airfoil"},
            "surface": [{"name": "te", "edge": "trailing", "chord_fraction": 0.2, "deflection_deg": 10.0},
                        {"name": "le", "edge": "leading", "chord_fraction": 0.15, "deflection_deg": 20.0,
                         "stiffness_Nm_per_rad": "inf", "torque_limit_Nm": 30.0}],
            "limits": {"alpha_deg": 8.0},
            "schedule": {"reference": "te", "lambda": [0.1, 1.0], "points": 4}}


def test_surface_and_wing_files_warn_of_keys_left_out() -> None:
    """[[surface]]: "te" gives neither stiffness nor torque limit, "le" both: one line each naming "te" only;
    the wing file the same for its surfaces."""
    warn = surfaces_warnings(surfaces_problem_from_dict(_surfaces(), file="s.toml"))
    (rigid,) = [w for w in warn if "stiffness_Nm_per_rad" in w]
    assert rigid == 's.toml: warning: no stiffness_Nm_per_rad on [[surface]] "te": taken as rigid (hinge moments ' \
        "do not deflect the surface)"
    (torque,) = [w for w in warn if "torque_limit_Nm" in w]
    assert '[[surface]] "te":' in torque and '"le"' not in torque and "not limited" in torque
    assert any("no [limits] flutter_lambda" in w for w in warn)
    import tomllib

    data = tomllib.loads((PROBLEMS / "wing-uniform-aileron-le.toml").read_text())
    del data["surface"][1]["stiffness_Nm_per_rad"], data["surface"][0]["torque_limit_Nm"]
    warn = wing_warnings(wing_problem_from_dict(data, file="w.toml"))
    assert [w for w in warn if w.split("warning: ", 1)[1].startswith("no ")] == [
        'w.toml: warning: no stiffness_Nm_per_rad on [[surface]] "le_out": taken as rigid (hinge moments do not '
        "deflect the surface)",
        'w.toml: warning: no torque_limit_Nm on [[surface]] "aileron": hinge moments are not limited',
        "w.toml: warning: no [wing] mass_kg_per_m, cg_axis, pitch_inertia_kg_m: the schedule is bounded by divergence "
        "only, not by flutter, which a static model cannot see (give the three to compute the wing's bending-torsion "
        "flutter; docs/dynamics.md)"]


@pytest.mark.parametrize("kind", ["section", "surfaces", "wing"])
def test_init_writes_a_file_that_checks_and_solves(kind: str, tmp_path: Path) -> None:
    path = tmp_path / f"{kind}.toml"
    proc = run_cli("init", kind, str(path), cwd=tmp_path)
    assert proc.returncode == 0 and proc.stdout.strip() == str(path), proc.stderr
    text = path.read_text()
    assert run_cli("check", str(path), cwd=tmp_path).returncode == 0
    problem = load(path)
    assert {"section": "Problem", "surfaces": "SurfacesProblem", "wing": "WingProblem"}[kind] == \
        type(problem).__name__
    few = tmp_path / f"{kind}-few.toml"
    few.write_text(text.replace("\npoints = ", "\npoints = 3  # was ", 1))
    res = solve(load(few))
    assert len(res.schedule) == 3 and (res.schedule["status"] == "optimal").any()
    # the comments are the loader's own ranges, not retyped
    if kind != "wing":
        line = next(ln for ln in text.splitlines() if ln.startswith("chord ="))
        assert SECTION_RANGES["chord"].describe() in line and "required" in line
    torque = next(ln for ln in text.splitlines() if "torque_limit" in ln and "=" in ln.split("#")[0])
    assert TORQUE_LIMIT.describe() in torque
    # refuses to overwrite: one line, exit 2, the file untouched
    path.write_text("mine")
    proc = run_cli("init", kind, str(path), cwd=tmp_path)
    assert proc.returncode == 2 and path.read_text() == "mine"
    assert len(proc.stderr.strip().splitlines()) == 1 and str(path) in proc.stderr and "exists" in proc.stderr


def test_init_comments_follow_the_schema() -> None:
    """Every key of the section template is a key of the loader's schema, with its default where it has one."""
    from gearing_opt.files.template import template

    table = ""
    for line in template("section").splitlines():
        if line.startswith("["):
            table = line.strip("[]")
        elif "=" in line and not line.startswith("#"):
            key = line.split("=")[0].strip()
            field = SCHEMA[table][key]
            if isinstance(field.default, float) and math.isfinite(field.default):
                assert f"default {field.default!r}" in line


def _index(src: Path, out: Path) -> dict[str, str]:
    rep = run_batch([src], out, jobs=1, figures=False, quiet=True)
    assert not rep.failed
    (row,) = list(csv.DictReader((out / "index.csv").open()))
    return row


def test_a_wing_row_gives_pressures_in_pa_and_no_lambda(tmp_path: Path) -> None:
    """A wing's index row: the q_*_Pa cells are the problem's own divergence and reference-alone reversal
    pressures (gearing_opt.wing.analysis) and its grid; the lambda cells are blank."""
    from gearing_opt.wing.analysis import divergence_pressure, reversal_pressure

    src = tmp_path / "wing.toml"
    src.write_text((PROBLEMS / "wing-uniform-aileron-le.toml").read_text())
    row = _index(src, tmp_path / "out")
    p = load(src)
    assert float(row["q_divergence_Pa"]) == pytest.approx(divergence_pressure(p), rel=1e-9)
    gearing = {n: float(n == p.reference) for n in p.model.names}
    assert float(row["q_reversal_r0_Pa"]) == pytest.approx(reversal_pressure(p, gearing, "roll"), rel=1e-6)
    assert float(row["q_min_Pa"]) == pytest.approx(float(np.min(p.q)), rel=1e-9)
    assert float(row["q_max_Pa"]) == pytest.approx(float(np.max(p.q)), rel=1e-9)
    assert row["q_reversal_schedule_Pa"] == "none"
    for col in ("lambda_min", "lambda_max", "lambda_reversal_r0", "schedule_reversal"):
        assert row[col] == "", col


def test_a_section_row_gives_both(tmp_path: Path) -> None:
    """paper-ec-0.06365: q = lambda k_alpha / (S c) with the paper's lambda_DIV = 2.325 and lambda_REV(r=0) =
    0.831 (Platanitis & Strganac, numerical derivatives)."""
    src = tmp_path / "p.toml"
    src.write_text((PROBLEMS / "paper-ec-0.06365.toml").read_text())
    row = _index(src, tmp_path / "out")
    s = load(src).section
    per_lambda = s.k_alpha / (s.area * s.chord)
    assert float(row["lambda_reversal_r0"]) == pytest.approx(0.831, abs=5e-4)
    assert float(row["q_divergence_Pa"]) == pytest.approx(2.325 * per_lambda, rel=2e-3)
    assert float(row["q_reversal_r0_Pa"]) == pytest.approx(float(row["lambda_reversal_r0"]) * per_lambda, rel=1e-8)
    assert float(row["q_min_Pa"]) == pytest.approx(0.05 * per_lambda, rel=1e-8)
    assert float(row["q_max_Pa"]) == pytest.approx(2.0 * per_lambda, rel=1e-8)


def test_every_shipped_te_le_file_states_its_servos() -> None:
    """The shipped section files keep the paper's servo (FUTABA S9402, 0.654 N m) by stating it."""
    for f in sorted(PROBLEMS.glob("*.toml")):
        p = load(f)
        if isinstance(p, go.Problem):
            assert p.actuators.te_torque_limit == p.actuators.le_torque_limit == 0.654, f.name
            assert p.unstated_stiffness == (), f.name
