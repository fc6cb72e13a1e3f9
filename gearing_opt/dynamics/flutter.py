"""Flutter and divergence of the section from Theodorsen aerodynamics (k-method roots, exact refinement, p-k V-g).

Method
------
0. **The flutter point** needs no p-k sweep: at a crossing Re p = 0 the p-k and the k-method solve the same
   harmonic equation. The k-method's roots at len(grid) reduced frequencies (geometric, 1/4 to 4x the in-vacuo
   frequencies over the range's speeds) of every model searched are one batch (:meth:`.pk.PkStack.harmonic`: the
   quadratic eigenproblem ``s^2 (M + rho b^2 A(k) / (2 k^2)) + s C + K = 0``, the viscous damping as s C,
   linearised); along each root, in order of frequency from high k (low speed) to low k, an onset as in step 2
   (the lambda of each point from U = omega b / k) is refined as in step 2; along each root the first onset (from
   low speed) whose refined point lies on the range at a reduced frequency of the scan (not ~0: that is
   divergence) counts, and the lowest over the roots is the flutter point. A mode already unstable (g > 1e-4) at
   the range's first lambda, with no stable point before, has no onset on the range and is not reported.
1. **p-k sweep** (Hassig 1971; Hodges & Pierce Sec. 5.5.3; run only when a V-g table or ``critical_mode`` is first
   asked for, :class:`VgSweep`): at each lambda of the grid the root ``p`` of every mode solves
   ``det(p^2 M + p C + K - q A(k)) = 0`` with the aerodynamic matrix frozen at ``k = |Im p| b / U``; the iteration
   on k starts from the mode's root at the previous lambda (in vacuo at the first), so modes are followed by
   continuity. ``A = s 4 b^2 T G(k) T`` (:mod:`.model`). Each iteration takes the eigenvalue nearest the
   mode's current root *and* most like its previous shape (MAC of the eigenvectors, plunge in semichords), and no
   two modes may end on one root: when they do, the one less like its previous shape is iterated again with the
   other's root excluded (NaN in the V-g data if it finds no distinct root).
2. **Refinement**: where a mode's damping goes from Re p < 0 to g = 2 Re p / Im p > ``DAMPING_TOL`` (1e-4: a sign
   change of rounding size, or of a mode with no damping that stays neutral, is not flutter), the flutter point is the exact
   solution of ``det(-omega^2 M + i omega C + K - q A(omega b / U)) = 0`` for real (lambda, omega) (two real equations),
   solved by a Newton-type root finder from the interpolated crossing. At that point the p-k, k- and p-methods
   coincide, so the result carries no approximation of the aerodynamics (Theodorsen's exact C(k)). The point is
   kept only if that solve ends near the crossing (lambda within 20 %), the flutter matrix is singular there (smallest singular
   value < 1e-8 of the largest) and its null vector (the mode) is nonzero; otherwise the crossing is discarded.
3. **Divergence** is the zero-frequency root: ``det(K - q A(0)) = 0``, A(0) = the static model's matrix; the
   generalised eigenvalues give every divergence pressure directly (:func:`dynamic_divergence_lambda`).

The sweep's damping ``g = 2 Re p / Im p`` and frequency ``Im p`` form the V-g and V-f data; ``critical_mode`` is the
sweep's mode whose onset (step 2) lies nearest the flutter point.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import root

from .model import DynamicModel, dynamic_model
from .pk import PkStack, PkSystem, pk_sweep, pk_system

if TYPE_CHECKING:
    import pandas as pd

    from ..files.spec import Problem

__all__ = ["FlutterResult", "PkSystem", "pk_system", "flutter", "flutter_of_model", "flutter_of_models", "computed_flutter_lambda", "dynamic_divergence_lambda",
           "flutter_determinant", "default_lambda_range", "sweep_grid", "DAMPING_SCALES", "FLUTTER_BASES"]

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
    sweep, row, undamped_row      the lazy p-k sweep behind the properties vg, vg_undamped and critical_mode (rows)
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
    divergence_lambda: float
    sweep: "VgSweep" = field(repr=False, compare=False)
    lam_range: tuple[float, float] = (0.0, 0.0)
    undamped_lambda: float = math.inf
    undamped_velocity_m_s: float = math.inf
    undamped_frequency_rad_s: float = math.nan
    limit_lambda: float = math.inf
    by_damping_scale: tuple[tuple[float, float], ...] = ()
    basis: str = "damped"
    natural_frequencies_rad_s: tuple[float, ...] = ()
    row: int = 0
    undamped_row: int | None = None

    @property
    def vg(self) -> pd.DataFrame:
        """The V-g table (class docstring), swept on first use."""
        return self.sweep.table(self.row)

    @property
    def vg_undamped(self) -> pd.DataFrame | None:
        """The undamped model's V-g table (class docstring), swept on first use."""
        return None if self.undamped_row is None else self.sweep.table(self.undamped_row)

    @property
    def critical_mode(self) -> int:
        """The mode of ``vg`` whose onset is the flutter point (-1 when not found): the sweep's onset nearest it."""
        roots = self.sweep.roots[:, self.row] if self.found else np.zeros((0, 0))
        near = [(abs(lam0 / self.lambda_ - 1) + abs(om0 / self.frequency_rad_s - 1), j) for j in range(roots.shape[1])
                for lam0, om0 in _onsets(self.sweep.lam_grid, roots[:, j])]
        return min(near, default=(0.0, -1))[1]

    def limit_scale(self) -> float:
        """The damping scale whose flutter point is ``limit_lambda`` (the lowest such; 1.0 for the damped
        basis, NaN when no flutter was found at any scale)."""
        if self.basis != "lowest-over-damping" or not math.isfinite(self.limit_lambda):
            return 1.0 if math.isfinite(self.limit_lambda) else math.nan
        return min(s for s, lam in self.by_damping_scale if lam == self.limit_lambda)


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
#: reduced frequencies the k-method scans for the flutter point, at least (``points`` sets more): a coarse V-g grid
#: (``points = 5``) must not turn the scan blind (a review found 4 of 5 damping scales without flutter at 5)
HARMONIC_POINTS = 200


def _onsets(lam_grid: np.ndarray, p: np.ndarray) -> list[tuple[float, float]]:
    """Where one mode's root crosses to genuine instability along the sweep: a grid point with g > DAMPING_TOL
    reached from a point with Re p < 0 (NaN points, where tracking found no distinct root, break the path).
    Returns (lambda, omega) interpolated at the Re p = 0 crossing."""
    fin, om, idx = np.isfinite(p), np.abs(p.imag), np.arange(p.size)
    with np.errstate(divide="ignore", invalid="ignore"):
        unstable = fin & (om > 0) & (2.0 * p.real / om > DAMPING_TOL)
    last_stable = np.maximum.accumulate(np.where(fin & (p.real < 0), idx, -1))
    last_nan = np.maximum.accumulate(np.where(fin, -1, idx))
    hit = np.flatnonzero(unstable & (last_stable > last_nan))  # an unstable point reached from a stable one
    s0 = np.unique(last_stable[hit])  # the last stable point before each onset; s0 + 1 is at or past Re p = 0
    t = -p[s0].real / (p[s0 + 1].real - p[s0].real)
    lam0, om0 = lam_grid[s0] + t * (lam_grid[s0 + 1] - lam_grid[s0]), om[s0] + t * (om[s0 + 1] - om[s0])
    return [(float(lam), float(w)) for lam, w in zip(lam0, om0) if w > 0]


def _refine(m: PkSystem, lam0: float, omega0: float) -> tuple[float, float, np.ndarray] | None:
    """The exact flutter point near (lam0, omega0): a real (lambda, omega > 0) root of the flutter determinant
    whose matrix is singular to working precision (smallest singular value < 1e-8 of the largest), with its
    null vector. None when there is none near (lambda within 20 % of lam0)."""
    scale_l, scale_w, det_k = lam0, omega0, np.linalg.det(m.stiffness)

    def fun(z: np.ndarray) -> list[float]:  # flutter_determinant; a step may try lambda < 0
        dv = complex(np.linalg.det(_flutter_matrix(m, abs(z[0]) * scale_l, z[1] * scale_w)) / det_k)
        return [dv.real, dv.imag]

    sol = root(fun, np.array([1.0, 1.0]), method="hybr", options={"xtol": 1e-13})
    # not sol.success: hybr says "not making good progress" also when it sits on the root; the singular-value test
    # below decides (a review found genuine onsets of compliant-servo sections discarded on that flag)
    lam, om = float(abs(sol.x[0]) * scale_l), float(abs(sol.x[1] * scale_w))
    if lam <= 0 or not math.isfinite(lam) or abs(lam / lam0 - 1.0) > 0.2 or not om > 0:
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


def sweep_grid(given: tuple[float, float] | None, default: tuple[float, float], points: int, name: str,
               unit: str = "") -> np.ndarray:
    """``points`` (>= 2) values from lo to hi of the range ``given`` (None: ``default``), 0 < lo < hi finite
    (else a ValueError naming the argument ``name``, its ``unit`` after the condition)."""
    lo, hi = default if given is None else (float(given[0]), float(given[1]))
    if not (0 < lo < hi and math.isfinite(hi)):
        raise ValueError(f"{name} must be (lo, hi) with 0 < lo < hi{unit}, got {given!r}")
    if points < 2:
        raise ValueError(f"points must be >= 2, got {points!r}")
    return np.linspace(lo, hi, int(points))


def default_lambda_range(problem: "Problem") -> tuple[float, float]:
    """(0.01, max(3, 2 x the schedule's largest lambda)) [-]."""
    return 0.01, max(3.0, 2.0 * float(np.max(problem.lambdas())))


def _vg_table(m: PkSystem, lam_grid: np.ndarray, roots: np.ndarray, mode_names: list[str],
              mode_labels: list[str]) -> pd.DataFrame:
    """The V-g table: damping and frequency of every mode (row blocks) at every lambda."""
    p, lam = roots.T.ravel(), np.tile(lam_grid, roots.shape[1])
    om = np.abs(p.imag)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.where(om > 0, 2.0 * p.real / om, np.nan)
    nl = lam_grid.size
    import pandas as pd  # here only: the flutter point needs no pandas (V-g tables do)

    return pd.DataFrame({
        "lambda": lam, "velocity_m_s": np.sqrt(2.0 * (lam * m.q_per_lambda) / m.air_density),
        "dynamic_pressure_Pa": lam * m.q_per_lambda, "mode": np.repeat(np.arange(roots.shape[1]), nl),
        "mode_name": np.repeat(mode_names, nl), "mode_label": np.repeat(mode_labels, nl), "damping_g": g,
        "damping_ratio": -p.real / np.maximum(np.abs(p), 1e-300), "real_part_1_s": p.real,
        "frequency_rad_s": om, "frequency_Hz": om / (2 * math.pi)})


class VgSweep:
    """The p-k sweep (:func:`.pk.pk_sweep`) of several systems of one size on one lambda grid, in one batch, run
    the first time a V-g table (or the critical mode) is asked for; the flutter points do not need it."""

    def __init__(self, systems: Sequence[PkSystem], lam_grid: np.ndarray) -> None:
        self.systems, self.lam_grid = list(systems), lam_grid

    @functools.cached_property
    def roots(self) -> np.ndarray:
        """The p-k roots (lambda, system, mode), from the in-vacuo modes by frequency (their names in ``names``)."""
        guesses, shapes, self.names = [], [], []
        for m in self.systems:
            w2, vecs = np.linalg.eig(np.linalg.solve(m.mass, m.stiffness))
            order = np.argsort(np.abs(w2.real))
            guesses.append(1j * np.sqrt(np.abs(w2.real[order])))
            shapes.append([vecs[:, j].astype(complex) * m.unit for j in order])
            self.names.append(_mode_names(m, vecs, order))
        return pk_sweep(PkStack(self.systems), self.lam_grid, np.array(guesses), np.array(shapes))

    def table(self, i: int) -> pd.DataFrame:
        """System ``i``'s V-g table."""
        return _vg_table(self.systems[i], self.lam_grid, self.roots[:, i], *self.names[i])  # roots sets names


def _harmonic_flutter(st: PkStack, lam_grid: np.ndarray) -> list[tuple[float, float, np.ndarray] | None]:
    """Every system's lowest flutter point on the grid's range (None: none) from the k-method (module docstring, 0)."""
    w = np.sqrt(np.abs(np.linalg.eigvals(st.mk)))  # (systems, n) in vacuo
    k = np.geomspace(np.max(4.0 * w.max(axis=1) * st.semichord / st.velocity(float(lam_grid[0]))), np.min(
        0.25 * np.maximum(w.min(axis=1), 1e-9 * w.max(axis=1)) * st.semichord / st.velocity(float(lam_grid[-1]))),
        max(lam_grid.size, HARMONIC_POINTS))
    roots, out = st.harmonic(k), []
    for i, m in enumerate(st.systems):
        r = np.where(roots[i].imag > 0, roots[i], complex(math.nan, math.nan))
        r = np.take_along_axis(r, np.argsort(r.imag, axis=1), axis=1)[:, :st.n]  # NaN (Im s <= 0) last
        lam = 0.5 * m.air_density * (r.imag * m.semichord / k[:, None]) ** 2 / m.q_per_lambda

        def kept(ref: tuple[float, float, np.ndarray] | None) -> bool:  # on the range, at a k scanned (not ~0)
            return ref is not None and lam_grid[0] <= ref[0] <= lam_grid[-1] and \
                k[-1] <= ref[1] * m.semichord / m.velocity(ref[0]) <= k[0]
        firsts = [next(filter(kept, (_refine(m, *o) for o in _onsets(lam[:, j], r[:, j]))), None) for j in range(st.n)]
        out.append(min((f for f in firsts if f is not None), key=lambda f: f[0], default=None))
    return out


def _flutter_result(m: PkSystem, best: tuple[float, float, np.ndarray] | None, sweep: VgSweep, row: int
                    ) -> FlutterResult:
    """System ``row``'s result at its flutter point ``best`` (None: not found), its mode shape scaled to alpha = 1
    (else the largest surface; a system without alpha: its largest coordinate)."""
    div, lr = dynamic_divergence_lambda(m), (float(sweep.lam_grid[0]), float(sweep.lam_grid[-1]))
    if best is None:
        return FlutterResult(False, math.inf, math.inf, math.inf, math.nan, {}, div, sweep, lr, row=row)
    (lam_f, om_f, vec), names = best, m.dof_names
    ref_i = int(np.argmax(np.abs(vec * m.unit))) if "alpha" not in names else names.index("alpha") \
        if np.abs(vec[names.index("alpha")]) > 1e-12 else int(np.argmax(np.abs(vec[1:]))) + 1
    if np.abs(vec[ref_i]) > 0:
        vec = vec / vec[ref_i]
    return FlutterResult(found=True, velocity_m_s=m.velocity(lam_f), dynamic_pressure_Pa=m.dynamic_pressure(lam_f),
                         lambda_=lam_f, frequency_rad_s=om_f, mode={nm: complex(v) for nm, v in zip(names, vec)},
                         divergence_lambda=div, sweep=sweep, lam_range=lr, undamped_lambda=lam_f,
                         undamped_velocity_m_s=m.velocity(lam_f), undamped_frequency_rad_s=om_f, limit_lambda=lam_f,
                         row=row)


def flutter_of_model(model: "DynamicModel | PkSystem", lam_grid: np.ndarray) -> FlutterResult:
    """Flutter search of a :class:`DynamicModel` (or any :class:`PkSystem`) on an increasing lambda grid (see the
    module docstring)."""
    return flutter_of_models([model], lam_grid)[0]


def flutter_of_models(models: "Sequence[DynamicModel | PkSystem]", lam_grid: np.ndarray) -> list[FlutterResult]:
    """:func:`flutter_of_model` of several models of one size (e.g. one section at several damping scales): their
    k-method roots in one batch, their p-k sweeps (the V-g tables) together when first asked for."""
    lam_grid = np.asarray(lam_grid, dtype=float)
    if lam_grid.ndim != 1 or lam_grid.size < 2 or np.any(np.diff(lam_grid) <= 0) or lam_grid[0] <= 0:
        raise ValueError("lam_grid must be an increasing 1-D array of lambda > 0 with at least 2 points")
    systems = [pk_system(m) for m in models]
    sweep = VgSweep(systems, lam_grid)
    return [_flutter_result(m, best, sweep, i)
            for i, (m, best) in enumerate(zip(systems, _harmonic_flutter(PkStack(systems), lam_grid)))]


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
        Grid points of the lambda range: the p-k sweep's (V-g tables, >= 2) and the reduced frequencies the k-method
        scans for the flutter point (at least :data:`HARMONIC_POINTS`).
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
    grid = sweep_grid(lam_range, default_lambda_range(problem), points, "lam_range")
    m = dynamic_model(problem)
    with_damping = problem.inertia is not None and problem.inertia.flutter_with_damping
    damped = bool(np.any(m.damping != 0.0))
    scales = DAMPING_SCALES if damped and undamped else (1.0,)
    scaled = dict(zip(scales, flutter_of_models(
        [m if s == 1.0 else dataclasses.replace(m, damping=s * m.damping) for s in scales], grid)))
    res = scaled[1.0]
    if not damped or not undamped:
        return dataclasses.replace(res, by_damping_scale=((1.0, res.lambda_),),
                                   basis="damped" if damped else "no-damping-stated")
    res0 = scaled[0.0]
    by_scale = tuple((s, r.lambda_) for s, r in scaled.items())
    limit = res.lambda_ if with_damping else min(lam for _, lam in by_scale)
    return dataclasses.replace(res, undamped_lambda=res0.lambda_, undamped_velocity_m_s=res0.velocity_m_s,
                               undamped_frequency_rad_s=res0.frequency_rad_s, limit_lambda=limit,
                               by_damping_scale=by_scale, undamped_row=res0.row,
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
