"""Fixed-gearing baselines over a LinearAeroelasticSystem (optimise/fixed_gearing.py) and of [[surface]] files.

Independent checks: the magnitude against a scan-and-bisect of t with ``system.response`` (the system's own
solve, not the output maps), the actual deflections against the gearing, the stick against both signs flown
by hand, q_margin and between-point rows on dense grids written here, the schedule's lift against every
baseline's (the optimum has more freedom under the same limits), the closed-form reversal against a root of
the response, and the CLI's files.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from gearing_opt.optimise.surfaces.baselines import gearing_reversal_lambda, surfaces_baseline_gearings
from gearing_opt.optimise.surfaces.schedule import solve_surfaces
from gearing_opt.optimise.fixed_gearing import baseline_grid, fixed_gearing_baseline
from gearing_opt.files.schema import ProblemError
from gearing_opt.files.surfaces import surfaces_problem_from_dict
from gearing_opt.system import OutputLimit, section_system
from gearing_opt.system.linear import LinearAeroelasticSystem

from ._cli_helpers import ROOT, run_cli
from .test_surfaces_problem import random_file
from .test_system_section import random_section, random_surfaces


def random_case(rng: np.random.Generator, n: int, rigid: bool) -> tuple[LinearAeroelasticSystem, list[OutputLimit],
                                                                       np.ndarray]:
    """A random section system (every servo rigid, or at least one compliant), limits on every kind of
    output, and a grid below 0.7 of its divergence pressure."""
    while True:
        surfs = random_surfaces(rng, n)
        if rigid:
            surfs = [s.__class__(**{**s.__dict__, "stiffness": math.inf}) for s in surfs]
        elif all(not s.compliant for s in surfs):
            continue
        system = section_system(random_section(rng), surfs)
        qd = system.divergence_pressure()
        if math.isfinite(qd):
            break
    lims = [OutputLimit("alpha", math.radians(rng.uniform(4, 12))), OutputLimit("cl", rng.uniform(0.4, 1.5))]
    for s in surfs:
        lims.append(OutputLimit(s.name, math.radians(rng.uniform(5, 20))))
        if s.compliant:
            lims.append(OutputLimit(f"{s.name}_cmd", math.radians(rng.uniform(5, 25))))
        lims.append(OutputLimit(f"{s.name}_hinge_moment", rng.uniform(0.05, 1.0)))
        if s.edge == "leading":
            lims.append(OutputLimit(f"{s.name}_incidence", math.radians(rng.uniform(6, 15))))
    return system, lims, np.linspace(0.02, 0.7, 12) * qd


def worst(system: LinearAeroelasticSystem, lims: list[OutputLimit], y: np.ndarray) -> np.ndarray:
    """Largest |y_k| / b_k over the limits, per row of outputs ``y`` (n, p)."""
    return np.max(np.stack([np.abs(y[:, system.find_output(lim.output)]) / lim.bound for lim in lims], 1), axis=1)


def commands_for(system: LinearAeroelasticSystem, q: float, g: np.ndarray) -> np.ndarray:
    """The commands whose actual deflections are ``g``, from the responses to unit commands (system.solve)."""
    m = len(system.inputs)
    y = system.response(np.full(m, q), np.eye(m))  # row j: outputs at command e_j
    md = y[:, [system.find_output(s) for s in system.inputs]].T  # column j: deflections of command e_j
    return np.linalg.solve(md, g)


def commands_at(system: LinearAeroelasticSystem, qs: np.ndarray, g: np.ndarray) -> np.ndarray:
    """:func:`commands_for` at every pressure of ``qs`` at once (nq, m): the same unit responses and solves."""
    m = len(system.inputs)
    y = system.response(np.repeat(qs, m), np.tile(np.eye(m), (qs.size, 1))).reshape(qs.size, m, -1)
    md = y[:, :, [system.find_output(s) for s in system.inputs]].transpose(0, 2, 1)
    return np.linalg.solve(md, np.broadcast_to(g, (qs.size, m))[..., None])[..., 0]


def brute_magnitude(system: LinearAeroelasticSystem, lims: list[OutputLimit], q: float, c: np.ndarray) -> float:
    """Largest t with every limit held at commands t c: a scan of [0, t_hi] then bisection (system.response)."""
    t_hi = 1.0
    while worst(system, lims, system.response([q], t_hi * c))[0] <= 1.0:
        t_hi *= 2.0
    ts = np.linspace(0.0, t_hi, 401)
    ok = worst(system, lims, system.response(np.full(ts.size, q), ts[:, None] * c[None, :])) <= 1.0
    lo, hi = ts[np.flatnonzero(ok)[-1]], ts[np.flatnonzero(~ok)[0]]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if worst(system, lims, system.response([q], mid * c))[0] <= 1.0:
            lo = mid
        else:
            hi = mid
    return lo


@pytest.mark.parametrize("rigid", [True, False])
@pytest.mark.parametrize("n", [3, 4])
def test_magnitude_and_stick_against_brute_force(n: int, rigid: bool) -> None:
    rng = np.random.default_rng(10 * n + rigid)
    flips = 0
    for _ in range(4):
        system, lims, q = random_case(rng, n, rigid)
        g = rng.normal(size=n)
        g[0] = 1.0
        b = fixed_gearing_baseline(baseline_grid(system, q, lims), g, label="random")
        for i, qi in enumerate(q):
            c = commands_for(system, qi, g)
            assert b.unit[i] == pytest.approx(c, rel=1e-9, abs=1e-12)
            delta = b.values[i, [system.find_output(s) for s in system.inputs]]
            assert delta == pytest.approx(b.sign[i] * b.magnitude[i] * g, rel=1e-9, abs=1e-14)  # actual = t g
            assert b.magnitude[i] == pytest.approx(brute_magnitude(system, lims, qi, c), rel=1e-9)
            t = b.magnitude[i]
            up, down = (system.response([qi], s * t * c)[0, system.find_output("lift")] for s in (1.0, -1.0))
            assert b.sign[i] == (1.0 if up >= down else -1.0)
            assert b.objective[i] == pytest.approx(max(up, down), rel=1e-9)
            flips += b.sign[i] < 0
    assert flips > 0  # the reversed stick is chosen somewhere


def test_q_margin_rows_hold_on_a_dense_check() -> None:
    rng = np.random.default_rng(5)
    hits = 0
    for _ in range(4):
        system, lims, q = random_case(rng, 3, False)
        g = np.r_[1.0, rng.normal(size=2)]
        m = 0.2
        plain = fixed_gearing_baseline(baseline_grid(system, q, lims), g)
        b = fixed_gearing_baseline(baseline_grid(system, q, lims, q_margin=m), g)
        for i, qi in enumerate(q):
            qs = qi * (1.0 + m * np.linspace(-1.0, 1.0, 41))
            y = system.response(qs, np.broadcast_to(b.commands[i], (qs.size, 3)))
            assert np.max(worst(system, lims, y)) <= 1.0 + 1e-3  # second order between the 8 samples
            assert b.magnitude[i] <= plain.magnitude[i] * (1 + 1e-12)
            if any(n.endswith("@q_margin") for n in b.binding[i]):
                hits += 1
                y8 = system.response(qi * (1.0 + m * np.array([-1, -.75, -.5, -.25, .25, .5, .75, 1.0])),
                                     np.broadcast_to(b.commands[i] * (1 + 1e-6), (8, 3)))
                assert np.max(worst(system, lims, y8)) > 1.0  # maximal: a sample binds
    assert hits > 0


def test_between_rows_hold_on_a_dense_check() -> None:
    rng = np.random.default_rng(8)
    cut = 0
    for _ in range(6):
        system, lims, q = random_case(rng, 4, False)
        q = q[::2]  # a coarse grid: interpolated commands leave the limits
        g = np.r_[1.0, rng.normal(size=3)]
        plain = fixed_gearing_baseline(baseline_grid(system, q, lims), g)
        b = fixed_gearing_baseline(baseline_grid(system, q, lims, between_samples=16), g)
        assert np.all(b.magnitude <= plain.magnitude * (1 + 1e-12))
        for i in range(q.size - 1):
            tau = np.linspace(0.0, 1.0, 97)
            qt = (1 - tau) * q[i] + tau * q[i + 1]
            u = (1 - tau)[:, None] * b.commands[i] + tau[:, None] * b.commands[i + 1]
            assert np.max(worst(system, lims, system.response(qt, u))) <= 1.0 + 1e-3
            ts = np.arange(1, 17) / 17
            us = (1 - ts)[:, None] * b.commands[i] + ts[:, None] * b.commands[i + 1]
            assert np.max(worst(system, lims, system.response((1 - ts) * q[i] + ts * q[i + 1], us))) <= 1 + 1e-9
        cut += sum(any(n.endswith("@between") for n in bind) for bind in b.binding)
        # the LP keeps the pointwise magnitudes wherever no interior row cuts them
        same = np.array([not any(n.endswith("@between") for n in bind) for bind in b.binding])
        assert b.magnitude[same] == pytest.approx(plain.magnitude[same], rel=1e-9)
    assert cut > 0


@pytest.mark.parametrize("objective", ["max-lift", "max-control-power"])
def test_the_schedule_lifts_at_least_as_much_as_every_baseline(objective: str) -> None:
    rng = np.random.default_rng(77 + len(objective))
    compared = 0
    for _ in range(8):
        n = int(rng.integers(3, 5))
        sec, surfs = random_section(rng), random_surfaces(rng, n)
        sys_ = section_system(sec, surfs)
        lam_div = sys_.divergence_pressure() * sec.area * sec.chord / sec.k_alpha
        data, _, _ = random_file(rng, sec, surfs, float(min(0.8 * lam_div, 3.0)), objective)
        data["compare"] = {"gearing": [{f"s{k}": float(rng.normal()) for k in range(1, n)}]}
        res = solve_surfaces(surfaces_problem_from_dict(data))
        lift = res.output("lift")
        ok = np.array([s == "optimal" for s in res.status])
        held = res.problem.held
        for b in res.baselines:
            pts = ok & np.isfinite(b.output("lift"))
            if objective != "max-lift":  # like with like where the baseline flies the reference at the held value
                pts &= b.output("s0") >= held * (1 - 1e-9)  # (not reversed: the schedule holds +held)
            assert np.all(lift[pts] >= b.output("lift")[pts] - 1e-7 * np.maximum(1.0, np.abs(lift[pts])))
            compared += int(pts.sum())
    assert compared > 40


def test_reversal_closed_form_and_reversal_free_label() -> None:
    rng = np.random.default_rng(3)
    for _ in range(6):
        sec, surfs = random_section(rng), random_surfaces(rng, 3)
        sys_ = section_system(sec, surfs)
        lam_div = sys_.divergence_pressure() * sec.area * sec.chord / sec.k_alpha
        data, _, _ = random_file(rng, sec, surfs, float(min(0.8 * lam_div, 3.0)), "max-lift")
        p = surfaces_problem_from_dict(data)
        pitch = sec.e_over_c * sec.cl_alpha + sec.cm_alpha  # deflections prescribed: only the pitch row responds
        top = min(lam_div, 1.0 / pitch if pitch > 0 else math.inf, 60.0)
        for label, g in surfaces_baseline_gearings(p, lam_div):
            lam = np.linspace(1e-3, 0.999 * top, 4000)
            qs = lam * sec.k_alpha / (sec.area * sec.chord)
            gv = np.array([g[s.name] for s in surfs])
            unit = sys_.response(qs[::8], commands_at(sys_, qs[::8], gv))[:, 0]
            signs = np.sign(unit)
            rev = gearing_reversal_lambda(p, g, lam_div)
            if top == 60.0 and rev > lam[-1]:  # beyond the scan (no divergence at all)
                continue
            if math.isfinite(rev):
                k = np.flatnonzero(signs[1:] != signs[:-1])[0]
                assert lam[::8][k] <= rev <= lam[::8][k + 1]
            else:
                assert np.all(signs == signs[0])
            if label == "reversal-free":
                assert abs(sum(s.cm * g[s.name] for s in surfs)) < 1e-12  # the moment cancels
        assert surfaces_baseline_gearings(p)[0] == ("s0 alone", {s.name: float(s.name == "s0") for s in surfs})


def _three() -> dict:
    import tomllib

    return tomllib.loads((ROOT / "problems" / "three-surfaces.toml").read_text())


@pytest.mark.parametrize("gearing,fault", [([{"lee": 1.0}], "lee = 1.0: not a surface"),
                                           ([{"te": 2.0}], "te = 2.0: the reference's own ratio can only be 1"),
                                           ([{"le": 1001.0}], "le = 1001.0: must be a finite number"),
                                           ([{"le": math.nan}], "le = nan: must be a finite number"),
                                           ("x", "must be a list of inline tables")])
def test_compare_faults_are_one_line(gearing: object, fault: str) -> None:
    d = _three()
    d["compare"] = {"gearing": gearing}
    with pytest.raises(ProblemError) as exc:
        surfaces_problem_from_dict(d, file="f.toml")
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith("f.toml: [compare]") and fault in msg and "gearing" in msg
    assert exc.value.table == "compare" and exc.value.key == "gearing"


def test_three_surfaces_through_the_cli(tmp_path: Path) -> None:
    text = (ROOT / "problems" / "three-surfaces.toml").read_text() + \
        '\n[compare]\ngearing = [{le = -0.5, tab = 0.3}]\n'
    f = tmp_path / "three-surfaces.toml"
    f.write_text(text)
    run = run_cli("solve", str(f), "-o", str(tmp_path / "out"), "--no-figures", cwd=ROOT)
    assert run.returncode == 0, run.stderr
    out = tmp_path / "out" / "three-surfaces"
    base = pd.read_csv(out / "baselines.csv")
    assert list(base.columns) == ["baseline", "lambda", "dynamic_pressure_Pa", "stick", "lift_N", "te_deg",
                                  "le_deg", "tab_deg", "binding", "control_power_N_per_deg"]
    assert list(dict.fromkeys(base["baseline"])) == ["te alone", "le alone", "tab alone", "reversal-free",
                                                     "compare 1"]
    c = base[(base["baseline"] == "compare 1") & base["lift_N"].notna()]
    assert c["le_deg"].to_numpy() == pytest.approx(-0.5 * c["te_deg"].to_numpy(), rel=1e-9)
    assert c["tab_deg"].to_numpy() == pytest.approx(0.3 * c["te_deg"].to_numpy(), rel=1e-9)
    te = base[base["baseline"] == "te alone"]
    assert te["control_power_N_per_deg"].to_numpy() == pytest.approx(te["lift_N"].to_numpy() / 10.0, nan_ok=True)
    sched = pd.read_csv(out / "schedule.csv")
    summary = json.loads((out / "summary.json").read_text())
    for g in summary["gains"]:
        b = base[base["baseline"] == g["baseline"]].reset_index(drop=True)
        ok = (sched["status"] == "optimal") & b["lift_N"].notna()
        diff = sched["lift_N"][ok] - b["lift_N"][ok]
        assert g["points"] == int(ok.sum()) and g["mean_gain_N"] == pytest.approx(diff.mean(), rel=1e-8)
        assert g["min_gain_N"] == pytest.approx(diff.min(), rel=1e-8) and g["min_gain_N"] > 0
    te_gain = summary["gains"][0]
    assert te_gain["r"] == 0.0 and te_gain["lambda_reversal"] == pytest.approx(summary["lambda_reversal_r0"])
    assert te_gain["stick_reversed_from"] == pytest.approx(0.9)  # te alone flies TE up past lambda_REV 0.859
    assert "## Gains over the baselines" in (out / "report.md").read_text()


def test_a_surface_left_at_rest_is_no_limit_on_the_gearing() -> None:
    """s1 alone, compliant servos: s0's deflection is 0 up to rounding (solved through M_delta^-1), so a limit on s0
    alone leaves the magnitude unbounded (a 1e-18 residual gave t = 1e17 and a violated limit)."""
    rng = np.random.default_rng(12)
    system, _, q = random_case(rng, 3, False)
    b = fixed_gearing_baseline(baseline_grid(system, q, [OutputLimit("s0", 0.2)]), np.array([0.0, 1.0, 0.0]))
    assert np.all(np.isinf(b.magnitude)) and all(bind == ("unbounded",) for bind in b.binding)
    assert np.all(np.isnan(b.commands))
