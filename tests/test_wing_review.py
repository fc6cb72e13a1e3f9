"""Review fixes of the wing and [[surface]] results (issues 10, 12): what the reports say about pointwise
schedules, gearing columns at a reference at rest, signed baselines, validity limits."""

from __future__ import annotations

import io
import math
import pathlib
import tomllib
from functools import lru_cache
from typing import Any

import numpy as np
import pandas as pd
import pytest

from gearing_opt.optimise.surfaces.schedule import solve_surfaces
from gearing_opt.optimise.wing.schedule import WingResult, solve_wing
from gearing_opt.shell.output import render_surfaces_result
from gearing_opt.report.wing import render_wing_result
from gearing_opt.files.surfaces import surfaces_problem_from_dict
from gearing_opt.wing.builder import rigid_wing_system, wing_system
from gearing_opt.optimise.wing.schedule import wing_warnings
from gearing_opt.files.wing import load_wing_problem, wing_problem_from_dict

from ._cli_helpers import ROOT

UNIFORM = ROOT / "problems" / "wing-uniform-aileron-le.toml"


@lru_cache(maxsize=None)
def _uniform() -> WingResult:
    return solve_wing(load_wing_problem(UNIFORM))


@lru_cache(maxsize=None)
def _csv_stiffness() -> WingResult:
    return solve_wing(load_wing_problem(ROOT / "problems" / "wing-csv-stiffness.toml"))


@lru_cache(maxsize=None)
def _uniform_files() -> dict[str, bytes]:
    return render_wing_result(_uniform(), figures=True)


def _first_paragraph(md: str) -> str:
    """The first screen (headline table and prose) and the Validity section: everything before the second heading."""
    return "\n## ".join(md.split("\n## ")[:2])


def test_reports_say_the_schedule_is_pointwise() -> None:
    """The pointwise note in the first paragraph and every q-axis caption only for a schedule solved point by
    point (between_points = false and no deflection rate); the shipped (continuous) files say what holds."""
    md = _uniform_files()["report.md"].decode()
    assert "no continuity between points" not in md
    assert "Continuous schedule" in _first_paragraph(md)
    data = _uniform_data(pointwise=True)
    pmd = render_wing_result(solve_wing(wing_problem_from_dict(data)), figures=True)["report.md"].decode()
    first = _first_paragraph(pmd)
    assert "Pointwise optimum at each q" in first and "no continuity between points" in first
    figs = pmd.split("## Figures", 1)[1]
    for f in ("roll.png", "gearing.png", "hinge_moments.png", "roll_effectiveness.png"):
        caption = figs.split(f"](figures/{f})", 1)[1].split("\n\n", 2)[1]
        assert "no continuity between points" in caption, f
    sdata = tomllib.loads((ROOT / "problems" / "three-surfaces.toml").read_text())
    sdata["schedule"].pop("deflection_rate_deg")
    sdata["schedule"]["between_points"] = False
    sp = surfaces_problem_from_dict(sdata, file="three-surfaces.toml")
    smd = render_surfaces_result(solve_surfaces(sp), figures=True)["report.md"].decode()
    assert "no continuity between points" in _first_paragraph(smd)
    for f in ("lift.png", "deflections.png", "gearings.png", "limits.png"):
        caption = smd.split(f"](figures/{f})", 1)[1].split("\n\n", 2)[1]
        assert "no continuity between points" in caption, f


def _uniform_data(pointwise: bool = False, **limits: float) -> dict[str, Any]:
    """The shipped uniform wing, with ``limits`` added; ``pointwise``: between_points = false and no rate."""
    data = tomllib.loads(UNIFORM.read_text())
    data["limits"].update(limits)
    if pointwise:
        data["schedule"].pop("deflection_rate_deg_per_kPa", None)
        data["schedule"]["between_points"] = False
    return data


def test_gearing_is_blank_where_the_reference_is_at_rest() -> None:
    """With the reviewer's root_bending_Nm = 250 the aileron rests (to ~1e-11 rad) at many points."""
    res = solve_wing(wing_problem_from_dict(_uniform_data(pointwise=True, root_bending_Nm=250.0)))
    df = pd.read_csv(io.BytesIO(render_wing_result(res, figures=False)["schedule.csv"]))
    ref = np.radians(df["aileron_deg"].to_numpy(float))
    le = np.radians(df["le_out_deg"].to_numpy(float))
    g = df["le_out_gearing"].to_numpy(float)
    limit = math.radians(20.0)  # the aileron's deflection_deg in the file
    rest = np.abs(ref) <= 1e-6 * limit
    assert rest.any() and (~rest).any()  # the shipped file has both kinds of points
    assert np.all(np.isnan(g[rest]))
    solved = ~rest & np.isfinite(ref)
    np.testing.assert_allclose(g[solved], le[solved] / ref[solved], rtol=1e-6, atol=1e-9)
    assert np.all(np.abs(g[solved]) < 1e3)  # was -3.7e9 with the 1e-12 rad threshold
    assert res.problem.reference == "aileron"


def test_baselines_carry_the_signed_command_and_the_stick() -> None:
    """Re-fly each baseline row with the wing's own solve: the signed command times the gearing gives the
    written roll (positive); stick = -1 exactly where the unscaled gearing's roll has the sign opposite to
    the rigid wing's (roll of the rigid wing by hand: rigid_wing_system's direct map D1)."""
    res = _uniform()
    p = res.problem
    system, rigid = wing_system(p.model), rigid_wing_system(p.model)
    df = pd.read_csv(io.BytesIO(_uniform_files()["baselines.csv"]))
    assert "stick" in df.columns
    iroll = system.find_output("roll_moment")
    seen_reversed = False
    for b in res.baselines:
        rows = df[df["baseline"] == b.label]
        g = np.array([b.gearing[n] for n in p.model.names])
        rigid_sign = 1.0 if float(rigid.D1[rigid.find_output("roll_moment")] @ g) >= 0 else -1.0
        for _, r in rows.iterrows():
            if not np.isfinite(r["reference_command_deg"]):
                continue
            q = np.array([r["dynamic_pressure_Pa"]])
            unit = system.response(q, g)[0][iroll]
            assert r["stick"] == rigid_sign * (1.0 if unit >= 0 else -1.0)
            y = system.response(q, math.radians(r["reference_command_deg"]) * g)[0]
            assert y[iroll] == pytest.approx(r["roll_moment_Nm"], rel=1e-6)  # CSV %.10g degrees
            assert y[iroll] > 0
            seen_reversed |= r["stick"] < 0
            if r["stick"] < 0:
                assert r["dynamic_pressure_Pa"] > b.reversal_pressure
    assert seen_reversed  # the aileron alone is flown reversed past its reversal in the shipped file
    md = _uniform_files()["report.md"].decode()
    row = next(ln for ln in md.splitlines() if ln.startswith("| aileron alone |"))
    assert "yes, from" in row


def test_report_writes_dashes_and_none_below_qd() -> None:
    """15 deg forward sweep: the aileron alone does not reverse below q_D; points past the margin are excluded."""
    from gearing_opt.report.wing import wing_report_markdown

    data = _uniform_data()
    data["wing"]["sweep_deg"] = -15.0
    res = solve_wing(wing_problem_from_dict(data))
    assert math.isfinite(res.divergence_pressure) and res.divergence_pressure < res.problem.q[-1]
    md = wing_report_markdown(res, figures=False)
    assert "nan" not in md
    assert "| excluded-divergence | — | — | — | — |" in md  # roll, best baseline, gain, active
    # forward sweep: the aileron's reversal lies beyond divergence (reversal_pressure returns inf)
    assert math.isinf(next(b for b in res.baselines if b.label == "aileron alone").reversal_pressure)
    row = next(ln for ln in md.splitlines() if ln.startswith("| aileron alone |"))
    assert "none below q_D" in row and "inf" not in row


def test_parallel_limit_warns_and_the_shipped_wing_shows_the_le_surface() -> None:
    """Unswept strip wing: root_bending and roll_moment columns agree (system.response at unit commands),
    so a root-bending bound warns; the incidence limits do not. The shipped file (no such bound) beats
    every baseline by more than 30 % somewhere below the aileron's reversal."""
    p = wing_problem_from_dict(_uniform_data(root_bending_Nm=250.0))
    system = wing_system(p.model)
    q = np.array([1000.0, 4000.0])
    for j in range(len(system.inputs)):
        y = system.response(q, np.eye(len(system.inputs))[j])
        np.testing.assert_allclose(y[:, system.find_output("root_bending")], y[:, system.find_output("roll_moment")],
                                   rtol=1e-9)
    warns = [w for w in wing_warnings(p) if "parallel" in w]
    assert len(warns) == 1 and "root_bending" in warns[0]
    shipped = solve_wing(wing_problem_from_dict(_uniform_data(pointwise=True)))  # the baselines are pointwise too
    assert not [w for w in wing_warnings(shipped.problem) if "parallel" in w]
    assert all(lim.output != "root_bending" for lim in shipped.problem.limits)
    roll = shipped.schedule.output("roll_moment")
    best = np.max(np.stack([b.roll for b in shipped.baselines]), axis=0)
    below = shipped.problem.q < next(b for b in shipped.baselines if b.label == "aileron alone").reversal_pressure
    assert np.max(roll[below] / best[below]) > 1.3
    assert np.all(roll >= best * (1 - 1e-7))


def test_min_effort_gain_is_an_effort_ratio_at_the_same_target() -> None:
    """wing-csv-stiffness (min-effort): each baseline scaled by hand to the roll target with the system's own
    solve; its effort (sum |delta| of every surface) over the schedule's is ``gain`` where it reaches it within its
    limits, and ``gain_reference_held`` where it does so with the reference at most at the held deflection (a cap,
    the schedule holding it at exactly held; blank where none does, and the sampled points include both). The
    aileron alone, flown
    a little past held_deg, needs less deflection than the schedule: ``gain`` < 1 at every sampled point (the held
    reference's cost, which the report must not hide behind the held comparison's gains > 1)."""
    from gearing_opt.report.wing import gains_table

    res = _csv_stiffness()
    p = res.problem
    assert p.objective == "min-effort" and res.target is not None
    system = wing_system(p.model)
    gt = gains_table(res)
    iroll = system.find_output("roll_moment")
    cols = [system.find_output(n) for n in p.model.names]
    with open(ROOT / "problems" / "wing-csv-stiffness.toml", "rb") as f:
        held = math.radians(float(tomllib.load(f)["schedule"]["held_deg"]))
    unreached = 0
    for i in range(0, p.q.shape[0], 7):
        q = np.array([p.q[i]])
        y = res.schedule.values[i]
        effort = float(np.sum(np.abs(y[cols])))
        assert gt["effort_rad"][i] == pytest.approx(effort, rel=1e-9)
        best, best_held = math.inf, math.inf
        for b in res.baselines:
            g = np.array([b.gearing[n] for n in p.model.names])
            r = system.response(q, g)[0]
            s = res.target[i] / abs(r[iroll])
            yb = system.response(q, s * g)[0]
            if all(abs(yb[system.find_output(lim.output)]) <= lim.bound * (1 + 1e-9) for lim in p.limits):
                e = float(np.sum(np.abs(yb[cols])))
                best = min(best, e)
                if abs(yb[system.find_output(p.reference)]) <= held * (1 + 1e-9):
                    best_held = min(best_held, e)
        assert math.isfinite(best)
        assert gt["best_baseline_effort_rad"][i] == pytest.approx(best, rel=1e-7)
        assert gt["gain"][i] == pytest.approx(best / effort, rel=1e-7)
        assert gt["gain"][i] < 1.0
        if not math.isfinite(best_held):
            unreached += 1
            assert math.isnan(gt["best_baseline_reference_held_effort_rad"][i])
            assert math.isnan(gt["gain_reference_held"][i])
            continue
        assert gt["gain_reference_held"][i] == pytest.approx(best_held / effort, rel=1e-7)
        assert gt["gain_reference_held"][i] >= gt["gain"][i]
    assert 0 < unreached < len(range(0, p.q.shape[0], 7))


def test_first_sentence_and_every_q_figure_carry_the_validity_limits(monkeypatch: pytest.MonkeyPatch) -> None:
    """q_D and the aileron's reversal in the first sentence (the reversal checked by hand: the aileron's roll
    changes sign across it, system.response); the marks drawn on every q-axis figure."""
    from gearing_opt.report.figures import wing as wing_figures

    res = _uniform()
    p = res.problem
    system = wing_system(p.model)
    ail = next(b for b in res.baselines if b.label == "aileron alone")
    u = np.array([1.0, 0.0])
    iroll = system.find_output("roll_moment")
    lo, hi = system.response(np.array([0.99 * ail.reversal_pressure, 1.01 * ail.reversal_pressure]), u)[:, iroll]
    assert lo > 0 > hi
    first = _first_paragraph(_uniform_files()["report.md"].decode())
    assert f"\n| divergence, q_D [Pa] | {res.divergence_pressure:.5g} |" in first
    assert f"aileron {ail.reversal_pressure:.5g} Pa" in first and "le_out none below q_D" in first
    assert f"{0.9 * res.divergence_pressure:.5g} Pa" in first
    calls: list[str] = []
    real = wing_figures._marks

    def spy(ax: Any, r: Any, q_hi: Any = None) -> None:
        calls.append(str(ax.get_ylabel()))
        real(ax, r, q_hi)

    monkeypatch.setattr(wing_figures, "_marks", spy)
    wing_figures.render_wing_figures(res)
    assert len(calls) == 5  # roll, effectiveness, gearing (2 axes), hinge moments
    assert any("gearing" in c for c in calls)


def test_reversal_free_label_only_when_it_does_not_reverse() -> None:
    """Two TE surfaces on disjoint spans: least squares cannot cancel each strip's moment, and the
    gearing's roll changes sign below q_D (checked by hand with system.response): not 'reversal-free'."""
    data = _uniform_data()
    data["surface"] = [
        {"name": "inner", "edge": "trailing", "chord_fraction": 0.2, "span": [0.1, 0.5], "deflection_deg": 20.0},
        {"name": "outer", "edge": "trailing", "chord_fraction": 0.2, "span": [0.6, 1.0], "deflection_deg": 20.0}]
    data["schedule"]["reference"] = "outer"
    res = solve_wing(wing_problem_from_dict(data))
    system = wing_system(res.problem.model)
    iroll = system.find_output("roll_moment")
    b = next(b for b in res.baselines if b.label not in ("inner alone", "outer alone"))
    g = np.array([b.gearing[n] for n in res.problem.model.names])
    qs = np.linspace(1.0, 0.999 * res.divergence_pressure, 400)
    roll = system.response(qs, g)[:, iroll]
    reverses = bool(np.any(np.sign(roll) != np.sign(roll[0])))
    assert b.label == ("least-moment (reverses)" if reverses else "reversal-free")
    assert math.isfinite(b.reversal_pressure) == reverses
    # the shipped uniform wing's (one TE, one LE surface on the same span) is reversal-free
    u = next(b for b in _uniform().baselines if b.label == "reversal-free")
    assert math.isinf(u.reversal_pressure)


def test_aft_swept_wing_has_no_spurious_divergence() -> None:
    """30 deg aft sweep: bending-torsion coupling washes out the incidence, no divergence (was 1.08e15 Pa);
    by hand, K - q A stays far from singular over the range a wing could fly (smallest singular value of
    the normalised matrix), whereas the unswept wing's closed-form q_D = 7757 Pa is kept."""
    data = _uniform_data()
    data["wing"]["sweep_deg"] = 30.0
    system = wing_system(wing_problem_from_dict(data).model)
    assert system.divergence_pressures().size == 0 and math.isinf(system.divergence_pressure())
    for q in np.linspace(0.0, 1e6, 21):
        m = system.K - q * system.A
        sv = np.linalg.svd(m, compute_uv=False)
        assert sv[-1] / sv[0] > 1e-12
    flat = wing_system(load_wing_problem(UNIFORM).model)
    assert flat.divergence_pressure() == pytest.approx(7757.0, rel=1e-3)


def test_check_warns_of_wing_points_past_the_divergence_margin_as_the_solve_excludes_them(tmp_path: pathlib.Path) -> None:
    """wing-uniform-aileron-le to 7500 Pa with q_margin 0.1: the check's count equals the points the solve
    reports excluded-divergence, and the threshold is (1 - divergence_margin) q_D / 1.1 by hand."""
    from gearing_opt.optimise.wing.schedule import wing_warnings
    from gearing_opt.wing.analysis import divergence_pressure

    text = (ROOT / "problems" / "wing-uniform-aileron-le.toml").read_text()
    assert "dynamic_pressure_Pa = [100.0, 6500.0]" in text and "[limits]" in text
    text = text.replace("dynamic_pressure_Pa = [100.0, 6500.0]", "dynamic_pressure_Pa = [100.0, 7500.0]")
    text = text.replace("[limits]", "[limits]\nq_margin = 0.1", 1)
    f = tmp_path / "w.toml"
    f.write_text(text)
    p = load_wing_problem(f)
    qd = divergence_pressure(p)
    edge = (1.0 - p.divergence_margin) * qd / 1.1
    over = p.q > edge
    assert 0 < int(over.sum()) < p.q.size
    (warn,) = [w for w in wing_warnings(p) if "divergence margin" in w]
    assert f"{int(over.sum())} of {p.q.size} points" in warn and f"q > {edge:.4g} Pa" in warn
    assert "/ (1 + q_margin 0.1)" in warn
    res = solve_wing(p)
    assert sum(s == "excluded-divergence" for s in res.schedule.status_values()) == int(over.sum())


def test_each_surface_keeps_its_colour_in_both_panels_of_the_gearing_figure() -> None:
    """gearing.png: the top panel leaves the reference out, so a default colour cycle gave the flaperon blue on top
    and orange below; each surface's lines now share one colour."""
    import matplotlib.colors as mcolors
    import matplotlib.pyplot as plt

    from gearing_opt.report.figures.wing import make_wing_figure

    res = _csv_stiffness()
    fig = make_wing_figure("gearing", res)
    try:
        top, bottom = fig.axes[:2]
        colour = {str(ln.get_label()).removesuffix(" actual"): mcolors.to_hex(ln.get_color())
                  for ln in bottom.get_lines() if str(ln.get_label()).removesuffix(" actual") in res.problem.model.names}
        shown = [ln for ln in top.get_lines() if ln.get_label() in res.problem.model.names]
        assert len(shown) == len(res.problem.model.names) - 1
        for ln in shown:
            assert mcolors.to_hex(ln.get_color()) == colour[ln.get_label()], ln.get_label()
    finally:
        plt.close(fig)


def test_a_bare_models_gearing_holds_unnamed_surfaces_at_zero() -> None:
    """Review finding: on a bare WingModel, ``{"ail_out": 1}`` silently added the first surface at 1 (5,273 Pa
    instead of 5,150 Pa on the shipped swept wing's lattice, le_out 3,396 instead of 74,836 Pa). A problem's
    gearing is still relative to its reference (1 unless named)."""
    import gearing_opt as go
    from gearing_opt.wing.analysis import gearing_vector, reversal_pressure

    p = go.load(ROOT / "problems" / "wing-tapered-swept-5-surfaces.toml")
    m = p.model
    for name in ("ail_out", "le_out"):
        alone = {n: (1.0 if n == name else 0.0) for n in m.names}
        assert reversal_pressure(m, {name: 1.0}) == reversal_pressure(m, alone)
    assert gearing_vector(m, {"ail_out": 1.0}, None).tolist() == [float(n == "ail_out") for n in m.names]
    ref = p.reference
    other = next(n for n in m.names if n != ref)
    u = gearing_vector(m, {other: 0.5}, ref)
    assert u[m.names.index(ref)] == 1.0 and u[m.names.index(other)] == 0.5
