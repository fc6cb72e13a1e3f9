"""robust-max-lift for ``[[surface]]`` files: the scenarios stacked as one system (issue 10).

What these tests guard against:

- a wrong robust optimum or status: random 3- and 4-surface sections with 2-4 scenarios (section overrides,
  surface derivative and hinge overrides, servo stiffness scales and absolute stiffnesses) against an
  independent per-point HiGHS LP written here (variables u and t; maximise t with t <= each scenario's lift and
  every limit in every scenario; rows from each scenario's ``system.response`` at unit commands, the scenario
  systems built here from the random surfaces, not from the file): statuses identical (optimal, unbounded,
  excluded-divergence occur), worst lift to 1e-6 relative;
- the invariants: the robust worst lift is at most any one scenario's own max-lift optimum (1e-7), and at least the
  worst-scenario lift of any one scenario's optimal commands where those hold every limit in every scenario;
  a robust file whose only extra scenario changes nothing is max-lift on the nominal;
- a certification that trusts the stack: a perturbed answer must be refused by the per-scenario re-solve;
- the file format: every fault is one line naming the file, the table, the key, the value and what is allowed;
- the outputs: ``schedule.csv``'s ``worst_lift_N`` is the smallest lift of ``scenarios.csv`` at each lambda, the
  nominal's rows of ``scenarios.csv`` are ``schedule.csv``'s columns, ``summary.json`` names the scenarios.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import tomllib
from typing import Any

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import linprog

import gearing_opt.optimise.surfaces.robust as srob
from gearing_opt.optimise.certify import CertificationError
from gearing_opt.optimise.surfaces.schedule import solve_surfaces
from gearing_opt.shell.output import render_surfaces_result
from gearing_opt.files.schema import ProblemError
from gearing_opt.files.surfaces import SurfacesProblem, load_surfaces_problem, surfaces_problem_from_dict
from gearing_opt.system import LinearAeroelasticSystem, OutputLimit, section_system
from gearing_opt.system.section import SectionParameters, Surface

from ._cli_helpers import ROOT
from .test_surfaces_problem import random_file
from .test_system_lp import unit_responses
from .test_system_section import random_section, random_surfaces

REL = 1e-6  # against HiGHS: its primal feasibility tolerance is 1e-7


# -- the independent reference -----------------------------------------------------------------------------------

def highs_robust(Ys: list[np.ndarray], systems: list[LinearAeroelasticSystem],
                 limits: list[OutputLimit]) -> tuple[str, float, np.ndarray]:
    """max t s.t. t <= lift_s u and |y_s,lim u| <= bound for every scenario s and limit (variables u, t):
    (status, optimum, commands)."""
    m = Ys[0].shape[1]
    rows, rhs = [], []
    for Y, sys in zip(Ys, systems):
        for lim in limits:
            r = Y[sys.find_output(lim.output)]
            rows += [np.append(r, 0.0), np.append(-r, 0.0)]
            rhs += [lim.bound, lim.bound]
        rows.append(np.append(-Y[sys.find_output("lift")], 1.0))
        rhs.append(0.0)
    c = np.zeros(m + 1)
    c[m] = -1.0
    res = linprog(c, A_ub=np.array(rows), b_ub=np.array(rhs), bounds=[(None, None)] * (m + 1), method="highs",
                  options={"presolve": False})
    if res.status == 3:
        return "unbounded", math.inf, np.full(m, np.nan)
    assert res.status == 0, res.message
    return "optimal", -res.fun, res.x[:m]


def random_scenarios(rng: np.random.Generator, sec: SectionParameters, surfs: list[Surface], k: int
                     ) -> tuple[list[dict[str, Any]], list[tuple[SectionParameters, list[Surface]]]]:
    """k scenario tables and, built here independently, each one's section and surfaces."""
    tables, models = [], []
    names = [s.name for s in surfs]
    for j in range(k):
        t: dict[str, Any] = {"name": f"sc-{j}"}
        sv: dict[str, float] = {}
        for key, lo, hi in (("cl_alpha", 0.85, 1.15), ("cm_alpha", 0.5, 1.5)):
            if rng.uniform() < 0.5:
                sv[key] = getattr(sec, key) * rng.uniform(lo, hi)
        if rng.uniform() < 0.3:
            sv["e_over_c"] = sec.e_over_c + rng.uniform(-0.03, 0.03)
        t.update(sv)
        over: dict[str, dict[str, Any]] = {}
        new = []
        for s in surfs:
            if rng.uniform() > 0.6:
                new.append(s)
                continue
            o: dict[str, Any] = {"cl": s.cl * rng.uniform(0.7, 1.3), "cm": s.cm * rng.uniform(0.7, 1.3)}
            cross = dict(s.ch_cross)
            if rng.uniform() < 0.5:
                o["ch_self"] = s.ch_self + rng.uniform(-0.3, 0.3)
                other = names[(names.index(s.name) + 1) % len(names)]
                o[f"ch_{other}"] = cross[other] = cross[other] + rng.uniform(-0.2, 0.2)
            stiffness = s.stiffness
            if s.compliant and rng.uniform() < 0.6:
                o["stiffness_scale"] = rng.uniform(0.5, 1.5)
                stiffness = s.stiffness * o["stiffness_scale"]
            elif rng.uniform() < 0.2:
                o["stiffness_Nm_per_rad"] = stiffness = rng.uniform(0.5, 5.0)
            over[s.name] = o
            new.append(dataclasses.replace(s, cl=o["cl"], cm=o["cm"], ch_self=o.get("ch_self", s.ch_self),
                                           ch_cross=cross, stiffness=stiffness))
        if over:
            t["surface"] = over
        tables.append(t)
        models.append((dataclasses.replace(sec, **sv), new))
    return tables, models


def _lambda_div(sec: SectionParameters, sys: LinearAeroelasticSystem) -> float:
    return sys.divergence_pressure() * sec.area * sec.chord / sec.k_alpha


#: random cases whose robust optimum needs a command beyond this [rad] are drawn again: with few limits the
#: scenarios' lifts can cancel only at thousands of radians, where the limit rows cancel terms 1e4 times their
#: bound and no LP solver meets the 1e-7 certification (seen: 6700 rad, 25 kN on a 0.4 m section)
PHYSICAL_COMMAND = 1.0


def random_robust_case(rng: np.random.Generator, n_surf: int, sparse: bool
                       ) -> tuple[SurfacesProblem, list[LinearAeroelasticSystem], list[OutputLimit], float, list]:
    """A random robust problem (from a dict), its scenario systems built here, its limits, min lambda_DIV and
    the HiGHS answer at each point (None where excluded)."""
    while True:
        sec, surfs = random_section(rng), random_surfaces(rng, n_surf)
        tables, models = random_scenarios(rng, sec, surfs, int(rng.integers(1, 4)))
        systems = [section_system(sec, surfs)] + [section_system(s, f) for s, f in models]
        lam_div = min(_lambda_div(s, y) for s, y in zip([sec] + [s for s, _ in models], systems))
        if lam_div <= 0.05:
            continue
        data, limits, _ = random_file(rng, sec, surfs, float(min(1.1 * lam_div, 3.0)), "max-lift", sparse=sparse)
        data["schedule"]["objective"] = "robust-max-lift"
        data["schedule"]["scenarios"] = tables
        p = surfaces_problem_from_dict(data, file="random.toml")
        Ys = [unit_responses(sys, p.q) for sys in systems]
        ref = [highs_robust([Y[i] for Y in Ys], systems, limits) if lam <= 0.8 * lam_div else None
               for i, lam in enumerate(p.lambdas)]
        if all(r is None or r[0] != "optimal" or np.max(np.abs(r[2])) <= PHYSICAL_COMMAND for r in ref):
            return p, systems, limits, lam_div, ref


@pytest.mark.parametrize("n_surf", [3, 4])
def test_random_robust_problems_against_per_point_highs(n_surf: int) -> None:
    rng = np.random.default_rng(500 + n_surf)
    seen: dict[str, int] = {}
    for case in range(8):
        p, systems, limits, lam_div, ref = random_robust_case(rng, n_surf, sparse=case % 4 == 0)
        res = solve_surfaces(p)
        assert [sc.name for sc in res.scenarios] == ["nominal"] + [f"sc-{j}" for j in range(len(systems) - 1)]
        for i, lam in enumerate(p.lambdas):
            if lam > 0.8 * lam_div:
                assert res.status[i] == "excluded-divergence" and ref[i] is None
                seen["excluded-divergence"] = seen.get("excluded-divergence", 0) + 1
                continue
            hs, hv, _ = ref[i]
            assert res.status[i] == hs, (case, i, res.status[i], hs)
            seen[hs] = seen.get(hs, 0) + 1
            if hs == "optimal":
                assert res.worst_lift[i] == pytest.approx(hv, rel=REL, abs=REL * 1e-3)
                # each scenario's lift at the commands, by the test's own systems
                lifts = [sys.response(p.q[i:i + 1], res.commands[i])[0, sys.find_output("lift")] for sys in systems]
                assert min(lifts) == pytest.approx(res.worst_lift[i], rel=1e-9, abs=1e-12)
    assert seen.get("optimal", 0) > 40 and seen.get("unbounded", 0) > 0 and seen.get("excluded-divergence", 0) > 0


def _single(p: SurfacesProblem, k: int) -> SurfacesProblem:
    """max-lift on scenario k alone (its section and surfaces, the same limits and grid)."""
    sc = p.scenarios[k]
    return dataclasses.replace(p, section=sc.section, surfaces=sc.surfaces, objective="max-lift", scenarios=())


def test_robust_lies_between_the_single_scenario_optima() -> None:
    rng = np.random.default_rng(77)
    checked_upper = checked_lower = 0
    for case in range(8):
        p, systems, limits, _, _ = random_robust_case(rng, 3 + case % 2, sparse=False)
        res = solve_surfaces(p)
        ok = np.array([s == "optimal" for s in res.status])
        for k in range(len(p.scenarios)):
            own = solve_surfaces(_single(p, k))
            lift_k = own.output("lift")
            both = ok & np.array([s == "optimal" for s in own.status])
            # upper: no command does better in the worst scenario than scenario k's best in scenario k (slack: the
            # certified commands may pass a limit by 1e-7 relative; observed excess 2.5e-10)
            assert np.all(res.worst_lift[both] <= lift_k[both] * (1 + 1e-7) + 1e-12)
            checked_upper += int(both.sum())
            for i in np.flatnonzero(both):
                u = own.commands[i]
                ys = [sys.response(p.q[i:i + 1], u)[0] for sys in systems]
                feasible = all(abs(y[sys.find_output(lim.output)]) <= lim.bound * (1 + 1e-9)
                               for sys, y in zip(systems, ys) for lim in limits)
                if feasible:  # scenario k's optimum is a robust candidate: robust can only do better (up to the
                    # tie-break's floor, 1e-9 below the optimum, and the interior-point tolerance)
                    worst = min(y[sys.find_output("lift")] for sys, y in zip(systems, ys))
                    assert res.worst_lift[i] >= worst - 1e-8 * abs(worst) - 1e-12
                    checked_lower += 1
        nominal = solve_surfaces(_single(p, 0))
        assert np.all(res.worst_lift[ok] <= nominal.output("lift")[ok] * (1 + 1e-7) + 1e-12)
    assert checked_upper > 100 and checked_lower > 5


def test_a_scenario_that_changes_nothing_is_max_lift_on_the_nominal() -> None:
    rng = np.random.default_rng(9)
    for case in range(6):
        sec, surfs = random_section(rng), random_surfaces(rng, 3 + case % 2)
        lam_div = _lambda_div(sec, section_system(sec, surfs))
        data, _, _ = random_file(rng, sec, surfs, float(min(1.1 * lam_div, 3.0)), "max-lift", sparse=case % 3 == 0)
        plain = solve_surfaces(surfaces_problem_from_dict(data, file="f.toml"))
        data["schedule"].update(objective="robust-max-lift", scenarios=[{"name": "same"}])
        rob = solve_surfaces(surfaces_problem_from_dict(data, file="f.toml"))
        assert rob.status == plain.status
        ok = np.array([s == "optimal" for s in plain.status])
        assert ok.any()
        np.testing.assert_allclose(rob.worst_lift[ok], plain.output("lift")[ok], rtol=1e-8, atol=1e-12)
        np.testing.assert_allclose(rob.output("lift")[ok], plain.output("lift")[ok], rtol=1e-8, atol=1e-12)
        # the same tie-break (the nominal's sum |delta_s|): the same commands (observed 1.5e-9 rad at most)
        np.testing.assert_allclose(rob.commands[ok], plain.commands[ok], rtol=0, atol=1e-6)


def test_certification_refuses_a_perturbed_answer(monkeypatch: pytest.MonkeyPatch) -> None:
    p = load_surfaces_problem(ROOT / "problems" / "three-surfaces-robust.toml")
    real = srob.solve_system_lp

    def perturbed(*args: Any, **kwargs: Any) -> Any:
        lp = real(*args, **kwargs)
        return dataclasses.replace(lp, commands=lp.commands * 1.01)

    monkeypatch.setattr(srob, "solve_system_lp", perturbed)
    with pytest.raises(CertificationError, match="scenario"):
        solve_surfaces(p)


# -- the shipped problem and the outputs --------------------------------------------------------------------------

def test_shipped_robust_problem_outputs() -> None:
    p = load_surfaces_problem(ROOT / "problems" / "three-surfaces-robust.toml")
    assert p.objective == "robust-max-lift" and p.scenarios[0].name == "nominal" and len(p.scenarios) == 5
    res = solve_surfaces(p)
    files = render_surfaces_result(res, figures=False)
    sched = pd.read_csv(io.BytesIO(files["schedule.csv"]))
    scen = pd.read_csv(io.BytesIO(files["scenarios.csv"]))
    summary = json.loads(files["summary.json"])
    names = [sc.name for sc in p.scenarios]
    assert summary["scenarios"] == names
    assert summary["lambda_divergence"] == pytest.approx(min(summary["lambda_divergence_scenarios"].values()))
    assert list(scen["scenario"].unique()) == names
    assert list(scen.columns[:9]) == ["scenario", "lambda", "velocity_m_s", "dynamic_pressure_Pa", "lift_N", "cl",
                                      "alpha_deg", "status", "active_constraints"]
    by = scen.pivot(index="lambda", columns="scenario", values="lift_N")[names]
    np.testing.assert_allclose(sched["worst_lift_N"].to_numpy(), by.min(axis=1).to_numpy(), rtol=1e-12)
    solved = sched["status"] == "optimal"
    assert solved.sum() >= 15
    for i in np.flatnonzero(solved.to_numpy()):  # the named worst scenario has the smallest lift (ties: any of them)
        assert by.iloc[i][sched["worst_scenario"][i]] == pytest.approx(by.iloc[i].min(), rel=1e-9)
    nominal = scen[scen["scenario"] == "nominal"].drop(columns="scenario").reset_index(drop=True)
    for col in ("lift_N", "alpha_deg", "te_deg", "le_deg", "tab_deg", "le_hinge_moment_Nm"):
        np.testing.assert_allclose(nominal[col].to_numpy(), sched[col].to_numpy(), rtol=1e-12)
    # every scenario's deflections within the file's limits (the robust commands hold in each)
    for s, bound in (("te", 10.0), ("le", 20.0), ("tab", 15.0)):
        assert np.nanmax(np.abs(scen[f"{s}_deg"])) <= bound * (1 + 1e-7)
    assert "## Scenarios" in files["report.md"].decode()
    # the robust worst lift never beats the nominal max-lift schedule, and that schedule's commands are not
    # admissible in every scenario (the reason for the robust one; the description quantifies both)
    plain = solve_surfaces(dataclasses.replace(p, objective="max-lift", scenarios=()))
    ok = solved.to_numpy() & np.array([s == "optimal" for s in plain.status])
    assert np.all(sched["worst_lift_N"].to_numpy()[ok] <= plain.output("lift")[ok] * (1 + 1e-7))
    worst_ratio = 0.0
    for sc in p.scenarios[1:]:
        sys = section_system(sc.section, sc.surfaces)
        y = sys.response(p.q[ok], plain.commands[ok])
        for lim in p.limits:
            worst_ratio = max(worst_ratio, float(np.max(np.abs(y[:, sys.find_output(lim.output)]) / lim.bound)))
    assert worst_ratio > 1.05


# -- the file format ------------------------------------------------------------------------------------------------

def _base() -> dict[str, Any]:
    return tomllib.loads((ROOT / "problems" / "three-surfaces-robust.toml").read_text())


def _error(data: dict[str, Any]) -> ProblemError:
    with pytest.raises(ProblemError) as exc:
        surfaces_problem_from_dict(data, file="f.toml")
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith("f.toml: "), msg
    return exc.value


def _set(path: str, value: Any) -> dict[str, Any]:
    """The shipped file with the value at ``path`` (dotted; [k] indexes a list) set (or deleted for None)."""
    d = _base()
    keys = path.replace("[", ".").replace("]", "").split(".")
    node: Any = d
    for k in keys[:-1]:
        node = node[int(k)] if k.isdigit() else node.setdefault(k, {})
    last = keys[-1]
    if value is None:
        del node[last]
    else:
        node[last] = value
    return d


@pytest.mark.parametrize("path,value,table,key,words", [
    ("schedule.scenarios[0].surface.tab.stiffness_scale", 0.5, "schedule.scenarios[1].surface.tab",
     "stiffness_scale", ["rigid", "stiffness_Nm_per_rad"]),
    ("schedule.scenarios[0].surface.tab.wiggle", 1.0, "schedule.scenarios[1].surface.tab", "wiggle",
     ["unknown key", "cl, cm"]),
    ("schedule.scenarios[0].surface.tab.ch_tab", 1.0, "schedule.scenarios[1].surface.tab", "ch_tab",
     ["unknown key"]),
    ("schedule.scenarios[0].surface.tab.cl", "big", "schedule.scenarios[1].surface.tab", "cl", ['"big"', "number"]),
    ("schedule.scenarios[0].surface.flap", {"cl": 1.0}, "schedule.scenarios[1].surface", "flap",
     ["unknown surface", "te, le, tab"]),
    ("schedule.scenarios[0].surface", 3, "schedule.scenarios[1]", "surface", ["table of tables"]),
    ("schedule.scenarios[1].name", "nominal", "schedule.scenarios[2]", "name", ['"nominal"']),
    ("schedule.scenarios[1].name", "tab-weak", "schedule.scenarios[2]", "name", ["twice"]),
    ("schedule.scenarios[1].name", "Tab Weak", "schedule.scenarios[2]", "name", ['"Tab Weak"', "lower-case"]),
    ("schedule.scenarios[2].cl_alpha", -1.0, "schedule.scenarios[3]", "cl_alpha", ["-1", "(0, 100]"]),
    ("schedule.scenarios[2].e_over_c", 2.0, "schedule.scenarios[3]", "e_over_c", ["[-0.75, 0.75]"]),
    ("schedule.scenarios[2].source", "panel", "schedule.scenarios[3]", "source", ["unknown key"]),
    ("schedule.scenarios", ["paper-numerical"], "schedule", "scenarios", ["te/le shorthand", "[[schedule.scenarios]]"]),
    ("schedule.scenarios", None, "schedule", "scenarios", ["robust-max-lift", "[[schedule.scenarios]]"]),
    ("schedule.objective", "max-lift", "schedule", "scenarios", ["robust-max-lift", "max-lift"]),
    ("schedule.points", 30000, "schedule", "points", ["30000", "estimated", "reduce points"]),
])
def test_faults_name_file_table_key_value(path: str, value: Any, table: str, key: str, words: list[str]) -> None:
    err = _error(_set(path, value))
    assert (err.table, err.key) == (table, key), str(err)
    assert f"[{table}]" in str(err)
    for w in words:
        assert w in str(err), (w, str(err))


def test_both_stiffness_keys_refused() -> None:
    d = _base()
    d["surface"][1]["stiffness_Nm_per_rad"] = 4.0
    d["schedule"]["scenarios"][0]["surface"] = {"le": {"stiffness_scale": 0.5, "stiffness_Nm_per_rad": 1.0}}
    err = _error(d)
    assert err.table == "schedule.scenarios[1].surface.le" and "not both" in str(err)
    d["schedule"]["scenarios"][0]["surface"] = {"le": {"stiffness_scale": 0.5}}
    p = surfaces_problem_from_dict(d, file="f.toml")
    assert p.scenarios[1].surfaces[1].stiffness == pytest.approx(2.0)
    assert "le.stiffness_Nm_per_rad = 2 (nominal 4)" in p.scenarios[1].changes


def test_toml_forms_of_a_scenario() -> None:
    """[schedule.scenarios.surface.<name>] sub-tables and inline tables read alike."""
    head = (ROOT / "problems" / "three-surfaces.toml").read_text().replace('objective = "max-lift"',
                                                                            'objective = "robust-max-lift"')
    a = head + '\n[[schedule.scenarios]]\nname = "x"\ncl_alpha = 6.0\n[schedule.scenarios.surface.tab]\ncl = 1.5\n'
    b = head + '\n[[schedule.scenarios]]\nname = "x"\ncl_alpha = 6.0\nsurface = {tab = {cl = 1.5}}\n'
    pa = surfaces_problem_from_dict(tomllib.loads(a), file="a.toml")
    pb = surfaces_problem_from_dict(tomllib.loads(b), file="b.toml")
    assert pa.scenarios == pb.scenarios
    assert [sc.name for sc in pa.scenarios] == ["nominal", "x"]
    assert pa.scenarios[1].section.cl_alpha == 6.0 and pa.scenarios[1].surfaces[2].cl == 1.5
    assert pa.scenarios[1].surfaces[2].cm == pa.surfaces[2].cm  # untouched values are the nominal's
    assert pa.scenarios[0].surfaces == pa.surfaces and pa.scenarios[0].section == pa.section


def test_divergence_margin_uses_the_smallest_scenario_divergence() -> None:
    """Rigid surfaces: lambda_DIV = 1 / (e/c C_l_alpha + C_m_alpha) (Eq. 9 of the paper with the surfaces at their
    commands); a scenario with a larger e/c diverges first and sets the excluded points, not the nominal."""
    d = _base()
    d["section"]["e_over_c"] = 0.10
    d["limits"].pop("flutter_lambda")
    d["schedule"].update(points=40, scenarios=[{"name": "aft", "e_over_c": 0.15}, {"name": "tab-weak",
                                                                               "surface": {"tab": {"cl": 1.5}}}])
    p = surfaces_problem_from_dict(d, file="f.toml")
    lam_nominal = 1.0 / (0.10 * 2 * math.pi)
    lam_aft = 1.0 / (0.15 * 2 * math.pi)  # 1.061 < 1.592
    res = solve_surfaces(p)
    assert res.lambda_divergence == pytest.approx(lam_aft, rel=1e-12)
    assert [sc.lambda_divergence for sc in res.scenarios] == pytest.approx([lam_nominal, lam_aft, lam_nominal],
                                                                            rel=1e-12)
    excluded = p.lambdas > 0.8 * lam_aft
    assert 0 < excluded.sum() < p.lambdas.size and np.any(p.lambdas[excluded] < 0.8 * lam_nominal)
    assert [s == "excluded-divergence" for s in res.status] == list(excluded)
    assert all(s == "optimal" for s, e in zip(res.status, excluded) if not e)
