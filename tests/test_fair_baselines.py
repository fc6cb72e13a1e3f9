"""Fair baselines (issue 9 item 3): every fixed gearing may reverse its stick (both deflections change
sign) wherever that gives more lift, as the schedule may; ``stick`` says where it did; the gains table
compares with that baseline.

Guards against: baselines that keep the TE down past reversal and make negative lift (the unfair gains of
18.79 / 3.01 / 4.58 N quoted in the issue), a stick column that disagrees with the deflections, and
control power that is not lift at full stick per degree of full-stick TE (positive when the lift is).

The hand recomputation below uses only the static model's response (``gearing_opt.model.response.static_response``,
without the API's |command| <= pi/2 guard, since a unit TE command with r = -11.45 asks for gamma = -11.45 rad) (at unit commands, to build the 2x2 map of
the actual deflections, and at the final commands) and the problem's limit values: no code of
``optimise/`` is reused, so it is an independent check of ``baselines.py`` and ``report.gain_rows``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linprog

import gearing_opt as go
from gearing_opt.model.response import static_response as unbounded_response
from gearing_opt.optimise.section.baselines import baseline_frame
from gearing_opt.optimise.section.baselines_nonlinear import nonlinear_baseline
from gearing_opt.optimise.pair_rows import Q_SAMPLES, interior_samples
from gearing_opt.report import gain_rows

from .conftest import PROBLEMS, make_problem

PAPER = ["paper-ec-0.06365", "paper-ec-m0.08595", "paper-ec-0"]


def _outputs(resp: go.StaticResponse) -> dict[str, np.ndarray]:
    return {"te_deflection": resp.beta, "le_deflection": resp.gamma, "te_command": resp.beta_cmd,
            "le_command": resp.gamma_cmd, "alpha": resp.alpha, "le_incidence": resp.alpha - resp.gamma,
            "cl_max": resp.cl, "te_torque": resp.te_hinge_moment, "le_torque": resp.le_hinge_moment}


def _bounds(p: go.Problem) -> dict[str, float]:
    lim, act = p.limits, p.actuators
    out = {k: v for k, v in (("te_deflection", lim.te_deflection), ("le_deflection", lim.le_deflection),
                             ("te_command", lim.te_command), ("le_command", lim.le_command),
                             ("alpha", lim.alpha), ("le_incidence", lim.le_incidence), ("cl_max", lim.cl_max))
           if v is not None}
    if lim.torque:
        out["te_torque"], out["le_torque"] = act.te_torque_limit, act.le_torque_limit
    return out


def unit_commands(p: go.Problem, lam: float, r: float) -> tuple[float, float]:
    """The commands giving actual (beta, gamma) = (1, r) at lambda, from the response to unit commands."""
    z = unbounded_response(p, lam, 0.0, 0.0)
    e_b, e_g = unbounded_response(p, lam, 1.0, 0.0), unbounded_response(p, lam, 0.0, 1.0)
    jac = np.array([[float(e_b.beta - z.beta), float(e_g.beta - z.beta)],
                    [float(e_b.gamma - z.gamma), float(e_g.gamma - z.gamma)]])
    bc, gc = np.linalg.solve(jac, [1.0, r])
    return float(bc), float(gc)


def hand_magnitude(p: go.Problem, lam: float, bc: float, gc: float) -> float:
    """The largest multiple of the commands (bc, gc) that meets every limit at lambda and, with
    ``q_margin = m``, at every lambda (1 + s m) of the schedule's sample set (same commands)."""
    lams = [lam] + [lam * (1.0 + p.limits.q_margin * s) for s in Q_SAMPLES if p.limits.q_margin > 0]
    mag = math.inf
    for lq in lams:
        outs = _outputs(unbounded_response(p, lq, bc, gc))
        mag = min([mag] + [bound / abs(float(outs[k])) for k, bound in _bounds(p).items() if abs(float(outs[k])) > 0])
    if p.schedule.te_deflection is not None:
        mag = min(mag, p.schedule.te_deflection)
    return mag


def hand_baseline(p: go.Problem, lam: float, r: float) -> tuple[float, float, int]:
    """(lift [N], beta [rad], stick) of the fixed actual gearing r at one lambda, by hand, with the limits
    at grid points (and under q_margin) only: the unit commands, the largest magnitude every limit and
    the schedule cap allow, and the better stick."""
    bc, gc = unit_commands(p, lam, r)
    mag = hand_magnitude(p, lam, bc, gc)
    up = float(unbounded_response(p, lam, mag * bc, mag * gc).lift)
    down = float(unbounded_response(p, lam, -mag * bc, -mag * gc).lift)
    return (down, -mag, -1) if down > up else (up, mag, 1)


def hand_schedule(p: go.Problem, lam: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lift [N], beta [rad], stick) of the fixed gearing r at consecutive grid points ``lam``, flown as a
    schedule: the pointwise magnitudes of :func:`hand_baseline`, and with ``[schedule] between_points``
    the largest total lift (HiGHS, on rows built here from the model's response) such that every limit
    also holds at the interior samples t = k / (K + 1) of each interval for the interpolated commands
    u(t) = (1 - t) stick_i b_i u1_i + t stick_j b_j u1_j."""
    n = lam.size
    u1 = np.array([unit_commands(p, float(x), r) for x in lam])
    mag = np.array([hand_magnitude(p, float(x), *u1[i]) for i, x in enumerate(lam)])
    unit_lift = np.array([float(unbounded_response(p, float(x), *u1[i]).lift) for i, x in enumerate(lam)])
    stick = np.where(unit_lift < 0, -1.0, 1.0)
    b = mag.copy()
    if p.schedule.between_points and n > 1:
        k_int = interior_samples(lam, np.arange(n - 1))
        t = np.arange(1, k_int + 1) / (k_int + 1)
        a_rows, rhs = [], []
        bounds = _bounds(p)
        for i in range(n - 1):
            lt = (1 - t) * lam[i] + t * lam[i + 1]
            z = _outputs(unbounded_response(p, lt, 0.0 * lt, 0.0 * lt))
            yi = _outputs(unbounded_response(p, lt, np.full_like(lt, u1[i, 0]), np.full_like(lt, u1[i, 1])))
            yj = _outputs(unbounded_response(p, lt, np.full_like(lt, u1[i + 1, 0]), np.full_like(lt, u1[i + 1, 1])))
            for key, bound in bounds.items():
                ci = (1 - t) * stick[i] * (yi[key] - z[key]) / bound
                cj = t * stick[i + 1] * (yj[key] - z[key]) / bound
                for sg in (1.0, -1.0):
                    for c_i, c_j in zip(sg * ci, sg * cj):
                        row = np.zeros(n)
                        row[i], row[i + 1] = c_i, c_j
                        a_rows.append(row)
                        rhs.append(1.0)
        sol = linprog(-np.abs(unit_lift), A_ub=np.array(a_rows), b_ub=np.array(rhs),
                      bounds=[(0.0, m) for m in mag], method="highs")
        assert sol.status == 0
        b = np.minimum(sol.x, mag)
    lift = np.array([float(unbounded_response(p, float(x), *(stick[i] * b[i] * u1[i])).lift) for i, x in enumerate(lam)])
    return lift, stick * b, stick


def _check_against_hand(res: go.Result, rel: float) -> None:
    """Every baseline row of ``res`` and every mean/min gain equal :func:`hand_schedule` (rel on lift)."""
    p = res.problem
    sched = res.schedule
    rows = {g.gearing: g for g in gain_rows(p, sched, res.baselines)}
    for gearing, b in res.baselines.groupby("gearing", sort=False):
        r = float(b["r"].iloc[0])
        b = b[np.isfinite(b["lift_N"].to_numpy())]
        lam = b["lambda"].to_numpy()
        diffs = []
        lifts, betas, sticks = np.full(lam.size, np.nan), np.full(lam.size, np.nan), np.full(lam.size, np.nan)
        # segments of consecutive grid points (the schedule's intervals)
        grid = p.lambdas()
        gi = np.array([int(np.argmin(np.abs(grid - x))) for x in lam])
        cuts = np.flatnonzero(np.diff(gi) != 1) + 1
        for seg in np.split(np.arange(lam.size), cuts):
            if seg.size:
                lifts[seg], betas[seg], sticks[seg] = hand_schedule(p, lam[seg], r)
        scale = max(1.0, float(np.max(np.abs(lifts))))
        np.testing.assert_allclose(b["lift_N"], lifts, rtol=rel, atol=rel * scale, err_msg=str(gearing))
        np.testing.assert_allclose(np.radians(b["beta_deg"]), betas, rtol=rel, atol=1e-12)
        np.testing.assert_array_equal(b["stick"], sticks)
        # control power: lift over the one full-stick TE travel (the cap, else the TE deflection limit)
        travel = p.schedule.te_deflection if p.schedule.te_deflection is not None else p.limits.te_deflection
        np.testing.assert_allclose(b["control_power_N_per_deg"], lifts / math.degrees(travel), rtol=rel,
                                   atol=rel * scale)
        for x, lift in zip(lam, lifts):
            s = sched[np.isclose(sched["lambda"], x, rtol=0, atol=1e-12)]
            if len(s) and s["status"].iloc[0] == "optimal":
                diffs.append(float(s["lift_N"].iloc[0]) - lift)
        g = rows[str(gearing)]
        assert g.points == len(diffs)
        assert g.mean_gain_N == pytest.approx(float(np.mean(diffs)), abs=rel * scale)
        assert g.min_gain_N == pytest.approx(float(np.min(diffs)), abs=rel * scale)


@pytest.fixture(scope="module")
def solved() -> dict[str, go.Result]:
    out = {n: go.solve(go.load_problem(PROBLEMS / f"{n}.toml")) for n in PAPER}
    # the shipped file states q_margin = 0.02; without it the baselines' grid-point magnitudes alone break a
    # limit between points by more (test_between_point_baselines_hold_every_limit_between_points)
    out["paper-ec-0.06365 q_margin=0"] = go.solve(go.replace_problem(go.load_problem(
        PROBLEMS / "paper-ec-0.06365.toml"), limits={"q_margin": 0.0}))
    return out


@pytest.mark.parametrize("name", PAPER)
def test_gains_recomputed_by_hand(solved: dict[str, go.Result], name: str) -> None:
    """Paper problems (limits also between grid points, the default): every baseline row and every
    mean/min gain equal the hand recomputation (1e-7 relative: the between-point cut is an LP)."""
    _check_against_hand(solved[name], 1e-7)


@pytest.mark.parametrize("between", [False, True])
def test_q_margin_baselines_by_hand(between: bool) -> None:
    """Defect: the baselines ignored q_margin (r = 0 at lambda 1.5 stayed at beta -4.384 deg, 19.19 N with
    q_margin 0.05 while the schedule held every limit at +/-5 % q). Now each baseline's commands meet every
    limit at lambda (1 + s q_margin) too (hand recomputation), and the r = 0 point at 1.5 is bound by alpha
    at the upper q sample: at those commands alpha(1.5 * 1.05) = 8 deg by hand."""
    p = go.replace_problem(go.load_problem(PROBLEMS / "paper-ec-0.06365.toml"), limits={"q_margin": 0.05},
                           schedule={"between_points": between})
    res = go.solve(p)
    _check_against_hand(res, 1e-7 if between else 1e-9)
    b0 = res.baselines[(res.baselines["gearing"] == "0") & np.isclose(res.baselines["lambda"], 1.5)].iloc[0]
    assert b0["lift_N"] < 19.18  # the grid-point-only value was 19.1888 N
    bc, gc = unit_commands(p, 1.5, 0.0)
    beta = math.radians(b0["beta_deg"])
    hi = unbounded_response(p, 1.5 * 1.05, beta * bc, beta * gc)
    assert abs(math.degrees(float(hi.alpha))) == pytest.approx(8.0, rel=1e-9)
    assert "alpha@q_margin" in b0["limiting_constraint"].split(";")


def test_between_point_baselines_hold_every_limit_between_points(solved: dict[str, go.Result]) -> None:
    """A baseline is a fixed gearing flown as a schedule: its interpolated commands meet every limit on a
    dense grid (24 points per interval) to 1e-4 relative, by hand from the model's response; the pointwise
    magnitudes alone (grid points only) would exceed a limit between points on paper-ec-0.06365 (without its
    q_margin) by more."""
    worst_pointwise = 0.0
    for name, res in solved.items():
        p = res.problem
        bounds = _bounds(p)
        for gearing, b in res.baselines.groupby("gearing", sort=False):
            r = float(b["r"].iloc[0])
            b = b[np.isfinite(b["lift_N"].to_numpy())]
            lam = b["lambda"].to_numpy()
            beta = np.radians(b["beta_deg"].to_numpy())
            u = np.array([unit_commands(p, float(x), r) for x in lam])
            pointwise = np.array([hand_magnitude(p, float(x), *u[i]) for i, x in enumerate(lam)])
            stick = b["stick"].to_numpy()
            for i in range(lam.size - 1):
                if not np.isclose(lam[i + 1] - lam[i], 0.05, atol=1e-9):
                    continue
                t = np.linspace(0, 1, 25)[1:-1]
                lt = (1 - t) * lam[i] + t * lam[i + 1]
                for mags, track in ((beta, False), (stick * pointwise, True)):
                    cmd = (1 - t)[:, None] * mags[i] * u[i] + t[:, None] * mags[i + 1] * u[i + 1]
                    outs = _outputs(unbounded_response(p, lt, cmd[:, 0], cmd[:, 1]))
                    v = max(float(np.max(np.abs(outs[k]) / bd)) - 1.0 for k, bd in bounds.items())
                    if track:
                        worst_pointwise = max(worst_pointwise, v)
                    else:
                        assert v <= 1e-4, (name, gearing, lam[i])
    assert worst_pointwise > 1e-4


@pytest.mark.parametrize("name", PAPER)
def test_reversed_stick_baseline_lifts_upward_past_reversal(solved: dict[str, go.Result], name: str) -> None:
    """Past lambda_REV(0) = 0.8313 (Eq. 7) the r = 0 wing flies with the TE up (stick -1) and positive lift;
    before it with the TE down. Its L_eff stays Eq. (15) (negative past reversal), as the paper plots it."""
    res = solved[name]
    p = res.problem
    b0 = res.baselines[(res.baselines["gearing"] == "0") & res.baselines["lift_N"].notna()]
    lam = b0["lambda"].to_numpy()
    lam_rev = go.lambda_reversal(p.derivatives, 0.0)
    assert lam_rev == pytest.approx(0.8313, abs=1e-4)
    np.testing.assert_array_equal(b0["stick"].to_numpy(), np.where(lam > lam_rev, -1.0, 1.0))
    assert np.all(np.sign(b0["beta_deg"].to_numpy()) == b0["stick"].to_numpy())
    assert np.all(b0["lift_N"].to_numpy() >= 0)
    np.testing.assert_allclose(b0["L_eff"], go.lift_effectiveness(p.derivatives, p.section.e_over_c, lam, 0.0),
                               rtol=1e-9)


def test_fair_gains_are_below_the_te_down_gains(solved: dict[str, go.Result]) -> None:
    """Against the TE-down-only r = 0 wing (its lift is -|lift| where the fair one reversed) the mean gains
    are those of the issue (18.79 / 3.01 / 4.58 N, on the schedule of the time); the fair ones are
    smaller, and positive (the schedule may fly every baseline's deflections)."""
    for name in PAPER:
        res = solved[name]
        g0 = next(g for g in gain_rows(res.problem, res.schedule, res.baselines) if g.gearing == "0")
        b0 = res.baselines[res.baselines["gearing"] == "0"].set_index("lambda")
        ok = res.schedule[res.schedule["status"] == "optimal"].set_index("lambda")["lift_N"]
        common = ok.index.intersection(b0.dropna(subset=["lift_N"]).index)
        te_down = b0.loc[common, "lift_N"] * b0.loc[common, "stick"]
        unfair = float((ok[common] - te_down).mean())
        assert 0 < g0.mean_gain_N < unfair
        assert g0.min_gain_N >= -1e-9


def test_small_deflections_are_reported_as_zero() -> None:
    """Issue 13 item 8: r = 0 gives gamma = 0 exactly (not -4e-18) in baselines.csv."""
    p = go.load_problem(PROBLEMS / "paper-ec-m0.08595-compliant.toml")
    lam = p.lambdas()
    bl = baseline_frame(p, lam, np.ones(lam.shape, bool))
    g = bl[bl["gearing"] == "0"]["gamma_deg"].dropna().to_numpy()
    assert g.size and np.all(g == 0.0)


@pytest.mark.parametrize("lift_model", ["saturating"])
def test_nonlinear_baseline_reverses_its_stick_too(lift_model: str) -> None:
    """Saturating lift (odd in the state): past reversal the scanned baseline reverses its stick, its lift is
    the negative of the TE-down one (1e-8 relative) and positive; before reversal it keeps the TE down."""
    p = make_problem(limits={"te_deflection_deg": 10.0, "le_deflection_deg": 20.0, "alpha_deg": 6.0},
                     aero={"lift_model": lift_model, "cl_saturation": 0.6}, schedule={"solver": "nonlinear"})
    lam = np.array([0.3, 0.6, 1.0, 1.2])
    out = nonlinear_baseline(p, lam, 0.0)
    lam_rev = go.lambda_reversal(p.derivatives, 0.0)
    np.testing.assert_array_equal(out["stick"], np.where(lam > lam_rev, -1.0, 1.0))
    assert np.all(out["lift_N"] > 0)
    assert np.all(np.sign(out["beta_deg"]) == out["stick"])
    # the TE-down response at the same magnitude lifts the other way past reversal
    from gearing_opt.model.equilibrium import SectionModel
    from gearing_opt.model.lift_factory import lift_model_for
    from gearing_opt.optimise.section.baselines_nonlinear import states_at_gearing

    m = SectionModel.from_problem(p, lift_model=lift_model_for(p))
    b = np.radians(np.abs(out["beta_deg"]))
    resp, bad = states_at_gearing(p, m, lam, b, 0.0)
    assert not any(bad)
    np.testing.assert_allclose(resp.lift * out["stick"], out["lift_N"], rtol=1e-8)


def test_q_margin_names_only_limits_that_vary_with_q() -> None:
    """Rigid servos: the TE deflection is its command at every q, so a baseline stopped by it at the grid point
    names ``te_deflection`` alone (no ``te_deflection@q_margin`` copy of the same row); its TE is then at the
    limit exactly (10 deg, by the problem file) and the hand magnitude at the q samples agrees."""
    p = go.replace_problem(go.load_problem(PROBLEMS / "paper-ec-0.06365.toml"), limits={"q_margin": 0.05},
                           schedule={"between_points": False})
    lam = p.lambdas()[:6]
    bl = baseline_frame(p, lam, np.ones(lam.shape, bool))
    assert not bl["limiting_constraint"].str.contains("te_deflection@q_margin").any()
    r0 = bl[bl["gearing"] == "0"]
    te = r0[r0["limiting_constraint"] == "te_deflection"]
    assert len(te)
    np.testing.assert_allclose(np.abs(te["beta_deg"]), 10.0, rtol=1e-12)
    for x in te["lambda"]:
        assert hand_magnitude(p, float(x), *unit_commands(p, float(x), 0.0)) == pytest.approx(math.radians(10.0),
                                                                                              rel=1e-9)
