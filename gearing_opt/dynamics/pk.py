"""The p-k iteration (Hassig 1971): the roots p of ``det(p^2 M + p C + K - q A(k)) = 0``, k = |Im p| b / U.

:class:`PkSystem` is the linear model; :class:`PkStack` holds several of the same size (a section at each damping
scale) with M^-1 applied, so that one iteration at one lambda of every system's every mode is one batch of state
matrices (C(k) of every k in one call) and one ``np.linalg.eigvals`` on the stack. Each root is iterated on k by
the secant on the fixed point k(p(k)) = k from the mode's predicted root, taking the nearest eigenvalue; only a
root whose nearest eigenvalue is not clearly the nearest (the second within 5x) gets its eigenvectors, to weigh
the modes' shapes (MAC) too; no two modes of a system may end on one root (:func:`pk_solve`).
:meth:`PkStack.harmonic` gives the k-method's roots of every system at many reduced frequencies in one batch."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .theodorsen import lag_exact

if TYPE_CHECKING:
    from .model import DynamicModel

__all__ = ["PkSystem", "pk_system", "PkStack", "pk_solve", "pk_sweep", "shapes_at"]


@dataclass(frozen=True)
class PkSystem:
    """The linear aeroelastic model the p-k machinery solves, on its n coordinates x (a section's free ones, a
    wing's natural modes):

        (p^2 M + p C + K - q A(k)) x = 0,   A(k) = R + ik B1 + (ik)^2 B2 + sum_g C(k r_g) (C0_g + ik C1_g),

    k = omega b / U on the reference semichord b; lag group g (a strip) sees k r_g, r_g its semichord over b.
    A is the generalised force per unit q [N, N m per unit coordinate per Pa]; q = lambda ``q_per_lambda``.

    Attributes
    ----------
    mass, damping, stiffness, res, b1, b2 : ndarray (n, n)
    lags : tuple of (r_g, C0_g, C1_g)   the circulatory groups
    semichord : float          b [m];  air_density : float [kg/m^3];  q_per_lambda : float [Pa]
    dof_names : tuple[str, ...]
    unit : ndarray (n,)        scales that make the coordinates commensurate in shape comparisons (1/b on plunge)
    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    res: np.ndarray
    b1: np.ndarray
    b2: np.ndarray
    lags: tuple[tuple[float, np.ndarray, np.ndarray], ...]
    semichord: float
    air_density: float
    q_per_lambda: float
    dof_names: tuple[str, ...]
    unit: np.ndarray

    def dynamic_pressure(self, lam: float) -> float:
        """q [Pa] at lambda."""
        return lam * self.q_per_lambda

    def velocity(self, lam: float) -> float:
        """U = sqrt(2 q / rho) [m/s]."""
        return math.sqrt(2.0 * self.dynamic_pressure(lam) / self.air_density)

    def aero(self, k: float, lag: Callable[[float], complex] | None = None) -> np.ndarray:
        """A(k) (class docstring); ``lag`` replaces Theodorsen's C(k)."""
        ik = 1j * k
        fn = (lambda x: complex(lag_exact(np.asarray(x)))) if lag is None else lag
        return self.res + ik * self.b1 + ik * ik * self.b2 + sum(
            (fn(k * r) * (c0 + ik * c1) for r, c0, c1 in self.lags), np.zeros_like(self.res, dtype=complex))

    def steady(self) -> np.ndarray:
        """A(0) [per Pa]."""
        return self.res + sum((c0 for _, c0, _ in self.lags), np.zeros_like(self.res))


def pk_system(m: "DynamicModel | PkSystem") -> PkSystem:
    """The section's model on its free coordinates (``s 4 b^2 T G T``, :mod:`.model`); a PkSystem unchanged."""
    if isinstance(m, PkSystem):
        return m
    f = np.ix_(list(m.free), list(m.free))
    fr = list(m.free)
    sc = m.aero_scale()[f]
    return PkSystem(mass=m.mass[f], damping=m.damping[f], stiffness=m.stiffness[f], res=sc * m.residual[f],
                    b1=sc * m.b1[f], b2=sc * m.b2[f],
                    lags=((1.0, sc * np.outer(m.r_p[fr], m.q_p[fr]), sc * np.outer(m.r_p[fr], m.q1[fr])),),
                    semichord=m.semichord, air_density=m.air_density, q_per_lambda=m.dynamic_pressure(1.0),
                    dof_names=m.dof_names, unit=np.array([1.0 / m.semichord if i == 0 else 1.0 for i in fr]))


class PkStack:
    """Systems of one size (and one number of lag groups) with every k-independent piece premultiplied by M^-1;
    :meth:`states` builds the first-order state matrices of many (system, k) pairs at one lambda."""

    def __init__(self, systems: Sequence[PkSystem]) -> None:
        self.systems = list(systems)
        self.n = n = self.systems[0].mass.shape[0]
        if any(m.mass.shape[0] != n or len(m.lags) != len(self.systems[0].lags) for m in self.systems):
            raise ValueError("a PkStack needs systems of one size and one number of lag groups")
        parts = []
        for m in self.systems:
            mi = np.linalg.inv(m.mass)
            base = np.block([[np.zeros((n, n)), np.eye(n)], [np.zeros((n, n)), -(mi @ m.damping)]]).astype(complex)
            parts.append((mi @ m.stiffness, mi @ m.res, mi @ m.b1, mi @ m.b2, base,
                          [r for r, _, _ in m.lags], [mi @ c0 for _, c0, _ in m.lags], [mi @ c1 for _, _, c1 in m.lags]))
        self.mk, self.mres, self.mb1, self.mb2, self.base, r, c0, c1 = (np.array(x) for x in zip(*parts))
        self.single = len(self.systems[0].lags) == 1
        self.r, self.c0, self.c1 = (r[:, 0], c0[:, 0], c1[:, 0]) if self.single else (r, c0, c1)
        self.semichord, self.unit, self.q_per_lambda, self.air_density = (np.array(
            [getattr(m, a) for m in self.systems]) for a in ("semichord", "unit", "q_per_lambda", "air_density"))

    def velocity(self, lam: float) -> np.ndarray:
        """U [m/s] of every system at lambda (:meth:`PkSystem.velocity`)."""
        return np.sqrt(2.0 * (lam * self.q_per_lambda) / self.air_density)

    def aero(self, s: np.ndarray, k: np.ndarray) -> np.ndarray:
        """M^-1 A(k) (len(s), n, n) of systems ``s`` at the reduced frequencies ``k`` (C(k r) once per value)."""
        ik = (1j * k)[:, None, None]
        comb = ik * self.mb1[s] + (ik * ik) * self.mb2[s]
        kr = k * self.r[s] if self.single else k[:, None] * self.r[s]
        uniq, inv = np.unique(kr, return_inverse=True)
        lg = lag_exact(uniq)[inv.reshape(kr.shape)]
        if self.single:
            return self.mres[s] + (comb + lg[:, None, None] * (self.c0[s] + ik * self.c1[s]))
        # many strips: C(k r_g) of every group at once, summed group by group
        return self.mres[s] + np.array([cb + np.tensordot(g, self.c0[i], 1) + iki * np.tensordot(g, self.c1[i], 1)
                                        for cb, g, i, iki in zip(comb, lg, s, ik)])

    def states(self, lam: float, s: np.ndarray, k: np.ndarray) -> np.ndarray:
        """The state matrices (len(s), 2n, 2n) of systems ``s`` at the reduced frequencies ``k``."""
        n = self.n
        out = self.base[s]
        out[:, n:, :n] = -self.mk[s] + (lam * self.q_per_lambda[s])[:, None, None] * self.aero(s, k)
        return out

    def harmonic(self, k: np.ndarray) -> np.ndarray:
        """The k-method's roots s (systems, len(k), 2n) at every reduced frequency ``k`` of every system: the
        harmonic motion with U = omega b / k, q = rho b^2 omega^2 / (2 k^2) and s = i omega solves
        ``(s^2 (I + rho b^2 M^-1 A(k) / (2 k^2)) + s M^-1 C + M^-1 K) x = 0`` (exact where Re s = 0)."""
        n, ns, nk = self.n, len(self.systems), k.size
        s = np.repeat(np.arange(ns), nk)
        kk = np.tile(k, ns)
        t = np.eye(n) + (self.air_density[s] * self.semichord[s] ** 2 / (2 * kk * kk))[:, None, None] * self.aero(s, kk)
        rhs = np.concatenate([np.broadcast_to(self.mk[s], t.shape), -self.base[s][:, n:, n:]], axis=2)
        comp = self.base[s]
        comp[:, n:, :] = -np.linalg.solve(t, rhs)
        return np.linalg.eigvals(comp).reshape(ns, nk, 2 * n)


def _macs(u: np.ndarray, shapes: np.ndarray, norms: np.ndarray) -> np.ndarray:
    """Modal assurance criterion |u^H v|^2 / (|u|^2 |v|^2) in [0, 1] of ``u`` against every column v of ``shapes``
    (column norms squared ``norms``)."""
    den = float(np.vdot(u, u).real) * norms
    num = np.abs(u.conj() @ shapes) ** 2
    return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)


def _upper(ev: np.ndarray) -> np.ndarray:
    """The roots of exp(i omega t) motion with omega >= 0 (the aerodynamic matrix is that of +k)."""
    return ev.imag >= -1e-9 * np.maximum(1.0, np.abs(ev))


def _secant(k: np.ndarray, h: np.ndarray, k_prev: np.ndarray, h_prev: np.ndarray, k_new: np.ndarray
            ) -> np.ndarray:
    """The next k of the secant on h(k) = k(p(k)) - k (k_new, the plain fixed-point step, without a previous
    point (NaN), with h = h_prev, or when the secant step is negative)."""
    use = np.isfinite(h_prev) & (h != h_prev)
    sec = k - h * (k - k_prev) / np.where(use, h - h_prev, 1.0)
    return np.where(use & ~(sec < 0), sec, k_new)


def _iterate(st: PkStack, lam: float, s: np.ndarray, p0: np.ndarray, refs: np.ndarray | None, tol: float,
             max_iter: int, forbidden: Sequence[tuple[complex, np.ndarray]] = ()) -> tuple[np.ndarray, np.ndarray]:
    """(roots, shapes) of every (system ``s[i]``, guess ``p0[i]``) pair, iterated together: each iteration takes
    the eigenvalue (Im p >= 0) nearest the current root; where that is not clear (the second nearest within 5x,
    or a root other modes hold in ``forbidden`` (root, shape) near) it weighs the eigenvector's likeness (MAC) to
    the mode's shape at the previous lambda ``refs[i]`` too, and skips the held roots alike in shape."""
    b, u, n = st.semichord[s], st.velocity(lam)[s], st.n
    p = p0.astype(complex)
    k = np.abs(p.imag) * b / u
    k_prev, h_prev = np.full(k.shape, math.nan), np.full(k.shape, math.nan)
    vecs = np.zeros((len(s), n), dtype=complex) if refs is None else refs.copy()
    active = np.ones(k.shape, dtype=bool)
    for _ in range(max_iter):
        a = np.flatnonzero(active)
        if not a.size:
            break
        mats = st.states(lam, s[a], k[a])
        ev = np.linalg.eigvals(mats)
        keep = _upper(ev)
        dist = np.where(keep, np.abs(ev - p[a, None]), np.inf)
        two = np.sort(dist, axis=1)[:, :2] if ev.shape[1] > 1 else np.c_[dist, np.full(len(a), np.inf)]
        clear = two[:, 0] < 0.2 * two[:, 1]
        for pf, _ in forbidden:
            clear &= ~np.any(keep & (np.abs(ev - pf) <= 1e-3 * max(abs(pf), 1e-6)), axis=1)
        best = np.argmin(dist, axis=1)
        fail = np.asarray(~keep.any(axis=1))
        for r in np.flatnonzero(~fail & ~clear if refs is not None or forbidden else []):
            ev[r], ew = np.linalg.eig(mats[r])  # ambiguous: weigh the shapes (eigenvectors) too
            kp = np.flatnonzero(_upper(ev[r]))
            shapes = ew[:n, kp] * st.unit[s[a[r]], :, None]
            norms = np.sum(np.abs(shapes) ** 2, axis=0)
            cost = np.abs(ev[r, kp] - p[a[r]]) / max(abs(p[a[r]]), 1e-6)
            if refs is not None:
                cost = cost + 1.0 - _macs(refs[a[r]], shapes, norms)
            for pf, vf in forbidden:  # roots other modes hold: near in p and alike in shape
                near = np.abs(ev[r, kp] - pf) <= 1e-3 * max(abs(pf), 1e-6)
                cost = np.where(near & (_macs(vf, shapes, norms) > 0.9), np.inf, cost)
            fail[r] = bool(kp.size == 0 or not np.isfinite(cost.min()))
            if not fail[r]:
                best[r] = kp[int(np.argmin(cost))]
                vecs[a[r]] = shapes[:, int(np.argmin(cost))]
        p[a[fail]] = complex(math.nan, math.nan)
        active[a[fail]] = False
        a, ev, best = a[~fail], ev[~fail], best[~fail]
        p[a] = ev[np.arange(a.size), best]
        # converged when the root reproduces the reduced frequency it was computed with
        k_new = np.abs(p[a].imag) * b[a] / u[a]
        h = k_new - k[a]
        active[a[np.abs(h) <= tol * np.maximum(k[a], 1e-3)]] = False
        k_next = _secant(k[a], h, k_prev[a], h_prev[a], k_new)
        k_prev[a], h_prev[a], k[a] = k[a], h, k_next
    return p, vecs


def shapes_at(st: PkStack, lam: float, s: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The (scaled) eigenvectors (len(s), n) of the p-k roots ``p`` of systems ``s`` at lambda: two steps of
    inverse iteration on the state matrices at k = |Im p| b / U (a shape's scale does not matter to the MAC)."""
    n = st.n
    mats = st.states(lam, s, np.abs(p.imag) * st.semichord[s] / st.velocity(lam)[s])
    mats[:, range(2 * n), range(2 * n)] -= p[:, None]
    x = np.ones((len(s), 2 * n, 1), dtype=complex)
    try:
        for _ in range(2):
            x = np.linalg.solve(mats, x)
            x = x / np.abs(x).max(axis=1, keepdims=True)
    except np.linalg.LinAlgError:  # p an eigenvalue to the last bit: its eigenvector directly
        ev, ew = np.linalg.eig(mats)
        x = ew[np.arange(len(s)), :, np.argmin(np.abs(ev), axis=1)][:, :, None]
    return x[:, :n, 0] * st.unit[s]


def _same_root(p1: complex, p2: complex) -> bool:
    return abs(p1 - p2) <= 1e-7 * max(abs(p1), abs(p2), 1e-9)


def _separate(st: PkStack, s: int, lam: float, guesses: np.ndarray, out: np.ndarray, vecs: np.ndarray,
              refs: np.ndarray | None, tol: float, max_iter: int) -> None:
    """No two modes of system ``s`` on one root (in place): the mode that matches its own previous shape worse is
    re-iterated away from the root the other holds (NaN if it finds none)."""
    n_modes = len(guesses)
    for _ in range(n_modes):
        clash = [(i, j) for i in range(n_modes) for j in range(i + 1, n_modes)
                 if math.isfinite(out[i].real) and math.isfinite(out[j].real) and _same_root(out[i], out[j])]
        if not clash:
            break
        i, j = clash[0]
        shared = shapes_at(st, lam, np.array([s]), out[i:i + 1])[0]
        vecs[i] = vecs[j] = shared
        # the one that resembles its previous shape less moves
        mac = None if refs is None else _macs(shared, refs[[i, j]].T, np.sum(np.abs(refs[[i, j]]) ** 2, axis=1))
        loser = j if mac is None or mac[0] >= mac[1] else i
        keeper = j if loser == i else i
        held = [(complex(out[q]), vecs[q]) for q in range(n_modes) if q != loser and math.isfinite(out[q].real)]
        got, v = _iterate(st, lam, np.array([s]), guesses[loser:loser + 1], None if refs is None else
                          refs[loser:loser + 1], tol, max_iter, held)
        p = complex(got[0])
        out[loser] = complex(math.nan, math.nan) if math.isfinite(p.real) and _same_root(p, out[keeper]) else p
        vecs[loser] = v[0]


def pk_solve(st: PkStack, lam: float, s: np.ndarray, guesses: np.ndarray, tol: float, max_iter: int,
             refs: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Every (system ``s[i]``, guess) pair's p-k root at lambda and its shape, no two of one system on one root.

    ``refs`` (len(s), n): the modes' shapes at the previous lambda (None: the nearest root, no shapes)."""
    out, vecs = _iterate(st, lam, s, guesses, refs, tol, max_iter)
    mag = np.abs(out)
    close = np.abs(out[:, None] - out[None, :]) <= 1e-7 * np.maximum(np.maximum(mag[:, None], mag[None, :]), 1e-9)
    fin = np.isfinite(out.real)
    close &= fin[:, None] & fin[None, :] & (s[:, None] == s[None, :]) & ~np.eye(len(s), dtype=bool)
    for sys_i in np.unique(s[close.any(axis=1)]):  # two modes on one root: separate them
        g = np.flatnonzero(s == sys_i)
        o, v = out[g], vecs[g]
        _separate(st, int(sys_i), lam, guesses[g], o, v, None if refs is None else refs[g], tol, max_iter)
        out[g], vecs[g] = o, v
    return out, vecs


def pk_sweep(st: PkStack, lam_grid: np.ndarray, guesses: np.ndarray, shapes: np.ndarray) -> np.ndarray:
    """The p-k roots (lambda, system, mode) of every system's modes along the lambda grid (NaN where not found),
    from the still-air ``guesses`` (systems, modes) and mode ``shapes`` (systems, modes, n), each step predicted
    linearly from the two before."""
    n_sys, n_modes = guesses.shape
    s = np.repeat(np.arange(n_sys), n_modes)
    start = guesses.ravel().astype(complex)
    shapes = shapes.reshape(n_sys * n_modes, -1).astype(complex)
    roots = np.empty((lam_grid.size, s.size), dtype=complex)
    last, pred = start.copy(), start
    for i, lam in enumerate(lam_grid):
        if i >= 2:  # linear predictor along the sweep: fewer p-k iterations
            t = (lam - lam_grid[i - 1]) / (lam_grid[i - 1] - lam_grid[i - 2])
            pred = roots[i - 1] + t * (roots[i - 1] - roots[i - 2])
            pred = np.where(np.isfinite(pred) & (pred.imag > 0), pred, last)
        got, got_shapes = pk_solve(st, float(lam), s, pred, 1e-5, 100, shapes)
        roots[i] = got
        ok = np.isfinite(got)
        last = np.where(ok, got, last)
        shapes = np.where(ok[:, None], got_shapes, shapes)
        if i % 5 == 4 and ok.any():  # shapes come from the iteration only where roots are close: refresh them
            shapes[ok] = shapes_at(st, float(lam), s[ok], got[ok])
    return roots.reshape(lam_grid.size, n_sys, n_modes)
