"""Fixed-gearing baselines over any :class:`LinearAeroelasticSystem`: one direction, scaled to the limits.

A *fixed gearing* is a direction ``g`` (one entry per input, ``g_ref = 1`` on the reference surface) of the
surfaces' ACTUAL deflections (``kind="actual"``; the outputs named after the inputs), or of the commands
themselves (``kind="command"``, the wing's historical baselines). With compliant servos the command that
produces actual deflections ``g`` depends on ``q``: every output is a linear map of the commands,
``y = Y(q) u`` (:meth:`LinearAeroelasticSystem.output_maps`), and the rows of ``Y`` named after the inputs
form the square map ``M_delta(q)`` of commands to actual deflections, so

    c(q) = M_delta(q)^-1 g        (delta = M_delta c = g: the actual deflections are exactly g)

and every output of the baseline at magnitude ``t`` is ``t Y(q) c(q)``. (For a rigid servo the row of
``M_delta`` is the unit row, for a compliant one ``k_s delta - q s c_s^2 C_h = k_s u`` mixes the states in;
``M_delta`` is singular only where a servo's own hinge stiffness cancels its spring, which the tests'
systems never reach below divergence. The tests check ``system.response(q, c)`` returns ``g``.)

At each included ``q`` the baseline flies ``u = sign t c`` with the largest ``t >= 0`` for which every limit
``|y_k| <= b_k`` holds: ``t = min_k b_k / |Y_k c|`` (limits are symmetric, so ``t`` is the same for both
signs), and ``sign`` (+1 or -1) the one giving the larger objective output (lift, roll; ties +1): the stick
may reverse, as the schedule may. ``stick = sign * orientation``, ``orientation`` the caller's sign of the
direction on the rigid structure (default +1), so ``stick = -1`` means "flown against its rigid sense".

The magnitude is one ratio test at every point at once (batched matrix products on the limit rows the grid
holds, :func:`baseline_grid`); an LP is solved only where the between-point rows cut it. The te/le shorthand's
linear baselines (:mod:`gearing_opt.optimise.section.baselines`) are these on its two-surface system.

Options, the same limits the schedules obey:

- ``cap = (input, bound)``: ``|t g_input| <= bound`` at the grid point (a held reference's deflection);
  binding name ``cap_name``.
- ``q_margin = m``: the same commands also hold every limit at ``q (1 + s m)``, ``s`` in ``q_samples``
  (default :data:`gearing_opt.optimise.pair_rows.Q_SAMPLES`); binding ``<limit>@q_margin``.
- ``between_samples = S > 0``: the baseline is flown as a schedule, its commands interpolated linearly in q
  between neighbouring included grid points, and every limit must also hold at ``S`` interior samples of
  each interval. Where the pointwise magnitudes break a limit there, one LP (HiGHS, highspy) maximises
  ``sum_i w_i t_i`` (``w_i = |objective per unit t|``) with ``0 <= t_i <= t_pointwise_i`` and the interior
  rows; binding ``<limit>@between`` where an interior row cuts a point.

Outputs whose map does not vary with q (a command, a rigid surface's deflection) are not repeated at the
q_margin and between samples: they hold there by convexity. Every returned point is re-evaluated with
:meth:`LinearAeroelasticSystem.response` and every limit checked to ``CHECK_TOL`` (CertificationError).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from ..system.limits import OutputLimit, check_output_limits
from ..system.linear import LinearAeroelasticSystem, OutputMaps
from .certify import CertificationError, certify_outputs
from .pair_rows import Q_SAMPLES
from .continuity import constant_outputs

__all__ = ["GearingKind", "GEARING_KINDS", "BaselineGrid", "FixedGearing", "baseline_grid", "command_direction",
           "fixed_gearing_baseline", "UNBOUNDED"]

GearingKind = Literal["actual", "command"]
#: what a gearing direction holds: actual deflections (solved for the commands at each q) or commands
GEARING_KINDS: tuple[str, ...] = ("actual", "command")
#: the binding name where no limit sees the direction (t = inf)
UNBOUNDED = "unbounded"
#: names within this relative distance of the smallest magnitude are all reported as binding
_TIE = 1e-9
#: |y| below this fraction of sum |Y_k,j c_j| is rounding, not a response of output k to the direction
_NOISE = 1e-11


@dataclass(frozen=True, eq=False)  # holds arrays
class BaselineGrid:
    """The output maps every baseline of one schedule shares (computed once, :func:`baseline_grid`).

    Attributes
    ----------
    system : LinearAeroelasticSystem
    q : ndarray (n,)                 the grid [Pa]
    limits : tuple[OutputLimit, ...]
    idx : ndarray (k,) int           the included points
    maps : OutputMaps                at ``q[idx]``
    grid_rows : ndarray (k, L, m)    every limit's row / bound at ``q[idx]`` (from ``maps``)
    varying : tuple[int, ...]        indices into ``limits`` of the limits whose output varies with q
    q_margin : float                 [-]
    margin_maps : ndarray (k, S, L', m) or None   varying limit rows / bound at ``q (1 + s q_margin)``
    between_samples : int            interior samples per interval (0: none)
    pairs : ndarray (r,) int         local indices j of the intervals (idx[j], idx[j] + 1)
    between_maps : ndarray (r, S, L', m) or None  varying limit rows / bound at the interior samples
    taus : ndarray (S,)              the interior samples' fractions of each interval
    """

    system: LinearAeroelasticSystem
    q: np.ndarray
    limits: tuple[OutputLimit, ...]
    idx: np.ndarray
    maps: OutputMaps
    grid_rows: np.ndarray
    varying: tuple[int, ...]
    q_margin: float
    margin_maps: np.ndarray | None
    between_samples: int
    pairs: np.ndarray
    between_maps: np.ndarray | None
    taus: np.ndarray


@dataclass(frozen=True, eq=False)  # holds arrays
class FixedGearing:
    """One fixed-gearing baseline on a grid (SI, radians).

    Attributes
    ----------
    label : str
    kind : "actual" | "command"
    direction : ndarray (m,)          the gearing, one entry per input [-]
    q : ndarray (n,)                  [Pa]
    magnitude : ndarray (n,)          t >= 0 [rad]; NaN at points not included, inf where no limit binds
    sign : ndarray (n,)               +1 / -1, the sense flown; NaN not included
    stick : ndarray (n,)              sign * orientation (-1: against the direction's rigid sense); NaN
    unit : ndarray (n, m)             c(q), the commands per unit t [rad/rad]; NaN not included
    commands : ndarray (n, m)         sign t c [rad]; NaN where not included or unbounded
    values : ndarray (n, p)           every output at the commands (the system's own solve); NaN likewise
    objective : ndarray (n,)          the objective output there; +inf where unbounded and it sees the direction
    binding : tuple[tuple[str, ...], ...]   the limits fixing t at each point (first: the smallest), () excluded
    inputs, outputs : tuple[str, ...]
    """

    label: str
    kind: str
    direction: np.ndarray
    q: np.ndarray
    magnitude: np.ndarray
    sign: np.ndarray
    stick: np.ndarray
    unit: np.ndarray
    commands: np.ndarray
    values: np.ndarray
    objective: np.ndarray
    binding: tuple[tuple[str, ...], ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]

    def output(self, name: str) -> np.ndarray:
        """Output ``name`` at every grid point [its unit]."""
        return self.values[:, self.outputs.index(name)]


def _rows(system: LinearAeroelasticSystem, q: np.ndarray, limits: tuple[OutputLimit, ...],
          sel: tuple[int, ...]) -> np.ndarray:
    """Limit rows / bound (len(q), len(sel), m) of the limits ``sel`` at ``q``."""
    if not sel or q.size == 0:
        return np.zeros((q.size, len(sel), len(system.inputs)))
    maps = system.output_maps(q)
    return np.stack([maps[limits[k].output] / limits[k].bound for k in sel], axis=1)


def baseline_grid(system: LinearAeroelasticSystem, q: ArrayLike, limits: Sequence[OutputLimit],
                  included: ArrayLike | None = None, *, q_margin: float = 0.0,
                  q_samples: Sequence[float] = Q_SAMPLES, between_samples: int = 0,
                  maps: OutputMaps | None = None) -> BaselineGrid:
    """The shared maps of the baselines (module docstring); ``maps``: at ``q[included]`` if already known."""
    qv = np.atleast_1d(np.asarray(q, dtype=float))
    lims = check_output_limits(system, limits)
    inc = np.ones(qv.shape, dtype=bool) if included is None else np.asarray(included, dtype=bool)
    if not (math.isfinite(q_margin) and q_margin >= 0.0):
        raise ValueError(f"q_margin must be finite and >= 0, got {q_margin!r}")
    if int(between_samples) < 0:
        raise ValueError(f"between_samples must be >= 0, got {between_samples!r}")
    idx = np.flatnonzero(inc)
    maps = system.output_maps(qv[idx]) if maps is None else maps
    const = constant_outputs(system)  # limits whose map changes with q: states or q-proportional terms in its row
    var = tuple(k for k, lim in enumerate(lims) if lim.output not in const)
    m = len(system.inputs)
    margin = None
    if q_margin > 0.0 and var and idx.size:
        s = np.asarray(q_samples, dtype=float)
        qs = (qv[idx][:, None] * (1.0 + q_margin * s[None, :])).ravel()
        margin = _rows(system, qs, lims, var).reshape(idx.size, s.size, len(var), m)
    pairs = np.flatnonzero(np.diff(idx) == 1) if idx.size > 1 else np.zeros(0, dtype=int)
    ns = int(between_samples)
    taus = np.arange(1, ns + 1) / (ns + 1) if ns else np.zeros(0)
    between = None
    if ns and var and pairs.size:
        ql, qr = qv[idx[pairs]], qv[idx[pairs] + 1]
        qt = ((1.0 - taus[None, :]) * ql[:, None] + taus[None, :] * qr[:, None]).ravel()
        between = _rows(system, qt, lims, var).reshape(pairs.size, ns, len(var), m)
    rows = (np.stack([maps[lim.output] / lim.bound for lim in lims], axis=1) if lims
            else np.zeros((idx.size, 0, m)))
    return BaselineGrid(system=system, q=qv, limits=lims, idx=idx, maps=maps, grid_rows=rows, varying=var,
                        q_margin=float(q_margin), margin_maps=margin, between_samples=ns, pairs=pairs,
                        between_maps=between, taus=taus)


def command_direction(system: LinearAeroelasticSystem, maps: OutputMaps, direction: np.ndarray,
                      kind: GearingKind = "actual") -> np.ndarray:
    """c(q) (k, m): the commands per unit t at each q of ``maps`` -- ``M_delta(q)^-1 g`` for actual deflections
    (``M_delta``: the maps of the outputs named after the inputs), ``g`` itself for ``kind="command"``."""
    g = np.asarray(direction, dtype=float)
    k = maps.q.shape[0]
    if kind == "command":
        return np.broadcast_to(g, (k, g.size)).copy()
    if kind != "actual":
        raise ValueError(f"kind must be one of {', '.join(GEARING_KINDS)}, got {kind!r}")
    missing = [s for s in system.inputs if s not in system.outputs]
    if missing:
        raise ValueError(f"actual gearings need an output named after every input; missing: {', '.join(missing)}")
    if k == 0:
        return np.zeros((0, g.size))
    md = np.stack([maps[s] for s in system.inputs], axis=1)  # (k, m, m): row i = deflection of input i
    return np.linalg.solve(md, np.broadcast_to(g, (k, g.size))[..., None])[..., 0]


def _seen(rows: np.ndarray, c: np.ndarray) -> np.ndarray:
    """|rows @ c| (k, ...) of rows (k, ..., m) and c (k, m) at every point at once (a batched matrix product), with
    rounding residuals (<= :data:`_NOISE` of |rows| @ |c|) set to 0: an output that the direction leaves at rest
    (the deflection of a surface at 0 solved through ``M_delta^-1``) is no limit on it."""
    k, m = c.shape
    flat = rows.reshape(k, -1, m)
    v = np.abs(flat @ c[:, :, None])[..., 0]
    scale = (np.abs(flat) @ np.abs(c)[:, :, None])[..., 0]
    return np.where(v <= _NOISE * scale, 0.0, v).reshape(rows.shape[:-1])


def _pointwise(grid: BaselineGrid, c: np.ndarray, gdir: np.ndarray, cap: tuple[str, float] | None,
               cap_name: str) -> tuple[np.ndarray, list[list[str]]]:
    """The largest t at each included point (k,) and the names of the limits fixing it (smallest first)."""
    lims, k = grid.limits, grid.idx.size
    cols: list[np.ndarray] = []
    names: list[str] = []
    if lims:
        cols.append(_seen(grid.grid_rows, c))
        names += [lim.output for lim in lims]
    if grid.margin_maps is not None:
        s = grid.margin_maps.shape[1]
        cols.append(_seen(grid.margin_maps, c).reshape(k, -1))
        names += [f"{lims[j].output}@q_margin" for _ in range(s) for j in grid.varying]
    if cap is not None:
        j = grid.system.find_input(cap[0])
        cols.append(np.full((k, 1), abs(float(gdir[j])) / cap[1]))
        names.append(cap_name)
    ratio = np.concatenate(cols, axis=1) if cols else np.zeros((k, 0))
    worst = np.max(ratio, axis=1) if ratio.shape[1] else np.zeros(k)
    with np.errstate(divide="ignore"):
        t = np.where(worst > 0, 1.0 / np.where(worst > 0, worst, 1.0), np.inf)
    return t, _binding_names(ratio, worst, names)


def _binding_names(ratio: np.ndarray, worst: np.ndarray, names: list[str]) -> list[list[str]]:
    """Per point the names of the columns of ``ratio`` (k, C) within :data:`_TIE` of its largest ``worst``: the
    largest first, then in column order ([UNBOUNDED] where ``worst`` is 0). One name per point from arrays; the
    few points where several columns tie are listed one by one."""
    k, ncol = ratio.shape
    if ncol == 0:
        return [[UNBOUNDED] for _ in range(k)]
    tie = (ratio >= worst[:, None] * (1 - _TIE)) & (worst[:, None] > 0)
    first = np.argmax(ratio, axis=1)
    out = [[names[j]] if w > 0 else [UNBOUNDED] for j, w in zip(first.tolist(), worst.tolist())]
    for i in np.flatnonzero(tie.sum(axis=1) > 1).tolist():
        out[i] = list(dict.fromkeys([names[first[i]]] + [names[j] for j in np.flatnonzero(tie[i]).tolist()]))
    return out


def _between(grid: BaselineGrid, u: np.ndarray, weight: np.ndarray, t: np.ndarray,
             binding: list[list[str]], keep_pointwise: bool = False) -> np.ndarray:
    """t (k,) cut so every varying limit holds at the interior samples for the interpolated commands ``t u``
    (u (k, m): unit commands with their signs); unchanged when the pointwise t already do (module docstring).
    Where a point is cut its binding names become the interior rows' (``keep_pointwise``: follow the pointwise ones)."""
    if grid.between_maps is None:
        return t
    ok = np.isfinite(t)
    pairs = grid.pairs[ok[grid.pairs] & ok[grid.pairs + 1]]
    if pairs.size == 0:
        return t
    sel = np.searchsorted(grid.pairs, pairs)
    a = grid.between_maps[sel]  # (r, S, L', m)
    tau = grid.taus[None, :, None]
    lf = (1.0 - tau) * np.einsum("rsjm,rm->rsj", a, u[pairs])
    rt = tau * np.einsum("rsjm,rm->rsj", a, u[pairs + 1])
    kk = np.broadcast_to(pairs[:, None, None], lf.shape)
    jj = np.broadcast_to(np.asarray(grid.varying)[None, None, :], lf.shape)
    lf, rt, kk, jj = (np.concatenate([x.ravel(), x.ravel()]) for x in (lf, rt, kk, jj))
    half = lf.size // 2
    lf[half:], rt[half:] = -lf[half:], -rt[half:]
    tz = np.where(ok, t, 0.0)
    if np.all(lf * tz[kk] + rt * tz[kk + 1] <= 1.0 + 1e-12):
        return t
    # rows that cannot bind inside the box 0 <= t <= t_pointwise are dropped (exactly redundant)
    live = np.maximum(lf, 0.0) * tz[kk] + np.maximum(rt, 0.0) * tz[kk + 1] > 1.0
    lf, rt, kk, jj = lf[live], rt[live], kk[live], jj[live]
    w = np.where(ok, weight, 0.0)
    w = w + 1e-9 * max(float(np.max(w)), 1e-300)  # points without objective still take their largest t
    x = _cut_lp(w, lf, rt, kk, tz)
    cut = np.clip(x, 0.0, tz)
    cut = np.where(cut >= tz * (1 - 1e-9), tz, cut)
    tight = lf * cut[kk] + rt * cut[kk + 1] >= 1.0 - 1e-9
    for p in [] if keep_pointwise else np.flatnonzero(cut < tz).tolist():  # the interior rows bind there instead
        binding[p] = []
    for row in np.flatnonzero(tight).tolist():
        for p in (int(kk[row]), int(kk[row]) + 1):
            nm = f"{grid.limits[int(jj[row])].output}@between"
            if cut[p] < tz[p] and nm not in binding[p]:
                binding[p].append(nm)
    return np.where(ok, cut, t)


def _cut_lp(w: np.ndarray, lf: np.ndarray, rt: np.ndarray, kk: np.ndarray, tz: np.ndarray) -> np.ndarray:
    """max ``w @ t`` s.t. ``lf_r t[kk_r] + rt_r t[kk_r + 1] <= 1`` for every row r and ``0 <= t <= tz``: the
    between-point cut, by HiGHS (highspy, its default options: what ``scipy.optimize.linprog(method="highs")``
    runs, without importing scipy.optimize); the rows passed column-wise, two entries each."""
    import highspy

    n, nrow = tz.shape[0], lf.size
    cols = np.concatenate([kk, kk + 1])
    order = np.argsort(cols, kind="stable")  # column-wise, rows ascending within a column
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = n, nrow
    lp.col_cost_ = -np.asarray(w, dtype=float)
    lp.col_lower_, lp.col_upper_ = np.zeros(n), np.asarray(tz, dtype=float)
    lp.row_lower_, lp.row_upper_ = np.full(nrow, -highspy.kHighsInf), np.ones(nrow)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = np.concatenate([[0], np.cumsum(np.bincount(cols, minlength=n))]).astype(np.int32)
    lp.a_matrix_.index_ = np.tile(np.arange(nrow), 2)[order].astype(np.int32)
    lp.a_matrix_.value_ = np.concatenate([lf, rt])[order].astype(float)
    h = highspy.Highs()  # type: ignore[no-untyped-call]
    h.setOptionValue("output_flag", False)
    h.passModel(lp)
    h.run()
    status = h.getModelStatus()
    if status != highspy.HighsModelStatus.kOptimal:
        raise CertificationError(f"the baseline's between-point LP failed: {h.modelStatusToString(status)}")
    return np.array(h.getSolution().col_value, dtype=float)


def _certify(grid: BaselineGrid, commands: np.ndarray, rows: np.ndarray, label: str) -> np.ndarray:
    """The outputs (len(rows), p) at the commands by the system's own solve; raises on a violated limit."""
    y = grid.system.response(grid.q[rows], commands)
    certify_outputs(grid.system, grid.q[rows], y, grid.limits, what=f"baseline {label!r}")
    return y


def fixed_gearing_baseline(grid: BaselineGrid, direction: ArrayLike, *, objective: str = "lift",
                           kind: GearingKind = "actual", cap: tuple[str, float] | None = None, cap_name: str = "cap",
                           orientation: float = 1.0, label: str = "", keep_pointwise: bool = False) -> FixedGearing:
    """One fixed gearing flown at its largest admissible magnitude at every included point (module docstring).

    Parameters
    ----------
    grid : BaselineGrid          :func:`baseline_grid` (the limits, q_margin and between samples)
    direction : array_like (m,)  the gearing g, one entry per input (actual deflections or commands)
    objective : str              the output whose larger value picks the sign (``"lift"``, ``"roll_moment"``)
    kind : "actual" | "command"
    cap : (input name, bound [rad]) or None   ``|t g_input| <= bound`` at the grid point
    orientation : float          +1 / -1: the direction's sense on the rigid structure (``stick = sign * it``)
    keep_pointwise : bool        where the between-point rows cut a point, list them after the pointwise limits
                                 in ``binding`` (the te/le baselines.csv) instead of in their place
    """
    system, n, m = grid.system, grid.q.shape[0], len(grid.system.inputs)
    g = np.asarray(direction, dtype=float)
    if g.shape != (m,) or not np.all(np.isfinite(g)) or not np.any(g):
        raise ValueError(f"a gearing direction needs {m} finite entries, not all zero, got {g!r}")
    jo = system.find_output(objective)
    idx = grid.idx
    c = command_direction(system, grid.maps, g, kind)
    t, binding = _pointwise(grid, c, g, cap, cap_name)
    o = np.einsum("km,km->k", grid.maps.matrix[:, jo, :], c)
    sign = np.where(o < 0, -1.0, 1.0)
    t = _between(grid, sign[:, None] * c, np.abs(o), t, binding, keep_pointwise)
    nan_n = np.full(n, np.nan)
    mag, sgn, unit = nan_n.copy(), nan_n.copy(), np.full((n, m), np.nan)
    mag[idx], sgn[idx], unit[idx] = t, sign, c
    cmd, values = np.full((n, m), np.nan), np.full((n, len(system.outputs)), np.nan)
    obj = nan_n.copy()
    fin = np.isfinite(t)
    if np.any(fin):
        cmd[idx[fin]] = (sign * t)[fin][:, None] * c[fin]
        values[idx[fin]] = _certify(grid, cmd[idx[fin]], idx[fin], label)
        obj[idx[fin]] = values[idx[fin], jo]
    obj[idx[~fin]] = np.where(np.abs(o[~fin]) > 0, np.inf, 0.0)
    full: list[tuple[str, ...]] = [()] * n
    for j, i in enumerate(idx):
        full[i] = tuple(binding[j])
    return FixedGearing(label=label, kind=kind, direction=g, q=grid.q, magnitude=mag, sign=sgn,
                        stick=sgn * (1.0 if orientation >= 0 else -1.0), unit=unit, commands=cmd, values=values,
                        objective=obj, binding=tuple(full), inputs=system.inputs, outputs=system.outputs)
