"""Report figures (matplotlib, headless): each function returns one figure as PNG bytes.

The figures follow the paper's plots: lift effectiveness against lambda with lambda_REV (r = 0)
and lambda_DIV marked (Figs. 4-6), control power L_beta in N/deg (Fig. 3), plus the schedule
r(lambda), the deflections (actual and commanded), the hinge moments against the servo torque
limit and where each limit binds. Figures are drawn on :class:`matplotlib.figure.Figure` with
the Agg canvas (no pyplot, no global state, no display) and saved without time stamps, so the
same result gives the same bytes.
"""

from __future__ import annotations

import io
import math
from typing import TYPE_CHECKING, Any, Callable

import numpy as np
import pandas as pd

from .tables import DerivedNumbers, gearing_label

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..problem import Problem

__all__ = ["render_figures", "FIGURES"]

_DPI = 90
_SIZE = (6.4, 4.2)
_LEGEND_FONTSIZE = 7
_TICK_BINS = 6  # at most this many tick intervals an axis: every tick is a label to lay out and draw
_PNG_COMPRESS = 1  # zlib level: level 3 costs twice the encoding time for ~10 % smaller files
_SCHEDULE_STYLE: dict[str, Any] = dict(color="black", lw=2.2, marker="o", ms=3.5, label="optimised schedule", zorder=5)


#: one Figure per layout and process, reused for every problem: building the axes and their ticks
#: is about a third of the drawing time. :func:`_figure` puts a reused Figure back into the state of a
#: new one (no artists, unit view limits, autoscaling on, empty data limits, colour cycle at its
#: start), so the bytes do not depend on what was drawn before (``tests/test_report.py``).
_CANVASES: dict[tuple[int, float, float], tuple["Figure", list["Axes"]]] = {}


def _figure(nrows: int = 1, height: float | None = None, left: float = 0.8) -> tuple["Figure", list["Axes"]]:
    h = height or _SIZE[1]
    key = (nrows, h, left)
    cached = _CANVASES.get(key)
    if cached is None:
        cached = _CANVASES[key] = _new_figure(nrows, h, left)
    else:
        _reset(*cached)
    return cached


def _new_figure(nrows: int, h: float, left: float) -> tuple["Figure", list["Axes"]]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(_SIZE[0], h), dpi=_DPI)
    FigureCanvasAgg(fig)
    # fixed margins (in inches, converted): a layout engine would double the drawing time
    fig.subplots_adjust(left=left / _SIZE[0], right=1 - 0.15 / _SIZE[0], top=1 - 0.35 / h, bottom=0.5 / h,
                        hspace=0.12 * nrows)
    axes = fig.subplots(nrows, 1, sharex=True, squeeze=False)[:, 0]
    from matplotlib.ticker import MaxNLocator

    for ax in axes:
        ax_h = ax.get_position().height * h  # [in]
        ax.xaxis.set_major_locator(MaxNLocator(_TICK_BINS, steps=[1, 2, 2.5, 5, 10]))
        ax.yaxis.set_major_locator(MaxNLocator(_TICK_BINS, steps=[1, 2, 2.5, 5, 10]))
        # the x label at a fixed place under the tick labels: placing it from the tick labels'
        # boxes (of every shared axes) costs ~2 ms a figure
        ax.xaxis.set_label_coords(0.5, -0.3 / ax_h)
    return fig, list(axes)


def _reset(fig: "Figure", axes: list["Axes"]) -> None:
    """Remove everything a previous problem drew; keep the axes, their ticks and the canvas."""
    for t in list(fig.texts):
        t.remove()
    for ax in axes:
        if ax.legend_ is not None:
            ax.legend_.remove()
        for a in [*ax.lines, *ax.collections, *ax.texts, *ax.patches, *ax.images, *ax.artists, *ax.tables]:
            a.remove()
        ax.set_prop_cycle(None)
        ax.set_xlabel("")
        ax.set_ylabel("")
    # a new Axes: unit view, not stale, autoscaling on, no data limits. Limits first, for all the
    # axes: setting a shared axis' limits switches autoscaling off on its siblings
    for ax in axes:
        ax.set_xlim(0.0, 1.0)
        ax.set_ylim(0.0, 1.0)
    for ax in axes:
        ax.set_autoscale_on(True)
        ax.relim()


#: legend candidate corners in matplotlib's "best" order: (x, y) anchor in axes fraction, 0 / 0.5 / 1
_LEGEND_SPOTS = ((1, 1), (0, 1), (0, 0), (1, 0), (1, 0.5), (0, 0.5), (1, 0.5), (0.5, 0), (0.5, 1), (0.5, 0.5))


def _legend(ax: "Axes", ncol: int = 1) -> None:
    """A legend of the labelled lines of ``ax``, drawn as plain lines and texts.

    ``Axes.legend`` costs ~20 ms a legend (offset boxes laid out and measured several times, the
    "best" search run twice), about a third of all the drawing. This one measures each label once
    and puts the box where it covers the fewest data vertices and line segments (matplotlib's
    "best" criterion, first candidate on ties). Call it last: it places against the final limits.
    """
    from matplotlib.font_manager import FontProperties
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle
    from matplotlib.path import Path
    from matplotlib.transforms import Bbox

    handles = [ln for ln in ax.lines if ln.get_label() and not str(ln.get_label()).startswith("_")]
    if not handles:
        return
    fig = ax.figure
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]  # an Agg canvas
    prop = FontProperties(size=_LEGEND_FONTSIZE)
    em = _LEGEND_FONTSIZE * fig.dpi / 72.0  # px
    widths = [renderer.get_text_width_height_descent(h.get_label(), prop, ismath=False)[0] for h in handles]
    rows = -(-len(handles) // ncol)
    cols = [list(range(c * rows, min((c + 1) * rows, len(handles)))) for c in range(ncol)]  # column-major
    pad, handle_len, text_pad, col_gap, row_h, edge = 0.4 * em, 2.0 * em, 0.8 * em, 1.6 * em, 1.45 * em, 0.5 * em
    col_w = [handle_len + text_pad + max(widths[i] for i in col) for col in cols if col]
    w = 2 * pad + sum(col_w) + col_gap * (len(col_w) - 1)
    h = 2 * pad + row_h * rows
    ax.get_xlim(), ax.get_ylim()  # settle autoscaling before transforming the data
    box_ax = ax.bbox
    paths = []
    verts = []
    for ln in ax.lines:
        xy = ln.get_transform().transform(ln.get_xydata())
        xy = xy[np.isfinite(xy).all(axis=1)]
        if len(xy):
            verts.append(xy)
            if len(xy) > 1 and ln.get_linestyle() not in ("None", "none", "", " "):
                paths.append(Path(xy))
    allv = np.concatenate(verts) if verts else np.zeros((0, 2))
    best = None
    for fx, fy in _LEGEND_SPOTS:
        x0 = box_ax.x0 + edge + fx * (box_ax.width - 2 * edge - w)
        y0 = box_ax.y0 + edge + fy * (box_ax.height - 2 * edge - h)
        bb = Bbox.from_bounds(x0, y0, w, h)
        inside = int(np.count_nonzero((allv[:, 0] > bb.x0) & (allv[:, 0] < bb.x1)
                                      & (allv[:, 1] > bb.y0) & (allv[:, 1] < bb.y1)))
        bad = inside + sum(bool(p.intersects_bbox(bb, filled=False)) for p in paths)
        if best is None or bad < best[0]:
            best = (bad, x0, y0)
    assert best is not None
    _, x0, y0 = best
    to_ax = ax.transAxes.inverted()
    (bx0, by0), (bx1, by1) = to_ax.transform([(x0, y0), (x0 + w, y0 + h)])
    ax.add_patch(Rectangle((bx0, by0), bx1 - bx0, by1 - by0, transform=ax.transAxes, facecolor="white",
                           edgecolor="0.8", lw=0.8, alpha=0.8, zorder=8, clip_on=False))
    x = x0 + pad
    for c, col in enumerate(cols):
        for j, i in enumerate(col):
            hd = handles[i]
            y = y0 + h - pad - (j + 0.5) * row_h
            (hx0, hy), (hx1, _) = to_ax.transform([(x, y), (x + handle_len, y)])
            ax.add_line(Line2D([hx0, 0.5 * (hx0 + hx1), hx1], [hy, hy, hy], transform=ax.transAxes,
                               color=hd.get_color(), ls=hd.get_linestyle(), lw=hd.get_linewidth(),
                               marker=hd.get_marker(), ms=hd.get_markersize(), markevery=[1],
                               zorder=9, clip_on=False, label="_legend"))
            tx, _ = to_ax.transform((x + handle_len + text_pad, y))
            ax.text(tx, hy, str(hd.get_label()), transform=ax.transAxes, fontsize=_LEGEND_FONTSIZE, va="center",
                    ha="left", zorder=9, clip_on=False)
        x += col_w[c] + col_gap


def _hline(ax: "Axes", y: float, **kw: Any) -> None:
    """``ax.axhline`` without its immediate autoscaling pass (~1 ms each): the line still counts in
    the data limits, and the view is autoscaled once, when it is drawn."""
    from matplotlib.lines import Line2D

    ax.add_line(Line2D([0.0, 1.0], [y, y], transform=ax.get_yaxis_transform(which="grid"), **kw))
    ax.autoscale(None)  # type: ignore[arg-type]  # None: request autoscaling, keep its on/off state


def _vline(ax: "Axes", x: float, **kw: Any) -> None:
    """``ax.axvline``, as :func:`_hline`."""
    from matplotlib.lines import Line2D

    ax.add_line(Line2D([x, x], [0.0, 1.0], transform=ax.get_xaxis_transform(which="grid"), **kw))
    ax.autoscale(None)  # type: ignore[arg-type]  # None: request autoscaling, keep its on/off state


def _title(fig: "Figure", text: str) -> None:
    """A title as figure text: an axes title would cost a tight-bounding-box pass on every draw."""
    fig.text(0.5, 1 - 0.08 / fig.get_figheight(), text, ha="center", va="top", fontsize=10)


def _png(fig: "Figure") -> bytes:
    """The figure as PNG bytes: RGB (the figure is opaque; an alpha channel is a third more to
    compress), zlib level ``_PNG_COMPRESS``, no time stamp or software chunk."""
    from PIL import Image

    fig.canvas.draw()
    rgb = np.asarray(fig.canvas.buffer_rgba())[..., :3]  # type: ignore[attr-defined]
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb)).save(buf, format="png", compress_level=_PNG_COMPRESS,
                                                    dpi=(_DPI, _DPI))
    return buf.getvalue()


def _baseline_groups(baselines: pd.DataFrame | None) -> list[tuple[str, float, pd.DataFrame]]:
    if baselines is None or baselines.empty:
        return []
    labels = baselines["gearing"].map(gearing_label)
    out = []
    for label in dict.fromkeys(labels):
        b = baselines[labels == label].sort_values("lambda")
        out.append((label, float(b["r"].iloc[0]), b))
    return out


def _baseline_name(label: str, r: float) -> str:
    return f"r = {r:.4g}" if label == f"{r:g}" else f"{label} (r = {r:.4g})"


def _mark_landmarks(ax: "Axes", derived: DerivedNumbers, lam_max: float) -> None:
    """Vertical lines at lambda_REV (r = 0) and lambda_DIV when they fall near the plotted range."""
    reach = 1.5 * lam_max
    lr = derived.lambda_reversal_r0
    if math.isfinite(lr) and 0 < lr <= reach:
        _vline(ax, lr, color="tab:red", ls=":", lw=1.2, label=f"λ_REV (r = 0) = {lr:.3f}")
    ld = derived.lambda_divergence
    if math.isfinite(ld) and 0 < ld <= reach:
        _vline(ax, ld, color="tab:purple", ls="--", lw=1.2, label=f"λ_DIV = {ld:.3f}")
    le = derived.lambda_divergence_effective
    if math.isfinite(le) and 0 < le <= reach and not (math.isfinite(ld) and abs(le - ld) <= 1e-6 * ld):
        _vline(ax, le, color="tab:purple", ls="-.", lw=1.2, label=f"λ_DIV compliant = {le:.3f}")


def _finite(df: pd.DataFrame, col: str) -> tuple[np.ndarray, np.ndarray]:
    x = df["lambda"].to_numpy(float)
    y = pd.to_numeric(df[col], errors="coerce").to_numpy(float)
    ok = np.isfinite(y)
    return x[ok], y[ok]


def _robust_ylim(ax: "Axes", values: list[np.ndarray], lo: float, hi: float) -> None:
    v = np.concatenate([a[np.isfinite(a)] for a in values] or [np.zeros(1)])
    if v.size == 0:
        return
    a, b = max(float(v.min()), lo), min(float(v.max()), hi)
    if b <= a:
        a, b = a - 1.0, b + 1.0
    pad = 0.06 * (b - a)
    ax.set_ylim(a - pad, b + pad)


def lift_effectiveness_figure(problem: "Problem", schedule: pd.DataFrame, baselines: pd.DataFrame | None,
                              derived: DerivedNumbers) -> bytes:
    """L_eff against lambda: each baseline and the schedule (paper Figs. 4-6)."""
    fig, (ax,) = _figure()
    vals = []
    for label, r, b in _baseline_groups(baselines):
        x, y = _finite(b, "L_eff")
        ax.plot(x, y, lw=1.4, label=_baseline_name(label, r))
        vals.append(y)
    x, y = _finite(schedule, "L_eff")
    ax.plot(x, y, **_SCHEDULE_STYLE)
    vals.append(y)
    _hline(ax, 1.0, color="0.6", lw=0.8)
    _hline(ax, 0.0, color="0.3", lw=0.8)
    lam_max = float(schedule["lambda"].max())
    _mark_landmarks(ax, derived, lam_max)
    _robust_ylim(ax, vals, -1.5, 3.0)
    ax.set_xlim(0.0, None)
    ax.set_xlabel("λ = q S c / k_α")
    ax.set_ylabel("lift effectiveness L_eff")
    _title(fig, f"{problem.name}: lift effectiveness (e/c = {problem.section.e_over_c:g})")
    ax.grid(alpha=0.3)
    _legend(ax)
    return _png(fig)


def control_power_figure(problem: "Problem", schedule: pd.DataFrame, baselines: pd.DataFrame | None,
                         derived: DerivedNumbers) -> bytes:
    """L_beta = lift per degree of TE deflection against lambda (paper Fig. 3), N/deg."""
    fig, (ax,) = _figure()
    for label, r, b in _baseline_groups(baselines):
        x, y = _finite(b, "L_beta_N_per_deg")
        ax.plot(x, y, lw=1.4, label=_baseline_name(label, r))
    x, y = _finite(schedule, "L_beta_N_per_deg")
    ax.plot(x, y, **_SCHEDULE_STYLE)
    _hline(ax, 0.0, color="0.3", lw=0.8)
    _mark_landmarks(ax, derived, float(schedule["lambda"].max()))
    ax.grid(alpha=0.3)
    ax.set_ylabel("L_β = lift / β [N/deg]")
    _title(fig, f"{problem.name}: control power")
    ax.set_xlabel("λ")
    ax.set_xlim(0.0, None)
    _legend(ax)
    return _png(fig)


def schedule_figure(problem: "Problem", schedule: pd.DataFrame, baselines: pd.DataFrame | None,
                    derived: DerivedNumbers) -> bytes:
    """The gearing r(lambda) and the deflections, actual (solid) and commanded (dashed), in degrees."""
    fig, (ax, ax2) = _figure(2, 6.2)
    same_r: dict[float, list[str]] = {}  # baselines with one gearing (rigid = reversal-free at e = 0) share a line
    for label, r, _ in _baseline_groups(baselines):
        same_r.setdefault(round(r, 9), []).append(_baseline_name(label, r))
    for r, names in same_r.items():
        _hline(ax, r, lw=0.9, ls="--", color="0.55")
        ax.annotate(" = ".join(names), (0.01, r), xycoords=("axes fraction", "data"), fontsize=6,
                    color="0.4", va="bottom")
    x, y = _finite(schedule, "r")
    ax.plot(x, y, **{**_SCHEDULE_STYLE, "label": "schedule, actual r"})
    if not problem.actuators.rigid:
        cmd = schedule.assign(r_cmd=pd.to_numeric(schedule["gamma_cmd_deg"], errors="coerce")
                              / pd.to_numeric(schedule["beta_cmd_deg"], errors="coerce"))
        x, y = _finite(cmd, "r_cmd")
        ax.plot(x, y, color="black", ls="--", lw=1.4, label="schedule, commanded γ_cmd / β_cmd")
    ax.set_ylabel("gearing r = γ / β")
    _title(fig, f"{problem.name}: schedule")
    ax.grid(alpha=0.3)
    for col, cmd_col, color, name in (("beta_deg", "beta_cmd_deg", "tab:blue", "β (TE)"),
                                      ("gamma_deg", "gamma_cmd_deg", "tab:orange", "γ (LE)")):
        x, y = _finite(schedule, col)
        ax2.plot(x, y, color=color, lw=1.6, marker="o", ms=2.5, label=f"{name} actual")
        x, y = _finite(schedule, cmd_col)
        ax2.plot(x, y, color=color, lw=1.2, ls="--", label=f"{name} commanded")
    lim = problem.limits
    for value, color in ((lim.te_deflection, "tab:blue"), (lim.le_deflection, "tab:orange")):
        if value is not None:
            for s in (1, -1):
                _hline(ax2, s * math.degrees(value), color=color, lw=0.8, ls=":")
    _hline(ax2, 0.0, color="0.3", lw=0.8)
    ax2.set_ylabel("deflection [deg]")
    ax2.set_xlabel("λ")
    ax2.grid(alpha=0.3)
    _legend(ax)
    _legend(ax2, ncol=2)
    return _png(fig)


def limits_figure(problem: "Problem", schedule: pd.DataFrame, baselines: pd.DataFrame | None,
                  derived: DerivedNumbers) -> bytes:
    """Hinge moments against the torque limits, and which limit binds at each lambda."""
    fig, (ax, ax2) = _figure(2, 6.2, left=1.45)
    act = problem.actuators
    for col, limit, color, name in (("te_hinge_moment_Nm", act.te_torque_limit, "tab:blue", "TE"),
                                    ("le_hinge_moment_Nm", act.le_torque_limit, "tab:orange", "LE")):
        x, y = _finite(schedule, col)
        ax.plot(x, y, color=color, lw=1.6, marker="o", ms=2.5, label=f"{name} hinge moment")
        for s in (1, -1):
            _hline(ax, s * limit, color=color, lw=0.9, ls=":",
                       label=f"{name} torque limit {limit:g} N m" if s > 0 else None)
    _hline(ax, 0.0, color="0.3", lw=0.8)
    ax.set_ylabel("hinge moment [N m]")
    title = f"{problem.name}: loads and binding limits"
    if not problem.limits.torque:
        title += " (torque limit not enforced)"
    _title(fig, title)
    ax.grid(alpha=0.3)

    lam = schedule["lambda"].to_numpy(float)
    active = schedule["active_constraints"].fillna("").astype(str).tolist()
    names = sorted({n for a in active for n in a.split(";") if n})
    status = schedule["status"].astype(str).tolist()
    rows = names + sorted({s for s in status if s != "optimal"})
    for i, n in enumerate(rows):
        if n in names:
            xs = [lv for lv, a in zip(lam, active) if n in a.split(";")]
            ax2.plot(xs, [i] * len(xs), ls="none", marker="s", ms=5, color="tab:green")
        else:
            xs = [lv for lv, s in zip(lam, status) if s == n]
            ax2.plot(xs, [i] * len(xs), ls="none", marker="x", ms=6, color="tab:red")
    ax2.set_yticks(range(len(rows)), rows if rows else [])
    ax2.set_ylim(-0.7, max(len(rows), 1) - 0.3)
    ax2.set_ylabel("binding limit / status", fontsize=8)
    ax2.tick_params(axis="y", labelsize=7)
    ax2.set_xlabel("λ")
    ax2.grid(alpha=0.3, axis="x")
    if not rows:
        ax2.text(0.5, 0.5, "no limit binds", transform=ax2.transAxes, ha="center", va="center")
    _legend(ax)
    return _png(fig)


def scenarios_figure(problem: "Problem", schedule: pd.DataFrame, scenarios: pd.DataFrame,
                     derived: DerivedNumbers) -> bytes:
    """Robust schedules: each scenario's lift under the one set of commands, and the worst case."""
    fig, (ax,) = _figure()
    names = list(dict.fromkeys(scenarios["scenario"].astype(str)))
    many = len(names) > 8
    for n in names:
        s = scenarios[scenarios["scenario"].astype(str) == n].sort_values("lambda")
        x, y = _finite(s, "lift_N")
        ax.plot(x, y, lw=0.8 if many else 1.4, color="0.6" if many else None, label=None if many else n)
    x, y = _finite(schedule, "lift_N")
    ax.plot(x, y, **{**_SCHEDULE_STYLE, "label": "worst scenario (schedule)"})
    _hline(ax, 0.0, color="0.3", lw=0.8)
    ax.set_xlabel("λ")
    ax.set_ylabel("lift [N]")
    _title(fig, f"{problem.name}: lift in each of {len(names)} scenarios")
    ax.grid(alpha=0.3)
    _legend(ax)
    return _png(fig)


Renderer = Callable[["Problem", pd.DataFrame, "pd.DataFrame | None", DerivedNumbers], bytes]

#: file name -> (caption, renderer), in report order
FIGURES: dict[str, tuple[str, Renderer]] = {
    "lift_effectiveness.png": ("Lift effectiveness against lambda (cf. paper Figs. 4-6)", lift_effectiveness_figure),
    "control_power.png": ("Control power L_beta [N/deg] against lambda (cf. paper Fig. 3)",
                          control_power_figure),
    "schedule.png": ("Gearing schedule r(lambda) and deflections, actual and commanded", schedule_figure),
    "limits.png": ("Hinge moments against the torque limits, and where each limit binds", limits_figure),
}


def render_figures(problem: "Problem", schedule: pd.DataFrame, baselines: pd.DataFrame | None,
                   scenarios: pd.DataFrame | None, derived: DerivedNumbers) -> dict[str, tuple[str, bytes]]:
    """All figures of one result: ``{file name: (caption, PNG bytes)}`` in report order."""
    out = {name: (caption, fn(problem, schedule, baselines, derived)) for name, (caption, fn) in FIGURES.items()}
    if scenarios is not None and not scenarios.empty:
        out["scenarios.png"] = ("Lift in each robust scenario under the schedule's commands",
                                scenarios_figure(problem, schedule, scenarios, derived))
    return out
