"""Issue 19 parts 1-2: the basis of a computed flutter limit, the true reason of a baseline exclusion, and no
gearing ratio over a TE passing through zero.

Guards against: a default limit above the flutter point at some damping between none and the stated one; a
summary or report that hides which point is in force; baselines labelled excluded-divergence on a wing that
cannot diverge; r, L_eff, L_eff_stick tabulated over a reference deflection of a fraction of a degree.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import gearing_opt as go
from gearing_opt.dynamics.flutter import DAMPING_SCALES, flutter
from gearing_opt.model.margin import flutter_basis, flutter_limit
from gearing_opt.optimise.ratios import REFERENCE_FRACTION
from gearing_opt.shell.output import render_result

ROOT = Path(__file__).resolve().parent.parent
PROBLEM = ROOT / "problems" / "flutter-paper-ec-m0.08595.toml"
#: Table 1's viscous damping, as the shipped file states it
C_H, C_ALPHA = 27.43, 0.036


@pytest.fixture(scope="module")
def shipped() -> go.Problem:
    """The shipped flutter problem opted in to the damped point (the file itself takes the conservative default)."""
    return go.replace_problem(go.load_problem(PROBLEM), inertia={"flutter_with_damping": True})


@pytest.fixture(scope="module")
def by_scale(shipped: go.Problem) -> dict[float, float]:
    """The damped flutter point of the shipped section with Table 1's damping times s, each from its own problem
    (the damping keys of the file scaled; one sweep, nothing reduced): an independent route to every sample."""
    out = {}
    for s in DAMPING_SCALES:
        p = go.replace_problem(shipped, inertia={"plunge_damping_kg_s": s * C_H, "pitch_damping_N_m_s": s * C_ALPHA})
        out[s] = flutter(p, undamped=False).lambda_
    return out


def test_conservative_limit_is_the_lowest_over_the_damping_samples(shipped: go.Problem,
                                                                   by_scale: dict[float, float]) -> None:
    """Without flutter_with_damping the limit in force is the minimum over 0..1 x the stated damping, so it is <=
    both the damped and the undamped point; the paper's 1.145 (damped, by construction) and the undamped 0.706."""
    assert by_scale[1.0] == pytest.approx(1.145, rel=1e-3) and by_scale[0.0] == pytest.approx(0.706, rel=1e-3)
    assert by_scale[0.5] == pytest.approx(0.887, rel=1e-3)  # issue 19: half of Table 1's damping
    default = go.replace_problem(shipped, inertia={"flutter_with_damping": None})
    res = flutter(default)
    assert res.basis == "lowest-over-damping"
    assert res.limit_lambda <= res.lambda_ and res.limit_lambda <= res.undamped_lambda
    assert res.limit_lambda == pytest.approx(min(by_scale.values()), rel=1e-9)
    assert dict(res.by_damping_scale) == pytest.approx(by_scale, rel=1e-9)
    lam_f, _ = flutter_limit(default)
    assert lam_f == pytest.approx(min(by_scale.values()), rel=1e-9)
    b = flutter_basis(default)
    assert b["basis"] == "lowest-over-damping" and b["lambda_in_force"] == lam_f
    assert b["lambda_damped"] == pytest.approx(by_scale[1.0], rel=1e-9)
    assert b["lambda_undamped"] == pytest.approx(by_scale[0.0], rel=1e-9)
    assert {float(k): v for k, v in b["lambda_by_damping_scale"].items()} == pytest.approx(by_scale, rel=1e-9)


def test_opting_in_keeps_the_damped_point_and_the_report_says_it_is_relied_on(shipped: go.Problem,
                                                                               by_scale: dict[float, float]) -> None:
    """flutter_with_damping = true: the limit in force is the damped point, summary.json's `flutter` names the
    basis next to every sample and the report says the schedule relies on the stated damping."""
    assert shipped.inertia is not None and shipped.inertia.flutter_with_damping
    assert flutter_limit(shipped)[0] == pytest.approx(by_scale[1.0], rel=1e-9)
    res = go.solve(shipped)
    s = res.summary
    assert s["lambda_flutter"] == s["flutter"]["lambda_in_force"] == pytest.approx(by_scale[1.0], rel=1e-9)
    assert s["flutter"]["basis"] == "damped" and s["flutter"]["scale_in_force"] == 1.0
    assert set(s["flutter"]["lambda_by_damping_scale"]) == {f"{x:g}" for x in DAMPING_SCALES}
    md = render_result(res, figures=False)["report.md"].decode()
    first = "\n## ".join(md.split("\n## ")[:2])  # the headline table, the prose and the Validity section
    assert "relies on the stated damping" in first and "0.7064" in first and "1.145" in first
    assert "by construction" in md.lower()  # the description: masses fitted to the paper's point


def test_baseline_exclusions_carry_the_schedules_reason(shipped: go.Problem) -> None:
    """At every lambda the baselines' exclusion label is the schedule's status; the e < 0 rigid-servo section
    cannot diverge (lambda_DIV = inf), so no row of it says excluded-divergence."""
    res = go.solve(shipped)
    sch, bl = res.schedule, res.baselines
    assert shipped.section.e_over_c < 0 and res.summary["lambda_divergence_effective"] == math.inf
    status = dict(zip(sch["lambda"], sch["status"]))
    assert "excluded-flutter" in status.values()
    for _, row in bl.iterrows():
        st = status[row["lambda"]]
        if st.startswith("excluded-"):
            assert row["limiting_constraint"] == st
        else:
            assert not str(row["limiting_constraint"]).startswith("excluded-")
    assert not (bl["limiting_constraint"] == "excluded-divergence").any()


def test_baselines_from_a_mask_label_by_the_exclusion_rule() -> None:
    """A boolean mask (the old call) gets the same labels as the schedule's exclusion: flutter above
    (1 - margin) lambda_F on an e < 0 section, and a point inside both margins marked excluded is refused."""
    from gearing_opt.optimise.section.baselines import baseline_frame

    p = go.load_problem(ROOT / "problems" / "paper-ec-m0.08595.toml")
    lam = p.lambdas()
    lam_f, _ = flutter_limit(p)
    inc = lam <= (1.0 - p.limits.flutter_margin) * lam_f
    bl = baseline_frame(p, lam, inc)
    ex = bl[~np.tile(inc, bl["gearing"].nunique())]
    assert len(ex) and (ex["limiting_constraint"] == "excluded-flutter").all()
    inc_bad = inc.copy()
    inc_bad[0] = False
    with pytest.raises(ValueError, match="inside the divergence and flutter margins"):
        baseline_frame(p, lam, inc_bad)


@pytest.mark.parametrize("name", ["paper-ec-m0.08595", "robust-named-scenarios"])
def test_ratios_are_empty_exactly_where_the_te_is_small(name: str) -> None:
    """r, L_eff and L_eff_stick are NaN exactly where a solved point's |beta| is below REFERENCE_FRACTION of the
    file's TE limit ([limits] te_deflection_deg = 10 deg read from the file here); elsewhere r = gamma / beta."""
    import tomllib

    path = ROOT / "problems" / f"{name}.toml"
    travel_deg = tomllib.loads(path.read_text())["limits"]["te_deflection_deg"]
    sch = go.solve(go.load_problem(path)).schedule
    sch = sch[sch["status"] == "optimal"]
    small = np.abs(sch["beta_deg"].to_numpy()) < REFERENCE_FRACTION * travel_deg
    assert small.any() and not small.all()
    for col in ("r", "L_eff", "L_eff_stick"):
        assert np.array_equal(sch[col].isna().to_numpy(), small), col
    ok = ~small
    assert np.allclose(sch["r"].to_numpy()[ok], (sch["gamma_deg"] / sch["beta_deg"]).to_numpy()[ok], rtol=1e-12)


def test_mode_labels_carry_the_relative_sign(shipped: go.Problem) -> None:
    """The in-vacuo modes from the 2x2 frequency equation: h / alpha = -w^2 S / (k_h - w^2 m) (h up, S > 0 for the
    c.g. aft): negative for the slow mode, positive for the fast one; the labels say antiphase / in phase."""
    i = shipped.inertia
    assert i is not None
    m_, s_, ia = i.plunge_mass, i.static_moment, i.pitch_inertia
    kh, ka = shipped.section.k_h, shipped.section.k_alpha
    w2s = sorted(np.roots([m_ * ia - s_**2, -(kh * ia + ka * m_), kh * ka]).real)
    b = 0.5 * shipped.section.chord
    ratios = [-w2 * s_ / (kh - w2 * m_) / b for w2 in w2s]  # h/b per unit alpha
    labels = flutter(shipped, points=20).vg.groupby("mode")["mode_label"].first().tolist()
    for lab, hb in zip(labels, ratios):
        assert f"h/b {hb:.2f} ({'antiphase' if hb < 0 else 'in phase'})" in lab, (lab, hb)
    assert ratios[0] < 0 < ratios[1]


def _flutter_row(problem: go.Problem, tmp_path: Path) -> str:
    out = go.solve(problem).write(tmp_path, figures=False)
    (row,) = [line for line in (out / "report.md").read_text().splitlines() if line.startswith("| flutter, lambda_F")]
    return row


def test_the_headline_names_the_basis_of_a_computed_flutter_point(shipped: go.Problem, tmp_path: Path) -> None:
    """The first screen says what the flutter limit rests on: the lowest over 0-1 x the stated damping (the
    default), the damped point the schedule relies on (opted in), and nothing of damping for a flutter point the
    file states ([limits] flutter_lambda: its basis is the file's)."""
    default = _flutter_row(go.load_problem(PROBLEM), tmp_path / "a")
    assert "the lowest over 0-1 x the stated damping" in default and "| 0.7064 |" in default
    opted = _flutter_row(shipped, tmp_path / "b")
    assert "the schedule relies on it" in opted and "| 1.145 |" in opted
    stated = _flutter_row(go.load_problem(PROBLEM.parent / "paper-ec-m0.08595.toml"), tmp_path / "c")
    assert "[limits] flutter_lambda" in stated and "damping" not in stated
