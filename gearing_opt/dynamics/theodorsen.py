"""Unsteady thin-airfoil aerodynamics of a section with pitch, plunge, a TE and an LE surface.

Theodorsen's function
---------------------
``C(k) = H1(k) / (H1(k) + i H0(k))`` with ``H_n = H_n^(2)`` the Hankel functions of the second kind
(Theodorsen 1935, NACA Report 496, Eq. (XV)); ``k = omega b / U`` the reduced frequency on the semichord.
:func:`jones_approximation` is R.T. Jones' two-pole fit ``1 - 0.165 ik/(ik + 0.0455) - 0.335 ik/(ik + 0.3)``
(NACA Report 681, 1940), the Fourier transform of his approximation of Wagner's function.

General unsteady loading (the engine)
-------------------------------------
Chord ``-b <= x <= b``, ``xi = x / b = -cos(theta)`` (``theta = 0`` at the leading edge). A degree of freedom
``j`` moves the plate upward by ``b zeta_j(xi)`` per unit amplitude; for harmonic motion ``exp(i omega t)``
the normal velocity of the plate relative to the fluid is ``w = dz/dt + U dz/dx``, i.e.
``w / U = v_j = i k zeta_j + d zeta_j / d xi``. Expand ``v = sum_n W_n cos(n theta)``. Glauert's steady
coefficients are ``A_0 = -W_0``, ``A_n = W_n``; put ``P_0 = W_0``, ``P_n = W_n / 2``. The unsteady pressure jump
(lower minus upper, upward load positive) is

    dp(theta) = 2 rho U^2 [ a_0 cot(theta/2) + sum_{n>=1} a_n sin(n theta) ],
    a_0 = C(k) (A_0 + A_1/2) - A_1/2,
    a_n = A_n + (i k / n) (P_{n+1} - P_{n-1}),        n >= 1,

which is the Kussner-Schwarz solution of the oscillating thin airfoil (Bisplinghoff, Ashley & Halfman,
*Aeroelasticity*, Ch. 5; Fung, *An Introduction to the Theory of Aeroelasticity*, Ch. 6) written in
Glauert's notation: at ``k = 0`` it is Glauert's steady solution, and only the ``cot(theta/2)`` (flat-plate)
part carries the wake's lag ``C(k)``, through ``A_0 + A_1/2 = Q / U`` (Theodorsen's 3/4-chord downwash).
The generalised force on degree of freedom ``i`` (virtual work of the load through ``b zeta_i``) is

    F_i = b^2 int_0^pi dp zeta_i sin(theta) d theta = 2 rho U^2 b^2 G_ij(k) xhat_j,

with ``xhat = (h / b, alpha, beta, gamma)``. The cosine coefficients of the piecewise-linear mode shapes and
their slopes are integrated in closed form, so the only approximation is the truncation of the series
(``n_terms``; the error falls as ``1 / n_terms^2``, about 1e-9 at the default 5000).

Mode shapes (upward displacement / b per unit amplitude; hinges and axis in semichords from mid-chord):
plunge ``h`` (UP positive) ``zeta = 1`` per unit ``h / b``; pitch ``alpha`` (nose up) about ``xi = a``:
``zeta = -(xi - a)``; TE surface ``beta`` (TE down) hinged at ``xi = c``: ``zeta = -(xi - c)`` for ``xi > c``;
LE surface ``gamma`` (LE down) hinged at ``xi = d``: ``zeta = (xi - d)`` for ``xi < d``.

Checks (``tests/test_theodorsen.py``): pitch and plunge reproduce Theodorsen's lift and moment, the TE surface
reproduces Theodorsen's flap terms (his T-functions, written out in the test) to 1e-7, and at ``k = 0`` the
LE and TE terms reproduce the Glauert derivatives of :mod:`gearing_opt.aero.thin_airfoil` (lift, quarter-chord
moment and all six hinge-moment slopes). The LE surface's unsteady terms follow from the same formula and
are therefore not a separate derivation: an LE droop is a TE-type deflection of the other part of the chord
plus a pitch of the whole, and the linear theory is exact for every superposition.

References
----------
Theodorsen, T., NACA Report 496 (1935); Jones, R.T., NACA Report 681 (1940); Bisplinghoff, Ashley & Halfman,
*Aeroelasticity* (1955), Ch. 5; Hodges & Pierce, *Introduction to Structural Dynamics and Aeroelasticity*,
2nd ed., Sec. 5.4-5.5.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.special import hankel2

__all__ = ["theodorsen_function", "lag_exact", "jones_approximation", "JONES_COEFFICIENTS", "UnsteadyThinAirfoil",
           "unsteady_thin_airfoil", "DOF_NAMES"]

DOF_NAMES: tuple[str, ...] = ("plunge", "alpha", "beta", "gamma")

#: R.T. Jones (1940): C(k) ~ 1 - sum A_i ik / (ik + b_i), as ((A_1, b_1), (A_2, b_2)).
JONES_COEFFICIENTS: tuple[tuple[float, float], ...] = ((0.165, 0.0455), (0.335, 0.3))


def theodorsen_function(k: ArrayLike) -> np.ndarray:
    """Theodorsen's function C(k) = F + iG (exact, from Hankel functions).

    Parameters
    ----------
    k : array_like
        Reduced frequency omega b / U [-], >= 0. ``C(0) = 1`` (the steady limit) is returned at k = 0.

    Returns
    -------
    numpy.ndarray
        Complex C(k) [-].

    References
    ----------
    Theodorsen (1935), NACA Report 496; Hodges & Pierce, Eq. (5.58).
    """
    k = np.asarray(k, dtype=float)
    if np.any(k < 0) or not np.all(np.isfinite(k)):
        raise ValueError(f"reduced frequency must be finite and >= 0, got {k!r}")
    return lag_exact(k)


def lag_exact(k: np.ndarray) -> np.ndarray:
    """:func:`theodorsen_function` of an array of k >= 0 without its argument checks."""
    kp = np.where(k > 0, k, 1.0)  # the Hankel functions are infinite at k = 0, where C = 1
    h1, h0 = hankel2(1, kp), hankel2(0, kp)
    return np.where(k > 0, h1 / (h1 + 1j * h0), 1.0 + 0.0j)


def jones_approximation(k: ArrayLike) -> np.ndarray:
    """R.T. Jones' rational approximation of C(k) [-] (the state-space / Wagner model of :mod:`simulate`).

    Parameters
    ----------
    k : array_like
        Reduced frequency [-], >= 0.
    """
    ik = 1j * np.asarray(k, dtype=float)
    out = np.ones(ik.shape, dtype=complex)
    for amp, pole in JONES_COEFFICIENTS:
        out = out - amp * ik / (ik + pole)
    return out


def _cos_coefficients(pieces: list[tuple[float, float, float, float]], n_terms: int) -> np.ndarray:
    """Cosine coefficients ``Z_n`` (``f = Z_0 + sum Z_n cos n theta``) of a piecewise-linear ``f(xi)``.

    ``pieces``: ``(theta_a, theta_b, c0, c1)`` with ``f = c0 + c1 xi = c0 - c1 cos theta`` on the interval.
    Closed form: ``int cos(m th) = sin(m th)/m`` and ``cos th cos m th = (cos(m-1)th + cos(m+1)th)/2``.
    """
    n = np.arange(n_terms + 2, dtype=float)
    out = np.zeros(n_terms + 2)

    def integral(m: np.ndarray, ta: float, tb: float) -> np.ndarray:
        safe = np.where(m == 0, 1.0, m)
        return np.where(m == 0, tb - ta, (np.sin(m * tb) - np.sin(m * ta)) / safe)

    for ta, tb, c0, c1 in pieces:
        out += c0 * integral(n, ta, tb) - 0.5 * c1 * (integral(np.abs(n - 1), ta, tb) + integral(n + 1, ta, tb))
    out[0] /= np.pi
    out[1:] *= 2.0 / np.pi
    return out


@dataclass(frozen=True)
class UnsteadyThinAirfoil:
    """Generalised aerodynamic forces of the flat plate, ``G(k) = B0 + ik B1 + (ik)^2 B2 + C(k) r (Q0 + ik Q1)``.

    All arrays are nondimensional, rows = generalised forces, columns = ``xhat = (h/b, alpha, beta, gamma)``;
    the dimensional generalised forces per unit span are ``2 rho U^2 b^2 G xhat``.

    Attributes
    ----------
    a, c, d : float     elastic axis, TE hinge, LE hinge [semichords from mid-chord]
    b0, b1, b2 : ndarray (4, 4)   the non-lagged parts (apparent mass and the C-independent terms)
    r : ndarray (4,)    the flat-plate (cot theta/2) loading's generalised forces per unit a_0 [-]
    q0, q1 : ndarray (4,)  Q / U = q0 . xhat + (b/U) q1 . dxhat/dt (Theodorsen's 3/4-chord downwash) [-]
    """

    a: float
    c: float
    d: float
    b0: np.ndarray
    b1: np.ndarray
    b2: np.ndarray
    r: np.ndarray
    q0: np.ndarray
    q1: np.ndarray

    def matrix(self, k: float, lag: complex | None = None) -> np.ndarray:
        """G(k) (4, 4) complex; ``lag`` replaces C(k) (e.g. by Jones' approximation), default exact."""
        ck = complex(theodorsen_function(k)) if lag is None else lag
        ik = 1j * k
        return self.b0 + ik * self.b1 + ik**2 * self.b2 + ck * np.outer(self.r, self.q0 + ik * self.q1)

    def steady(self) -> np.ndarray:
        """G(0) (4, 4) real: the quasi-steady stiffness (Glauert's derivatives in these units)."""
        return self.b0 + np.outer(self.r, self.q0)


def unsteady_thin_airfoil(a: float, c: float, d: float, n_terms: int = 5000) -> UnsteadyThinAirfoil:
    """Build :class:`UnsteadyThinAirfoil` for an elastic axis and two hinges (see the module docstring).

    Parameters
    ----------
    a : float  elastic axis [semichords aft of mid-chord], in (-1, 1)
    c : float  TE hinge [semichords aft of mid-chord], ``c = 1 - 2 f_te``
    d : float  LE hinge [semichords aft of mid-chord], ``d = -1 + 2 f_le``, ``d < c``
    n_terms : int  length of the cosine series (error ~ 1/n_terms^2: ~1e-9 at the default)

    Cached by its arguments (the arrays of the result must not be modified).
    """
    for name, v in (("a", a), ("c", c), ("d", d)):
        if not -1.0 < v < 1.0:
            raise ValueError(f"{name} must be in (-1, 1) semichords, got {v!r}")
    if not d < c:
        raise ValueError(f"the LE hinge must lie ahead of the TE hinge, got d = {d!r}, c = {c!r}")
    if n_terms < 10:
        raise ValueError(f"n_terms must be >= 10, got {n_terms!r}")
    return _build(float(a), float(c), float(d), int(n_terms))


@functools.lru_cache(maxsize=64)
def _build(a: float, c: float, d: float, n_terms: int) -> UnsteadyThinAirfoil:
    tc, td, pi = float(np.arccos(-c)), float(np.arccos(-d)), float(np.pi)
    z = np.array([_cos_coefficients(p, n_terms) for p in (
        [(0.0, pi, 1.0, 0.0)], [(0.0, pi, a, -1.0)], [(tc, pi, c, -1.0)], [(0.0, td, -d, 1.0)])])
    dz = np.array([_cos_coefficients(p, n_terms) for p in (
        [], [(0.0, pi, -1.0, 0.0)], [(tc, pi, -1.0, 0.0)], [(0.0, td, 1.0, 0.0)])])
    # generalised-force weights: flat-plate loading r_i and sin(n theta) loadings s_i(n)
    cf = 0.5 * pi * z
    cf[:, 0] = pi * z[:, 0]
    r = pi * (z[:, 0] + 0.5 * z[:, 1])
    s = 0.5 * (cf[:, 0:n_terms] - cf[:, 2:n_terms + 2])  # s_i(n), n = 1..n_terms
    m = np.arange(1, n_terms + 1, dtype=float)

    def a_n_parts(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(W_n, (P_{n+1} - P_{n-1}) / n) for n = 1..n_terms, from the cosine coefficients W."""
        p = 0.5 * w.copy()
        p[:, 0] = w[:, 0]
        return w[:, 1:n_terms + 1], (p[:, 2:n_terms + 2] - p[:, 0:n_terms]) / m

    # W = D + ik Z  ->  a_n = [D_n] + ik [Z_n + dP(D)] + (ik)^2 [dP(Z)];  a_0 = C Qv - W_1/2
    dn, dpd = a_n_parts(dz)
    zn, dpz = a_n_parts(z)
    b0 = s @ dn.T - 0.5 * np.outer(r, dz[:, 1])
    b1 = s @ (zn + dpd).T - 0.5 * np.outer(r, z[:, 1])
    b2 = s @ dpz.T
    q0 = -(dz[:, 0] - 0.5 * dz[:, 1])
    q1 = -(z[:, 0] - 0.5 * z[:, 1])
    return UnsteadyThinAirfoil(a=float(a), c=float(c), d=float(d), b0=b0, b1=b1, b2=b2, r=r, q0=q0, q1=q1)
