"""Schedules of any number of surfaces: one block LP over a :class:`LinearAeroelasticSystem`'s output maps.

At each dynamic pressure ``q`` of the grid the commands ``u`` (one per input) are chosen. Every output
is a linear map of them (:meth:`LinearAeroelasticSystem.output_maps`), every limit ``|y_k| <= b_k``
a pair of rows ``+-M_k u / b_k <= 1``, so each objective is a small LP per point; all points are solved
together as one sparse block-diagonal LP by :func:`gearing_opt.optimise.lp.solve_block_lp`.

Objectives (``output`` is the maximised or targeted output, lift by default; the *surfaces* are the
inputs, and input ``s``'s actual deflection is the output of the same name):

- ``max-output``: maximise ``output``, every command free. The feasible set is symmetric and holds
  u = 0, so it is never infeasible; the maximum is >= 0.
- ``max-output-held`` (max-control-power): the actual deflection of surface ``reference`` is held at
  ``held`` [rad]; maximise ``output``.
- ``min-effort``: ``reference`` held; minimise the sum of ``|delta_s|`` (actual) of the other surfaces
  subject to ``output >= target`` (per point, in the output's unit). Where even the largest output
  falls short, the point is ``target-unreachable`` and reports the least-effort command reaching that
  largest output.
- ``max-min-output``: maximise the smallest of ``outputs`` (an epigraph variable ``t <= y_r``; e.g. each
  scenario's lift of a stacked system, for a robust schedule); optionally with ``reference`` held.

Where several commands give the same maximum (an optimal face), the one with the smallest sum of
``|delta_s|`` over all surfaces is returned (a second stage, as ``optimise/formulate.py``'s tie-break:
the objective kept within 1e-9 relative of its optimum). Statuses: ``excluded-divergence`` (q above
``(1 - margin)`` times the system's smallest divergence pressure: not solved), ``infeasible`` (held
objectives only, decided by a phase-one LP whose duals name the conflicting limits), ``unbounded``
(the exact n-dimensional recession test of :mod:`gearing_opt.system.recession`, before any solve),
``target-unreachable`` and ``optimal``. Every returned point is re-evaluated with
:meth:`LinearAeroelasticSystem.response` (the system's own solve, not the maps) and every limit
checked to 1e-7 relative; a violation raises :class:`~gearing_opt.optimise.certify.CertificationError`.

Shadow prices: per named limit, the objective gained per unit increase of its bound (both rows
summed): [objective unit per limit unit]; for min-effort the effort saved [rad per limit unit]
(NaN at target-unreachable points, where the floor pins the answer and the duals are no prices).

Speed (``working_set=True``, the default, for grids of 24 points or more; max-output and max-output-held
only, min-effort always uses every row): the maximisation stage is first solved with every row at every
8th point; each point then starts from the rows active at any coarse point (both rows of each such limit;
one or two rounds on the benchmark wings, where the neighbouring coarse points' rows alone took up to five), and
any row outside the set that the answer reaches (>= 1 - 1e-9) or violates is added and the LP re-solved (up to 8 rounds) until none is left; then the answer is optimal for every row, and
the duals, 0 on the rows left out, are the full LP's. A round that fails is retried with other padding;
if the rounds do not close (for instance a working set that leaves the output unbounded), every row is
used. Where the optimum is a vertex (exactly ``m - e`` rows with positive duals, independent together
with the ``e`` held rows), it is polished to the exact vertex by solving those rows as equations (kept
only if every row holds to 1e-12 and the objective does not drop), so unique optima are exact to
rounding, not to the solver's 1e-9.

Continuity (``continuity=SystemContinuity(...)``, :mod:`.continuity`): deflection-rate rows between
neighbours, limits at interior samples of every interval and under an airspeed error (``q_margin``) make the
schedule ONE LP over every point (:mod:`.joint`; objective the sum of the per-point objectives, rows
generated lazily from each point's own optimum, the tie-break at the points their own rows do not pin; for the
maximising objectives with rate or between-point rows the sum is guarded: first the smallest worst relative
shortfall s* of any point against its own pointwise optimum, ``continuity_shortfall``, then the sum with every
point kept within s* of it, so no point is sacrificed to the total), checked
densely between points (``between_max_violation``) and re-solved with four times denser samples (at most
:data:`REFINE_ROUNDS` times) while above 1e-3. Held chains a rate breaks: the first point of a prefix without a command is ``infeasible`` naming
``rate_limit``. ``continuity=None``: every point alone, as described above. max-min-output always takes the
joint path (without coupling rows it decomposes into the per-point LPs).

References
----------
issue 10 ("Optimisers over named variables"); docs/system.md.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from ..options import SYSTEM_LP_OBJECTIVES as OBJECTIVES
from ..options import SOLVED_STATUSES, Status, SystemObjective
from ..system.limits import OutputLimit, check_output_limits
from ..system.linear import LinearAeroelasticSystem, OutputMaps
from ..system.recession import clearly_full_rank, recession
from .certify import CertificationError, certify_outputs
from .limits import CHECK_TOL
from .pair_rows import VIOLATION_TOL, PairRows, join_rows, pairs_of
from .formulate import FLOOR_LADDER, floor_values, objective_scale
from .lp import Backend, BlockLP, LPSolution, LPSolverError, solve_block_lp
from .margin import included_points
from .continuity import (SystemCheck, SystemContinuity, between_pair_rows, default_spacing,
                         margin_point_rows, output_rate_rows, sample_count, schedule_variable,
                         system_dense_check, varying_limits)
from .tie_break import deflection_maps, degenerate_points, smoothest, travel
from .joint import (Coupling, JointData, JointOutcome, chain_breaks, compress_rows, epigraph_rows, max_min_unbounded,
                    pad_columns, phase_one_lp, reached, solve_joint, take_points)

__all__ = ["Status", "SystemObjective", "SystemLPResult", "solve_system_lp", "maps_at", "binding", "BINDING_REL", "OBJECTIVES",
           "SystemContinuity"]

#: a returned schedule whose largest |y| / bound exceeds 1 + CHECK_TOL but not 1 + CONTRACT_TOL (an interior-point
#: answer at a limit far smaller than the others, e.g. a 0.01 deg tab) is scaled by bound / |y| before
#: certification, where the objective has no held row and no target: every limit and coupling row is
#: |linear in u| <= constant, so the scaled commands keep all of them and give up at most CONTRACT_TOL (relative)
#: of the objective
CONTRACT_TOL = 1e-5
#: a limit binds (``active``) where |y| >= bound (1 - BINDING_REL)
BINDING_REL = 1e-6
#: re-solves with four times denser samples while the dense check exceeds VIOLATION_TOL (coarse grids)
REFINE_ROUNDS = 2
#: a phase-one infeasibility above this (on rows of bound 1) makes a held point infeasible
_PHASE1_TOL = 1e-7


@dataclass(frozen=True, eq=False)  # holds arrays: identity equality, hashable
class SystemLPResult:
    """A solved schedule, SI units.

    Attributes
    ----------
    q : ndarray (n,)                   dynamic pressures [Pa]
    status : tuple[Status, ...]        per point
    inputs, outputs, limits : tuple[str, ...]   names of the commands, outputs and limits
    commands : ndarray (n, m)          [rad]; NaN where not solved (excluded, infeasible, unbounded)
    values : ndarray (n, p)            every output at the commands (the system's own solve) [its unit]
    objective : ndarray (n,)           the objective's value: the output maximised, or min-effort's
                                       sum of |delta| [rad]; NaN where not solved
    prices : ndarray (n, L)            shadow price of each limit (module docstring); NaN where not solved
    active : tuple[tuple[str, ...], ...]   binding limits (|y| >= bound (1 - 1e-6)), ``target`` where
                                       min-effort's target binds; at infeasible points the conflicting limits
    solver_status : str                the LP solver's last status
    iterations : int                   solver iterations, all stages
    solve_time : float                 wall time of the whole call [s]
    between_max_violation : float or None   with ``continuity``: the dense check's largest limit violation of the
                                       interpolated schedule, relative to each limit (max(|y| / bound - 1, 0))
    between_check : dict or None       where: ``{"q" [Pa], "x", "limit", "points"}``
    pointwise_objective : ndarray (n,) or None   with rate rows: each point's objective without them (same other
                                       rows; the cost of continuity is its difference from ``objective``)
    continuity_shortfall : float or None   with ``continuity``, maximising objectives: s*, the smallest worst
                                       relative shortfall of any point against its own pointwise optimum (grid
                                       and q-margin rows kept, no rate or between-point rows) that the coupling
                                       rows allow; every point reaches at least (1 - s*) of it (module docstring);
                                       0.0 when nothing couples the points or the coupling costs nothing
                                       (s* <= 1e-9); None for min-effort and without ``continuity``
    continuity_shortfall_index : int or None   the point (index into ``q``) where the returned schedule's
                                       shortfall is largest (reaches s*); None where s* is 0.0 or None
    contracted_by : float              the smallest factor the commands were scaled by to enter the limits
                                       (:data:`CONTRACT_TOL`; 1.0 when none was needed): every point's objective
                                       is at least that factor times the LP's, on top of s* (the coupling's cost)
    maps : OutputMaps or None          the output maps at the points the LP included (``maps.q``, a subset of
                                       ``q``), for the callers' baselines to reuse (:func:`maps_at`)
    degenerate : ndarray (n,) bool or None   the solved points whose own optimum is not unique
                                       (:func:`~.tie_break.degenerate_points`); False elsewhere
    tie_break : "smallest" | "smoothest"   the tie-break among equal optima the commands come from ("smallest"
                                       where "smoothest" was asked but HiGHS found no smoothest schedule)
    tie_break_rel : float | None           with "smoothest": the relative tolerance every point's objective was
                                           kept to (1e-9, else 1e-8 or 1e-7)
    """

    q: np.ndarray
    status: tuple[Status, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    limits: tuple[str, ...]
    commands: np.ndarray
    values: np.ndarray
    objective: np.ndarray
    prices: np.ndarray
    active: tuple[tuple[str, ...], ...]
    solver_status: str
    iterations: int
    solve_time: float
    between_max_violation: float | None = None
    between_check: dict[str, object] | None = None
    pointwise_objective: np.ndarray | None = None
    continuity_shortfall: float | None = None
    continuity_shortfall_index: int | None = None
    contracted_by: float = 1.0
    maps: OutputMaps | None = None
    degenerate: np.ndarray | None = None
    tie_break: str = "smallest"
    tie_break_rel: float | None = None

    def __post_init__(self) -> None:
        n = self.q.shape[0]
        for label, arr, shape in (("commands", self.commands, (n, len(self.inputs))),
                                  ("values", self.values, (n, len(self.outputs))),
                                  ("objective", self.objective, (n,)),
                                  ("prices", self.prices, (n, len(self.limits)))):
            if arr.shape != shape:
                raise ValueError(f"{label} must have shape {shape}, got {arr.shape}")
        if len(self.status) != n or len(self.active) != n:
            raise ValueError("status and active need one entry per point")

    def command(self, name: str) -> np.ndarray:
        """Command of input ``name`` at each point [rad]."""
        return self.commands[:, _find(self.inputs, name, "input")]

    def output(self, name: str) -> np.ndarray:
        """Output ``name`` at each point [its unit]."""
        return self.values[:, _find(self.outputs, name, "output")]

    def shadow_price(self, name: str) -> np.ndarray:
        """Shadow price of the limit on output ``name`` at each point."""
        return self.prices[:, _find(self.limits, name, "limit")]

    def status_values(self) -> tuple[str, ...]:
        """The statuses as plain strings."""
        return tuple(s.value for s in self.status)


def maps_at(res: "SystemLPResult | None", q: np.ndarray) -> OutputMaps | None:
    """The result's output maps when they are at exactly the pressures ``q`` [Pa], else None."""
    maps = None if res is None else res.maps
    return maps if maps is not None and np.array_equal(maps.q, q) else None


def _find(names: tuple[str, ...], name: str, kind: str) -> int:
    if name not in names:
        raise KeyError(f"no {kind} named {name!r}; the {kind}s are: {', '.join(names)}")
    return names.index(name)


def _build(system: LinearAeroelasticSystem, maps: OutputMaps, limits: tuple[OutputLimit, ...], output: str,
           reference: str | None, held: float | None, objective: str) -> JointData:
    """The LP data of the points of ``maps``: the grid rows (+ and - of each limit interleaved, named), the objective
    map ``output`` and its scale, the held row, the surfaces' actual-deflection maps and min-effort's."""
    n, m = maps.q.shape[0], len(system.inputs)
    if limits:
        rows = [maps[lim.output] / lim.bound for lim in limits]
        G = np.stack([r for a in rows for r in (a, -a)], axis=1)
    else:
        G = np.zeros((n, 0, m))
    c = maps[output]
    surfaces = [s for s in system.inputs if s in system.outputs]
    surf = np.stack([maps[s] for s in surfaces], axis=1) if surfaces else np.zeros((n, 0, m))
    if objective == "max-output" or reference is None or held is None:
        E, f = np.zeros((n, 0, m)), np.zeros((n, 0))
    else:
        E, f = maps[reference][:, None, :], np.full((n, 1), float(held))
    eff_names = [s for s in surfaces if s != reference]
    effort = np.stack([maps[s] for s in eff_names], axis=1) if eff_names else np.zeros((n, 0, m))
    return JointData(G=G, names=tuple(lim.output for lim in limits for _ in (0, 1)), Y=c[:, None, :],
                     scale=objective_scale(c) if n else np.zeros(0), E=E, f=f, surf=surf, effort=effort)


def _max_lp(d: JointData) -> BlockLP:
    """Stage 1: maximise c @ u / scale subject to the limits (and the held row)."""
    n = d.c.shape[0]
    return BlockLP(c=-d.c / d.scale[:, None], G=d.G, h=np.ones((n, d.G.shape[1])), E=d.E, f=d.f)


def _floor_lp(d: JointData, floor: np.ndarray, maps: np.ndarray, floor_first: bool) -> BlockLP:
    """min sum |maps_s @ u| keeping c @ u >= floor (rows: limits, then the floor and the epigraph of ``maps`` in
    that order when ``floor_first``, else the other): the tie-break (every surface, floor first) and min-effort
    (the non-reference surfaces, floor last)."""
    n, k, m = d.G.shape
    nv = m + maps.shape[1]
    rows = [pad_columns((-d.c / d.scale[:, None])[:, None, :], nv), epigraph_rows(maps, nv, m)]
    rhs = [(-floor / d.scale)[:, None], np.zeros((n, 2 * maps.shape[1]))]
    order = slice(None) if floor_first else slice(None, None, -1)
    G = np.concatenate([pad_columns(d.G, nv), *rows[order]], axis=1)
    h = np.concatenate([np.ones((n, k)), *rhs[order]], axis=1)
    c = np.zeros((n, nv))
    c[:, m:] = 1.0
    return BlockLP(c=c, G=G, h=h, E=pad_columns(d.E, nv), f=d.f)


def _subset(lp: BlockLP, idx: np.ndarray) -> BlockLP:
    return BlockLP(c=lp.c[idx], G=lp.G[idx], h=lp.h[idx], E=lp.E[idx], f=lp.f[idx])


@dataclass
class _Tally:
    """Iterations and last solver status over the stages (private scratch)."""

    iterations: int = 0
    solver_status: str = "not solved"
    tie_break: str | None = None  # the tie-break applied where "smoothest" was asked
    tie_break_rel: float | None = None

    def add(self, sol: LPSolution) -> LPSolution:
        self.iterations += sol.iterations
        self.solver_status = sol.solver_status
        return sol


def _exact(sol: LPSolution) -> LPSolution:
    """The solution, or :class:`LPSolverError` where the solver stopped short of its tolerance ("almost"):
    this path then retries (other padding, all rows, or the caller's other backend) instead of taking an
    inaccurate vertex or calling the point infeasible."""
    if sol.status == "almost":
        raise LPSolverError(f"the LP solver stopped short of its tolerance ({sol.solver_status})")
    return sol


def _solve(lp: BlockLP, backend: Backend, tally: _Tally) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve a block LP; where the joint problem is infeasible, point by point.

    Returns ``(x, z, ok)``: ``ok`` false at points with no solution (x, z NaN there). The solver's
    reduced-accuracy stop (``"almost"``, Clarabel's AlmostSolved) counts as a solution: every returned point is
    certified afterwards (1e-7), so an inaccurate answer cannot pass unnoticed, while reading it as "no
    solution" reported feasible max-output points as infeasible.
    """
    n, nv, mi, _ = lp.shape
    if n == 0:
        return np.zeros((0, nv)), np.zeros((0, mi)), np.zeros(0, dtype=bool)
    sol = _exact(tally.add(solve_block_lp(lp, backend)))
    if sol.status == "solved":
        return sol.x, sol.z, np.ones(n, dtype=bool)
    x, z, ok = np.full((n, nv), np.nan), np.full((n, mi), np.nan), np.zeros(n, dtype=bool)
    for i in range(n):
        one = _exact(tally.add(solve_block_lp(_subset(lp, np.array([i])), backend)))
        if one.status == "solved":
            x[i], z[i], ok[i] = one.x[0], one.z[0], True
    return x, z, ok


#: working set: every COARSE-th point is solved with all rows first; every point starts from the rows active at
#: any of them. Rows at or beyond ``1 - _WS_NEAR`` outside the working set are added until none is left.
_WS_COARSE = 8
_WS_NEAR = 1e-9
_WS_ROUNDS = 8


def _masked(d: JointData, mask: np.ndarray, pad: float) -> tuple[JointData, np.ndarray, np.ndarray]:
    """The data with only the rows in ``mask`` (n, k), padded to a common count with ``pad`` times a kept
    row (``pad`` in [0, 1): implied by that row, so never active).

    Returns the reduced data, the full-row index of each of its rows (n, w) and which are not padding.
    """
    g, order, valid = compress_rows(d.G, mask, pad)
    return dataclasses.replace(d, G=g), order, valid


def _solve_rounds(d: JointData, mask: np.ndarray, backend: Backend, tally: _Tally
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The working-set rounds from ``mask``; None if they do not close (the caller then uses every row).

    A round that stops without a usable answer (Clarabel at AlmostSolved on a few of these LPs, whatever
    the padding) is retried once with the other padding (half rows, then zero rows).
    """
    n, k, m = d.G.shape
    for _ in range(_WS_ROUNDS):
        sol = None
        for pad in (0.5, 0.0):
            sub, order, valid = _masked(d, mask, pad)
            try:
                sol = _solve(_max_lp(sub), backend, tally)
            except LPSolverError:
                continue
            break
        if sol is None or not np.all(sol[2]):
            return None
        x, z, ok = sol
        new = (_rows_at(d.G, x[:, :m]) >= 1.0 - _WS_NEAR) & ~mask
        if not new.any():
            zf = np.zeros((n, k))
            np.add.at(zf, (np.arange(n)[:, None], order), np.where(valid, z, 0.0))
            return x, zf, ok
        mask = mask | new
    return None


def _solve_max(d: JointData, backend: Backend, tally: _Tally, working_set: bool
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stage 1 (maximise the output), on all rows or on a working set of them; same ``(x, z, ok)`` as
    :func:`_solve`, with ``z`` over all rows (0 on rows outside the working set: inactive, so the duals
    are those of the full LP). Exact: it stops only when no row outside the set is reached or violated,
    and falls back to all rows if the rounds fail (e.g. a working set that does not bound the output)."""
    n, k, m = d.G.shape
    if not working_set or n < 3 * _WS_COARSE or k <= 2 * m:
        return _solve(_max_lp(d), backend, tally)
    coarse = np.unique(np.r_[np.arange(0, n, _WS_COARSE), n - 1])
    xc, zc, okc = _solve(_max_lp(take_points(d, coarse)), backend, tally)
    if not np.all(okc):
        return _solve(_max_lp(d), backend, tally)
    slack = 1.0 - _rows_at(d.G[coarse], xc[:, :m])
    act = (zc > 1e-9) | (slack <= 1e-7)
    act = act | act.reshape(act.shape[0], -1, 2)[:, :, ::-1].reshape(act.shape)  # both rows of a limit
    out = _solve_rounds(d, np.broadcast_to(act.any(axis=0), (n, k)).copy(), backend, tally)
    return out if out is not None else _solve(_max_lp(d), backend, tally)


def _polish(d: JointData, x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The exact vertex where the stage-1 optimum is one: exactly ``m - e`` rows carry a positive dual and,
    with the ``e`` held rows, they are independent; then ``[G_S; E] u = [1; f]`` is solved directly.

    The interior-point answer is kept wherever that system is ill-conditioned, or its solution leaves any
    row by more than 1e-12 or loses objective (so polishing can only sharpen an answer, never move it).
    """
    n, k, m = d.G.shape
    e = d.E.shape[1]
    u = np.array(x[:, :m], copy=True)
    if k == 0 or m - e <= 0:
        return u
    zmax = np.max(z, axis=1, keepdims=True)
    support = z > 1e-6 * np.maximum(zmax, 1e-12)
    sel = np.flatnonzero(support.sum(axis=1) == m - e)
    if sel.size == 0:
        return u
    top = np.argsort(-z[sel], axis=1)[:, : m - e]
    mat = np.concatenate([np.take_along_axis(d.G[sel], top[:, :, None], axis=1), d.E[sel]], axis=1)
    rhs = np.concatenate([np.ones((sel.size, m - e)), d.f[sel]], axis=1)
    w = np.linalg.eigvalsh(np.swapaxes(mat, 1, 2) @ mat)  # cond(mat)^2 = w_max / w_min
    good = w[:, 0] > 1e-20 * w[:, -1]
    sel, mat, rhs = sel[good], mat[good], rhs[good]
    if sel.size == 0:
        return u
    try:
        v = np.linalg.solve(mat, rhs[..., None])[..., 0]
    except np.linalg.LinAlgError:  # exactly singular at some point (a held row equal to a limit row): per point
        v = np.full(rhs.shape, np.nan)
        for j in range(sel.size):
            try:
                v[j] = np.linalg.solve(mat[j], rhs[j])
            except np.linalg.LinAlgError:
                pass  # that point keeps the interior-point answer
    with np.errstate(invalid="ignore"):
        inside = np.all(_rows_at(d.G[sel], v) <= 1.0 + 1e-12, axis=1)
    better = np.einsum("nm,nm->n", d.c[sel], v) >= np.einsum("nm,nm->n", d.c[sel], u[sel]) - 1e-9 * d.scale[sel]
    keep = inside & better
    u[sel[keep]] = v[keep]
    return u


def _rows_at(G: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``G[i] @ u[i]`` for every point: (n, k, m) x (n, m) -> (n, k) (batched matmul; einsum is slower)."""
    return (G @ u[:, :, None])[:, :, 0]


def _unique(d: JointData, z: np.ndarray) -> np.ndarray:
    """Points whose stage-1 optimum is certainly unique: the rows with a positive dual (and the held
    rows) span the command space, so complementary slackness pins every optimal point to one vertex."""
    n, _, m = d.G.shape
    zmax = np.max(np.abs(z), axis=1, keepdims=True) if z.shape[1] else np.zeros((n, 1))
    support = z > 1e-6 * np.maximum(zmax, 1e-12)
    rows = np.concatenate([np.where(support[..., None], d.G, 0.0), d.E], axis=1)
    if rows.shape[1] == 0:
        return np.zeros(n, dtype=bool)
    out = clearly_full_rank(rows)
    hard = np.flatnonzero(~out)
    if hard.size:
        s = np.linalg.svd(rows[hard], compute_uv=False)
        out[hard] = np.sum(s > 1e-9 * np.maximum(s[:, :1], 1e-300), axis=1) >= m
    return out


def _tie_break(d: JointData, x1: np.ndarray, z1: np.ndarray, backend: Backend, tally: _Tally) -> np.ndarray:
    """Stage 2 at the points whose optimum may not be unique; returns the commands (n, m)."""
    m = d.G.shape[2]
    u = np.array(x1[:, :m], copy=True)
    sel = np.flatnonzero(~_unique(d, z1))
    if sel.size == 0:
        return u
    best = np.einsum("ni,ni->n", d.c, u)
    sub = take_points(d, sel)
    for rel in FLOOR_LADDER:
        try:
            x, _, ok = _solve(_floor_lp(sub, floor_values(best[sel], sub.scale, rel), sub.surf, True), backend, tally)
        except LPSolverError:
            continue
        if np.all(ok):
            u[sel] = x[:, :m]
            return u
    tally.solver_status += " (tie-break not converged)"
    return u


def _prices(z: np.ndarray, bounds: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Objective gained per unit of each limit's bound: scale z / bound over the limit's two rows."""
    n, L = z.shape[0], bounds.shape[0]
    if L == 0:
        return np.zeros((n, 0))
    zz = z[:, : 2 * L].reshape(n, L, 2).sum(axis=2)
    return scale[:, None] * zz / bounds[None, :]


@dataclass
class _Points:
    """Per point: commands, statuses, prices, notes; a continuous round also its intervals and shortfall (private
    scratch)."""

    u: np.ndarray
    status: list[Status]
    prices: np.ndarray
    notes: list[tuple[str, ...]]
    pairs: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    shortfall: float | None = None
    shortfall_index: int | None = None

    @classmethod
    def blank(cls, n: int, m: int, limits: int, status: Status) -> "_Points":
        """``n`` points of ``status``, no commands or prices yet."""
        return cls(u=np.full((n, m), np.nan), status=[status] * n, prices=np.full((n, limits), np.nan), notes=[()] * n)


def _phase_one(d: JointData, backend: Backend, tally: _Tally) -> tuple[np.ndarray, dict[int, tuple[str, ...]]]:
    """Mask of the points with a feasible command (held objectives: phase one) and the conflicting limits of the
    others (none where phase one itself found no answer)."""
    n, _, m = d.G.shape
    if d.E.shape[1] == 0 or n == 0:
        return np.ones(n, dtype=bool), {}
    x, z, ok = _solve(phase_one_lp(d.G, d.E, d.f), backend, tally)
    feasible = ok & (np.nan_to_num(x[:, m], nan=np.inf) <= _PHASE1_TOL)
    return feasible, {int(i): _row_conflicts(z[i], d.names) if ok[i] else () for i in np.flatnonzero(~feasible)}


def _screen(d: JointData, backend: Backend, tally: _Tally, out: _Points) -> np.ndarray:
    """:func:`_phase_one`, the infeasible points marked in ``out``."""
    feasible, why = _phase_one(d, backend, tally)
    for i, names in why.items():
        out.status[i], out.notes[i] = Status.INFEASIBLE, names
    return feasible


def _run_max(d: JointData, bounds: np.ndarray, backend: Backend, tally: _Tally, working_set: bool) -> _Points:
    """max-output and max-output-held on the included points (``bounds``: the limits')."""
    n, _, m = d.G.shape
    out = _Points.blank(n, m, bounds.size, Status.OPTIMAL)
    feasible = _screen(d, backend, tally, out)
    unb = feasible & recession(d.G, d.c, d.E).unbounded
    for i in np.flatnonzero(unb):
        out.status[i] = Status.UNBOUNDED
    sel = np.flatnonzero(feasible & ~unb)
    sub = take_points(d, sel)
    x1, z1, ok = _solve_max(sub, backend, tally, working_set)
    for j in np.flatnonzero(~ok):
        out.status[sel[j]] = Status.INFEASIBLE
    good = np.flatnonzero(ok)
    if good.size:
        sg = take_points(sub, good)
        x1g = _polish(sg, x1[good], z1[good])
        out.u[sel[good]] = _tie_break(sg, x1g, z1[good], backend, tally)
        out.prices[sel[good]] = _prices(z1[good], bounds, sg.scale)
    return out


def _run_effort(d: JointData, bounds: np.ndarray, target: np.ndarray, backend: Backend, tally: _Tally) -> _Points:
    """min-effort on the included points (``target`` per point, in the output's unit)."""
    n, _, m = d.G.shape
    out = _Points.blank(n, m, bounds.size, Status.OPTIMAL)
    feasible = _screen(d, backend, tally, out)
    unb = recession(d.G, d.c, d.E).unbounded
    best = np.where(unb, np.inf, np.nan)
    sel = np.flatnonzero(feasible & ~unb)
    # every row here (no working set): the floor is set 1e-9 below this optimum, and min-effort's answer on
    # that floor moves by d|delta|/d(lift) times any change in it; all rows keep it the LP today's path solves
    x1, _, ok = _solve(_max_lp(take_points(d, sel)), backend, tally)
    best[sel[ok]] = np.einsum("ni,ni->n", d.c[sel[ok]], x1[ok, :m])
    for i in np.flatnonzero(feasible & np.isnan(best)):
        out.status[i] = Status.INFEASIBLE
    cand = np.flatnonzero(feasible & ~np.isnan(best))
    fin = np.isfinite(best[cand])
    fv = np.where(fin, floor_values(np.where(fin, best[cand], 0.0), d.scale[cand]), np.inf)
    reach = best[cand] >= target[cand] - 1e-9 * np.abs(target[cand])
    floor = np.where(reach, np.minimum(target[cand], fv), fv)
    sub = take_points(d, cand)
    x3, z3, ok3 = _solve(_floor_lp(sub, floor, sub.effort, False), backend, tally)
    for j, i in enumerate(cand):
        if not ok3[j]:
            out.status[i] = Status.INFEASIBLE
            continue
        out.u[i] = x3[j, :m]
        if not reach[j]:
            out.status[i] = Status.TARGET_UNREACHABLE
            continue
        out.prices[i] = _prices(z3[j:j + 1], bounds, np.ones(1))[0]
        if float(d.c[i] @ out.u[i]) <= target[i] + 1e-6 * max(abs(float(target[i])), 1e-12):
            out.notes[i] = ("target",)
    return out


def _arguments(system: LinearAeroelasticSystem, objective: str, output: str, reference: str | None,
               held: float | None, target: ArrayLike | None, n: int,
               outputs: Sequence[str] | None = None) -> np.ndarray | None:
    """Check the objective's arguments; returns the target per point (min-effort) or None."""
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    system.find_output(output)
    if objective == "max-min-output":
        _max_min_arguments(system, outputs, reference, held, target)
        return None
    if outputs is not None:
        raise ValueError(f"{objective} takes no outputs (max-min-output does)")
    if objective == "max-output":
        if reference is not None or held is not None or target is not None:
            raise ValueError("max-output takes no reference, held or target")
        return None
    if reference is None or held is None:
        raise ValueError(f"{objective} needs reference (a surface name) and held (its actual deflection [rad])")
    _held_arguments(system, reference, held)
    if objective == "max-output-held":
        if target is not None:
            raise ValueError("max-output-held takes no target")
        return None
    if target is None:
        raise ValueError("min-effort needs target (per point, in the unit of the output)")
    t = np.broadcast_to(np.asarray(target, dtype=float), (n,)).copy()
    if not np.all(np.isfinite(t)):
        raise ValueError("min-effort target must be finite")
    return t


def _contract(system: LinearAeroelasticSystem, q: np.ndarray, u: np.ndarray, limits: tuple[OutputLimit, ...],
              objective: str, held: float | None, per_point: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(commands, every output at them, factor per point): the commands scaled into the limits where they leave
    them by at most :data:`CONTRACT_TOL` (max-output and max-min-output without a held row; ``per_point``: each
    point by its own factor, else the whole coupled schedule by the smallest, which keeps the rate,
    between-point and q-margin rows too); factor 1 where nothing is scaled. The outputs are linear in the
    commands, so one solve serves both."""
    y = system.response(q, u)
    one = np.ones(q.shape[0])
    if objective not in ("max-output", "max-min-output") or held is not None or not limits or u.size == 0:
        return u, y, one
    ratio = np.max(np.stack([np.abs(y[:, system.find_output(lim.output)]) / lim.bound for lim in limits], axis=1),
                   axis=1)
    if not np.all(ratio <= 1.0 + CONTRACT_TOL) or np.all(ratio <= 1.0 + CHECK_TOL):
        return u, y, one  # certified as it is, or a real violation (certification names it)
    t = 1.0 / np.maximum(ratio, 1.0)
    if not per_point:
        t = np.full_like(t, float(np.min(t)))
    return u * t[:, None], y * t[:, None], t


def _certify(system: LinearAeroelasticSystem, q: np.ndarray, u: np.ndarray, limits: tuple[OutputLimit, ...],
             reference: str | None, held: float | None, y: np.ndarray | None = None) -> np.ndarray:
    """The outputs at the returned commands by the system's own solve (``y`` when given: computed so); raises on
    any violated limit."""
    y = system.response(q, u) if y is None else y
    certify_outputs(system, q, y, limits)
    if reference is not None and held is not None:
        err = np.abs(y[:, system.find_output(reference)] - held)
        if np.any(err > CHECK_TOL * max(abs(held), 1e-3)):
            raise CertificationError(f"the held deflection of {reference!r} is off by {err.max():.3g} rad")
    return y


def solve_system_lp(system: LinearAeroelasticSystem, q: ArrayLike, limits: Sequence[OutputLimit],
                    objective: SystemObjective = "max-output", *, output: str = "lift", reference: str | None = None,
                    held: float | None = None, target: ArrayLike | None = None, divergence_margin: float = 0.2,
                    backend: Backend = "clarabel", working_set: bool = True, outputs: Sequence[str] | None = None,
                    continuity: SystemContinuity | None = None) -> SystemLPResult:
    """Optimise the commands of every surface at each dynamic pressure; see the module docstring.

    Parameters
    ----------
    system : LinearAeroelasticSystem
    q : array_like (n,)          dynamic pressures [Pa], >= 0
    limits : sequence of OutputLimit   ``|y| <= bound`` on named outputs [their units]
    objective : "max-output" | "max-output-held" | "min-effort"
    output : str                 the output maximised or targeted (default ``"lift"``)
    reference : str              held objectives: the surface whose actual deflection is held
    held : float                 its actual deflection [rad]
    target : array_like          min-effort: ``output >= target`` per point [output unit]
    divergence_margin : float    solve only q <= (1 - margin) q_div, q_div the smallest divergence pressure [-]
    backend : "clarabel" | "cvxpy"   as :func:`gearing_opt.optimise.lp.solve_block_lp`
    working_set : bool           solve the maximisation stage of max-output and max-output-held on a working
                                 set of rows (module docstring); False: every row in one LP (same optimum)
    outputs : sequence of str    max-min-output: the outputs whose smallest is maximised (e.g. each scenario's
                                 lift of a stacked system)
    continuity : SystemContinuity, optional   rate rows, limits between points and under an airspeed error:
                                 the schedule is then one LP (module docstring); None: each point alone

    Returns
    -------
    SystemLPResult
        certified: every limit holds to 1e-7 (relative) at the returned commands, by the system's solve.
    """
    t0 = time.perf_counter()
    qv = np.atleast_1d(np.asarray(q, dtype=float))
    lims = check_output_limits(system, limits)
    tgt = _arguments(system, objective, output, reference, held, target, qv.shape[0], outputs)
    if not 0.0 <= divergence_margin < 1.0:
        raise ValueError(f"divergence_margin must be in [0, 1), got {divergence_margin!r}")
    if continuity is not None and not isinstance(continuity, SystemContinuity):
        raise TypeError(f"continuity must be a SystemContinuity, got {type(continuity).__name__}")
    spec = _Spec(system=system, q=qv, limits=lims, objective=objective, output=output, outputs=tuple(outputs or ()),
                 reference=reference, held=held, target=tgt, margin=divergence_margin, backend=backend,
                 tie_break=continuity.tie_break if continuity is not None else "smallest")
    if objective == "max-min-output" or (continuity is not None and _couples(system, qv, continuity,
                                                                             divergence_margin)):
        return _solve_continuous(spec, continuity or SystemContinuity(between=False), t0)
    res = _pointwise(spec, working_set, t0)
    if continuity is None:
        return res
    chk = _check(system, qv, schedule_variable(continuity, qv), res.commands, lims, 0.0, res.status)
    return dataclasses.replace(res, between_max_violation=chk.max_violation,
                               continuity_shortfall=None if objective == "min-effort" else 0.0,
                               between_check={**chk.as_dict(), "samples": 0, "q_samples": (), "refined": False},
                               solve_time=time.perf_counter() - t0)


def _couples(system: LinearAeroelasticSystem, q: np.ndarray, cont: SystemContinuity, margin: float) -> bool:
    """Whether any row would couple points or add rows (rates, q margin, between-point samples > 0)."""
    if cont.rates or cont.q_margin > 0.0:
        return True
    if not cont.between:
        return False
    x = schedule_variable(cont, q)
    idx = np.flatnonzero(included_points(q, system.divergence_pressure(), margin))
    pairs = pairs_of(idx) if idx.size > 1 else np.zeros(0, dtype=int)
    return sample_count(cont, x[idx], pairs, default_spacing(cont, system, q)) > 0


def _pointwise(sp: "_Spec", working_set: bool, t0: float, seed: bool = False) -> SystemLPResult:
    """Every point alone (today's path, unchanged); ``seed``: the joint path's seed (no tie-break among equal optima
    beyond the smallest, no degeneracy test)."""
    system, qv, lims = sp.system, sp.q, sp.limits
    n, m = qv.shape[0], len(system.inputs)
    idx = np.flatnonzero(included_points(qv, system.divergence_pressure(), sp.margin))
    maps = sp.maps_at(qv[idx])
    sp = dataclasses.replace(sp, maps=maps)
    d = _build(system, maps, lims, sp.output, sp.reference, sp.held, sp.objective)
    tally = _Tally()
    if sp.objective == "min-effort" and sp.target is not None:
        out = _run_effort(d, np.array([lim.bound for lim in lims]), sp.target[idx], sp.backend, tally)
    else:
        out = _run_max(d, np.array([lim.bound for lim in lims]), sp.backend, tally, working_set)
    status = [Status.EXCLUDED_DIVERGENCE] * n
    active: list[tuple[str, ...]] = [()] * n
    u, prices = np.full((n, m), np.nan), np.full((n, len(lims)), np.nan)
    for j, i in enumerate(idx):
        status[i], active[i] = out.status[j], out.notes[j]
    solved = np.array([s in SOLVED_STATUSES for s in out.status], dtype=bool)
    u[idx[solved]], prices[idx] = out.u[solved], out.prices
    degenerate = None if seed else _among_equal(sp, _take_maps(maps, np.flatnonzero(solved)), u, idx[solved], None,
                                                None, tally)
    return _finish(sp, status, u, prices, active, tally, t0, per_point=True, degenerate=degenerate)


def _finish(sp: "_Spec", status: list[Status], u: np.ndarray, prices: np.ndarray, active: list[tuple[str, ...]],
            tally: "_Tally", t0: float, per_point: bool, degenerate: np.ndarray | None = None) -> SystemLPResult:
    """The result: the solved points' commands contracted into the limits (:func:`_contract`, ``per_point`` or
    the whole schedule by one factor), certified by the system's own solve, their objective and binding limits
    (before the notes of ``active``)."""
    system, qv, n = sp.system, sp.q, sp.q.shape[0]
    values, obj = np.full((n, len(system.outputs)), np.nan), np.full(n, np.nan)
    pts = np.flatnonzero([s in SOLVED_STATUSES for s in status])
    factor = 1.0
    if pts.size:
        u[pts], y, t = _contract(system, qv[pts], u[pts], sp.limits, sp.objective, sp.held, per_point=per_point)
        factor = float(np.min(t))
        values[pts] = _certify(system, qv[pts], u[pts], sp.limits, sp.held_ref, sp.held, y)
        obj[pts] = _objective_value(system, values[pts], sp.objective, sp.output, sp.reference, sp.outputs)
        # binding as the LP left it (the contraction moves every scaled point off its limits by < 1e-5)
        for i, bind in zip(pts, binding(system, sp.limits, values[pts] / t[:, None])):
            active[i] = bind + tuple(a for a in active[i] if not (a.endswith("@between") and a[:-8] in bind))
    return SystemLPResult(q=qv, status=tuple(status), inputs=system.inputs, outputs=system.outputs,
                          limits=tuple(lim.output for lim in sp.limits), commands=u, values=values, objective=obj,
                          prices=prices, active=tuple(active), solver_status=tally.solver_status,
                          iterations=tally.iterations, solve_time=time.perf_counter() - t0, contracted_by=factor,
                          maps=sp.maps, degenerate=degenerate, tie_break=tally.tie_break or sp.tie_break,
                          tie_break_rel=tally.tie_break_rel)


def binding(system: LinearAeroelasticSystem, limits: Sequence[OutputLimit], y: np.ndarray) -> tuple[tuple[str, ...], ...]:
    """The limits at their bounds (|y| >= bound (1 - BINDING_REL)) at each row of ``y`` (n, p); () on NaN rows."""
    cols = [system.find_output(lim.output) for lim in limits]
    at = np.abs(y[:, cols]) >= np.array([lim.bound for lim in limits]) * (1.0 - BINDING_REL)
    return tuple(tuple(lim.output for lim, hit in zip(limits, row) if hit) for row in at.tolist())


def _max_min_arguments(system: LinearAeroelasticSystem, outputs: Sequence[str] | None, reference: str | None,
                       held: float | None, target: ArrayLike | None) -> None:
    if outputs is None or isinstance(outputs, str) or len(outputs) == 0:
        raise ValueError("max-min-output needs outputs: a non-empty sequence of output names")
    for o in outputs:
        system.find_output(o)
    if len(set(outputs)) != len(outputs):
        raise ValueError(f"max-min-output: outputs repeat ({', '.join(outputs)})")
    if target is not None:
        raise ValueError("max-min-output takes no target")
    if (reference is None) != (held is None):
        raise ValueError("max-min-output: give both reference and held (a held surface), or neither")
    if reference is not None:
        _held_arguments(system, reference, held)


def _held_arguments(system: LinearAeroelasticSystem, reference: str, held: float | None) -> None:
    """The held surface is an input and an output (its actual deflection); ``held`` finite [rad]."""
    system.find_input(reference)
    system.find_output(reference)
    if held is None or not np.isfinite(held):
        raise ValueError(f"held must be finite [rad], got {held!r}")


def _objective_value(system: LinearAeroelasticSystem, y: np.ndarray, objective: str, output: str,
                     reference: str | None, outputs: Sequence[str] = ()) -> np.ndarray:
    if objective == "max-min-output":
        return np.min(y[:, [system.find_output(o) for o in outputs]], axis=1)
    if objective != "min-effort":
        return y[:, system.find_output(output)]
    cols = [system.find_output(s) for s in system.inputs if s in system.outputs and s != reference]
    return np.sum(np.abs(y[:, cols]), axis=1) if cols else np.zeros(y.shape[0])



# -- the continuous schedule (continuity rows; also max-min-output without them) -----------------------------

@dataclass(frozen=True, eq=False)
class _Spec:
    """The arguments of one solve_system_lp call (private scratch of the continuous path)."""

    system: LinearAeroelasticSystem
    q: np.ndarray
    limits: tuple[OutputLimit, ...]
    objective: str
    output: str
    outputs: tuple[str, ...]
    reference: str | None
    held: float | None
    target: np.ndarray | None
    margin: float
    backend: Backend
    maps: OutputMaps | None = None  # at the included points, computed once (_solve_continuous)
    tie_break: str = "smallest"

    @property
    def held_ref(self) -> str | None:
        return self.reference if self.held is not None else None

    def maps_at(self, q: np.ndarray) -> OutputMaps:
        """The output maps at ``q``: the ones computed once where they are at ``q``."""
        return self.maps if self.maps is not None and np.array_equal(self.maps.q, q) else self.system.output_maps(q)


def _at(v: np.ndarray | None, idx: np.ndarray) -> np.ndarray | None:
    return None if v is None else v[idx]


def _check(system: LinearAeroelasticSystem, q: np.ndarray, x: np.ndarray, u: np.ndarray,
           lims: tuple[OutputLimit, ...], q_margin: float, status: Sequence[Status]) -> SystemCheck:
    """The dense check of the interpolated schedule between solved neighbours (and across the q margin)."""
    ok = np.array([s in SOLVED_STATUSES for s in status], dtype=bool)
    uu = np.where(ok[:, None], u, np.nan)
    return system_dense_check(system, q, x, uu, pairs_of(np.flatnonzero(ok)) if ok.size > 1 else np.zeros(0, int),
                              lims, q_margin)


def _joint_data(sp: _Spec, maps: OutputMaps, extra: tuple[tuple[str, ...], np.ndarray], uniform: bool,
                grid: bool = True) -> JointData:
    """The joint LP's data at the points of ``maps``: the grid rows (unless ``grid`` is False: they are then
    lazy coupling rows) and the ``extra`` rows (names, (n, r, m))."""
    d = _build(sp.system, maps, sp.limits, sp.output, sp.reference, sp.held,
               "max-output" if sp.held is None else "max-output-held")
    base = d.G if grid else d.G[:, :0]
    G = np.concatenate([base, extra[1]], axis=1) if extra[1].shape[1] else base
    Y = (np.stack([maps[o] for o in sp.outputs], axis=1) if sp.objective == "max-min-output"
         else maps[sp.output][:, None, :])
    n = Y.shape[0]
    scale = _max_min_scale(Y, uniform) if n else np.zeros(0)
    cap = sp.target if sp.objective == "min-effort" else None
    return JointData(G=G, names=(d.names if grid else ()) + extra[0], Y=Y, scale=scale, E=d.E, f=d.f, surf=d.surf,
                     effort=d.effort, cap=cap)


def _max_min_scale(Y: np.ndarray, uniform: bool) -> np.ndarray:
    """Per point, the objective scale of ``t <= Y_r u``: the smallest of the maps' largest coefficients (the
    minimum is bounded by its smallest output; with one map, ``objective_scale``); one value for all points when
    ``uniform``."""
    big = np.max(np.abs(Y), axis=2)  # (n, r)
    s = np.min(np.where(big > 0, big, np.inf), axis=1)
    s = np.where(np.isfinite(s), s, 1.0)
    return np.full_like(s, s.max()) if uniform and s.size else s


def _row_conflicts(z: np.ndarray, names: tuple[str, ...]) -> tuple[str, ...]:
    """Limits with a positive phase-one dual (the Farkas certificate of infeasibility), over every row of each
    (its two signs, at the grid point and the q-margin samples; ``names``: the limit of each row)."""
    tot: dict[str, float] = {}
    for nm, v in zip(names, z[: len(names)]):
        tot[nm] = tot.get(nm, 0.0) + float(v)
    big = max(tot.values(), default=0.0)
    return tuple(nm for nm, v in tot.items() if v > 1e-6 * max(big, 1e-12))


def _screen_points(sp: _Spec, d: JointData, tally: _Tally, bounded: np.ndarray | None = None
                   ) -> tuple[np.ndarray, list[Status], list[tuple[str, ...]]]:
    """Feasible (phase one, held objectives) and bounded points; statuses and notes of the others. ``bounded``
    (n,): points known bounded (solved alone on fewer rows), not tested again."""
    n = d.G.shape[0]
    status: list[Status] = [Status.OPTIMAL] * n
    notes: list[tuple[str, ...]] = [()] * n
    feasible, why = _phase_one(d, sp.backend, tally)
    for k, names in why.items():
        status[k], notes[k] = Status.INFEASIBLE, names
    test = np.flatnonzero(feasible & (~bounded if bounded is not None else True))
    unb = np.zeros(n, dtype=bool)
    if test.size and sp.objective == "max-min-output":
        unb[test] = max_min_unbounded(d.G[test], d.Y[test], d.E[test])
    elif test.size:
        unb[test] = recession(d.G[test], d.Y[test, 0], d.E[test]).unbounded
    for i in np.flatnonzero(unb):
        status[i] = Status.UNBOUNDED
    return feasible & ~unb, status, notes


def _coupling(sp: _Spec, cont: SystemContinuity, q: np.ndarray, x: np.ndarray, maps: OutputMaps, pairs: np.ndarray,
              blocks: Sequence[tuple[tuple[str, ...], np.ndarray, np.ndarray]], spacing: float) -> Coupling:
    """Rate rows and between-point rows on neighbours, and the per-point rows of ``blocks`` (names, rows (n, r, m),
    rows in the LP from the start (n, r)): the grid rows and the q-margin rows."""
    parts = [output_rate_rows(maps, x, pairs, cont.rates, skip=(sp.held_ref,) if sp.held_ref else ())]
    if cont.between:
        parts.append(between_pair_rows(sp.system, q, pairs, sp.limits, sample_count(cont, x, pairs, spacing)))
    rows = join_rows(parts)
    start = np.zeros(rows.m if rows is not None else 0, dtype=bool)  # rate rows: system_joint.rate_window
    blocks = [b for b in blocks if b[1].shape[1]]
    g = np.concatenate([b[1] for b in blocks], axis=1)
    names = np.array([nm for b in blocks for nm in b[0]])
    return Coupling(rows=rows, start=start, g=g, names=names, g_start=np.concatenate([b[2] for b in blocks], axis=1))


def _rate_breaks(sp: _Spec, cont: SystemContinuity, d: JointData, gidx: np.ndarray, x: np.ndarray,
                 maps: OutputMaps, tally: _Tally) -> list[int]:
    """Held objectives with rates: the points (local) a held chain cannot reach (system_joint.chain_breaks)."""
    skip = (sp.held_ref,) if sp.held_ref else ()
    if d.E.shape[1] == 0 or not [o for o in cont.rates if o not in skip] or gidx.size < 2:
        return []
    pairs = pairs_of(gidx)
    rows = output_rate_rows(maps, x, pairs, cont.rates, skip=skip)
    drop, it = chain_breaks(d.G, d.E, d.f, rows, pairs, sp.backend)
    tally.iterations += it
    return drop


def _among_equal(sp: _Spec, maps: OutputMaps, u: np.ndarray, pts: np.ndarray,
                 extra: tuple[tuple[str, ...], np.ndarray] | None, coupling: PairRows | None, tally: _Tally,
                 guess: np.ndarray | None = None) -> np.ndarray:
    """The degenerate points (n,) bool of the solved points ``pts`` (global; ``maps`` there) and, with
    ``tie_break = "smoothest"``, their commands ``u`` (n, m) replaced in place by the smoothest schedule
    (:mod:`.tie_break`): their own rows (the grid rows and ``extra``: the q-margin rows, names and (len(pts), r, m)),
    the ``coupling`` pair rows (local to ``pts``) and each point's objective kept; ``guess`` (len(pts), m): other
    commands near each point's own optimum (the pointwise seed), for the uniqueness certificate."""
    n, m = sp.q.shape[0], len(sp.system.inputs)
    out = np.zeros(n, dtype=bool)
    if pts.size == 0:
        return out
    sub = dataclasses.replace(sp, target=_at(sp.target, pts))
    d = _joint_data(sub, maps, extra if extra is not None else ((), np.zeros((pts.size, 0, m))), uniform=False)
    dmaps = deflection_maps(d)
    bounds = {lim.output: lim.bound for lim in sp.limits}
    names = [s for s in sp.system.inputs if s in sp.system.outputs] if d.surf.shape[1] else []
    tr = travel(dmaps, u[pts], np.array([bounds.get(s, np.nan) for s in names]) if names else None)
    out[pts] = degenerate_points(d, tr, u[pts], () if guess is None else (guess,))[0]  # a report, not the solve: its iterations are not counted
    if sp.tie_break == "smoothest":
        sm = smoothest(d, u[pts], pairs_of(pts), coupling)
        tally.iterations += sm.iterations
        if sm.u is None:
            tally.solver_status += " (smoothest tie-break not solved: smallest kept)"
            tally.tie_break, tally.tie_break_rel = "smallest", None
        else:
            u[pts] = sm.u
            tally.tie_break, tally.tie_break_rel = "smoothest", sm.rel
    return out


def _take_maps(maps: OutputMaps, loc: np.ndarray) -> OutputMaps:
    return OutputMaps(q=maps.q[loc], matrix=maps.matrix[loc], outputs=maps.outputs, inputs=maps.inputs)


def _continuous_round(sp: _Spec, cont: SystemContinuity, idx: np.ndarray, x_all: np.ndarray, spacing: float,
                      tally: _Tally, seed: np.ndarray, seed_u: np.ndarray | None = None) -> _Points:
    """Screen, break held chains, build the coupling on the solved points and solve them as one LP; ``seed``
    (len(idx), 2L): the grid rows the joint LP starts with (the rest join when reached)."""
    n, m, L = sp.q.shape[0], len(sp.system.inputs), len(sp.limits)
    rd = _Points.blank(n, m, L, Status.EXCLUDED_DIVERGENCE)
    maps = sp.maps_at(sp.q[idx])
    mrows, mnames = margin_point_rows(sp.system, sp.q[idx], sp.limits, cont.q_margin, cont.q_samples)
    sub = dataclasses.replace(sp, target=_at(sp.target, idx))
    d_full = _joint_data(sub, maps, (mnames, mrows), uniform=False)
    known = np.all(np.isfinite(seed_u), axis=1) if seed_u is not None else None
    feas, st, nt = _screen_points(sub, d_full, tally, known)
    for j, i in enumerate(idx):
        rd.status[i], rd.notes[i] = st[j], nt[j]
    loc = np.flatnonzero(feas)
    drop = _rate_breaks(sub, cont, take_points(d_full, loc), idx[loc], x_all[idx[loc]], _take_maps(maps, loc), tally)
    for j in drop:
        rd.status[idx[loc[j]]], rd.notes[idx[loc[j]]] = Status.INFEASIBLE, ("rate_limit",)
    loc = np.delete(loc, np.asarray(drop, dtype=int))
    if loc.size == 0:
        return rd
    pts = idx[loc]
    rd.pairs = pairs_of(pts)
    mp = _take_maps(maps, loc)
    psub = dataclasses.replace(sp, target=_at(sp.target, pts))
    empty = ((), np.zeros((loc.size, 0, m)))
    d = _joint_data(psub, mp, empty, uniform=False)
    if loc.size >= 2 and cont.coupled:  # every limit row lazy: the grid rows start from the pointwise active set
        gseed = _bounded_seed(sp, d, seed[loc])
        mseed = _margin_seed(sp, gseed, cont)
        blocks = [(d.names, d.G, gseed), (mnames, mrows[loc], mseed if mseed.shape[1] == mrows.shape[1]
                                              else np.zeros(mrows[loc].shape[:2], dtype=bool))]
        cp = _coupling(psub, cont, sp.q[pts], x_all[pts], mp, rd.pairs, blocks, spacing)
    else:
        cp = None
    d = _joint_data(psub, mp, (mnames, mrows[loc]) if cp is None else empty, uniform=cp is not None,
                       grid=cp is None)
    warm = seed_u[loc] if seed_u is not None and np.all(np.isfinite(seed_u[loc])) else None
    kind = "effort" if sp.objective == "min-effort" else "max"
    try:
        jo = solve_joint(d, cp, kind, sp.backend, warm)
    except LPSolverError:
        if cp is None:
            raise
        # the working set left the solver without an answer: once more with every limit row from the start
        jo = solve_joint(d, dataclasses.replace(cp, g_start=np.ones_like(cp.g_start)), kind, sp.backend, warm)
    tally.iterations += jo.iterations
    tally.solver_status = jo.solver_status
    if jo.status == "infeasible":
        why = (("rate_limit",) if cont.rates else ()) + (("between_points",) if cont.between else ()) + \
            (("q_margin",) if cont.q_margin > 0 else ())
        for i in pts:
            rd.status[i], rd.notes[i] = Status.INFEASIBLE, why
        return rd
    _fill_round(rd, sp, d, cp, jo, pts)
    rd.shortfall = jo.shortfall if kind == "max" else None
    rd.shortfall_index = None if jo.shortfall_index is None else int(pts[jo.shortfall_index])
    return rd


def _fill_round(rd: _Points, sp: _Spec, d: JointData, cp: Coupling | None, jo: JointOutcome, pts: np.ndarray) -> None:
    """Commands, statuses, prices and notes of the solved points."""
    rd.u[pts] = jo.u
    effort = sp.objective == "min-effort"
    cap = d.cap if d.cap is not None else np.full(pts.size, np.inf)
    unreach = np.zeros(pts.size, dtype=bool) if not effort else ~reached(jo.value, cap, d.scale)
    bounds = {lim.output: lim.bound for lim in sp.limits}
    scale = np.ones(pts.size) if effort else d.scale
    pr = np.zeros((pts.size, len(sp.limits)))
    for c, lim in enumerate(sp.limits):
        cols = [r for r, nm in enumerate(d.names) if nm == lim.output]
        tot = np.sum(jo.z[:, cols], axis=1) if cols else np.zeros(pts.size)
        tot = tot + jo.zpoint.get(lim.output, 0.0)
        pr[:, c] = scale * tot / bounds[lim.output]
    notes = _pair_notes([list(rd.notes[i]) for i in pts], None if cp is None else cp.rows, jo.u)
    for j, i in enumerate(pts):
        rd.status[i] = Status.TARGET_UNREACHABLE if unreach[j] else Status.OPTIMAL
        if effort and not unreach[j]:
            lift = float(d.Y[j, 0] @ jo.u[j])
            if lift <= cap[j] + 1e-6 * max(abs(float(cap[j])), 1e-12):
                notes[j].append("target")
        rd.prices[i] = np.nan if unreach[j] else pr[j]
        rd.notes[i] = tuple(notes[j])


def _pair_notes(notes: list[list[str]], rows: PairRows | None, u: np.ndarray) -> list[list[str]]:
    """``notes`` (per point of ``u``) with ``rate_limit`` and ``<limit>@between`` where a pair row binds at ``u``
    (both points of its interval), those names first dropped."""
    notes = [[a for a in nt if a != "rate_limit" and not a.endswith("@between")] for nt in notes]
    if rows is not None and rows.m:
        tight = np.abs(rows.slack(u)) <= 1e-6 * np.maximum(1.0, np.abs(rows.rhs))
        for r in np.flatnonzero(tight):
            name = "rate_limit" if rows.is_rate[r] else f"{rows.names[r]}@between"
            for j in (int(rows.k[r]), int(rows.k[r]) + 1):
                if name not in notes[j]:
                    notes[j].append(name)
    return notes


def _solve_continuous(sp: _Spec, cont: SystemContinuity, t0: float) -> SystemLPResult:
    """The schedule as one LP (continuity rows), certified and densely checked (module docstring)."""
    system, qv = sp.system, sp.q
    x_all = schedule_variable(cont, qv)
    idx = np.flatnonzero(included_points(qv * (1.0 + cont.q_margin), system.divergence_pressure(), sp.margin))
    spacing = default_spacing(cont, system, qv)
    tally = _Tally()
    sp = dataclasses.replace(sp, maps=system.output_maps(qv[idx]))
    pointwise, seed, seed_u = _pointwise_seed(sp, idx, x_all, spacing)
    cur = cont
    for attempt in range(REFINE_ROUNDS + 1):
        rd = _continuous_round(sp, cur, idx, x_all, spacing, tally, seed, seed_u)
        chk = _check(system, qv, x_all, rd.u, sp.limits, cur.q_margin, rd.status)
        if chk.max_violation <= VIOLATION_TOL or not (cur.between or cur.q_margin > 0) or attempt == REFINE_ROUNDS:
            break
        cur = cur.refined(x_all[idx], pairs_of(idx), spacing)
    pts = np.array([i for i in idx if rd.status[i] in SOLVED_STATUSES], dtype=int)
    loc = np.flatnonzero(np.isin(idx, pts))
    mp = sp.maps_at(qv[pts]) if sp.maps is None else _take_maps(sp.maps, loc)
    pairs = pairs_of(pts)
    extra = margin_point_rows(system, qv[pts], sp.limits, cur.q_margin, cur.q_samples)[::-1]
    parts = [output_rate_rows(mp, x_all[pts], pairs, cur.rates, skip=(sp.held_ref,) if sp.held_ref else ())]
    if cur.between:
        parts.append(between_pair_rows(system, qv[pts], pairs, sp.limits, sample_count(cur, x_all[pts], pairs, spacing)))
    pair_rows = join_rows(parts)
    degenerate = _among_equal(sp, mp, rd.u, pts, extra, pair_rows, tally, seed_u[loc])
    if sp.tie_break == "smoothest":  # the pair rows binding and the dense check of the smoothed schedule
        for i, nt in zip(pts, _pair_notes([list(rd.notes[i]) for i in pts], pair_rows, rd.u[pts])):
            rd.notes[i] = tuple(nt)
        chk = _check(system, qv, x_all, rd.u, sp.limits, cur.q_margin, rd.status)
    res = _finish(sp, rd.status, rd.u, rd.prices, list(rd.notes), tally, t0, per_point=False, degenerate=degenerate)
    if res.contracted_by < 1.0:  # the dense check of the schedule as returned
        chk = _check(system, qv, x_all, res.commands, sp.limits, cur.q_margin, rd.status)
    shortfall = None if sp.objective == "min-effort" else rd.shortfall if rd.shortfall is not None else 0.0
    return dataclasses.replace(
        res, between_max_violation=chk.max_violation, pointwise_objective=pointwise if cont.coupled else None,
        between_check={**chk.as_dict(), "samples": sample_count(cur, x_all[idx], pairs_of(idx), spacing)
                       if cur.between else 0, "q_samples": tuple(cur.q_samples) if cur.q_margin > 0 else (),
                       "refined": cur is not cont},
        continuity_shortfall=shortfall, continuity_shortfall_index=rd.shortfall_index,
        solve_time=time.perf_counter() - t0)


def _pointwise_seed(sp: _Spec, idx: np.ndarray, x_all: np.ndarray, spacing: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each included point alone (grid-point limits only): its objective (n,), the grid rows (len(idx), 2L)
    within 1e-4 of binding there, the rows the joint LP starts with (every row where the point is not solved),
    and its commands (len(idx), m; NaN where not solved)."""
    n, L = sp.q.shape[0], len(sp.limits)
    obj = np.full(n, np.nan)
    if sp.objective == "max-min-output":
        rd = _continuous_round(sp, SystemContinuity(between=False), idx, x_all, spacing, _Tally(),
                               np.ones((idx.size, 2 * L), dtype=bool))
        u, status = rd.u[idx], rd.status
    else:
        res = _pointwise(dataclasses.replace(sp, q=sp.q[idx], target=_at(sp.target, idx)), True, 0.0, seed=True)
        u, status = res.commands, [Status.EXCLUDED_DIVERGENCE] * n
        for j, i in enumerate(idx):
            status[i] = res.status[j]
    ok = np.array([status[i] in SOLVED_STATUSES for i in idx], dtype=bool)
    seed = np.ones((idx.size, 2 * L), dtype=bool)
    if ok.any():
        y = sp.system.response(sp.q[idx[ok]], u[ok])
        obj[idx[ok]] = _objective_value(sp.system, y, sp.objective, sp.output, sp.reference, sp.outputs)
        seed[ok] = False
        for c, lim in enumerate(sp.limits):  # the row (sign) at its bound
            v = y[:, sp.system.find_output(lim.output)] / lim.bound
            seed[ok, 2 * c], seed[ok, 2 * c + 1] = v >= 1.0 - 1e-4, v <= -(1.0 - 1e-4)
    return obj, seed, np.where(ok[:, None], u, np.nan)


def _bounded_seed(sp: _Spec, d: JointData, seed: np.ndarray) -> np.ndarray:
    """The seed rows, with every grid row at the points where the seed alone would leave the objective
    unbounded (a tie-broken pointwise optimum may sit off a bounding row with a tiny dual)."""
    g = np.where(seed[:, :, None], d.G, 0.0)
    if sp.objective == "max-min-output":
        unb = max_min_unbounded(g, d.Y, d.E)
    elif sp.objective == "min-effort":
        return seed  # capped by the target
    else:
        unb = recession(g, d.Y[:, 0], d.E).unbounded
    out = seed.copy()
    out[unb] = True
    return out


def _margin_seed(sp: _Spec, seed: np.ndarray, cont: SystemContinuity) -> np.ndarray:
    """The q-margin rows the joint LP starts with: at s = +-1, the rows (limit and sign) of ``seed`` that vary
    with q (a limit binding at the point binds at an end of its margin range, where the map is monotone)."""
    const = {lim.output for lim in sp.limits} - {lim.output for lim in varying_limits(sp.system, sp.limits)}
    keep = np.array([lim.output not in const for lim in sp.limits for _ in (0, 1)], dtype=bool)
    ends = np.array([abs(abs(s) - 1.0) < 1e-12 for s in cont.q_samples], dtype=bool)
    if cont.q_margin <= 0.0 or not keep.any():
        return np.zeros((seed.shape[0], 0), dtype=bool)
    g = seed[:, keep]
    return np.concatenate([g & e for e in ends], axis=1)
