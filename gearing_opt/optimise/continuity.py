"""Continuous schedules over any :class:`LinearAeroelasticSystem`: coupling rows and the dense check.

The n-surface counterpart of :mod:`gearing_opt.optimise.pair_rows` (which reads a te/le ``Problem``).
Between neighbouring grid points ``i, j = i + 1`` the commands are linear in the schedule variable ``x``
(lambda for sections, q for wings; ``x`` and ``q`` are taken as affine in each other, so both are
interpolated linearly): ``u(t) = (1 - t) u_i + t u_j`` at ``q(t) = (1 - t) q_i + t q_j``. Every output is
``y(t) = M(q(t)) u(t)`` (:meth:`LinearAeroelasticSystem.output_maps`), linear in ``(u_i, u_j)``, so

- a limit at an interior sample ``t_k = k / (K + 1)`` is a pair of rows on ``(u_i, u_j)``;
- a rate ``|y(q_j) - y(q_i)| <= r (x_j - x_i)`` on a named output (each surface's actual deflection) is a
  pair of rows, scaled to a largest coefficient of 1 (as the te/le rows);
- ``q_margin = m``: the limits at ``q_i (1 + s m)``, ``s`` in :data:`~.pair_rows.Q_SAMPLES`, with the point's
  own commands (rows on ``u_i`` alone).

Limits whose map does not depend on q (the output has neither state nor q-proportional terms: ``C0``,
``C1`` and ``D1`` rows all zero, e.g. ``<s>_cmd`` and a rigid surface's deflection) hold between points
and under an airspeed error by convexity and get no sampled rows.

Neighbours are consecutive points of the caller's grid that are both solved: excluded, infeasible and
unbounded points split the schedule into segments.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..options import TIE_BREAKS, TieBreak
from ..system.limits import OutputLimit
from ..system.linear import LinearAeroelasticSystem, OutputMaps
from .pair_rows import (CHECK_PER_INTERVAL, CHECK_Q_SAMPLES, INTERIOR_SAMPLES, Q_SAMPLES, SAMPLE_SPACING, PairRows,
                        empty_rows, join_rows)

__all__ = ["SystemContinuity", "SystemCheck", "constant_outputs", "varying_limits", "schedule_variable",
           "sample_count", "between_pair_rows", "margin_point_rows", "output_rate_rows", "system_dense_check",
           "default_spacing", "limit_maps"]


@dataclass(frozen=True)
class SystemContinuity:
    """What couples the points of a system schedule (:func:`~.pointwise.solve_system_lp`'s ``continuity``).

    Parameters
    ----------
    rates : mapping str -> float   output name -> largest |y(i+1) - y(i)| per unit of x between neighbours
                                   (e.g. each surface's actual deflection [rad per unit x]); > 0, finite
    x : ndarray or None            the schedule variable at the points given to solve_system_lp (lambda for
                                   sections, q [Pa] for wings), increasing with q; None: q itself
    between : bool                 limits enforced at interior samples of each interval
    samples : int or None          interior samples per interval; None: min(8, ceil(dx_max / spacing) - 1)
    spacing : float or None        sample spacing in x for the default count; None: 0.006 when x is given
                                   (the te/le rule, x = lambda), else 0.006 times the smallest divergence
                                   pressure (or the largest q when there is none) [Pa]
    q_margin : float               each point's commands also satisfy every limit at q (1 + s q_margin)
    q_samples : tuple[float, ...]  the fractions s (default :data:`~.pair_rows.Q_SAMPLES`)
    tie_break : "smallest" | "smoothest"   among equal optima: each point's smallest deflections, or the
                                   schedule of least total variation (:mod:`.tie_break`); couples nothing itself
    """

    rates: Mapping[str, float] = field(default_factory=dict)
    x: np.ndarray | None = None
    between: bool = True
    samples: int | None = None
    spacing: float | None = None
    q_margin: float = 0.0
    q_samples: tuple[float, ...] = Q_SAMPLES
    tie_break: TieBreak = "smallest"

    def __post_init__(self) -> None:
        object.__setattr__(self, "rates", dict(self.rates))
        for name, r in self.rates.items():
            if not (isinstance(r, (int, float)) and 0.0 < float(r) < math.inf):
                raise ValueError(f"continuity rate on {name!r} must be finite and > 0, got {r!r}")
        if self.x is not None:
            x = np.array(self.x, dtype=float, copy=True)
            if x.ndim != 1 or not np.all(np.isfinite(x)):
                raise ValueError("continuity x must be a finite 1-D array (one value per q point)")
            x.setflags(write=False)
            object.__setattr__(self, "x", x)
        if self.samples is not None and (not isinstance(self.samples, int) or self.samples < 0):
            raise ValueError(f"continuity samples must be an integer >= 0, got {self.samples!r}")
        if self.spacing is not None and not (0.0 < self.spacing < math.inf):
            raise ValueError(f"continuity spacing must be finite and > 0, got {self.spacing!r}")
        if not (0.0 <= self.q_margin < 1.0):
            raise ValueError(f"continuity q_margin must be in [0, 1), got {self.q_margin!r}")
        if self.tie_break not in TIE_BREAKS:
            raise ValueError(f"continuity tie_break must be one of {', '.join(TIE_BREAKS)}, got {self.tie_break!r}")

    @property
    def coupled(self) -> bool:
        """True when any row couples points or adds rows beyond the grid points' own."""
        return bool(self.rates) or self.between or self.q_margin > 0.0

    def refined(self, x: np.ndarray, pairs: np.ndarray, spacing: float) -> "SystemContinuity":
        """Four times denser samples between points and across the q margin (the dense check found more
        than :data:`~.pair_rows.VIOLATION_TOL`)."""
        k = sample_count(self, x, pairs, spacing)
        nq = len(self.q_samples) // 2
        s = np.linspace(-1.0, 1.0, 2 * (4 * nq) + 1)
        return dataclasses.replace(self, samples=4 * (k + 1) - 1, q_samples=tuple(float(v) for v in s if v != 0.0))


def schedule_variable(cont: SystemContinuity, q: np.ndarray) -> np.ndarray:
    """The schedule variable x at the points (q when ``cont.x`` is None); checks its length and order."""
    if cont.x is None:
        return np.asarray(q, dtype=float)
    if cont.x.shape != q.shape:
        raise ValueError(f"continuity x needs one value per q point ({q.shape[0]}), got {cont.x.shape[0]}")
    if np.any(np.diff(cont.x) * np.diff(q) < 0):
        raise ValueError("continuity x must increase with q")
    return np.asarray(cont.x, dtype=float)


def default_spacing(cont: SystemContinuity, system: LinearAeroelasticSystem, q: np.ndarray) -> float:
    """The sample spacing in x (:class:`SystemContinuity`'s ``spacing``)."""
    if cont.spacing is not None:
        return float(cont.spacing)
    if cont.x is not None:
        return SAMPLE_SPACING
    qd = system.divergence_pressure()
    ref = qd if math.isfinite(qd) else (float(np.max(q)) if q.size else 1.0)
    return SAMPLE_SPACING * max(ref, 1e-300)


def sample_count(cont: SystemContinuity, x: np.ndarray, pairs: np.ndarray, spacing: float) -> int:
    """Interior samples per interval: ``cont.samples``, or enough for ``spacing``, at most 8 (te/le rule)."""
    if cont.samples is not None:
        return cont.samples
    if pairs.size == 0:
        return 0
    dx = float(np.max(np.abs(x[pairs + 1] - x[pairs])))
    return int(min(INTERIOR_SAMPLES, max(0, math.ceil(dx / spacing) - 1)))


def constant_outputs(system: LinearAeroelasticSystem) -> frozenset[str]:
    """Outputs whose map of the commands is the same at every q (rows of C0, C1 and D1 all zero)."""
    zero = ~np.any(system.C0 != 0, axis=1) & ~np.any(system.C1 != 0, axis=1) & ~np.any(system.D1 != 0, axis=1)
    return frozenset(n for n, z in zip(system.outputs, zero) if z)


def varying_limits(system: LinearAeroelasticSystem, limits: Sequence[OutputLimit]) -> tuple[OutputLimit, ...]:
    """The limits that need sampled rows (their output's map depends on q)."""
    const = constant_outputs(system)
    return tuple(lim for lim in limits if lim.output not in const)


def _limit_rows(system: LinearAeroelasticSystem, q: np.ndarray, limits: Sequence[OutputLimit]
                ) -> tuple[np.ndarray, list[str]]:
    """Normalised rows ``+-M_k(q) / b_k`` (nq, 2L, m), interleaved, and the limit name of each row."""
    mp = limit_maps(system, q, [lim.output for lim in limits]) / np.array([lim.bound for lim in limits])[None, :, None]
    g = np.stack([mp, -mp], axis=2).reshape(q.shape[0], 2 * len(limits), mp.shape[2])
    return g, [lim.output for lim in limits for _ in (0, 1)]


def limit_maps(system: LinearAeroelasticSystem, q: np.ndarray, outputs: Sequence[str]) -> np.ndarray:
    """The maps of ``outputs`` at every q, (nq, L, m): :meth:`LinearAeroelasticSystem.output_maps` restricted to
    them, by the eigen-decomposition of ``K^-1 A`` (as :func:`_states`: probed against ``output_maps`` at up to
    16 of the pressures, 1e-10 relative of the largest entry; else ``output_maps`` itself)."""
    ks = [system.find_output(o) for o in outputs]
    q = np.asarray(q, dtype=float)
    eig = _eigen(system) if system.states and q.size > 32 else None
    fast = None
    if eig is not None:
        d, v, w = eig
        w0, w1 = w @ system.B0, w @ system.B1  # (n, m)
        z = (w0[None] + q[:, None, None] * w1[None]) / (1.0 - q[:, None, None] * d[None, :, None])  # (nq, n, m)
        p0, p1 = system.C0[ks] @ v, system.C1[ks] @ v  # (L, n)
        fast = (np.einsum("kj,qjm->qkm", p0, z) + q[:, None, None] * np.einsum("kj,qjm->qkm", p1, z)).real \
            + system.D0[ks][None] + q[:, None, None] * system.D1[ks][None]
    probe = np.unique(np.linspace(0, q.size - 1, min(16, q.size)).astype(int))
    if fast is not None:
        exact = system.output_maps(q[probe]).matrix[:, ks, :]
        if np.max(np.abs(fast[probe] - exact)) <= 1e-10 * max(float(np.max(np.abs(exact))), 1e-300):
            return fast
    return system.output_maps(q).matrix[:, ks, :]


def margin_point_rows(system: LinearAeroelasticSystem, q: np.ndarray, limits: Sequence[OutputLimit],
                      q_margin: float, q_samples: Sequence[float]) -> tuple[np.ndarray, tuple[str, ...]]:
    """The limit rows of each point at ``q (1 + s q_margin)``: (n, S 2L, m) and their names (varying limits)."""
    n, m = q.shape[0], len(system.inputs)
    lims = varying_limits(system, limits)
    s = np.asarray(q_samples, dtype=float)
    if q_margin <= 0.0 or not lims or s.size == 0 or n == 0:
        return np.zeros((n, 0, m)), ()
    qs = (q[:, None] * (1.0 + q_margin * s[None, :])).ravel()
    g, names = _limit_rows(system, qs, lims)
    return g.reshape(n, s.size * g.shape[1], m), tuple(names) * s.size


def between_pair_rows(system: LinearAeroelasticSystem, q: np.ndarray, pairs: np.ndarray,
                      limits: Sequence[OutputLimit], samples: int) -> PairRows:
    """Limit rows at ``samples`` interior points of every interval (k, k+1), k in ``pairs``."""
    m = len(system.inputs)
    lims = varying_limits(system, limits)
    if pairs.size == 0 or samples <= 0 or not lims:
        return empty_rows(m)
    t = np.arange(1, samples + 1) / (samples + 1)
    tt = np.broadcast_to(t[None, :], (pairs.size, samples)).ravel()
    kk = np.repeat(pairs, samples)
    g, names = _limit_rows(system, (1.0 - tt) * q[kk] + tt * q[kk + 1], lims)  # (ns, 2L, m)
    nr = g.shape[1]
    left = ((1.0 - tt)[:, None, None] * g).reshape(-1, m)
    right = (tt[:, None, None] * g).reshape(-1, m)
    return PairRows(left, right, np.repeat(kk, nr), np.ones(left.shape[0]), np.tile(np.asarray(names), kk.size),
                    np.zeros(left.shape[0], dtype=bool))


def output_rate_rows(maps: OutputMaps, x: np.ndarray, pairs: np.ndarray, rates: Mapping[str, float],
                     skip: Sequence[str] = ()) -> PairRows:
    """``|M(q_j) u_j - M(q_i) u_i| <= rate (x_j - x_i)`` per rated output (not those in ``skip``: a held
    output is constant), each row scaled to a largest coefficient of 1 (as :func:`.pair_rows.rate_rows`)."""
    m = maps.matrix.shape[2]
    names = [o for o in rates if o not in skip]
    if pairs.size == 0 or not names:
        return empty_rows(m)
    dx = np.abs(x[pairs + 1] - x[pairs])
    parts = []
    for o in names:
        mp = maps[o]
        w = 1.0 / (float(rates[o]) * dx)
        a_l, a_r = -w[:, None] * mp[pairs], w[:, None] * mp[pairs + 1]
        big = np.maximum(np.max(np.abs(a_l), axis=1), np.max(np.abs(a_r), axis=1))
        big = np.where(big > 0, big, 1.0)
        for sign in (1.0, -1.0):
            parts.append(PairRows(sign * a_l / big[:, None], sign * a_r / big[:, None], pairs, 1.0 / big,
                                  np.full(pairs.size, "rate_limit"), np.ones(pairs.size, dtype=bool)))
    return join_rows(parts) or empty_rows(m)


def _states(system: LinearAeroelasticSystem, q: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``(K - q A) x = (B0 + q B1) u`` at every check point (the system's equations).

    By the eigen-decomposition ``K^-1 A = V diag(d) V^-1``: ``(K - q A)^-1 = V diag(1 / (1 - q d)) V^-1 K^-1``,
    so each point costs two small products instead of a solve (``V^-1 K^-1 B`` formed once: the products are with
    the m commands, not the n states). Checked against the direct solve at up to 16 of the points, spread over
    the check grid (1e-10 relative, as :func:`limit_maps`); where K is singular, V ill-conditioned or the check fails, every point is solved directly."""
    n = len(system.states)
    if n == 0:
        return np.zeros((q.shape[0], 0))
    fast = _states_by_eigen(system, q, u)
    probe = np.unique(np.linspace(0, q.shape[0] - 1, min(16, q.shape[0])).astype(int))
    exact = _states_direct(system, q[probe], u[probe] @ system.B0.T + q[probe, None] * (u[probe] @ system.B1.T))
    if fast is not None:
        err = np.max(np.abs(fast[probe] - exact)) / max(float(np.max(np.abs(exact))), 1e-300)
        if err <= 1e-10:
            return fast
    return _states_direct(system, q, u @ system.B0.T + q[:, None] * (u @ system.B1.T))


def _eigen(system: LinearAeroelasticSystem) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``K^-1 A = V diag(d) V^-1``: (d, V, V^-1 K^-1), real where the spectrum is; None where K or V is too
    ill-conditioned for it."""
    try:  # 1-norm condition numbers from the inverses at hand (the 2-norm's SVDs took 9 ms at 160 states)
        kinv = np.linalg.inv(system.K)
        if not _cond1(system.K, kinv) <= 1e12:
            return None
        d, v = np.linalg.eig(kinv @ system.A)
        if not _cond1(v, np.linalg.inv(v)) <= 1e8:
            return None
        if np.all(np.abs(d.imag) <= 1e-14 * np.max(np.abs(d), initial=1.0)) and np.all(np.abs(v.imag) <= 1e-14):
            d, v = d.real, v.real  # the usual case (a real spectrum): real arithmetic
        return d, v, np.linalg.solve(v, kinv)
    except np.linalg.LinAlgError:
        return None


def _cond1(a: np.ndarray, inv: np.ndarray) -> float:
    """The 1-norm condition number of ``a`` given its inverse."""
    return float(np.linalg.norm(a, 1) * np.linalg.norm(inv, 1))


def _states_direct(system: LinearAeroelasticSystem, q: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    kq = system.K[None, :, :] - q[:, None, None] * system.A[None, :, :]
    return np.linalg.solve(kq, rhs[:, :, None])[:, :, 0]


def _states_by_eigen(system: LinearAeroelasticSystem, q: np.ndarray, u: np.ndarray) -> np.ndarray | None:
    """The states through ``K^-1 A = V diag(d) V^-1`` (None where K or V is too ill-conditioned)."""
    eig = _eigen(system)
    if eig is None:
        return None
    d, v, w = eig
    wb0, wb1 = w @ system.B0, w @ system.B1
    if np.iscomplexobj(d):
        return _states_by_pairs(d, v, wb0, wb1, q, u)
    return ((u @ wb0.T + q[:, None] * (u @ wb1.T)) / (1.0 - q[:, None] * d[None, :])) @ v.T


def _states_by_pairs(d: np.ndarray, v: np.ndarray, wb0: np.ndarray, wb1: np.ndarray, q: np.ndarray,
                     u: np.ndarray) -> np.ndarray:
    """:func:`_states_by_eigen` for a spectrum with complex pairs, in real arithmetic (a fifth of the complex
    products' time on a swept wing): a conjugate pair's modes sum to ``2 Re(z_j v_j)``, so only the member with
    Im d > 0 is kept, as its real and imaginary parts (LAPACK lists a real matrix's pairs as neighbours)."""
    real, pos = np.flatnonzero(d.imag == 0.0), np.flatnonzero(d.imag > 0.0)
    qc = q[:, None]
    if real.size + 2 * pos.size != d.size or not np.all(d[np.minimum(pos + 1, d.size - 1)] == d[pos].conj()):
        return (((u @ wb0.T + qc * (u @ wb1.T)) / (1.0 - qc * d[None, :])) @ v.T).real
    zr = (u @ wb0[real].real.T + qc * (u @ wb1[real].real.T)) / (1.0 - qc * d[real].real)
    nr = u @ wb0[pos].real.T + qc * (u @ wb1[pos].real.T)
    ni = u @ wb0[pos].imag.T + qc * (u @ wb1[pos].imag.T)
    c, sn = 1.0 - qc * d[pos].real, qc * d[pos].imag  # 1 - q d = c - i sn
    den = c * c + sn * sn
    z = np.concatenate([zr, (nr * c - ni * sn) / den, (nr * sn + ni * c) / den], axis=1)
    vs = np.concatenate([v[:, real].real, 2.0 * v[:, pos].real, -2.0 * v[:, pos].imag], axis=1)
    return z @ vs.T


@dataclass(frozen=True)
class SystemCheck:
    """The largest limit violation of an interpolated system schedule on the dense check grid.

    Attributes
    ----------
    max_violation : float    max over limits and check points of (|y| / bound - 1), clipped at 0 [-]
    q : float or None        where it occurs [Pa]
    x : float or None        there, in the schedule variable
    limit : str              which limit ("" when none is exceeded)
    points : int             check points evaluated
    """

    max_violation: float
    q: float | None
    x: float | None
    limit: str
    points: int

    def as_dict(self) -> dict[str, object]:
        return {"q": self.q, "x": self.x, "limit": self.limit, "points": self.points}


def system_dense_check(system: LinearAeroelasticSystem, q: np.ndarray, x: np.ndarray, u: np.ndarray,
                       pairs: np.ndarray, limits: Sequence[OutputLimit], q_margin: float = 0.0,
                       per_interval: int = CHECK_PER_INTERVAL) -> SystemCheck:
    """Every limit of the interpolated schedule on a dense grid, by the system's own solve
    (:meth:`LinearAeroelasticSystem.solve`, then ``y = C(q) x + D(q) u`` for the limited outputs): the grid points, ``per_interval`` sub-intervals of each
    interval in ``pairs`` (points with NaN commands are skipped) and :data:`~.pair_rows.CHECK_Q_SAMPLES`
    points across q (1 +/- q_margin) with each point's own commands (q_margin > 0)."""
    ok = np.all(np.isfinite(u), axis=1)
    pairs = pairs[ok[pairs] & ok[pairs + 1]] if pairs.size else pairs
    qp, xp, up = [q[ok]], [x[ok]], [u[ok]]
    if pairs.size:
        t = np.linspace(0.0, 1.0, per_interval + 1)[1:-1]
        tt = np.broadcast_to(t[None, :], (pairs.size, t.size)).ravel()
        kk = np.repeat(pairs, t.size)
        qp.append((1.0 - tt) * q[kk] + tt * q[kk + 1])
        xp.append((1.0 - tt) * x[kk] + tt * x[kk + 1])
        up.append((1.0 - tt)[:, None] * u[kk] + tt[:, None] * u[kk + 1])
    if q_margin > 0.0 and ok.any():
        s = np.linspace(-1.0, 1.0, CHECK_Q_SAMPLES)
        qp.append((q[ok][:, None] * (1.0 + q_margin * s[None, :])).ravel())
        xp.append(np.repeat(x[ok], s.size))  # the point's own x (the schedule is read there)
        up.append(np.repeat(u[ok], s.size, axis=0))
    qs, xs, us = np.concatenate(qp), np.concatenate(xp), np.concatenate(up)
    if qs.size == 0 or not limits:
        return SystemCheck(0.0, None, None, "", int(qs.size))
    xs_state = _states(system, qs, us)
    ks = [system.find_output(lim.output) for lim in limits]
    y = (xs_state @ system.C0[ks].T + qs[:, None] * (xs_state @ system.C1[ks].T)
         + us @ system.D0[ks].T + qs[:, None] * (us @ system.D1[ks].T))
    v = np.abs(y) / np.array([lim.bound for lim in limits])[None, :] - 1.0
    j, c = np.unravel_index(int(np.argmax(v)), v.shape)
    if not v[j, c] > 0.0:
        return SystemCheck(0.0, None, None, "", int(qs.size))
    return SystemCheck(float(v[j, c]), float(qs[j]), float(xs[j]), limits[int(c)].output, int(qs.size))
