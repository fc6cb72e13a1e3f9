"""Gearing figures break their line where the reference surface passes through zero (the ratio's pole).

Guards against: a figure joining a gearing of -40 just before the reference reverses to +35 just after it with a
straight segment, which reads as a schedule value the surfaces never take (wing ``gearing.png`` and the n-surface
``gearings.png`` did; the te/le ``schedule.png`` already broke its r line). The sign of the reference is read
from the schedule table, not from the plotting code.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pandas as pd

import gearing_opt as go
from gearing_opt.report.figures.section import make_surfaces_figure
from gearing_opt.report.figures.pole import broken_at_pole
from gearing_opt.report.surfaces import surfaces_landmarks

from ._cli_helpers import ROOT

PROBLEMS = ROOT / "problems"


def _joined_pairs(x: np.ndarray, y: np.ndarray) -> list[tuple[float, float]]:
    """(x_k, x_k+1) of every segment a line draws (both ends finite)."""
    ok = np.isfinite(x) & np.isfinite(y)
    return [(float(x[k]), float(x[k + 1])) for k in range(x.size - 1) if ok[k] and ok[k + 1]]


def _no_segment_across(line_x: np.ndarray, line_y: np.ndarray, at: np.ndarray, ref: np.ndarray) -> int:
    """Assert no drawn segment joins points whose reference deflection differs in sign; return how many
    neighbouring plotted points do differ in sign (the test must see a crossing to test anything)."""
    sign = dict(zip(np.round(at, 9), np.sign(ref)))
    crossings = 0
    pts = [float(v) for v, w in zip(line_x, line_y) if np.isfinite(v) and np.isfinite(w)]
    for a, b in zip(pts[:-1], pts[1:]):
        crossings += int(sign[round(a, 9)] != sign[round(b, 9)])
    for a, b in _joined_pairs(line_x, line_y):
        assert sign[round(a, 9)] == sign[round(b, 9)], f"a segment joins {a} and {b} across the pole"
    return crossings


def test_broken_at_pole_inserts_a_break_at_each_sign_change_only() -> None:
    x = np.arange(6.0)
    ref = np.array([2.0, 1.0, -1.0, -2.0, np.nan, 3.0])
    y = 1.0 / ref
    bx, by = broken_at_pole(x, y, ref)
    assert np.isnan(bx).sum() == 2  # between 1 and 2 (sign), between 3 and 5 (sign; 4 dropped as NaN)
    assert _joined_pairs(bx, by) == [(0.0, 1.0), (2.0, 3.0)]


def test_surfaces_gearing_figure_breaks_where_the_reference_reverses() -> None:
    res = go.solve(go.load(PROBLEMS / "three-surfaces.toml"))
    s = res.schedule.copy()
    ref = res.problem.reference
    ok = s["status"] == "optimal"
    flip = ok & (s["lambda"] > s.loc[ok, "lambda"].median())
    s.loc[flip, f"{ref}_deg"] *= -1.0  # a reference that reverses mid-schedule
    for name in (n.name for n in res.problem.surfaces if n.name != ref):
        s.loc[flip, f"{name}_gearing"] *= -1.0
    fig = make_surfaces_figure("surfaces_gearings", res.problem, s, surfaces_landmarks(res.result))
    lines = [ln for ln in fig.axes[0].lines if " / " in str(ln.get_label())]
    assert lines
    seen = sum(_no_segment_across(np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float),
                                  s["lambda"].to_numpy(float), s[f"{ref}_deg"].to_numpy(float)) for ln in lines)
    assert seen >= len(lines)


def test_wing_gearing_figure_breaks_where_the_aileron_reverses() -> None:
    res = go.solve(go.load(PROBLEMS / "wing-uniform-aileron-le.toml"))
    s: pd.DataFrame = res.schedule
    ref = res.problem.reference
    fig = res.plot("gearing")
    lines = [ln for ln in fig.axes[0].lines if not str(ln.get_label()).startswith("_")]
    lines = [ln for ln in lines if np.size(ln.get_xdata()) > 2]
    assert lines
    seen = sum(_no_segment_across(np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float),
                                  s["dynamic_pressure_Pa"].to_numpy(float), s[f"{ref}_deg"].to_numpy(float))
               for ln in lines)
    assert seen >= 1, "the shipped wing's aileron reverses: the figure must see the crossing"
