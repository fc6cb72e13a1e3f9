"""Report figures as matplotlib :class:`~matplotlib.figure.Figure` objects a user can restyle, and as the
PNG bytes of ``figures/*.png``.

:func:`make_figure` builds one new Figure per call (an Agg canvas attached, no pyplot and no global
state; matplotlib's own legend, so ``ax.get_legend()`` finds it); in Jupyter a returned Figure shows
inline. :func:`render_figures` draws every figure of a result to PNG bytes for the result folder.

Kinds (:data:`FIGURE_KINDS`):

- ``lift``: the lift [N] of the schedule and of every fixed-gearing baseline (the objective), with the
  pointwise optimum where the schedule has rate rows (``pointwise_lift_N``);
- ``lift_effectiveness``: the baselines' L_eff (paper Figs. 4-6, negative past reversal) and the
  schedule's against its stick direction (``L_eff_stick``: a flipped TE that still lifts upward is not
  drawn as a reversal);
- ``control_power``: lift at full stick within all limits per degree of the full-stick TE travel
  (``control_power_N_per_deg``, one reference travel for the schedule and every baseline: lift per degree
  of stick), like with like;
- ``control_power_theory``: the paper's limit-free L_beta (Fig. 3, rigid servos, Eq. 15 times q S
  (C_l_beta + r C_l_gamma)) of each baseline gearing, labelled as theory, not split across the pole;
- ``schedule``: the gearing r and the deflections, actual and commanded;
- ``limits``: hinge moments against the torque limits, and where each limit binds;
- ``scenarios``: robust schedules, each scenario's lift under the one set of commands.

n-surface results (``[[surface]]`` files, :data:`SURFACES_FIGURE_KINDS`, :func:`make_surfaces_figure`):
``surfaces_lift`` (lift, and min-effort's target), ``surfaces_deflections`` (each surface's deflection,
actual and, for a compliant servo, commanded, with its limits), ``surfaces_gearings`` (delta_s /
delta_reference) and
``surfaces_limits`` (hinge moments against the torque limits, where each limit binds), with the same marks.

Every figure but ``scenarios`` marks lambda_DIV (rigid and effective), lambda_F where known, and shades
what lies beyond the schedule's valid range. The x axis is lambda, the airspeed [m/s] or the dynamic
pressure [Pa] (``x``); the written report uses the schedule's own variable. PNGs carry no time stamp,
so the same result gives the same bytes.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Mapping

import numpy as np
import pandas as pd

from ...options import Status
from ...optimise.assemble import BETA_AT_REST
from ...optimise.ratios import control_power_per_deg, full_stick_travel, reference_threshold
from .panels import is_split, panels_into, set_xlabel
from .pole import broken_at_pole
from ..tables import DerivedNumbers, gearing_label
from ..validity import Landmarks, caption_note, X_VARIABLES, landmarks, valid_range, x_label, x_values

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ...files.spec import Problem
    from ...files.surfaces import SurfacesProblem

__all__ = ["FIGURE_KINDS", "FIGURES", "make_figure", "render_figures", "figure_png", "new_figure", "SurfaceCurves",
           "deflection_panel", "hinge_panel", "SURFACES_FIGURES", "SURFACES_FIGURE_KINDS", "make_surfaces_figure",
           "render_surfaces_figures"]

_DPI = 90
_SIZE = (6.4, 4.2)
_LEGEND_FONTSIZE = 7
_LEGEND_ROW_IN = 0.16  # height of one legend row at _LEGEND_FONTSIZE [in]
_EDGE_PAD = 0.03  # the x axis ends this fraction of its span past the last grid point or landmark
_PNG_COMPRESS = 1  # zlib level: level 3 costs twice the encoding time for ~10 % smaller files
_SCHEDULE_STYLE: dict[str, Any] = dict(color="black", lw=2.2, marker="o", ms=3.5, label="optimised schedule", zorder=5)

#: every kind :func:`make_figure` draws, in report order
FIGURE_KINDS: tuple[str, ...] = ("lift", "lift_effectiveness", "control_power", "control_power_theory", "schedule",
                                 "limits", "scenarios")

#: file name -> (kind, caption), in report order (``scenarios.png`` only for robust results)
FIGURES: dict[str, tuple[str, str]] = {
    "lift.png": ("lift", "Lift of the schedule and of every fixed gearing (limits applied, stick reversed where "
                         "that lifts more)"),
    "lift_effectiveness.png": ("lift_effectiveness", "Lift effectiveness: baselines as the paper's L_eff "
                               "(cf. Figs. 4-6), the schedule against its stick direction"),
    "control_power.png": ("control_power", "Control power: lift at full stick within all limits per degree of "
                          "full-stick TE travel [N/deg], one reference travel for every curve ([schedule] "
                          "te_deflection_deg, else [limits] te_deflection_deg): lift per degree of stick, so a "
                          "gearing whose TE stops short of full travel is not rewarded"),
    "control_power_theory.png": ("control_power_theory", "Limit-free theory: L_beta [N/deg] of the fixed gearings, "
                                 "rigid servos, no limits (cf. paper Fig. 3)"),
    "schedule.png": ("schedule", "Gearing schedule r and deflections, actual and commanded"),
    "limits.png": ("limits", "Hinge moments against the torque limits, and where each limit binds"),
    "scenarios.png": ("scenarios", "Lift in each robust scenario under the schedule's commands"),
}


@dataclass(frozen=True)
class _Ctx:
    problem: Any  # a Problem; a SurfacesProblem for the n-surface kinds (which read only .name and .surfaces)
    schedule: pd.DataFrame
    baselines: pd.DataFrame | None
    scenarios: pd.DataFrame | None
    marks: Landmarks
    valid_high: float
    x: str
    ax: "Axes | None" = None  # draw the main panel into this Axes (``panels``) instead of a new figure

    def xs(self, lam: np.ndarray) -> np.ndarray:
        return x_values(self.problem, lam, self.x)


def _new_figure(ctx: _Ctx, nrows: int = 1, height: float | None = None, left: float = 0.8
                ) -> tuple["Figure", list["Axes"]]:
    return new_figure(nrows, height, left, ctx.ax)


def new_figure(nrows: int = 1, height: float | None = None, left: float = 0.8, into: "Axes | None" = None
               ) -> tuple["Figure", list["Axes"]]:
    """A report figure of ``nrows`` panels sharing x (Agg canvas, fixed margins, at most 6 tick intervals), or
    the panels of :func:`~.panels.panels_into` when drawing ``into`` a caller's Axes."""
    if into is not None:
        return panels_into(into, nrows)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    h = height or _SIZE[1]
    fig = Figure(figsize=(_SIZE[0], h), dpi=_DPI)
    FigureCanvasAgg(fig)
    # fixed margins (in inches, converted): a layout engine would double the drawing time
    fig.subplots_adjust(left=left / _SIZE[0], right=1 - 0.15 / _SIZE[0], top=1 - 0.35 / h, bottom=0.5 / h,
                        hspace=0.12 * nrows)
    axes = fig.subplots(nrows, 1, sharex=True, squeeze=False)[:, 0]
    for ax in axes:  # at most 6 tick intervals: every tick is a label to lay out and draw
        ax.xaxis.set_major_locator(MaxNLocator(6, steps=[1, 2, 2.5, 5, 10]))
        ax.yaxis.set_major_locator(MaxNLocator(6, steps=[1, 2, 2.5, 5, 10]))
    return fig, list(axes)


def _legend(ax: "Axes", ncol: int = 1) -> None:
    if any(not str(a.get_label()).startswith("_") for a in [*ax.lines, *ax.patches, *ax.collections]):
        ax.legend(fontsize=_LEGEND_FONTSIZE, ncol=ncol, loc="best", framealpha=0.8)


def _legend_below(ctx: _Ctx, fig: "Figure", ax: "Axes", ncol: int = 3) -> None:
    """The legend below the axes (under the x label), outside the data: the figure grows at the bottom by
    the legend's rows, the axes keep their size in inches. For figures with many curves (``lift``,
    ``control_power``), where ``loc="best"`` still covers curves. In a caller's Axes (``ctx.ax``): the
    usual legend (the caller's figure is not resized)."""
    if ctx.ax is not None:
        _legend(ax)
        return
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return
    rows = math.ceil(len(handles) / ncol)
    extra = 0.12 + _LEGEND_ROW_IN * rows  # inches
    w, h = (float(v) for v in fig.get_size_inches())
    pars = fig.subplotpars
    top_in, bottom_in = (1.0 - pars.top) * h, pars.bottom * h
    h2 = h + extra
    fig.set_size_inches(w, h2)
    fig.subplots_adjust(top=1.0 - top_in / h2, bottom=(bottom_in + extra) / h2)
    ax.legend(handles, labels, fontsize=_LEGEND_FONTSIZE, ncol=ncol, loc="upper center",
              bbox_to_anchor=(0.5, (extra + 0.02) / h2), bbox_transform=fig.transFigure, frameon=False,
              columnspacing=1.0, handlelength=1.8)


def _baseline_groups(baselines: pd.DataFrame | None) -> list[tuple[str, float, pd.DataFrame]]:
    """(legend name, r, rows sorted by lambda) per baseline: te/le ``baselines.csv`` (``gearing``, ``r``) or
    n-surface (``baseline``; r nan)."""
    if baselines is None or baselines.empty:
        return []
    te_le = "gearing" in baselines.columns
    labels = baselines["gearing"].map(gearing_label) if te_le else baselines["baseline"].astype(str)
    out = []
    for label in dict.fromkeys(labels):
        b = baselines[labels == label].sort_values("lambda")
        r = float(b["r"].iloc[0]) if te_le else math.nan
        name = f"baseline: {label}" if not te_le else f"r = {r:.4g}" if label == f"{r:g}" else f"{label} (r = {r:.4g})"
        out.append((name, r, b))
    return out


def _column(df: pd.DataFrame, col: str) -> np.ndarray:
    return pd.to_numeric(df[col], errors="coerce").to_numpy(float) if col in df.columns else \
        np.full(len(df), np.nan)


def _control_power(df: pd.DataFrame, travel: float) -> np.ndarray:
    """``control_power_N_per_deg`` where the frame has it, else (older frames) lift over the full-stick TE
    travel ``travel`` [rad] (:func:`gearing_opt.optimise.ratios.full_stick_travel`)."""
    if "control_power_N_per_deg" in df.columns:
        return _column(df, "control_power_N_per_deg")
    return control_power_per_deg(_column(df, "lift_N"), travel)


def _plot(ctx: _Ctx, ax: "Axes", df: pd.DataFrame, y: np.ndarray, **kw: Any) -> np.ndarray:
    lam = df["lambda"].to_numpy(float)
    ok = np.isfinite(y)
    ax.plot(ctx.xs(lam[ok]), y[ok], **kw)
    return np.asarray(y[ok])


def _plot_broken_at_pole(ctx: _Ctx, ax: "Axes", df: pd.DataFrame, y: np.ndarray, beta: np.ndarray,
                         **kw: Any) -> np.ndarray:
    """Plot ``y`` (a ratio over ``beta``, such as r = gamma / beta) against lambda with the line broken
    between neighbouring points where ``beta`` passes through zero (a sign change or a zero): the ratio
    has a pole there and a straight segment across it (e.g. r from -2.8 to +1.5) is no schedule value."""
    lam = df["lambda"].to_numpy(float)
    ok = np.isfinite(y) & np.isfinite(beta)
    ax.plot(*broken_at_pole(ctx.xs(lam[ok]), np.asarray(y, float)[ok], np.asarray(beta, float)[ok]), **kw)
    return np.asarray(y[ok])


def _mark(ctx: _Ctx, ax: "Axes", reversal: bool = False) -> None:
    """lambda_REV (r = 0, optional), lambda_DIV, the effective lambda_DIV and lambda_F where they fall near
    the plotted range, and a grey band beyond the valid range."""
    m = ctx.marks
    lam_max = float(np.nanmax(ctx.schedule["lambda"].to_numpy(float)))
    reach = 1.5 * lam_max

    def line(lam: float, label: str, **kw: Any) -> None:
        if math.isfinite(lam) and 0 < lam <= reach:
            ax.axvline(float(ctx.xs(np.array([lam]))[0]), lw=1.2, label=f"{label} = {lam:.3f}", **kw)

    if reversal:
        line(m.lambda_reversal_r0, "λ_REV (r = 0)", color="tab:red", ls=":")
    line(m.lambda_divergence, "λ_DIV", color="tab:purple", ls="--")
    ld, le = m.lambda_divergence, m.lambda_divergence_effective
    if not (math.isfinite(ld) and math.isfinite(le) and abs(le - ld) <= 1e-6 * ld):
        line(le, f"λ_DIV ({m.effective_label})", color="tab:purple", ls="-.")
    line(m.lambda_flutter, "λ_F" + (f" ({m.flutter_source})" if m.flutter_source and len(m.flutter_source) < 30
                                    else ""), color="tab:brown", ls="--")
    # the band runs from the end of the valid range to the right edge of the axes, which is put just past
    # the last grid point or the last landmark drawn (lambda_DIV, lambda_F): the region up to lambda_DIV
    # beyond the last valid point is not valid either
    drawn = [v for v in (m.lambda_divergence, m.lambda_divergence_effective, m.lambda_flutter)
             if math.isfinite(v) and 0 < v <= reach]
    right = max([lam_max, *drawn])
    if math.isfinite(ctx.valid_high) and ctx.valid_high < right:
        x0, x1, xl = (float(v) for v in ctx.xs(np.array([ctx.valid_high, right, 0.0])))
        edge = x1 + _EDGE_PAD * (x1 - xl)
        ax.axvspan(x0, edge, color="0.85", alpha=0.6, lw=0, zorder=0, label="outside the valid range")
        ax.set_xlim(right=edge)


def _ylim(ax: "Axes", values: list[np.ndarray], lo: float, hi: float) -> None:
    v = np.concatenate([a[np.isfinite(a)] for a in values] or [np.zeros(1)])
    if v.size == 0:
        return
    a, b = max(float(v.min()), lo), min(float(v.max()), hi)
    if b <= a:
        a, b = a - 1.0, b + 1.0
    pad = 0.06 * (b - a)
    ax.set_ylim(a - pad, b + pad)


def _finish(ctx: _Ctx, fig: "Figure", axes: list["Axes"], title: str, ylabel: str | list[str]) -> None:
    labels = [ylabel] if isinstance(ylabel, str) else ylabel
    for ax, yl in zip(axes, labels):
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3)
    set_xlabel(axes, x_label(ctx.x))
    if ctx.x == "lambda":
        for ax in (axes[0], axes[-1]) if is_split(axes) else (axes[-1],):
            ax.set_xlim(0.0, None)
    # y given: the title is not re-placed from the tick labels' boxes on every draw (~40 ms a figure)
    axes[0].set_title(f"{ctx.problem.name}: {title}", fontsize=10, y=1.0)


@dataclass(frozen=True)
class SurfaceCurves:
    """A control surface as every kind's figures draw it: legend name, colour, limits (deflection [rad], torque
    [N m]; None: none) and its schedule: actual and commanded deflection [deg], hinge moment [N m] (None: not
    drawn)."""

    name: str
    color: str
    deflection_limit: float | None
    torque_limit: float | None
    actual: np.ndarray
    commanded: np.ndarray | None = None
    hinge: np.ndarray | None = None


_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive")


def _line(ax: "Axes", x: np.ndarray, y: np.ndarray, **kw: Any) -> np.ndarray:
    ok = np.isfinite(x) & np.isfinite(y)
    ax.plot(x[ok], y[ok], **kw)
    return np.asarray(y[ok])


def deflection_panel(ax: "Axes", x: np.ndarray, surfaces: list[SurfaceCurves]) -> None:
    """Each surface's actual (and commanded, dashed) deflection [deg] against ``x`` with its limits dotted."""
    for sf in surfaces:
        _line(ax, x, sf.actual, color=sf.color, lw=1.6, marker="o", ms=2.5, label=f"{sf.name} actual")
        if sf.commanded is not None:
            _line(ax, x, sf.commanded, color=sf.color, lw=1.2, ls="--", label=f"{sf.name} commanded")
        if sf.deflection_limit is not None:
            for sgn in (1, -1):
                ax.axhline(sgn * math.degrees(sf.deflection_limit), color=sf.color, lw=0.8, ls=":")
    ax.axhline(0.0, color="0.3", lw=0.8)


def hinge_panel(ax: "Axes", x: np.ndarray, surfaces: list[SurfaceCurves]) -> None:
    """Each surface's hinge moment [N m] against ``x`` with its torque limit dotted (and in the legend)."""
    for sf in surfaces:
        if sf.hinge is None or not np.any(np.isfinite(sf.hinge)):
            continue
        _line(ax, x, sf.hinge, color=sf.color, lw=1.6, marker="o", ms=2.5, label=f"{sf.name} hinge moment")
        if sf.torque_limit is not None:
            for sgn in (1, -1):
                ax.axhline(sgn * sf.torque_limit, color=sf.color, lw=0.9, ls=":",
                           label=f"{sf.name} torque limit {sf.torque_limit:g} N m" if sgn > 0 else "_nolegend_")
    ax.axhline(0.0, color="0.3", lw=0.8)


def _surfaces(ctx: _Ctx) -> list[SurfaceCurves]:
    """The te/le section's beta and gamma, or every surface of an n-surface problem (commanded: compliant only)."""
    p, s = ctx.problem, ctx.schedule
    if hasattr(p, "actuators"):
        lim, act = p.limits, p.actuators
        return [SurfaceCurves(name, color, limit, torque, _column(s, f"{sym}_deg"), _column(s, f"{sym}_cmd_deg"),
                              _column(s, f"{edge}_hinge_moment_Nm"))
                for name, sym, edge, color, limit, torque in (
                    ("β (TE)", "beta", "te", "tab:blue", lim.te_deflection, act.te_torque_limit),
                    ("γ (LE)", "gamma", "le", "tab:orange", lim.le_deflection, act.le_torque_limit))]
    bounds = {lim.output: lim.bound for lim in p.limits}
    return [SurfaceCurves(sf.name, _COLORS[k % len(_COLORS)], bounds.get(sf.name), sf.torque_limit,
                          _column(s, f"{sf.name}_deg"), _column(s, f"{sf.name}_cmd_deg") if sf.compliant else None,
                          _column(s, f"{sf.name}_hinge_moment_Nm")) for k, sf in enumerate(p.surfaces)]


def _deflection_panel(ctx: _Ctx, ax: "Axes") -> None:
    deflection_panel(ax, ctx.xs(ctx.schedule["lambda"].to_numpy(float)), _surfaces(ctx))
    _mark(ctx, ax)


def _curves(ctx: _Ctx, y_of: Callable[[pd.DataFrame], np.ndarray], title: str, ylabel: str,
            extra: tuple[tuple[str, str], ...] = (), label: str = "optimised schedule",
            ylim: tuple[float, float] | None = None) -> "Figure":
    """``y_of`` of every baseline and of the schedule (with the schedule's ``extra`` columns dashed) against x,
    with the landmarks; the legend below the axes, or inside with a clipped ``ylim`` (then a line at 1)."""
    fig, (ax,) = _new_figure(ctx)
    groups = _baseline_groups(ctx.baselines)
    vals = [_plot(ctx, ax, b, y_of(b), lw=1.4, label=name) for name, _, b in groups]
    s = ctx.schedule
    for col, text in extra:
        if col in s.columns:
            _plot(ctx, ax, s, _column(s, col), color="black", lw=1.2, ls="--", label=text)
    vals.append(_plot(ctx, ax, s, y_of(s), **{**_SCHEDULE_STYLE, "label": label}))
    if ylim is not None:
        ax.axhline(1.0, color="0.6", lw=0.8)
    ax.axhline(0.0, color="0.3", lw=0.8)
    _mark(ctx, ax, reversal=True)
    if ylim is not None:
        _ylim(ax, vals, *ylim)
    _finish(ctx, fig, [ax], title, ylabel)
    if groups and ylim is None:
        _legend_below(ctx, fig, ax)
    else:
        _legend(ax)
    return fig


def _lift(ctx: _Ctx) -> "Figure":
    """The lift of the schedule and of every baseline; the pointwise optimum (rate rows) and a min-effort target."""
    many = "" if "beta_deg" in ctx.schedule.columns else f", {len(ctx.problem.surfaces)} surfaces"
    return _curves(ctx, lambda df: _column(df, "lift_N"), f"lift at full stick{many}", "lift [N]",
                   (("pointwise_lift_N", "pointwise optimum (no rate rows)"), ("lift_target_N", "lift target")))


def _lift_effectiveness(ctx: _Ctx) -> "Figure":
    stick = "L_eff_stick" in ctx.schedule.columns
    return _curves(ctx, lambda df: _column(df, "L_eff_stick" if "L_eff_stick" in df.columns else "L_eff"),
                   f"lift effectiveness (e/c = {ctx.problem.section.e_over_c:g})", "lift effectiveness L_eff",
                   label="schedule, against its stick" if stick else "schedule", ylim=(-1.5, 3.0))


def _control_power_fig(ctx: _Ctx) -> "Figure":
    travel = full_stick_travel(ctx.problem)
    t = f"{math.degrees(travel):.4g} deg" if math.isfinite(travel) else "not given"
    return _curves(ctx, lambda df: _control_power(df, travel),
                   f"control power within the limits (full-stick TE travel {t})", "lift / full-stick TE travel [N/deg]")


def _control_power_theory(ctx: _Ctx) -> "Figure":
    """Paper Fig. 3: L_beta = dL/dbeta at fixed r, rigid servos, no limits; NaN-split at lambda_DIV."""
    from ...model.response import control_power

    fig, (ax,) = _new_figure(ctx)
    lam_max = float(np.nanmax(ctx.schedule["lambda"].to_numpy(float)))
    lam = np.linspace(0.0, lam_max, 241)
    ld = ctx.marks.lambda_divergence
    vals = []
    for name, r, _ in _baseline_groups(ctx.baselines):
        if not math.isfinite(r):
            continue
        y = np.asarray(control_power(ctx.problem, lam, r), dtype=float) * (math.pi / 180.0)
        if math.isfinite(ld):
            y = np.where(np.abs(lam - ld) < 0.02 * ld, np.nan, y)  # no line across the pole
        ax.plot(ctx.xs(lam), y, lw=1.4, label=f"{name}, limit-free theory")
        vals.append(y)
    ax.axhline(0.0, color="0.3", lw=0.8)
    _mark(ctx, ax, reversal=True)
    if vals:
        v = np.concatenate(vals)
        v = v[np.isfinite(v)]
        if v.size:
            lo, hi = np.percentile(v, [1, 99])
            pad = 0.08 * max(hi - lo, 1e-9)
            ax.set_ylim(float(lo - pad), float(hi + pad))
    _finish(ctx, fig, [ax], "limit-free theory (paper Fig. 3)", "L_β = dL/dβ, no limits [N/deg]")
    _legend(ax)
    return fig


def _schedule_fig(ctx: _Ctx) -> "Figure":
    fig, (ax, ax2) = _new_figure(ctx, 2, 6.2)
    s = ctx.schedule
    same_r: dict[float, list[str]] = {}  # baselines with one gearing (rigid = reversal-free at e = 0) share a line
    for name, r, _ in _baseline_groups(ctx.baselines):
        if math.isfinite(r):
            same_r.setdefault(round(r, 9), []).append(name)
    for r, names in same_r.items():
        ax.axhline(r, lw=0.9, ls="--", color="0.55")
        ax.annotate(" = ".join(names), (0.01, r), xycoords=("axes fraction", "data"), fontsize=6, color="0.4",
                    va="bottom")
    _plot_broken_at_pole(ctx, ax, s, _column(s, "r"), _column(s, "beta_deg"),
                         **{**_SCHEDULE_STYLE, "label": "schedule, actual r"})
    if not ctx.problem.actuators.rigid:
        b_cmd = _column(s, "beta_cmd_deg")
        with np.errstate(divide="ignore", invalid="ignore"):  # not drawn where r is not tabulated (ratios.py)
            r_cmd = np.where(np.abs(b_cmd) >= math.degrees(reference_threshold(ctx.problem, BETA_AT_REST)),
                             _column(s, "gamma_cmd_deg") / b_cmd, np.nan)
        _plot_broken_at_pole(ctx, ax, s, np.where(np.isfinite(r_cmd), r_cmd, np.nan), b_cmd,
                             color="black", ls="--", lw=1.4, label="schedule, commanded γ_cmd / β_cmd")
    _mark(ctx, ax)
    _deflection_panel(ctx, ax2)
    _finish(ctx, fig, [ax, ax2], "schedule", ["gearing r = γ / β", "deflection [deg]"])
    _legend(ax)
    _legend(ax2, ncol=2)
    return fig


def _binding_panel(ctx: _Ctx, ax2: "Axes") -> None:
    """Where each limit binds (green squares) and the points not optimal (red crosses)."""
    s = ctx.schedule
    xs = ctx.xs(s["lambda"].to_numpy(float))
    active = s["active_constraints"].fillna("").astype(str).tolist()
    names = sorted({n for a in active for n in a.split(";") if n})
    status = s["status"].astype(str).tolist()
    rows = names + sorted({v for v in status if v != Status.OPTIMAL})
    for i, n in enumerate(rows):
        if n in names:
            pts = [xv for xv, a in zip(xs, active) if n in a.split(";")]
            ax2.plot(pts, [i] * len(pts), ls="none", marker="s", ms=5, color="tab:green")
        else:
            pts = [xv for xv, v in zip(xs, status) if v == n]
            ax2.plot(pts, [i] * len(pts), ls="none", marker="x", ms=6, color="tab:red")
    ax2.set_yticks(range(len(rows)), rows if rows else [])
    ax2.set_ylim(-0.7, max(len(rows), 1) - 0.3)
    ax2.tick_params(axis="y", labelsize=7)
    if not rows:
        ax2.text(0.5, 0.5, "no limit binds", transform=ax2.transAxes, ha="center", va="center")


def _limits_fig(ctx: _Ctx) -> "Figure":
    fig, (ax, ax2) = _new_figure(ctx, 2, 6.2, left=1.45)
    hinge_panel(ax, ctx.xs(ctx.schedule["lambda"].to_numpy(float)), _surfaces(ctx))
    _mark(ctx, ax)
    enforced = getattr(ctx.problem.limits, "torque", True)
    _binding_panel(ctx, ax2)
    _finish(ctx, fig, [ax, ax2], "loads and binding limits" + ("" if enforced else " (torque limit not enforced)"),
            ["hinge moment [N m]", "binding limit / status"])
    ax2.yaxis.label.set_fontsize(8)
    ax2.grid(False, axis="y")
    _legend(ax)
    return fig


def _scenarios_fig(ctx: _Ctx) -> "Figure":
    fig, (ax,) = _new_figure(ctx)
    sc = ctx.scenarios
    if sc is None or sc.empty:
        raise ValueError("kind 'scenarios' needs a robust result's scenarios table, got none")
    names = list(dict.fromkeys(sc["scenario"].astype(str)))
    many = len(names) > 8
    for n in names:
        part = sc[sc["scenario"].astype(str) == n].sort_values("lambda")
        _plot(ctx, ax, part, _column(part, "lift_N"), lw=0.8 if many else 1.4, color="0.6" if many else None,
              label="_nolegend_" if many else n)
    _plot(ctx, ax, ctx.schedule, _column(ctx.schedule, "lift_N"),
          **{**_SCHEDULE_STYLE, "label": "worst scenario (schedule)"})
    ax.axhline(0.0, color="0.3", lw=0.8)
    _mark(ctx, ax)
    _finish(ctx, fig, [ax], f"lift in each of {len(names)} scenarios", "lift [N]")
    _legend(ax)
    return fig


_DRAW: dict[str, Callable[[_Ctx], "Figure"]] = {
    "lift": _lift, "lift_effectiveness": _lift_effectiveness, "control_power": _control_power_fig,
    "control_power_theory": _control_power_theory, "schedule": _schedule_fig, "limits": _limits_fig,
    "scenarios": _scenarios_fig,
}


def _context(problem: "Problem", schedule: pd.DataFrame, baselines: pd.DataFrame | None,
             summary: Mapping[str, Any] | None, scenarios: pd.DataFrame | None, x: str,
             ax: "Axes | None" = None) -> _Ctx:
    if x not in X_VARIABLES:
        raise ValueError(f"x must be one of {', '.join(X_VARIABLES)}, got {x!r}")
    vr = valid_range(schedule, summary)
    return _Ctx(problem, schedule, baselines, scenarios, landmarks(problem, summary), vr.lambda_high, x, ax)


def make_figure(kind: str, problem: "Problem", schedule: pd.DataFrame, baselines: pd.DataFrame | None,
                summary: Mapping[str, Any] | None, scenarios: pd.DataFrame | None = None,
                x: str = "lambda", ax: "Axes | None" = None) -> "Figure":
    """One figure of a result, as a new :class:`matplotlib.figure.Figure` (not tied to pyplot), or drawn into
    ``ax`` (:mod:`gearing_opt.report.figures.panels`: ``ax``'s figure is returned; of the two-panel ``schedule`` and
    ``limits`` only the upper panel is drawn there).

    Parameters
    ----------
    kind : str                  one of :data:`FIGURE_KINDS`
    problem : Problem
    schedule : DataFrame        ``Result.schedule``
    baselines : DataFrame or None   ``Result.baselines``
    summary : mapping or None   ``Result.summary`` (landmarks, valid range; the problem's own values when absent)
    scenarios : DataFrame, optional  ``Result.scenarios`` (needed by ``"scenarios"``)
    x : str                     ``"lambda"`` [-], ``"velocity_m_s"`` [m/s] or ``"dynamic_pressure_Pa"`` [Pa]
    ax : Axes, optional         draw into this Axes (the main panel) instead of a new figure

    Returns
    -------
    Figure with an Agg canvas; its axes carry matplotlib legends (``ax.get_legend()``).
    """
    draw = _DRAW.get(kind)
    if draw is None:
        raise ValueError(f"kind must be one of {', '.join(FIGURE_KINDS)}, got {kind!r}")
    return draw(_context(problem, schedule, baselines, summary, scenarios, x, ax))


def figure_png(fig: "Figure") -> bytes:
    """The figure as PNG bytes: RGB (the figure is opaque; an alpha channel is a third more to compress),
    zlib level ``_PNG_COMPRESS``, no time stamp or software chunk, so equal figures give equal bytes."""
    from PIL import Image

    fig.canvas.draw()
    rgb = np.asarray(fig.canvas.buffer_rgba())[..., :3]  # type: ignore[attr-defined]
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb)).save(buf, format="png", compress_level=_PNG_COMPRESS,
                                                    dpi=(_DPI, _DPI))
    return buf.getvalue()


def render_figures(problem: "Problem", schedule: pd.DataFrame, baselines: pd.DataFrame | None,
                   scenarios: pd.DataFrame | None, derived: DerivedNumbers | None = None, *,
                   summary: Mapping[str, Any] | None = None, x: str | None = None
                   ) -> dict[str, tuple[str, bytes]]:
    """All figures of one result: ``{file name: (caption, PNG bytes)}`` in report order.

    ``summary`` (the result's) gives the landmarks and the valid range; without it they come from
    ``derived`` and the points' statuses. ``x`` defaults to the schedule's own variable.
    """
    s = dict(summary) if summary is not None else derived.summary() if derived is not None else {}
    xv = x or ("velocity_m_s" if problem.schedule.variable == "velocity_m_s" else "lambda")
    ctx = _context(problem, schedule, baselines, s, scenarios, xv)
    out: dict[str, tuple[str, bytes]] = {}
    for name, (kind, caption) in FIGURES.items():
        if kind == "scenarios" and (scenarios is None or scenarios.empty):
            continue
        fig = _DRAW[kind](ctx)
        out[name] = (caption, figure_png(fig))
    return out


# ---- n-surface ([[surface]]) results: the same machinery, drawn from the surface list -----------------

#: file name -> (kind, caption) of an n-surface result, in report order
SURFACES_FIGURES: dict[str, tuple[str, str]] = {
    "lift.png": ("surfaces_lift", "Lift of the schedule and of the fixed-gearing baselines [N] (limits applied)"),
    "deflections.png": ("surfaces_deflections", "Every surface's deflection, actual (and commanded for a compliant "
                                                "servo), with its limits"),
    "gearings.png": ("surfaces_gearings", "Gearing of every surface relative to the reference surface, "
                                          "δ_s / δ_reference (none where the reference is at rest, the line "
                                          "broken where the reference reverses)"),
    "limits.png": ("surfaces_limits", "Hinge moments against the torque limits, and where each limit binds"),
}
#: every kind :func:`make_surfaces_figure` draws
SURFACES_FIGURE_KINDS: tuple[str, ...] = tuple(kind for kind, _ in SURFACES_FIGURES.values())


def _surfaces_deflections(ctx: _Ctx) -> "Figure":
    fig, (ax,) = _new_figure(ctx)
    _deflection_panel(ctx, ax)
    _finish(ctx, fig, [ax], "deflections (dotted: limits)", "deflection [deg]")
    _legend(ax, ncol=2)
    return fig


def _surfaces_gearings(ctx: _Ctx) -> "Figure":
    fig, (ax,) = _new_figure(ctx)
    s, ref = ctx.schedule, ctx.problem.reference
    vals = []
    for k, surf in enumerate(ctx.problem.surfaces):
        if surf.name != ref:
            vals.append(_plot_broken_at_pole(ctx, ax, s, _column(s, f"{surf.name}_gearing"), _column(s, f"{ref}_deg"),
                                             color=_COLORS[k % len(_COLORS)], lw=1.6, marker="o", ms=2.5,
                                             label=f"{surf.name} / {ref}"))
    ax.axhline(0.0, color="0.3", lw=0.8)
    _ylim(ax, vals, -50.0, 50.0)
    _mark(ctx, ax, reversal=True)
    _finish(ctx, fig, [ax], f"gearings relative to {ref}", f"gearing δ_s / δ_{ref}")
    _legend(ax)
    return fig


_SURFACES_DRAW: dict[str, Callable[[_Ctx], "Figure"]] = {
    "surfaces_lift": _lift, "surfaces_deflections": _surfaces_deflections, "surfaces_gearings": _surfaces_gearings,
    "surfaces_limits": _limits_fig,
}


def make_surfaces_figure(kind: str, problem: "SurfacesProblem", schedule: pd.DataFrame,
                         marks: Landmarks, baselines: pd.DataFrame | None = None, ax: "Axes | None" = None
                         ) -> "Figure":
    """One figure of an n-surface result (x axis lambda), as a new Figure, or drawn into ``ax`` (as
    :func:`make_figure`; of the two-panel ``surfaces_limits`` only the upper panel is drawn there).

    Parameters
    ----------
    kind : str                  one of :data:`SURFACES_FIGURE_KINDS`
    problem : SurfacesProblem
    schedule : DataFrame        the result's ``schedule.csv`` table (:mod:`gearing_opt.report.surface_columns`)
    marks : Landmarks           lambda_DIV, lambda_F, the reference-only reversal point, the margins
    baselines : DataFrame or None   the result's ``baselines.csv`` table (drawn in ``surfaces_lift``)
    ax : Axes, optional         draw into this Axes (the main panel) instead of a new figure
    """
    draw = _SURFACES_DRAW.get(kind)
    if draw is None:
        raise ValueError(f"kind must be one of {', '.join(SURFACES_FIGURE_KINDS)}, got {kind!r}")
    vr = valid_range(schedule, None)
    return draw(_Ctx(problem, schedule, baselines, None, marks, vr.lambda_high, "lambda", ax))


def render_surfaces_figures(problem: "SurfacesProblem", schedule: pd.DataFrame, marks: Landmarks,
                            baselines: pd.DataFrame | None = None) -> dict[str, tuple[str, bytes]]:
    """All figures of an n-surface result: ``{file name: (caption, PNG bytes)}`` in report order; a pointwise
    schedule's captions end with :data:`~gearing_opt.report.validity.POINTWISE_NOTE`."""
    note = caption_note(problem.continuous)
    return {name: (f"{caption}." + (f" {note}" if note else ""),
                   figure_png(make_surfaces_figure(kind, problem, schedule, marks, baselines)))
            for name, (kind, caption) in SURFACES_FIGURES.items()}
