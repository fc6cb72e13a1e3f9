"""``[[surface]]`` section problems (issue 10, the wiring): files -> system -> solve_system_lp -> outputs.

What these tests guard against:

- the general path departing from today's two-surface path: the paper problems written as ``[[surface]]``
  files (their derivative sets as overrides) against ``solve_convex`` on the te/le files with
  ``between_points = false`` and no rate rows (both files; with them: tests/test_surfaces_continuity.py): same statuses, lift to 1e-9 of the largest lift, deflections and
  commands to 1e-9 rad (observed <= 1.4e-10 and <= 9.3e-11 rad; the difference is Clarabel's interior-point
  tolerance on today's path, which the general path polishes to the vertex);
- a loader that maps a key to the wrong output, unit or surface: random 3- and 4-surface problem FILES
  (written as TOML text) against an independent per-point HiGHS LP whose rows come from a system built
  directly from the random surfaces (not from the file) by ``system.response`` at unit commands, every
  objective: same statuses, lift (or min-effort's effort) to 1e-6 relative;
- schedule.csv columns by surface name that do not mean what they say (gearing = delta_s / delta_ref, the
  te/le shorthand's appended columns equal to its old ones);
- bad ``[[surface]]`` tables accepted or reported without naming what is wrong.
"""

from __future__ import annotations

import io
import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from gearing_opt.optimise.section.convex import solve_convex
from gearing_opt.optimise.surfaces.schedule import solve_surfaces
from gearing_opt.shell.output import render_surfaces_result
from gearing_opt.files.section import Problem, load_problem, problem_from_dict
from gearing_opt.report.surface_columns import with_shorthand_surface_columns
from gearing_opt.report.surfaces import reversal_lambda_reference_only
from gearing_opt.files.schema import ProblemError
from gearing_opt.files.surfaces import SurfacesProblem, load_surfaces_problem, surfaces_problem_from_dict
from gearing_opt.system import OutputLimit, section_system
from gearing_opt.system.section import SectionParameters, Surface

from ._cli_helpers import ROOT
from .test_system_lp import highs_point, unit_responses
from .test_system_section import random_section, random_surfaces

REL = 1e-6


# -- n = 2: the paper problems as [[surface]] files vs today's te/le path --------------------------------------

def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return '"inf"' if value == math.inf else repr(value)
    if isinstance(value, (int,)):
        return str(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    raise TypeError(type(value))


def toml_text(data: dict[str, Any]) -> str:
    """A problem dictionary as TOML text (top-level keys, tables, and the [[surface]] array)."""
    out = [f"{k} = {_toml(v)}" for k, v in data.items() if not isinstance(v, (dict, list)) or k == "x"]
    for k, v in data.items():
        if isinstance(v, dict):
            out += ["", f"[{k}]", *(f"{kk} = {_toml(vv)}" for kk, vv in v.items())]
    for surf in data.get("surface", []):
        out += ["", "[[surface]]", *(f"{kk} = {_toml(vv)}" for kk, vv in surf.items())]
    return "\n".join(out) + "\n"


def as_surfaces_file(p: Problem) -> dict[str, Any]:
    """The te/le problem written with two [[surface]] tables and its derivative set as overrides."""
    d, sec, lim, act, sch = p.derivatives, p.section, p.limits, p.actuators, p.schedule
    te = {"name": "te", "edge": "trailing", "chord_fraction": sec.te_chord_fraction, "cl": d.cl_beta,
          "cm": d.cm_beta, "ch_alpha": d.ch_te_alpha, "ch_self": d.ch_te_beta, "ch_le": d.ch_te_gamma,
          "stiffness_Nm_per_rad": act.te_stiffness, "torque_limit_Nm": act.te_torque_limit}
    le = {"name": "le", "edge": "leading", "chord_fraction": sec.le_chord_fraction, "cl": d.cl_gamma,
          "cm": d.cm_gamma, "ch_alpha": d.ch_le_alpha, "ch_self": d.ch_le_gamma, "ch_te": d.ch_le_beta,
          "stiffness_Nm_per_rad": act.le_stiffness, "torque_limit_Nm": act.le_torque_limit}
    for surf, defl, cmd in ((te, lim.te_deflection, lim.te_command), (le, lim.le_deflection, lim.le_command)):
        if defl is not None:
            surf["deflection_deg"] = math.degrees(defl)
        if cmd is not None:
            surf["command_deg"] = math.degrees(cmd)
    limits: dict[str, Any] = {"torque": lim.torque, "divergence_margin": lim.divergence_margin,
                              "flutter_margin": lim.flutter_margin}
    for key, value in (("alpha_deg", lim.alpha), ("le_incidence_deg", lim.le_incidence)):
        if value is not None:
            limits[key] = math.degrees(value)
    if lim.cl_max is not None:
        limits["cl_max"] = lim.cl_max
    if lim.flutter_lambda is not None:
        limits["flutter_lambda"] = lim.flutter_lambda
    schedule: dict[str, Any] = {"lambda": [sch.low, sch.high], "points": sch.points, "reference": "te",
                                "objective": sch.objective, "target": sch.target}
    if sch.objective != "max-lift":
        schedule["held_deg"] = math.degrees(sch.held_te_deflection())
    schedule["between_points"] = sch.between_points  # the continuity keys, as the te/le file has them
    if sch.deflection_rate is not None:
        schedule["deflection_rate_deg"] = math.degrees(sch.deflection_rate)
    if lim.q_margin > 0:
        limits["q_margin"] = lim.q_margin
    return {"name": p.name, "section": {"chord": sec.chord, "span": sec.span, "k_alpha": sec.k_alpha,
                                        "k_h": sec.k_h, "e_over_c": sec.e_over_c, "air_density": sec.air_density},
            "aero": {"source": "table", "cl_alpha": d.cl_alpha, "cm_alpha": d.cm_alpha, "hinge_source": "none"},
            "limits": limits, "schedule": schedule, "surface": [te, le]}


def pointwise_problem(path: Path) -> Problem:
    """The te/le file without rate rows and between-points limits (what the general path solves)."""
    data = tomllib.loads(path.read_text())
    for key in ("rate_limit", "deflection_rate_deg"):
        data["schedule"].pop(key, None)
    data["schedule"]["between_points"] = False
    return problem_from_dict(data, file=str(path), path=path)


N2_FILES = ["paper-ec-0", "paper-ec-0.06365", "paper-ec-m0.08595", "paper-ec-m0.08595-compliant",
            "compliance-soft-servos", "objective-max-control-power", "objective-min-effort"]


@pytest.mark.parametrize("name", N2_FILES)
def test_two_surfaces_through_the_general_path_equal_the_shorthand(name: str, tmp_path: Path) -> None:
    p = pointwise_problem(ROOT / "problems" / f"{name}.toml")
    old = solve_convex(p).schedule
    f = tmp_path / f"{name}.toml"
    f.write_text(toml_text(as_surfaces_file(p)))
    sp = load_surfaces_problem(f)
    new = solve_surfaces(sp)
    assert list(new.status) == old["status"].astype(str).tolist()
    np.testing.assert_allclose(sp.lambdas, old["lambda"].to_numpy(float), rtol=1e-15)
    lift_old = old["lift_N"].to_numpy(float)
    scale = np.nanmax(np.abs(lift_old))
    np.testing.assert_allclose(new.output("lift"), lift_old, rtol=0, atol=1e-9 * scale, equal_nan=True)
    for surf, col in (("te", "beta_deg"), ("le", "gamma_deg"), ("te_cmd", "beta_cmd_deg"),
                      ("le_cmd", "gamma_cmd_deg")):
        np.testing.assert_allclose(new.output(surf), np.radians(old[col].to_numpy(float)), rtol=0, atol=1e-9,
                                   equal_nan=True)


# -- random 3- and 4-surface problem files vs per-point HiGHS ---------------------------------------------------

def random_file(rng: np.random.Generator, sec: SectionParameters, surfs: list[Surface], lam_hi: float,
                objective: str, sparse: bool = False) -> tuple[dict[str, Any], list[OutputLimit], dict[str, Any]]:
    """A [[surface]] problem dict for ``sec``/``surfs`` with random limits; the same limits as OutputLimits.
    ``sparse``: only the first surface's deflection and a few random others (unbounded max-lift occurs)."""
    keep = 0.2 if sparse else 1.0
    limits: list[OutputLimit] = []
    tables = []
    for s in surfs:
        t: dict[str, Any] = {"name": s.name, "edge": s.edge, "chord_fraction": s.chord_fraction, "cl": s.cl,
                             "cm": s.cm, "ch_alpha": s.ch_alpha, "ch_self": s.ch_self,
                             **{f"ch_{o}": v for o, v in s.ch_cross.items()}, "stiffness_Nm_per_rad": s.stiffness}
        if s.name == "s0" or rng.uniform() < 0.5 * keep:  # some surfaces unlimited: unbounded max-lift occurs
            deg = rng.uniform(4.0, 20.0)
            t["deflection_deg"] = deg
            limits.append(OutputLimit(s.name, math.radians(deg)))
        if s.compliant and rng.uniform() < 0.5:
            cmd = rng.uniform(4.0, 25.0)
            t["command_deg"] = cmd
            limits.append(OutputLimit(f"{s.name}_cmd", math.radians(cmd)))
        if rng.uniform() < 0.3 * keep:
            tq = rng.uniform(0.05, 1.0)
            t["torque_limit_Nm"] = tq
            limits.append(OutputLimit(f"{s.name}_hinge_moment", tq))
        tables.append(t)
    lim: dict[str, Any] = {"divergence_margin": 0.2}
    if rng.uniform() < 0.4 * keep:
        lim["alpha_deg"] = rng.uniform(4.0, 12.0)
        limits.append(OutputLimit("alpha", math.radians(lim["alpha_deg"])))
    if rng.uniform() < 0.4 * keep:
        lim["le_incidence_deg"] = rng.uniform(6.0, 15.0)
        limits += [OutputLimit(f"{s.name}_incidence", math.radians(lim["le_incidence_deg"]))
                   for s in surfs if s.edge == "leading"]
    if rng.uniform() < 0.3 * keep:
        lim["cl_max"] = rng.uniform(0.4, 1.5)
        limits.append(OutputLimit("cl", lim["cl_max"]))
    sch: dict[str, Any] = {"lambda": [0.05, lam_hi], "points": 9, "objective": objective, "reference": "s0",
                           "between_points": False}  # per point, as the HiGHS reference
    if objective != "max-lift":  # at most the reference's own limit (a larger held_deg is refused at load)
        sch["held_deg"] = min(rng.uniform(2.0, 12.0), tables[0]["deflection_deg"])
    if objective == "min-effort":
        sch["target"] = float(rng.choice([rng.uniform(0.2, 0.9), rng.uniform(1.1, 2.0)]))
    data = {"name": "random", "section": {"chord": sec.chord, "span": sec.span, "k_alpha": sec.k_alpha,
                                          "k_h": sec.k_h, "e_over_c": sec.e_over_c},
            "aero": {"source": "table", "cl_alpha": sec.cl_alpha, "cm_alpha": sec.cm_alpha, "hinge_source": "none"},
            "limits": lim, "schedule": sch, "surface": tables}
    return data, limits, sch


@pytest.mark.parametrize("n_surf", [3, 4])
@pytest.mark.parametrize("objective", ["max-lift", "max-control-power", "min-effort"])
def test_random_files_against_per_point_highs(n_surf: int, objective: str, tmp_path: Path) -> None:
    rng = np.random.default_rng(1000 * n_surf + len(objective))
    seen: dict[str, int] = {}
    sys_objective = {"max-lift": "max-output", "max-control-power": "max-output-held"}.get(objective, objective)
    for case in range(10):
        sec, surfs = random_section(rng), random_surfaces(rng, n_surf)
        ref_sys = section_system(sec, surfs)  # built from the surfaces, not from the file
        lam_div = ref_sys.divergence_pressure() * sec.area * sec.chord / sec.k_alpha
        lam_hi = float(min(1.1 * lam_div, 3.0))
        data, limits, sch = random_file(rng, sec, surfs, lam_hi, objective, sparse=case % 3 == 0)
        if case == 9 and objective != "max-lift":
            # the other surfaces and alpha held to 0.05 deg: the held reference twists the section past that at
            # the higher pressures, so infeasible points occur (a held_deg above the reference's own limit, which
            # gave them before, is refused at load); HiGHS must agree
            tight = {t["name"] for t in data["surface"][1:]} | {"alpha"}
            for t in data["surface"][1:]:
                t["deflection_deg"] = 0.05
            data["limits"]["alpha_deg"] = 0.05
            limits = [lim for lim in limits if lim.output not in tight] + \
                [OutputLimit(name, math.radians(0.05)) for name in sorted(tight)]
        f = tmp_path / f"case{case}.toml"
        f.write_text(toml_text(data))
        res = solve_surfaces(load_surfaces_problem(f))
        lam = np.linspace(0.05, lam_hi, 9)
        q = lam * sec.k_alpha / (sec.area * sec.chord)
        Y = unit_responses(ref_sys, q)
        held = math.radians(sch["held_deg"]) if "held_deg" in sch else None
        ref = "s0" if held is not None else None
        for i in range(q.size):
            if lam[i] > 0.8 * lam_div:
                assert res.status[i] == "excluded-divergence"
                continue
            target = sch["target"] * q[i] * sec.area * surfs[0].cl * held if objective == "min-effort" else None
            try:
                hs, hv = highs_point(Y[i], ref_sys, limits, sys_objective, ref, held, target)
            except TypeError:  # HiGHS without presolve stopped with "Solve error" (status 4): no reference
                seen["reference-failed"] = seen.get("reference-failed", 0) + 1
                continue
            assert res.status[i] == hs, (case, i, res.status[i], hs)
            seen[hs] = seen.get(hs, 0) + 1
            lp = res.lp
            assert lp is not None
            if hs == "optimal":
                value = res.output("lift")[i] if objective != "min-effort" else lp.objective[i]
                assert value == pytest.approx(hv, rel=REL, abs=REL * 1e-3)
            if hs == "target-unreachable":
                _, mx = highs_point(Y[i], ref_sys, limits, "max-output-held", ref, held, None)
                assert res.output("lift")[i] == pytest.approx(mx, rel=REL)
    assert seen.get("reference-failed", 0) <= 2  # of ~80 points (HiGHS status 4 on 2 min-effort points)
    assert seen.get("optimal", 0) > 20  # not vacuous; and the other statuses occur
    if objective == "max-lift":
        assert seen.get("unbounded", 0) > 0
    else:
        assert seen.get("infeasible", 0) > 0
    if objective == "min-effort":
        assert seen.get("target-unreachable", 0) > 0



# -- outputs by surface name ------------------------------------------------------------------------------------

def test_three_surface_schedule_columns_mean_what_they_say() -> None:
    sp = load_surfaces_problem(ROOT / "problems" / "three-surfaces.toml")
    res = solve_surfaces(sp)
    df = pd.read_csv(io.BytesIO(render_surfaces_result(res, figures=False)["schedule.csv"]))
    head = ["lambda", "velocity_m_s", "dynamic_pressure_Pa", "lift_N", "cl", "alpha_deg", "status",
            "active_constraints"]
    assert list(df.columns[:8]) == head
    for n in sp.names:
        assert [f"{n}_deg", f"{n}_cmd_deg", f"{n}_hinge_moment_Nm", f"{n}_gearing"] == \
            [c for c in df.columns if c.startswith(f"{n}_")]
    ok = (df["status"] == "optimal").to_numpy()
    assert ok.sum() >= 10
    ref = df["te_deg"].to_numpy(float)
    for n in ("le", "tab"):  # gearing = delta_s / delta_ref, written to 10 significant digits
        np.testing.assert_allclose(df[f"{n}_gearing"][ok], (df[f"{n}_deg"].to_numpy(float) / ref)[ok], rtol=1e-9)
    assert np.all(df["te_gearing"][ok] == 1.0) and df["te_gearing"][~ok].isna().all()
    # every hinge moment as physics.md defines it, from the CSV's own deflections (te and tab too: thin-airfoil
    # theory gives the slope between two surfaces on one edge, aero.thin_airfoil.hinge_slope)
    a, d = np.radians(df["alpha_deg"]), {n: np.radians(df[f"{n}_deg"]) for n in sp.names}
    for s in sp.surfaces:
        ch = s.ch_alpha * a + s.ch_self * d[s.name] + sum(v * d[o] for o, v in s.ch_cross.items())
        h = df["dynamic_pressure_Pa"] * sp.section.span * (s.chord_fraction * sp.section.chord) ** 2 * ch
        np.testing.assert_allclose(df[f"{s.name}_hinge_moment_Nm"][ok], h[ok], rtol=1e-8)
    # lift = q S C_L with C_L from the CSV's alpha and deflections
    cl = sp.section.cl_alpha * a + sum(s.cl * d[s.name] for s in sp.surfaces)
    np.testing.assert_allclose(df["cl"][ok], cl[ok], rtol=1e-8)


def test_shorthand_columns_are_the_old_columns() -> None:
    p = load_problem(ROOT / "problems" / "paper-ec-0.toml")
    old = solve_convex(p).schedule
    new = with_shorthand_surface_columns(old)
    assert list(new.columns[:len(old.columns)]) == list(old.columns)
    assert list(new.columns[len(old.columns):]) == ["te_deg", "te_cmd_deg", "te_gearing", "le_deg", "le_cmd_deg",
                                                    "le_gearing"]
    pd.testing.assert_series_equal(new["te_deg"], old["beta_deg"], check_names=False)
    pd.testing.assert_series_equal(new["le_cmd_deg"], old["gamma_cmd_deg"], check_names=False)
    pd.testing.assert_series_equal(new["le_gearing"], old["r"], check_names=False)
    beta = old["beta_deg"].to_numpy(float)
    np.testing.assert_allclose(new["le_gearing"], old["gamma_deg"] / np.where(beta == 0, np.nan, beta), rtol=1e-12)


def test_reference_only_reversal_point_zeroes_its_lift() -> None:
    """The closed form of the report's lambda_REV against the system: lift of the reference alone vanishes."""
    sp = load_surfaces_problem(ROOT / "problems" / "three-surfaces.toml")
    res = solve_surfaces(sp)
    lam = reversal_lambda_reference_only(res)
    assert 0.5 < lam < 1.2
    q = lam * sp.section.k_alpha / (sp.section.area * sp.section.chord)
    sys = res.system
    u = np.zeros(len(sys.inputs))
    u[sys.inputs.index("te")] = 1.0
    lift = sys.response(np.array([q, 0.5 * q]), u)[:, sys.find_output("lift")]
    assert abs(lift[0]) <= 1e-12 * abs(lift[1])


# -- errors -------------------------------------------------------------------------------------------------------

def _base() -> dict[str, Any]:
    return {"section": {"chord": 0.381, "span": 0.5945, "k_alpha": 7.445, "k_h": 2844.0, "e_over_c": -0.08595},
            "aero": {"source": "thin-airfoil"},
            "surface": [{"name": "te", "edge": "trailing", "chord_fraction": 0.2, "deflection_deg": 10.0},
                        {"name": "le", "edge": "leading", "chord_fraction": 0.15, "deflection_deg": 20.0}],
            "schedule": {"lambda": [0.05, 1.0], "points": 5, "reference": "te"}}


def _error(data: dict[str, Any]) -> str:
    with pytest.raises(ProblemError) as exc:
        surfaces_problem_from_dict(data, file="f.toml")
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith("f.toml: ")
    return msg


def test_the_base_file_loads() -> None:
    p = surfaces_problem_from_dict(_base(), file="f.toml")
    assert isinstance(p, SurfacesProblem) and p.names == ("te", "le")
    assert [lim.output for lim in p.limits] == ["te", "le"]


def test_duplicate_names() -> None:
    d = _base()
    d["surface"][1]["name"] = "te"
    msg = _error(d)
    assert "[surface[2]]" in msg and "unique" in msg and '"te"' in msg


def test_bad_edge() -> None:
    d = _base()
    d["surface"][0]["edge"] = "middle"
    msg = _error(d)
    assert "surface[1]" in msg and "edge" in msg and "trailing" in msg and "leading" in msg


def test_unknown_cross_hinge_slope() -> None:
    d = _base()
    d["surface"][0]["ch_tab"] = 0.1
    msg = _error(d)
    assert "ch_tab" in msg and "surface[1]" in msg


def test_missing_and_unknown_reference() -> None:
    d = _base()
    del d["schedule"]["reference"]
    msg = _error(d)
    assert "[schedule]" in msg and "reference" in msg
    d["schedule"]["reference"] = "flap"
    msg = _error(d)
    assert 'reference = "flap"' in msg and "te, le" in msg


def test_shorthand_keys_cannot_be_mixed_with_surfaces() -> None:
    d = _base()
    d["section"]["te_chord_fraction"] = 0.2
    msg = _error(d)
    assert "te_chord_fraction" in msg and "shorthand" in msg
    d = _base()
    d["limits"] = {"te_deflection_deg": 10.0}
    assert "shorthand" in _error(d)
    with pytest.raises(ProblemError, match=r"\[\[surface\]\]"):
        problem_from_dict(_base(), file="f.toml")  # the te/le loader names the other loader


@pytest.mark.parametrize("table,key", [("schedule", "rate_limit"), ("schedule", "box_sigma"),
                                       ("schedule", "multistart"), ("", "inertia")])
def test_keys_not_available_yet_are_refused(table: str, key: str) -> None:
    d = _base()
    if table:
        d[table] = {**d.get(table, {}), key: 1.0}
    else:
        d[key] = {"gearing": [0.0]}
    msg = _error(d)
    assert key in msg and "not available for [[surface]] problems; the te/le shorthand has it" in msg


def test_missing_derivatives_are_named() -> None:
    d = _base()
    d["aero"] = {"source": "table", "cl_alpha": 6.0, "hinge_source": "none"}
    d["surface"][0].update(cl=3.0, cm=-0.6)
    msg = _error(d)
    assert 'surface "le"' in msg and "'cl'" in msg and "table" in msg
    d = _base()  # no hinge source: a torque limit names the slopes it needs
    d["aero"]["hinge_source"] = "none"
    d["surface"].append({"name": "tab", "edge": "trailing", "chord_fraction": 0.08, "torque_limit_Nm": 0.5})
    msg = _error(d)
    assert 'surface "tab"' in msg and "torque_limit_Nm" in msg and "ch_le, ch_te" in msg
    d["surface"][2].update(ch_alpha=-0.3, ch_self=-0.9, ch_te=0.1, ch_le=0.0)
    assert "tab_hinge_moment" in [lim.output for lim in surfaces_problem_from_dict(d, file="f.toml").limits]


def test_paper_sources_belong_to_the_shorthand() -> None:
    d = _base()
    d["aero"] = {"source": "paper-numerical"}
    msg = _error(d)
    assert "source" in msg and "thin-airfoil" in msg and "table" in msg


def test_thin_airfoil_defaults_equal_the_shorthands_thin_airfoil_source(tmp_path: Path) -> None:
    """A [[surface]] file with no derivative overrides (source and hinge_source thin-airfoil) solves like the te/le
    file with [aero] source = "thin-airfoil" (the shorthand resolves its derivatives through aero/resolve.py):
    the per-surface defaults are Glauert's values for each surface's chord fraction."""
    te_le = {"name": "ta", "section": {"chord": 0.381, "span": 0.5945, "k_alpha": 7.445, "k_h": 2844.0,
                                       "e_over_c": 0.03, "te_chord_fraction": 0.25, "le_chord_fraction": 0.12},
             "aero": {"source": "thin-airfoil", "hinge_source": "thin-airfoil"},
             "actuators": {"te_stiffness": 2.0, "le_stiffness": 4.0, "te_torque_limit": 0.5, "le_torque_limit": 0.4},
             "limits": {"te_deflection_deg": 10.0, "le_deflection_deg": 18.0, "alpha_deg": 8.0,
                        "le_incidence_deg": 12.0},
             "schedule": {"lambda": [0.05, 1.5], "points": 12, "objective": "max-lift", "between_points": False}}
    p = problem_from_dict(te_le, file="ta.toml")
    old = solve_convex(p).schedule
    surf = {"name": "ta", "section": {k: v for k, v in te_le["section"].items() if "chord_fraction" not in k},
            "aero": te_le["aero"], "limits": {"alpha_deg": 8.0, "le_incidence_deg": 12.0},
            "schedule": {"lambda": [0.05, 1.5], "points": 12, "reference": "te", "between_points": False},
            "surface": [{"name": "te", "edge": "trailing", "chord_fraction": 0.25, "deflection_deg": 10.0,
                         "stiffness_Nm_per_rad": 2.0, "torque_limit_Nm": 0.5},
                        {"name": "le", "edge": "leading", "chord_fraction": 0.12, "deflection_deg": 18.0,
                         "stiffness_Nm_per_rad": 4.0, "torque_limit_Nm": 0.4}]}
    f = tmp_path / "ta.toml"
    f.write_text(toml_text(surf))
    new = solve_surfaces(load_surfaces_problem(f))
    assert list(new.status) == old["status"].astype(str).tolist()
    assert sum(s == "optimal" for s in new.status) >= 5
    lift = old["lift_N"].to_numpy(float)
    np.testing.assert_allclose(new.output("lift"), lift, rtol=0, atol=1e-9 * np.nanmax(np.abs(lift)), equal_nan=True)
    np.testing.assert_allclose(new.output("le_hinge_moment"), old["le_hinge_moment_Nm"].to_numpy(float), rtol=0,
                               atol=1e-9, equal_nan=True)


def test_le_incidence_limit_applies_to_every_leading_edge_surface() -> None:
    d = _base()
    d["surface"].append({"name": "le2", "edge": "leading", "chord_fraction": 0.1})
    d["limits"] = {"le_incidence_deg": 12.0, "alpha_deg": 8.0}
    p = surfaces_problem_from_dict(d, file="f.toml")
    inc = {lim.output: lim.bound for lim in p.limits if lim.output.endswith("_incidence")}
    assert inc == {"le_incidence": pytest.approx(math.radians(12.0)), "le2_incidence": pytest.approx(math.radians(12.0))}
    res = solve_surfaces(p)
    y = res.values[np.array([s == "optimal" for s in res.status])]
    sysm = res.system
    for name in ("le", "le2"):  # alpha - delta, within the limit at every solved point
        inc_v = y[:, sysm.find_output("alpha")] - y[:, sysm.find_output(name)]
        np.testing.assert_allclose(inc_v, y[:, sysm.find_output(f"{name}_incidence")], rtol=1e-12, atol=1e-15)
        assert np.all(np.abs(inc_v) <= math.radians(12.0) * (1 + 1e-7))


def test_velocity_schedule_and_flutter_exclusion() -> None:
    """velocity_m_s = [lo, hi] gives those airspeeds (lambda = rho U^2 c^2 s / (2 k_alpha)); points above
    (1 - flutter_margin) flutter_lambda are excluded-flutter, the others solved."""
    d = _base()
    d["schedule"] = {"velocity_m_s": [3.0, 14.0], "points": 12, "reference": "te"}
    d["limits"] = {"flutter_lambda": 1.0, "flutter_margin": 0.1, "alpha_deg": 8.0}
    p = surfaces_problem_from_dict(d, file="f.toml")
    np.testing.assert_allclose(p.velocity, np.linspace(3.0, 14.0, 12), rtol=1e-13)
    np.testing.assert_allclose(p.lambdas, 1.225 * p.velocity**2 * 0.381**2 * 0.5945 / (2 * 7.445), rtol=1e-13)
    res = solve_surfaces(p)
    want = ["excluded-flutter" if lam > 0.9 else "optimal" for lam in p.lambdas]
    assert list(res.status) == want and "excluded-flutter" in want and "optimal" in want
    assert np.all(np.isnan(res.output("lift")[np.array([s != "optimal" for s in want])]))
