"""Figures a notebook user can restyle (issue 13 item 5) and that mark the validity limits (issue 9 item 6).

Guards against: figures returned only as PNG bytes or tied to pyplot state, a hand-drawn legend that
``ax.get_legend()`` cannot find, figures drawn against lambda for a velocity schedule, a missing lambda_DIV
or lambda_F mark, the schedule's L_eff drawn through zero where only its TE flips, control power of the
fixed gearings drawn without limits, and the paper's Fig. 3 curves drawn across the divergence pole.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import gearing_opt as go
from gearing_opt.model.conversions import dynamic_pressure_from_lambda, velocity_from_lambda
from gearing_opt.report.figures.section import FIGURE_KINDS, figure_png, make_figure, render_figures

from .conftest import PROBLEMS


@pytest.fixture(scope="module")
def res_m() -> go.Result:
    """paper-ec-m0.08595 solved point by point over its whole range (no flutter exclusion, no rate rows),
    where the optimum flips its TE near lambda 0.93 (issue 9)."""
    import dataclasses

    p = go.load_problem(PROBLEMS / "paper-ec-m0.08595.toml")
    p = dataclasses.replace(p, limits=dataclasses.replace(p.limits, flutter_lambda=None),
                            schedule=dataclasses.replace(p.schedule, deflection_rate=None))
    return go.solve(p)


@pytest.fixture(scope="module")
def res_p() -> go.Result:
    return go.solve(go.load_problem(PROBLEMS / "paper-ec-0.06365.toml"))


def _fig(res: go.Result, kind: str, **kw: object):  # type: ignore[no-untyped-def]
    return make_figure(kind, res.problem, res.schedule, res.baselines, res.summary, res.scenarios, **kw)


def _vlines(ax) -> dict[str, float]:  # type: ignore[no-untyped-def]
    """label -> x of the vertical lines of an axes."""
    out = {}
    for ln in ax.lines:
        x = np.asarray(ln.get_xdata(), float)
        if x.size == 2 and x[0] == x[1]:
            out[str(ln.get_label())] = float(x[0])
    return out


def test_kinds_and_signature(res_m: go.Result) -> None:
    from matplotlib.figure import Figure

    assert set(FIGURE_KINDS) >= {"lift", "lift_effectiveness", "control_power", "control_power_theory", "schedule",
                                 "limits", "scenarios"}
    for kind in FIGURE_KINDS:
        if kind == "scenarios":
            continue
        a, b = _fig(res_m, kind), _fig(res_m, kind)
        assert isinstance(a, Figure) and a is not b, kind
        assert a.axes[0].get_legend() is not None, kind  # matplotlib's own legend
        assert figure_png(a) == figure_png(b), kind  # deterministic bytes
    with pytest.raises(ValueError, match="kind must be one of .*lift.*got 'nope'"):
        _fig(res_m, "nope")
    with pytest.raises(ValueError, match="x must be one of lambda, velocity_m_s, dynamic_pressure_Pa"):
        _fig(res_m, "lift", x="mach")


def test_not_tied_to_pyplot(res_m: go.Result) -> None:
    import matplotlib.pyplot as plt

    before = plt.get_fignums()
    _fig(res_m, "lift")
    assert plt.get_fignums() == before


@pytest.mark.parametrize("x, convert", [("lambda", None), ("velocity_m_s", velocity_from_lambda),
                                        ("dynamic_pressure_Pa", dynamic_pressure_from_lambda)])
def test_x_variable(res_m: go.Result, x: str, convert) -> None:  # type: ignore[no-untyped-def]
    """The schedule line's x data are lambda, U = sqrt(2 q / rho) or q = lambda k_alpha / (S c) of its rows."""
    fig = _fig(res_m, "lift", x=x)
    line = next(ln for ln in fig.axes[0].lines if ln.get_label() == "optimised schedule")
    s = res_m.schedule
    lam = s["lambda"].to_numpy(float)[np.isfinite(s["lift_N"].to_numpy(float))]
    sec = res_m.problem.section
    expect = {"lambda": lam, "velocity_m_s": np.sqrt(2 * lam * sec.k_alpha / (sec.chord * sec.span * sec.chord)
                                                     / sec.air_density),
              "dynamic_pressure_Pa": lam * sec.k_alpha / (sec.chord * sec.span * sec.chord)}[x]
    np.testing.assert_allclose(line.get_xdata(), expect, rtol=1e-12)
    if convert is not None:
        np.testing.assert_allclose(line.get_xdata(), convert(sec, lam), rtol=1e-12)


def test_velocity_schedule_report_figures_use_velocity() -> None:
    """Issue 13 item 8: a velocity schedule's written figures have airspeed on x."""
    p = go.load_problem(PROBLEMS / "paper-ec-m0.08595.toml")
    import dataclasses

    sched = dataclasses.replace(p.schedule, variable="velocity_m_s", low=4.0, high=12.0, points=9)
    pv = dataclasses.replace(p, schedule=sched)
    res = go.solve(pv)
    fig = make_figure("lift", pv, res.schedule, res.baselines, res.summary, x="velocity_m_s")
    assert "airspeed" in fig.axes[0].get_xlabel()
    files = render_figures(pv, res.schedule, res.baselines, None, None, summary=res.summary)
    assert files.keys() >= {"lift.png", "schedule.png"}


def test_divergence_and_flutter_marked(res_p: go.Result) -> None:
    """e/c = 0.06365: lambda_DIV = 2.325 (paper text) marked on every L_eff, control-power, lift and schedule
    figure; with a flutter point in the summary (1.5, say), lambda_F too."""
    summary = {**res_p.summary, "lambda_flutter": 1.5, "flutter_source": "test"}
    for kind in ("lift", "lift_effectiveness", "control_power", "control_power_theory", "schedule"):
        fig = make_figure(kind, res_p.problem, res_p.schedule, res_p.baselines, summary)
        marks = _vlines(fig.axes[0])
        div = [v for k, v in marks.items() if k.startswith("λ_DIV")]
        assert div and div[0] == pytest.approx(2.325, abs=5e-4), kind
        flut = [v for k, v in marks.items() if k.startswith("λ_F")]
        assert flut == [1.5], kind


def test_no_flutter_mark_without_a_flutter_point(res_m: go.Result) -> None:
    """Without ``summary["lambda_flutter"]`` (or with inf) no lambda_F line is drawn; with the paper's 1.145
    (e/c = -0.08595) it is."""
    for summary, expect in (({}, []), ({"lambda_flutter": math.inf}, []), ({"lambda_flutter": 1.145}, [1.145])):
        fig = make_figure("lift", res_m.problem, res_m.schedule, res_m.baselines, summary)
        assert [v for k, v in _vlines(fig.axes[0]).items() if k.startswith("λ_F")] == expect


def test_schedule_leff_against_the_stick(res_m: go.Result) -> None:
    """paper-ec-m0.08595: the schedule flips its TE near lambda 0.93 (issue 9) while its lift stays positive;
    the drawn L_eff stays positive (= C_L / |C_l_beta beta + C_l_gamma gamma|, recomputed here), although the
    paper's L_eff changes sign."""
    s = res_m.schedule[res_m.schedule["status"] == "optimal"]
    assert (s["beta_deg"] < 0).any() and (s["beta_deg"] > 0).any() and (s["lift_N"] > 0).all()
    assert (s["L_eff"] < 0).any()
    fig = _fig(res_m, "lift_effectiveness")
    line = next(ln for ln in fig.axes[0].lines if str(ln.get_label()).startswith("schedule"))
    d = res_m.problem.derivatives
    rigid = d.cl_beta * np.radians(s["beta_deg"]) + d.cl_gamma * np.radians(s["gamma_deg"])
    np.testing.assert_allclose(line.get_ydata(), s["cl"] / np.abs(rigid), rtol=1e-9)
    assert np.all(np.asarray(line.get_ydata()) > 0)


def test_control_power_like_with_like(res_m: go.Result) -> None:
    """Control power = lift at full stick within all limits / the full-stick TE travel [N/deg], one travel
    for the schedule and every baseline (here [limits] te_deflection_deg = 10 deg): recomputed from the lift
    column, positive where the lift is."""
    fig = _fig(res_m, "control_power")
    lines = {str(ln.get_label()): ln for ln in fig.axes[0].lines}
    travel = math.degrees(res_m.problem.limits.te_deflection)
    assert travel == pytest.approx(10.0)
    s = res_m.schedule.dropna(subset=["lift_N"])
    np.testing.assert_allclose(lines["optimised schedule"].get_ydata(), s["lift_N"] / travel, rtol=1e-12)
    b0 = res_m.baselines[res_m.baselines["gearing"] == "0"].dropna(subset=["lift_N"])
    np.testing.assert_allclose(lines["r = 0"].get_ydata(), b0["lift_N"] / travel, rtol=1e-12)
    assert np.all(np.asarray(lines["r = 0"].get_ydata()) >= 0)


def test_control_power_same_reference_for_every_curve(res_0: go.Result) -> None:
    """Defect: with lift / |beta| the rigid gearing of paper-ec-0 (its LE saturates at |beta| <= 3 deg) sat
    ~3x above the schedule although it gives about half the lift, and the schedule spiked where beta passes
    0 (lambda 0.95). With one reference travel the ratio of two curves' control power is the ratio of their
    lifts at every lambda, and the schedule is finite at beta = 0."""
    s = res_0.schedule.set_index(res_0.schedule["lambda"].round(9))
    b = res_0.baselines
    rigid = b[b["gearing"] == "rigid"].set_index(b[b["gearing"] == "rigid"]["lambda"].round(9))
    common = s.index[(s["status"] == "optimal").to_numpy()].intersection(rigid.dropna(subset=["lift_N"]).index)
    assert len(common) > 10
    cp_s, cp_r = s.loc[common, "control_power_N_per_deg"], rigid.loc[common, "control_power_N_per_deg"]
    np.testing.assert_allclose(cp_s / cp_r, s.loc[common, "lift_N"] / rigid.loc[common, "lift_N"], rtol=1e-9)
    assert float(np.abs(rigid.loc[common, "beta_deg"]).min()) < 10.0  # some point stops short of full travel
    # where beta passes 0 (the guarded schedule: -1.5 deg at lambda 0.95, the smallest |beta|; lift / |beta|
    # would be ~7x the curve there)
    ok = s[s["status"] == "optimal"]
    k = ok.index[int(np.argmin(np.abs(ok["beta_deg"].to_numpy())))]
    assert abs(s.loc[k, "beta_deg"]) < 2.0 and np.isfinite(s.loc[k, "control_power_N_per_deg"])
    assert s.loc[k, "control_power_N_per_deg"] == pytest.approx(s.loc[k, "lift_N"] / 10.0, rel=1e-12)
    # the rigid gearing gives less lift than the schedule over the range, so its curve lies below now
    assert float(np.mean(cp_r < cp_s)) > 0.8


def test_theory_figure_is_limit_free_and_not_across_the_pole(res_p: go.Result) -> None:
    """control_power_theory: the paper's L_beta (Fig. 3, rigid servos) = q S (C_l_beta + r C_l_gamma) L_eff
    (Eq. 15) in N/deg, labelled as theory; with lambda_DIV = 2.325 inside an extended range no segment joins
    points on both sides of the pole."""
    p = res_p.problem
    sched = res_p.schedule.copy()
    sched.loc[sched.index[-1], "lambda"] = 3.0  # stretch the plotted range past lambda_DIV
    fig = make_figure("control_power_theory", p, sched, res_p.baselines, res_p.summary)
    d, e = p.derivatives, p.section.e_over_c
    sec = p.section
    ld = go.lambda_divergence(d, e)
    rs = [float(b["r"].iloc[0]) for _, b in res_p.baselines.groupby("gearing", sort=False)]
    theory = [ln for ln in fig.axes[0].lines if "limit-free theory" in str(ln.get_label())]
    assert len(theory) == len(rs)
    for ln, r in zip(theory, rs):
        label = str(ln.get_label())
        lam, y = np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)
        ok = np.isfinite(y)
        q = lam * sec.k_alpha / (sec.chord * sec.span * sec.chord)
        expect = q * sec.chord * sec.span * (d.cl_beta + r * d.cl_gamma) * go.lift_effectiveness(d, e, lam, r) \
            * math.pi / 180
        np.testing.assert_allclose(y[ok], expect[ok], rtol=1e-6, atol=1e-9)
        below, above = np.flatnonzero(ok & (lam < ld)), np.flatnonzero(ok & (lam > ld))
        if below.size and above.size:
            assert not np.all(ok[below[-1]:above[0] + 1]), label  # a NaN separates the two branches


def test_render_figures_names_and_captions(res_m: go.Result) -> None:
    files = render_figures(res_m.problem, res_m.schedule, res_m.baselines, None, None, summary=res_m.summary)
    assert list(files) == ["lift.png", "lift_effectiveness.png", "control_power.png", "control_power_theory.png",
                           "schedule.png", "limits.png"]
    assert "limit-free" in files["control_power_theory.png"][0].lower()
    for caption, png in files.values():
        assert caption and png[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def res_0() -> go.Result:
    return go.solve(go.load_problem(PROBLEMS / "paper-ec-0.toml"))


def _segments(ln) -> list[tuple[float, float]]:  # type: ignore[no-untyped-def]
    """(x0, x1) of every drawn straight segment of a line (both ends finite)."""
    x, y = np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)
    ok = np.isfinite(x) & np.isfinite(y)
    return [(float(x[i]), float(x[i + 1])) for i in range(x.size - 1) if ok[i] and ok[i + 1]]


def test_schedule_r_not_drawn_across_the_beta_pole(res_0: go.Result) -> None:
    """Defect: paper-ec-0's r line ran straight from -2.8 (lambda 0.90, beta +5 deg) over beta = 0 at 0.95
    to +1.5 (1.00, beta -5 deg). Every drawn segment of r now joins points whose beta has one sign."""
    s = res_0.schedule
    beta = dict(zip(s["lambda"].round(9), s["beta_deg"]))
    assert beta[0.9] > 0 and beta[1.0] < 0  # the case of the finding
    ax = _fig(res_0, "schedule").axes[0]
    ln = next(line for line in ax.lines if line.get_label() == "schedule, actual r")
    segs = _segments(ln)
    assert segs  # the line is drawn
    for x0, x1 in segs:
        assert np.sign(beta[round(x0, 9)]) == np.sign(beta[round(x1, 9)]) != 0, (x0, x1)
    assert (0.9, 1.0) not in [(round(a, 9), round(b, 9)) for a, b in segs]


def test_invalid_band_reaches_divergence_and_the_axis_edge(res_p: go.Result) -> None:
    """Defect: the grey band stopped at the last grid point (1.85), so lambda 1.85 to lambda_DIV = 2.325 looked
    valid. The band now starts at the valid range's end and reaches the right edge of the axes, which lies
    past lambda_DIV; the curves end at the last grid point."""
    vr_high = res_p.summary["valid_range"]["lambda_high"]
    for kind in ("lift", "lift_effectiveness", "control_power", "schedule"):
        fig = _fig(res_p, kind)
        ax = fig.axes[0]
        fig.canvas.draw()
        band = [p for p in ax.patches if p.get_label() == "outside the valid range"]
        assert len(band) == 1, kind
        bb, axb = band[0].get_window_extent(), ax.get_window_extent()
        x_left = ax.transData.inverted().transform((bb.x0, 0.0))[0]
        assert x_left == pytest.approx(vr_high, abs=1e-9), kind
        assert bb.x1 == pytest.approx(axb.x1, abs=1.0), kind  # to the axis edge (1 pixel)
        assert ax.get_xlim()[1] > 2.325 > vr_high, kind


@pytest.mark.parametrize("name", ["res_m", "res_p"])
def test_lift_legend_outside_the_data(name: str, request: pytest.FixtureRequest) -> None:
    """Defect: the legend of lift.png covered the curves (lambda 0.8-1.05). It is below the axes now: its
    box does not overlap the axes' box and stays inside the figure."""
    res = request.getfixturevalue(name)
    fig = _fig(res, "lift")
    ax = fig.axes[0]
    fig.canvas.draw()
    leg = ax.get_legend()
    assert leg is not None
    lb, axb, fb = leg.get_window_extent(), ax.get_window_extent(), fig.bbox
    assert lb.y1 < axb.y0  # below the axes (and the x tick labels: the x label sits between)
    label_box = ax.xaxis.label.get_window_extent()
    assert lb.y1 <= label_box.y0 + 1.0
    assert lb.x0 >= fb.x0 - 1 and lb.x1 <= fb.x1 + 1 and lb.y0 >= fb.y0 - 1
