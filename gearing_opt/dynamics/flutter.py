"""Flutter and divergence of the section from Theodorsen aerodynamics (p-k continuation, exact refinement).

Method
------
1. **p-k sweep** (Hassig 1971; Hodges & Pierce Sec. 5.5.3): at each lambda of the grid the root ``p`` of every mode
   solves ``det(p^2 M + p C + K - q A(k)) = 0`` with the aerodynamic matrix frozen at ``k = |Im p| b / U``; the
   iteration on k starts from the mode's root at the previous lambda (in vacuo at the first), so modes are followed
   by continuity. ``A = s 4 b^2 T G(k) T`` (:mod:`.model`). Each iteration takes the eigenvalue nearest the
   mode's current root *and* most like its previous shape (MAC of the eigenvectors, plunge in semichords), and no
   two modes may end on one root: when they do, the one less like its previous shape is iterated again with the
   other's root excluded (NaN in the V-g data if it finds no distinct root).
2. **Refinement**: where a mode's damping goes from Re p < 0 to g = 2 Re p / Im p > ``DAMPING_TOL`` (1e-4: a sign
   change of rounding size, or of a mode with no damping that stays neutral, is not flutter), the flutter point is the exact
   solution of ``det(-omega^2 M + i omega C + K - q A(omega b / U)) = 0`` for real (lambda, omega) (two real equations),
   solved by a Newton-type root finder from the interpolated crossing. At that point the p-k, k- and p-methods
   coincide, so the result carries no approximation of the aerodynamics (Theodorsen's exact C(k)). The point is
   kept only if that solve converges near the crossing, the flutter matrix is singular there (smallest singular
   value < 1e-8 of the largest) and its null vector (the mode) is nonzero; otherwise the crossing is discarded.
3. **Divergence** is the zero-frequency root: ``det(K - q A(0)) = 0``, A(0) = the static model's matrix; the
   generalised eigenvalues give every divergence pressure directly (:func:`dynamic_divergence_lambda`).

The sweep's damping ``g = 2 Re p / Im p`` and frequency ``Im p`` form the V-g and V-f data.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from scipy.optimize import root
from scipy.special import hankel2

from .model import DynamicModel, dynamic_model
from .theodorsen import theodorsen_function

if TYPE_CHECKING:
    from ..spec import Problem

__all__ = ["FlutterResult", "PkSystem", "pk_system", "flutter", "flutter_of_model", "computed_flutter_lambda", "dynamic_divergence_lambda",
           "pk_roots", "flutter_determinant", "default_lambda_range", "DAMPING_SCALES", "FLUTTER_BASES"]

#: the multiples of the stated viscous damping (c_h, c_alpha, servo damping) searched for the conservative limit:
#: the limit in force is the LOWEST flutter lambda over them (the onset need not be monotonic in the damping)
DAMPING_SCALES: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75, 1.0)

#: what a computed flutter limit rests on: ``lowest-over-damping`` (the default: the minimum over
#: :data:`DAMPING_SCALES` x the stated damping), ``damped`` (``[inertia] flutter_with_damping = true``: the stated
#: damping is relied on) and ``no-damping-stated`` (the model has no viscous damping: one point)
FLUTTER_BASES: tuple[str, ...] = ("lowest-over-damping", "damped", "no-damping-stated")


@dataclass(frozen=True)
class FlutterResult:
    """The lowest flutter point on the searched range.

    Attributes
    ----------
    found : bool                  whether a mode crossed to positive damping on the range
    velocity_m_s : float          U_F [m/s] (inf when not found)
    dynamic_pressure_Pa : float   q_F [Pa]
    lambda_ : float               lambda_F = q_F S c / k_alpha [-]
    frequency_rad_s : float       omega_F [rad/s] (nan when not found)
    mode : dict[str, complex]     the flutter eigenvector by degree of freedom (plunge [m], angles [rad]),
                                  normalised to pitch amplitude 1 (or the largest angle when pitch is absent)
    critical_mode : int           index of the fluttering mode in ``vg`` (-1 when not found)
    divergence_lambda : float     lambda of the lowest zero-frequency root (inf if none)
    vg : pandas.DataFrame         the p-k sweep: lambda, velocity_m_s, dynamic_pressure_Pa, mode, mode_name (the
                                  coordinate with the largest kinetic-energy share of the mode in vacuo), mode_label
                                  (name, in-vacuo frequency and dimensionless amplitudes h/b, angles), damping_g,
                                  damping_ratio, real_part_1_s, frequency_rad_s, frequency_Hz
    lam_range : tuple[float, float]  the searched range [-]
    undamped_lambda : float       lambda_F of the same model with every viscous damping set to zero (c_h, c_alpha
                                  and the servo damping) [-] (inf when none on the range); :func:`flutter_of_model`
                                  and ``flutter(undamped=False)`` do not compute it and copy ``lambda_``
    undamped_velocity_m_s : float, undamped_frequency_rad_s : float   its U [m/s] and omega [rad/s]
    limit_lambda : float          the schedule's flutter limit (:func:`computed_flutter_lambda`): the lowest
                                  flutter lambda over the damping scales ``by_damping_scale`` (conservative), or
                                  ``lambda_`` when the problem sets ``[inertia] flutter_with_damping = true``
    by_damping_scale : tuple[tuple[float, float], ...]   (scale s, lambda_F) of the same model with every viscous
                                  damping times s, for s in :data:`DAMPING_SCALES` (inf: none on the range);
                                  ``((1.0, lambda_),)`` when only the damped model was searched
    vg_undamped : DataFrame or None   the V-g table of the undamped model (None when not searched or the model
                                  has no damping: then ``vg`` is it)
    basis : str                   what ``limit_lambda`` rests on, one of :data:`FLUTTER_BASES`
    natural_frequencies_rad_s : tuple[float, ...]   a wing's natural (coupled, in vacuo) frequencies of the modes
                                  kept [rad/s]; () for a section

    A wing's result (:func:`gearing_opt.wing.flutter.wing_flutter`) sweeps q itself: every lambda is q [Pa]
    (``lambda_ == dynamic_pressure_Pa``, ``divergence_lambda`` the q_D of its modes), its coordinates its natural
    modes (``bending-1``, ``torsion-1``, ...).
    """

    found: bool
    velocity_m_s: float
    dynamic_pressure_Pa: float
    lambda_: float
    frequency_rad_s: float
    mode: dict[str, complex]
    critical_mode: int
    divergence_lambda: float
    vg: pd.DataFrame = field(repr=False)
    lam_range: tuple[float, float] = (0.0, 0.0)
    undamped_lambda: float = math.inf
    undamped_velocity_m_s: float = math.inf
    undamped_frequency_rad_s: float = math.nan
    limit_lambda: float = math.inf
    by_damping_scale: tuple[tuple[float, float], ...] = ()
    vg_undamped: pd.DataFrame | None = field(default=None, repr=False)
    basis: str = "damped"
    natural_frequencies_rad_s: tuple[float, ...] = ()

    def limit_scale(self) -> float:
        """The damping scale whose flutter point is ``limit_lambda`` (the lowest such; 1.0 for the damped
        basis, NaN when no flutter was found at any scale)."""
        if self.basis != "lowest-over-damping" or not math.isfinite(self.limit_lambda):
            return 1.0 if math.isfinite(self.limit_lambda) else math.nan
        return min(s for s, lam in self.by_damping_scale if lam == self.limit_lambda)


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
        fn = _lag if lag is None else lag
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


def _lag(k: float) -> complex:
    """Theodorsen's C(k) of one k >= 0 (:func:`.theodorsen.theodorsen_function`)."""
    if k > 0:
        h1, h0 = hankel2(1, k), hankel2(0, k)
        return complex(h1 / (h1 + 1j * h0))
    return 1.0 + 0.0j


class _Reduced:
    """A :class:`PkSystem` with everything that does not depend on k premultiplied by M^-1."""

    def __init__(self, m: PkSystem) -> None:
        self.m = m
        self.n = m.mass.shape[0]
        mi = np.linalg.inv(m.mass)
        n = self.n
        # M^-1 times every piece, so that a state matrix costs one complex combination
        self._mk, self._mres, self._mb1, self._mb2 = mi @ m.stiffness, mi @ m.res, mi @ m.b1, mi @ m.b2
        self._mlags = tuple((r, mi @ c0, mi @ c1) for r, c0, c1 in m.lags)
        if len(m.lags) > 1:  # many strips: C(k r_g) in one call
            self._r = np.array([r for r, _, _ in m.lags])
            self._c0 = np.stack([c0 for _, c0, _ in self._mlags])
            self._c1 = np.stack([c1 for _, _, c1 in self._mlags])
        self._base = np.zeros((2 * n, 2 * n), dtype=complex)
        self._base[:n, n:] = np.eye(n)
        self._base[n:, n:] = -(mi @ m.damping)

    def state(self, lam: float, k: float) -> np.ndarray:
        n = self.n
        q = self.m.dynamic_pressure(lam)
        ik = 1j * k
        comb = ik * self._mb1 + (ik * ik) * self._mb2
        if len(self._mlags) == 1:
            r, c0, c1 = self._mlags[0]
            comb = comb + _lag(k * r) * (c0 + ik * c1)
        else:
            lg = theodorsen_function(k * self._r)
            comb = comb + np.tensordot(lg, self._c0, 1) + ik * np.tensordot(lg, self._c1, 1)
        out = self._base.copy()
        out[n:, :n] = -self._mk + q * (self._mres + comb)
        return out


def _mac(u: np.ndarray, v: np.ndarray) -> float:
    """Modal assurance criterion |u^H v|^2 / (|u|^2 |v|^2) in [0, 1]."""
    den = float(np.vdot(u, u).real * np.vdot(v, v).real)
    return float(abs(np.vdot(u, v)) ** 2 / den) if den > 0 else 0.0


def _macs(u: np.ndarray, shapes: np.ndarray, norms: np.ndarray) -> np.ndarray:
    """MAC of ``u`` against every column of ``shapes`` (column norms squared ``norms``)."""
    den = float(np.vdot(u, u).real) * norms
    num = np.abs(u.conj() @ shapes) ** 2
    return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)


def _pk_one(red: _Reduced, lam: float, p0: complex, ref: np.ndarray | None, tol: float, max_iter: int,
            forbidden: list[tuple[complex, np.ndarray]]) -> tuple[complex, np.ndarray]:
    """One mode's p-k root from ``p0``: each iteration takes the eigenvalue (Im p >= 0) nearest the current root,
    weighted by the eigenvector's likeness (MAC) to ``ref`` (the mode's shape at the previous lambda), skipping
    the roots in ``forbidden`` (root, shape) that other modes hold. Returns (p, scaled shape)."""
    m = red.m
    b = m.semichord
    u = m.velocity(lam)
    n = red.n
    unit = m.unit
    p = complex(p0)
    k = abs(p.imag) * b / u
    k_prev = h_prev = None
    vec = np.zeros(n, dtype=complex) if ref is None else ref
    for _ in range(max_iter):
        st = red.state(lam, k)
        ev = np.linalg.eigvals(st)
        # roots of exp(i omega t) motion with omega >= 0 only: the aerodynamic matrix is that of +k
        keep = np.flatnonzero(ev.imag >= -1e-9 * np.maximum(1.0, np.abs(ev)))
        if keep.size == 0:
            return complex(math.nan, math.nan), vec
        dist = np.abs(ev[keep] - p)
        two = np.partition(dist, 1)[:2] if keep.size > 1 else np.array([dist[0], math.inf])
        clear = two[0] < 0.2 * two[1] and not any(
            np.any(np.abs(ev[keep] - pf) <= 1e-3 * max(abs(pf), 1e-6)) for pf, _ in forbidden)
        if clear or ref is None and not forbidden:  # one root is much the nearest: no shapes needed
            best = int(keep[int(np.argmin(dist))])
        else:  # ambiguous: weigh the shapes (eigenvectors) too
            ev, ew = np.linalg.eig(st)
            keep = np.flatnonzero(ev.imag >= -1e-9 * np.maximum(1.0, np.abs(ev)))
            shapes = ew[:n, keep] * unit[:, None]
            norms = np.sum(np.abs(shapes) ** 2, axis=0)
            cost = np.abs(ev[keep] - p) / max(abs(p), 1e-6)
            if ref is not None:
                cost = cost + 1.0 - _macs(ref, shapes, norms)
            for pf, vf in forbidden:  # roots other modes hold: near in p and alike in shape
                near = np.abs(ev[keep] - pf) <= 1e-3 * max(abs(pf), 1e-6)
                cost = np.where(near & (_macs(vf, shapes, norms) > 0.9), np.inf, cost)
            if keep.size == 0 or not np.isfinite(cost.min()):
                return complex(math.nan, math.nan), vec
            best = int(keep[int(np.argmin(cost))])
            vec = ew[:n, best] * unit
        p = complex(ev[best])
        # converged when the root reproduces the reduced frequency it was computed with
        k_new = abs(p.imag) * b / u
        h = k_new - k
        if abs(h) <= tol * max(k, 1e-3):
            break
        # secant on h(k) = k(p(k)) - k, the fixed point of the p-k iteration
        if k_prev is not None and h_prev is not None and h != h_prev:
            k_next = k - h * (k - k_prev) / (h - h_prev)
            k_next = k_new if k_next < 0 else k_next
        else:
            k_next = k_new
        k_prev, h_prev, k = k, h, k_next
    return p, vec


def _shape_at(red: _Reduced, lam: float, p: complex) -> np.ndarray:
    """The (scaled) eigenvector of the p-k root p at lambda (state matrix at k = |Im p| b / U)."""
    m = red.m
    ev, ew = np.linalg.eig(red.state(lam, abs(p.imag) * m.semichord / m.velocity(lam)))
    c = int(np.argmin(np.abs(ev - p)))
    return ew[:red.n, c] * m.unit


def _same_root(p1: complex, p2: complex) -> bool:
    return abs(p1 - p2) <= 1e-7 * max(abs(p1), abs(p2), 1e-9)


def _pk(red: _Reduced, lam: float, guesses: np.ndarray, tol: float, max_iter: int,
        refs: list[np.ndarray] | None = None) -> tuple[np.ndarray, list[np.ndarray]]:
    """Every mode's p-k root at lambda, distinct: no two modes end on one root (the mode that matches its own
    previous shape worse is re-iterated away from the root the other holds; NaN if it finds none)."""
    n_modes = len(guesses)
    out = np.empty(n_modes, dtype=complex)
    vecs: list[np.ndarray] = []
    for i, p0 in enumerate(guesses):
        ref = None if refs is None else refs[i]
        p, v = _pk_one(red, lam, complex(p0), ref, tol, max_iter, [])
        out[i] = p
        vecs.append(v)
    for _ in range(n_modes):
        clash = [(i, j) for i in range(n_modes) for j in range(i + 1, n_modes)
                 if math.isfinite(out[i].real) and math.isfinite(out[j].real) and _same_root(out[i], out[j])]
        if not clash:
            break
        i, j = clash[0]
        shared = _shape_at(red, lam, complex(out[i]))
        vecs[i] = vecs[j] = shared
        if refs is not None:  # the one that resembles its previous shape less moves
            loser = i if _mac(shared, refs[i]) < _mac(shared, refs[j]) else j
        else:
            loser = j
        keeper = j if loser == i else i
        held = [(complex(out[q]), vecs[q]) for q in range(n_modes) if q != loser and math.isfinite(out[q].real)]
        ref = None if refs is None else refs[loser]
        p, v = _pk_one(red, lam, complex(guesses[loser]), ref, tol, max_iter, held)
        if math.isfinite(p.real) and _same_root(p, out[keeper]):
            p = complex(math.nan, math.nan)
        out[loser] = p
        vecs[loser] = v
    return out, vecs


def pk_roots(m: "DynamicModel | PkSystem", lam: float, guesses: np.ndarray, tol: float = 1e-10,
             max_iter: int = 100) -> np.ndarray:
    """p-k roots [1/s] at lambda, one per guess (each iterated from its guess; Im p >= 0).

    Parameters
    ----------
    m : DynamicModel or PkSystem
    lam : float          [-], > 0
    guesses : ndarray    complex starting roots [1/s]
    tol : float          relative mismatch of k(p) and the k used that ends the iteration [-]
    """
    return _pk(_Reduced(pk_system(m)), lam, guesses, tol, max_iter)[0]


def flutter_determinant(m: "DynamicModel | PkSystem", lam: float, omega: float,
                        lag: Callable[[float], complex] | None = None) -> complex:
    """det(-omega^2 M + i omega C + K - q A(omega b / U)) over the free coordinates, scaled by det K [-].

    ``lag``: a function k -> C(k) replacing Theodorsen's (e.g. Jones' approximation); default exact.
    """
    ps = pk_system(m)
    return complex(np.linalg.det(_flutter_matrix(ps, lam, omega, lag)) / np.linalg.det(ps.stiffness))


def _flutter_matrix(m: PkSystem, lam: float, omega: float, lag: Callable[[float], complex] | None = None
                    ) -> np.ndarray:
    """-omega^2 M + i omega C + K - q A(omega b / U)."""
    k = abs(omega) * m.semichord / m.velocity(lam)
    return -omega**2 * m.mass + 1j * omega * m.damping + m.stiffness - m.dynamic_pressure(lam) * m.aero(k, lag)


#: a mode is unstable when its damping g = 2 Re p / Im p exceeds this [-]: a sign change of g smaller than this is
#: rounding (or a neutral mode with no damping at all), not flutter. 1e-4 is a hundredth of the lightest structural
#: damping a real wing has (g ~ 0.01-0.03).
DAMPING_TOL = 1e-4


def _onsets(lam_grid: np.ndarray, p: np.ndarray) -> list[tuple[float, float, float, float]]:
    """Where one mode's root crosses to genuine instability along the sweep: a grid point with g > DAMPING_TOL
    reached from a point with Re p < 0 (NaN points, where tracking found no distinct root, break the path).
    Returns (lambda, omega) interpolated at the Re p = 0 crossing and the lambda bracket (stable, unstable)."""
    out = []
    stable_at: int | None = None
    for i in range(lam_grid.size):
        pi = p[i]
        if not np.isfinite(pi):
            stable_at = None
            continue
        om = abs(pi.imag)
        if pi.real < 0:
            stable_at = i
        elif stable_at is not None and om > 0 and 2.0 * pi.real / om > DAMPING_TOL:
            s0 = stable_at
            s1 = s0 + 1  # the first point at or past Re p = 0 after the last stable one
            t = -p[s0].real / (p[s1].real - p[s0].real)
            lam0 = float(lam_grid[s0] + t * (lam_grid[s1] - lam_grid[s0]))
            om0 = float(abs(p[s0].imag) + t * (abs(p[s1].imag) - abs(p[s0].imag)))
            if om0 > 0:
                out.append((lam0, om0, float(lam_grid[s0]), float(lam_grid[i])))
            stable_at = None
    return out


def _refine(m: PkSystem, lam0: float, omega0: float,
            bracket: tuple[float, float] | None = None) -> tuple[float, float, np.ndarray] | None:
    """The exact flutter point near (lam0, omega0): a real (lambda, omega > 0) root of the flutter determinant
    whose matrix is singular to working precision (smallest singular value < 1e-8 of the largest), with its
    null vector. None when there is none near (inside the sweep's bracket widened by one grid step)."""
    scale_l, scale_w = lam0, omega0

    def fun(z: np.ndarray) -> list[float]:
        dv = flutter_determinant(m, z[0] * scale_l, z[1] * scale_w)
        return [dv.real, dv.imag]

    sol = root(fun, np.array([1.0, 1.0]), method="hybr", options={"xtol": 1e-13})
    if not sol.success:
        return None
    lam, om = float(sol.x[0] * scale_l), float(abs(sol.x[1] * scale_w))
    if lam <= 0 or not math.isfinite(lam) or abs(lam / lam0 - 1.0) > 0.2 or not om > 0:
        return None
    if bracket is not None:
        lo, hi = bracket
        width = hi - lo
        if not lo - width <= lam <= hi + width:
            return None
    d = _flutter_matrix(m, lam, om)
    t = m.unit  # plunge in semichords: commensurate rows
    _, sv, vh = np.linalg.svd(d / t[:, None] / t[None, :])
    if not sv[-1] <= 1e-8 * sv[0]:
        return None
    vec = vh[-1].conj() / t
    if not np.all(np.isfinite(vec)) or np.max(np.abs(vec)) == 0:
        return None
    return lam, om, vec


def dynamic_divergence_lambda(m: "DynamicModel | PkSystem") -> float:
    """Lowest lambda > 0 with a zero-frequency root, det(K - q A(0)) = 0 (inf if none).

    ``K x = lambda (q/lambda) A(0) x``: lambda = 1 / mu for the real positive eigenvalues mu of K^-1 A(0) q/lambda.
    """
    ps = pk_system(m)
    mu = np.linalg.eigvals(np.linalg.solve(ps.stiffness, ps.q_per_lambda * ps.steady()))
    tol = 1e-9 * max(1.0, float(np.max(np.abs(mu))))
    real = mu[np.abs(mu.imag) <= tol].real
    pos = real[real > 1e-14]
    return float(1.0 / pos.max()) if pos.size else math.inf


def _mode_names(m: PkSystem, vecs: np.ndarray, order: np.ndarray) -> tuple[list[str], list[str]]:
    """Each in-vacuo mode's name (the coordinate with the largest share of its kinetic energy, M_ii |x_i|^2, which
    is commensurate across plunge [m] and angles [rad]) and a label with its dimensionless amplitudes (plunge over
    the semichord b, angles in rad, relative to the largest and signed: "h/b -0.24 (antiphase)" moves against the
    largest coordinate; plunge positive up, angles as docs/physics.md) and its in-vacuo frequency [Hz]."""
    mass, stiff, unit = m.mass, m.stiffness, m.unit
    names, labels = [], []
    for j in order:
        x = vecs[:, j].real
        energy = np.diag(mass) * x * x
        name = m.dof_names[int(np.argmax(energy))]
        amp = x * unit
        amp = amp / amp[int(np.argmax(np.abs(amp)))]  # the largest +1: the others' signs are their phases
        om2 = float(x @ stiff @ x) / float(x @ mass @ x)
        shape = ", ".join(f"{'h/b' if nm == 'plunge' else nm} {a:.2f}" + (
            "" if a == 1.0 or abs(a) < 5e-3 else " (antiphase)" if a < 0 else " (in phase)")
            for nm, a in zip(m.dof_names, amp))
        names.append(name)
        hz = f"{math.sqrt(max(om2, 0.0)) / (2 * math.pi):.3g} Hz in vacuo"
        # natural modes (a wing's coordinates) are uncoupled in vacuo: the name says it all
        labels.append(f"{name}-dominated ({hz}; {shape})" if "alpha" in m.dof_names else f"{name} ({hz})")
    return names, labels


def default_lambda_range(problem: "Problem") -> tuple[float, float]:
    """(0.01, max(3, 2 x the schedule's largest lambda)) [-]."""
    return 0.01, max(3.0, 2.0 * float(np.max(problem.lambdas())))


def _sweep(red: _Reduced, lam_grid: np.ndarray, guesses: np.ndarray, shapes: list[np.ndarray]) -> np.ndarray:
    """The p-k roots of every mode along the lambda grid (rows: lambda, columns: mode; NaN where not found),
    from the still-air ``guesses`` and mode ``shapes``, each step predicted from the two before."""
    n = len(guesses)
    roots = np.empty((lam_grid.size, n), dtype=complex)
    last = guesses.copy()
    for i, lam in enumerate(lam_grid):
        if i >= 2:  # linear predictor along the sweep: fewer p-k iterations
            t = (lam - lam_grid[i - 1]) / (lam_grid[i - 1] - lam_grid[i - 2])
            pred = roots[i - 1] + t * (roots[i - 1] - roots[i - 2])
            guesses = np.where(np.isfinite(pred) & (pred.imag > 0), pred, last)
        got, got_shapes = _pk(red, float(lam), guesses, 1e-5, 100, shapes)
        roots[i] = got
        ok = np.isfinite(got)
        last = np.where(ok, got, last)
        shapes = [got_shapes[j] if ok[j] else shapes[j] for j in range(n)]
        if i % 5 == 4:  # the iteration computes shapes only where roots are close: refresh the references
            shapes = [_shape_at(red, float(lam), complex(got[j])) if ok[j] else shapes[j] for j in range(n)]
    return roots


def _vg_table(m: PkSystem, lam_grid: np.ndarray, roots: np.ndarray, mode_names: list[str],
              mode_labels: list[str]) -> pd.DataFrame:
    """The V-g table: damping and frequency of every mode at every lambda."""
    rows = []
    for j in range(roots.shape[1]):
        p = roots[:, j]
        om = np.abs(p.imag)
        with np.errstate(divide="ignore", invalid="ignore"):
            g = np.where(om > 0, 2.0 * p.real / om, np.nan)
        rows.append(pd.DataFrame({
            "lambda": lam_grid, "velocity_m_s": [m.velocity(x) for x in lam_grid],
            "dynamic_pressure_Pa": [m.dynamic_pressure(x) for x in lam_grid], "mode": j,
            "mode_name": mode_names[j], "mode_label": mode_labels[j], "damping_g": g,
            "damping_ratio": -p.real / np.maximum(np.abs(p), 1e-300), "real_part_1_s": p.real,
            "frequency_rad_s": om, "frequency_Hz": om / (2 * math.pi)}))
    return pd.concat(rows, ignore_index=True)


def _first_flutter(m: PkSystem, lam_grid: np.ndarray, roots: np.ndarray
                   ) -> tuple[float, float, np.ndarray, int] | None:
    """(lambda, frequency [rad/s], mode shape, mode) of the lowest onset the exact determinant confirms."""
    best: tuple[float, float, np.ndarray, int] | None = None
    for j in range(roots.shape[1]):
        for lam0, om0, lo, hi in _onsets(lam_grid, roots[:, j]):
            ref = _refine(m, lam0, om0, (lo, hi))
            if ref is None:  # not confirmed by the exact determinant: no flutter point here
                continue
            if best is None or ref[0] < best[0]:
                best = (ref[0], ref[1], ref[2], j)
            break
    return best


def _flutter_found(m: PkSystem, best: tuple[float, float, np.ndarray, int], div: float, vg: pd.DataFrame,
                   lr: tuple[float, float]) -> FlutterResult:
    """The result at the flutter point ``best``, its mode shape scaled to alpha = 1 (else the largest surface; a
    system without alpha: its largest coordinate)."""
    lam_f, om_f, vec, j = best
    names = m.dof_names
    if "alpha" not in names:
        ref_i = int(np.argmax(np.abs(vec * m.unit)))
    else:
        ref_i = names.index("alpha") if np.abs(vec[names.index("alpha")]) > 1e-12 \
            else int(np.argmax(np.abs(vec[1:]))) + 1
    if np.abs(vec[ref_i]) > 0:
        vec = vec / vec[ref_i]
    return FlutterResult(found=True, velocity_m_s=m.velocity(lam_f), dynamic_pressure_Pa=m.dynamic_pressure(lam_f),
                         lambda_=lam_f, frequency_rad_s=om_f, mode={nm: complex(v) for nm, v in zip(names, vec)},
                         critical_mode=j, divergence_lambda=div, vg=vg, lam_range=lr, undamped_lambda=lam_f,
                         undamped_velocity_m_s=m.velocity(lam_f), undamped_frequency_rad_s=om_f, limit_lambda=lam_f)


def flutter_of_model(model: "DynamicModel | PkSystem", lam_grid: np.ndarray) -> FlutterResult:
    """Flutter search of a :class:`DynamicModel` (or any :class:`PkSystem`) on an increasing lambda grid (see the
    module docstring)."""
    lam_grid = np.asarray(lam_grid, dtype=float)
    if lam_grid.ndim != 1 or lam_grid.size < 2 or np.any(np.diff(lam_grid) <= 0) or lam_grid[0] <= 0:
        raise ValueError("lam_grid must be an increasing 1-D array of lambda > 0 with at least 2 points")
    m = pk_system(model)
    w2, vecs = np.linalg.eig(np.linalg.solve(m.mass, m.stiffness))
    order = np.argsort(np.abs(w2.real))
    guesses = 1j * np.sqrt(np.abs(w2.real[order]))
    unit = m.unit
    mode_names, mode_labels = _mode_names(m, vecs, order)
    red = _Reduced(m)
    shapes: list[np.ndarray] = [vecs[:, j].astype(complex) * unit for j in order]
    roots = _sweep(red, lam_grid, guesses, shapes)
    vg = _vg_table(m, lam_grid, roots, mode_names, mode_labels)
    div = dynamic_divergence_lambda(m)
    best = _first_flutter(m, lam_grid, roots)
    lr = (float(lam_grid[0]), float(lam_grid[-1]))
    if best is None:
        return FlutterResult(found=False, velocity_m_s=math.inf, dynamic_pressure_Pa=math.inf, lambda_=math.inf,
                             frequency_rad_s=math.nan, mode={}, critical_mode=-1, divergence_lambda=div, vg=vg,
                             lam_range=lr)  # undamped_lambda, limit_lambda: inf by default
    return _flutter_found(m, best, div, vg, lr)


def flutter(problem: "Problem", lam_range: tuple[float, float] | None = None, points: int = 200,
            undamped: bool = True) -> FlutterResult:
    """Lowest flutter point of a problem with an ``[inertia]`` table (Theodorsen aerodynamics, exact C(k)).

    Parameters
    ----------
    problem : Problem
        Needs ``problem.inertia``; compliant servos make their surfaces degrees of freedom (their inertia must be
        given); rigid servos hold their surfaces at zero. Viscous damping (c_h, c_alpha) is included; Coulomb
        friction is not (it is nonlinear; see :func:`gearing_opt.dynamics.simulate`).
    lam_range : (float, float), optional
        Searched lambda range [-]; default :func:`default_lambda_range`.
    points : int
        Grid points of the p-k sweep (>= 2).
    undamped : bool
        Also search the model with its viscous damping scaled by every :data:`DAMPING_SCALES` (0 gives the
        ``undamped_*`` fields and ``vg_undamped``; four more sweeps when the model has damping). The paper's
        c_h = 27.43 kg/s is 7 % of critical in plunge and moves the onset by metres per second.

    Returns
    -------
    FlutterResult

    References
    ----------
    Theodorsen (1935); Hodges & Pierce Sec. 5.5; paper p. 5 (predicted lambda_F = 1.145 and 1.275).
    """
    lo, hi = default_lambda_range(problem) if lam_range is None else (float(lam_range[0]), float(lam_range[1]))
    if not (0 < lo < hi and math.isfinite(hi)):
        raise ValueError(f"lam_range must be (lo, hi) with 0 < lo < hi, got {lam_range!r}")
    if points < 2:
        raise ValueError(f"points must be >= 2, got {points!r}")
    m = dynamic_model(problem)
    grid = np.linspace(lo, hi, int(points))
    res = flutter_of_model(m, grid)
    with_damping = problem.inertia is not None and problem.inertia.flutter_with_damping
    if not np.any(m.damping != 0.0):
        return dataclasses.replace(res, by_damping_scale=((1.0, res.lambda_),), basis="no-damping-stated")
    if not undamped:
        return dataclasses.replace(res, by_damping_scale=((1.0, res.lambda_),), basis="damped")
    scaled = {s: res if s == 1.0 else flutter_of_model(dataclasses.replace(m, damping=s * m.damping), grid)
              for s in DAMPING_SCALES}
    res0 = scaled[0.0]
    by_scale = tuple((s, r.lambda_) for s, r in scaled.items())
    limit = res.lambda_ if with_damping else min(lam for _, lam in by_scale)
    return dataclasses.replace(res, undamped_lambda=res0.lambda_, undamped_velocity_m_s=res0.velocity_m_s,
                               undamped_frequency_rad_s=res0.frequency_rad_s, limit_lambda=limit,
                               by_damping_scale=by_scale, vg_undamped=res0.vg,
                               basis="damped" if with_damping else "lowest-over-damping")


def computed_flutter_lambda(problem: "Problem", lam_range: tuple[float, float] | None = None) -> float:
    """The schedule's flutter limit lambda_F (inf if no flutter on the range); requires ``problem.inertia``.

    The lowest flutter lambda over the stated viscous damping times :data:`DAMPING_SCALES` (0 .. 1: the damping of a
    rig is rarely known well, and the paper's values move the onset by several m/s), or the damped one when the problem sets
    ``[inertia] flutter_with_damping = true`` (:attr:`FlutterResult.limit_lambda`). Points above
    ``(1 - flutter_margin) lambda_F`` are to be excluded.
    """
    if problem.inertia is None:
        raise ValueError(f"{problem.name}: computed_flutter_lambda needs an [inertia] table")
    return flutter(problem, lam_range).limit_lambda
