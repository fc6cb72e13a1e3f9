"""Figures of a wing result (matplotlib, headless Agg canvas, PNG bytes without time stamps).

- ``roll_effectiveness.png``: flexible over rigid roll of each baseline gearing against q, with its
  reversal pressure and the divergence pressure marked;
- ``gearing.png``: the optimised actual gearing (delta_s / delta_reference) and the deflections against q;
- ``spanwise.png``: twist and lift per unit length along the span at the chosen pressures (the
  optimised commands at the nearest solved point);
- ``hinge_moments.png``: each surface's hinge moment against q with its torque limit;
- ``roll.png``: the schedule's roll moment against the baselines'.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ...optimise.wing.schedule import WingResult
from ...wing.analysis import control_effectiveness, spanwise_distribution
from .section import SurfaceCurves, deflection_panel, figure_png, hinge_panel, new_figure
from .panels import set_xlabel
from .pole import broken_at_pole

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["render_wing_figures", "make_wing_figure", "WING_FIGURES", "WING_FIGURE_KINDS", "WING_FIGURE_CAPTIONS"]

#: the figure files, in report order
WING_FIGURES: tuple[str, ...] = ("roll.png", "roll_effectiveness.png", "gearing.png", "spanwise.png",
                                 "hinge_moments.png")
#: file -> caption in report.md (a pointwise schedule's q-axis captions end with validity.POINTWISE_NOTE)
WING_FIGURE_CAPTIONS: dict[str, str] = {
    "roll.png": "Roll moment of the schedule and of the fixed-gearing baselines against q",
    "roll_effectiveness.png": "Roll effectiveness (flexible / rigid) of each baseline gearing, with its reversal "
                              "and the divergence pressure",
    "gearing.png": "Optimised gearing (delta / delta_reference, none where the reference is at rest, the line "
                   "broken where the reference reverses) and "
                   "deflections against q",
    "spanwise.png": "Twist and lift per unit length along the span at the chosen pressures",
    "hinge_moments.png": "Hinge moment of each surface against q, with its torque limits",
}


_Q = "dynamic pressure q [Pa]"


def _finish(axes: list[Axes], ylabels: tuple[str, ...], xlabel: str = _Q, res: WingResult | None = None) -> None:
    """Labels and legends; with ``res`` the validity marks on every panel (:func:`_marks`)."""
    set_xlabel(axes, xlabel)
    for ax, label in zip(axes, ylabels):
        ax.set_ylabel(label)
        if res is not None:
            _marks(ax, res)
        ax.legend(fontsize=7)


def _marks(ax: Axes, res: WingResult, q_hi: float | None = None) -> None:
    """The validity limits on a q axis: divergence, the valid edge (1 - margin) q_D, and each surface-alone
    baseline's roll reversal (dotted, in its legend), where they fall on the axis."""
    p = res.problem
    hi = float(p.q[-1]) if q_hi is None else q_hi
    qd = res.divergence_pressure
    if math.isfinite(qd):
        on = qd <= 1.05 * hi
        kw: dict[str, Any] = dict(color="red", ls="--", lw=1, label=f"divergence q_D {qd:.4g} Pa" + ("" if on else " (off scale)"))
        if on:
            ax.axvline(qd, **kw)
        else:
            ax.plot([], [], **kw)
    edge = (1.0 - p.divergence_margin) * qd
    if math.isfinite(edge) and edge <= 1.05 * hi:
        ax.axvline(edge, color="grey", ls="-.", lw=1, label=f"valid up to {edge:.4g} Pa")
    for k, b in enumerate(res.baselines):
        if b.label.endswith(" alone") and math.isfinite(b.reversal_pressure) and b.reversal_pressure <= 1.05 * hi:
            ax.axvline(b.reversal_pressure, color=f"C{k}", ls=":", lw=1.2,
                       label=f"{b.label[:-6]} reversal {b.reversal_pressure:.4g} Pa")


def _roll(res: WingResult, into: Axes | None) -> Figure:
    fig, (ax,) = new_figure(1, None, 0.8, into)
    q = res.problem.q
    ax.plot(q, res.schedule.output("roll_moment"), "k-o", ms=3, lw=2, label="optimised schedule")
    for k, b in enumerate(res.baselines):
        ax.plot(q, b.roll, lw=1, color=f"C{k}", label=b.label)
    _finish([ax], ("roll moment, one half-wing [N m]",), res=res)
    return fig


def _effectiveness(res: WingResult, into: Axes | None) -> Figure:
    fig, (ax,) = new_figure(1, None, 0.8, into)
    qd = res.divergence_pressure
    q_hi = float(res.problem.q[-1]) if not math.isfinite(qd) else min(float(res.problem.q[-1]), 0.98 * qd)
    q = np.linspace(0.0, q_hi, 120)
    for k, b in enumerate(res.baselines):
        ax.plot(q, np.asarray(control_effectiveness(res.problem, q, b.gearing, "roll")), lw=1.2, color=f"C{k}",
                label=b.label)
        if not b.label.endswith(" alone") and math.isfinite(b.reversal_pressure) and b.reversal_pressure <= q_hi:
            ax.axvline(b.reversal_pressure, color=f"C{k}", ls=":", lw=1,
                       label=f"{b.label} reversal {b.reversal_pressure:.4g} Pa")
    _marks(ax, res, q_hi)
    ax.axhline(0.0, color="grey", lw=0.6)
    ax.set_ylim(-2.0, 3.0)
    _finish([ax], ("roll effectiveness (flexible / rigid) [-]",))
    return fig


def _gearing(res: WingResult, into: Axes | None) -> Figure:
    fig, (ax1, ax2) = new_figure(2, 2 * 4.2, 0.8, into)
    q, ref = res.problem.q, res.problem.reference
    for k, n in enumerate(res.problem.model.names):  # one colour per surface in both panels
        if n != ref:
            ax1.plot(*broken_at_pole(q, res.gearing(n), res.schedule.output(ref)), "-o", ms=3, color=f"C{k}", label=n)
    deflection_panel(ax2, q, _surfaces(res))
    _finish([ax1, ax2], (f"gearing, delta / delta_{ref} [-]", "deflection [deg] (dotted: limits)"), res=res)
    return fig


def _spanwise(res: WingResult, into: Axes | None) -> Figure:
    fig, (ax1, ax2) = new_figure(2, 2 * 4.2, 0.8, into)
    q = res.problem.q
    ok = np.isfinite(res.schedule.commands).all(axis=1)
    for qs in res.problem.spanwise_q if ok.any() else ():
        i = int(np.flatnonzero(ok)[np.argmin(np.abs(q[ok] - qs))])
        eta_n, twist, eta_m, lift = spanwise_distribution(res.problem.model, float(q[i]), res.schedule.commands[i])
        ax1.plot(eta_n, np.degrees(twist), label=f"q = {q[i]:.4g} Pa")
        ax2.plot(eta_m, lift, label=f"q = {q[i]:.4g} Pa")
    _finish([ax1, ax2], ("twist (nose up) [deg]", "lift per unit length [N/m]"), "y / semi-span [-]")
    return fig


def _surfaces(res: WingResult) -> list[SurfaceCurves]:
    """Every surface's actual deflection and hinge moment (where its slopes are known) with its limits."""
    bounds = {lim.output: lim.bound for lim in res.problem.limits}
    out = res.schedule.output
    return [SurfaceCurves(ws.name, f"C{k}", bounds.get(ws.name), ws.surface.torque_limit, np.degrees(out(ws.name)),
                          hinge=out(f"{ws.name}_hinge_moment") if f"{ws.name}_hinge_moment" in res.system.outputs
                          else None) for k, ws in enumerate(res.problem.model.surfaces)]


def _hinge(res: WingResult, into: Axes | None) -> Figure:
    fig, (ax,) = new_figure(1, None, 0.8, into)
    hinge_panel(ax, res.problem.q, _surfaces(res))
    _finish([ax], ("hinge moment [N m]",), res=res)
    return fig


#: figure kind (the file's stem) -> its drawing function
_DRAW: dict[str, Callable[[WingResult, "Axes | None"], "Figure"]] = {
    "roll": _roll, "roll_effectiveness": _effectiveness, "gearing": _gearing, "spanwise": _spanwise,
    "hinge_moments": _hinge}
#: every kind :func:`make_wing_figure` draws, in report order (``WING_FIGURES`` without ``.png``)
WING_FIGURE_KINDS: tuple[str, ...] = tuple(name[:-len(".png")] for name in WING_FIGURES)


def make_wing_figure(kind: str, res: WingResult, ax: Axes | None = None) -> Figure:
    """One figure of a wing result as a new :class:`matplotlib.figure.Figure` (not tied to pyplot), or drawn
    into ``ax`` (:mod:`gearing_opt.report.figures.panels`: ``ax``'s figure is returned; of the two-panel ``gearing`` and
    ``spanwise`` only the upper panel, the gearings and the twist, is drawn there).

    Raises
    ------
    ValueError   ``kind`` is not one of :data:`WING_FIGURE_KINDS`
    """
    draw = _DRAW.get(kind)
    if draw is None:
        raise ValueError(f"kind must be one of {', '.join(WING_FIGURE_KINDS)}, got {kind!r}")
    return draw(res, ax)


def render_wing_figures(res: WingResult) -> dict[str, bytes]:
    """Every figure of :data:`WING_FIGURES` as PNG bytes, keyed ``figures/<file>``."""
    return {f"figures/{name}": figure_png(make_wing_figure(name[:-len(".png")], res)) for name in WING_FIGURES}
