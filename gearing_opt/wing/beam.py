"""A cantilever beam in bending and torsion along a straight elastic axis, by finite elements.

The beam runs along the elastic axis from the root (``s = 0``, clamped in bending) to the tip
(``s = l``), in ``stations`` equal elements. Bending ``w(s)`` (up positive) uses Hermite cubic elements
(nodal deflection ``w`` and slope ``w' = dw/ds``), torsion ``theta(s)`` (nose up positive, about the
elastic axis) linear elements; both are the textbook stiffness matrices with the element's EI, GJ
constant over the element:

    K_bend = EI/h^3 [[12, 6h, -12, 6h], [6h, 4h^2, -6h, 2h^2], [-12, -6h, 12, -6h], [6h, 2h^2, -6h, 4h^2]]
    K_tors = GJ/h [[1, -1], [-1, 1]]

Limits, used by the one-strip test of the typical section: ``ei = inf`` (every element) removes the
bending states (rigid in bending); ``gj = inf`` makes the twist one rigid-body rotation ``theta(s) =
theta_root``, which then needs a finite ``root_torsion_spring`` [N m/rad] (a rigid wing otherwise, no
twist state); a finite root spring with finite GJ frees the root twist ``theta_0`` against that spring.

States (names) of :func:`assemble_beam`: ``w_<k>``, ``slope_<k>`` (nodes k = 1..stations), ``twist_<k>`` (k = 1..stations, and
``twist_0`` with a finite root spring) or ``twist`` (rigid torsion). Units: m, rad, N m.

:func:`modal_beam` changes to the stiffness-normalised modes of ``K`` (all of them: an exact change of
basis, no truncation), states ``mode_<k>`` with ``K = I``. The wing system uses them: its static
matrix ``I - q A`` is then well scaled at any number of stations (the nodal stiffness matrix has a
condition number growing as stations^4, and the system's singularity test looks at a scaled
determinant).

References
----------
Przemieniecki, *Theory of Matrix Structural Analysis* (1968), Ch. 5 (beam and torsion elements).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["Beam", "assemble_beam", "modal_beam", "mass_matrix", "SlopeBeam", "slope_beam", "StructuralBeam"]


class StructuralBeam(Protocol):
    """What the builder needs of a beam: its states, stiffness, the fields and the load rows."""

    @property
    def length(self) -> float: ...

    @property
    def nodes(self) -> np.ndarray: ...

    @property
    def states(self) -> tuple[str, ...]: ...

    @property
    def K(self) -> np.ndarray: ...

    def fields(self, s: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    def force_rows(self, s: ArrayLike) -> np.ndarray: ...


def _per_element(label: str, value: ArrayLike, stations: int) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (stations,)).copy()
    if np.any(np.isnan(arr)) or np.any(arr <= 0):
        raise ValueError(f"{label} must be > 0 (inf = rigid) on every element, got {arr.min()!r}")
    if np.any(np.isinf(arr)) and not np.all(np.isinf(arr)):
        raise ValueError(f"{label} must be finite on every element or inf on all of them")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class Beam:
    """The assembled beam (module docstring); build it with :func:`assemble_beam`.

    Attributes
    ----------
    length : float            l along the elastic axis [m]
    nodes : ndarray (N+1,)    node positions s_k [m]
    K : ndarray (n, n)        stiffness on the states [N m per state unit]
    T : ndarray (3(N+1), n)   nodal dofs (w_k, w'_k, theta_k for k = 0..N) from the states
    states : tuple[str, ...]
    """

    length: float
    nodes: np.ndarray
    K: np.ndarray
    T: np.ndarray
    states: tuple[str, ...]

    @property
    def stations(self) -> int:
        """Number of elements."""
        return int(self.nodes.shape[0] - 1)

    def fields(self, s: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rows giving ``w(s)`` [m], ``w'(s)`` [rad] and ``theta(s)`` [rad] from the states, each (len(s), n)."""
        sv = np.atleast_1d(np.asarray(s, dtype=float))
        N = self.stations
        h = self.length / N
        e = np.clip(np.floor(sv / h).astype(int), 0, N - 1)
        xi = sv / h - e
        r = np.arange(sv.shape[0])
        full_th = np.zeros((sv.shape[0], 3 * (N + 1)))
        full_th[r, 3 * e + 2] = 1 - xi
        full_th[r, 3 * e + 5] = xi
        if not (np.any(self.T[0::3]) or np.any(self.T[1::3])):  # no state bends it (a torsion beam): w = w' = 0
            return np.zeros((sv.shape[0], self.T.shape[1])), np.zeros((sv.shape[0], self.T.shape[1])), full_th @ self.T
        full_w, full_wp = np.zeros_like(full_th), np.zeros_like(full_th)
        shape = (1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3, h * (xi**3 - xi**2))
        slope = ((6 * xi**2 - 6 * xi) / h, 1 - 4 * xi + 3 * xi**2, (6 * xi - 6 * xi**2) / h, 3 * xi**2 - 2 * xi)
        cols = (3 * e, 3 * e + 1, 3 * e + 3, 3 * e + 4)
        for c, nw, nwp in zip(cols, shape, slope):
            full_w[r, c] = nw
            full_wp[r, c] = nwp
        return full_w @ self.T, full_wp @ self.T, full_th @ self.T

    def force_rows(self, s: ArrayLike) -> np.ndarray:
        """Generalised force on each state per unit upward point force at ``s`` (virtual work: w(s)), (np, n)."""
        return self.fields(s)[0]


def _full_stiffness(h: float, ei: np.ndarray, gj: np.ndarray, root_spring: float) -> np.ndarray:
    N = ei.shape[0]
    K = np.zeros((3 * (N + 1), 3 * (N + 1)))
    kb = np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h**2, -6 * h, 2 * h**2],
                   [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h**2, -6 * h, 4 * h**2]]) / h**3
    kt = np.array([[1.0, -1.0], [-1.0, 1.0]]) / h
    for k in range(N):
        if math.isfinite(ei[k]):
            idx = np.array([3 * k, 3 * k + 1, 3 * k + 3, 3 * k + 4])
            K[np.ix_(idx, idx)] += ei[k] * kb
        if math.isfinite(gj[k]):
            idx = np.array([3 * k + 2, 3 * k + 5])
            K[np.ix_(idx, idx)] += gj[k] * kt
    if math.isfinite(root_spring):
        K[2, 2] += root_spring
    return K


def _basis(N: int, bending: bool, torsion: bool, root_spring: float) -> tuple[np.ndarray, tuple[str, ...]]:
    cols: list[np.ndarray] = []
    names: list[str] = []

    def unit(i: int) -> np.ndarray:
        v = np.zeros(3 * (N + 1))
        v[i] = 1.0
        return v

    if bending:
        for k in range(1, N + 1):
            cols += [unit(3 * k), unit(3 * k + 1)]
            names += [f"w_{k}", f"slope_{k}"]
    if torsion:
        first = 0 if math.isfinite(root_spring) else 1
        for k in range(first, N + 1):
            cols.append(unit(3 * k + 2))
            names.append(f"twist_{k}")
    elif math.isfinite(root_spring):
        v = np.zeros(3 * (N + 1))
        v[2::3] = 1.0
        cols.append(v)
        names.append("twist")
    T = np.stack(cols, axis=1) if cols else np.zeros((3 * (N + 1), 0))
    return T, tuple(names)


def assemble_beam(length: float, stations: int, ei: ArrayLike, gj: ArrayLike,
                  root_torsion_spring: float = math.inf) -> Beam:
    """The beam's stiffness on its states (module docstring).

    Parameters
    ----------
    length : float       along the elastic axis [m], > 0
    stations : int       number of elements, >= 1
    ei, gj : float or array (stations,)   bending and torsional stiffness per element [N m^2]; inf = rigid
    root_torsion_spring : float   torsional spring at the root [N m/rad]; inf = clamped (default)

    Returns
    -------
    Beam
    """
    if not (0 < length < math.inf):
        raise ValueError(f"beam length must be finite and > 0 m, got {length!r}")
    if not isinstance(stations, int) or stations < 1:
        raise ValueError(f"stations must be a whole number >= 1, got {stations!r}")
    if not root_torsion_spring > 0:
        raise ValueError(f"root_torsion_spring must be > 0 N m/rad (inf = clamped), got {root_torsion_spring!r}")
    ei_e, gj_e = _per_element("ei", ei, stations), _per_element("gj", gj, stations)
    h = length / stations
    K_full = _full_stiffness(h, ei_e, gj_e, root_torsion_spring)
    T, names = _basis(stations, bool(np.isfinite(ei_e[0])), bool(np.isfinite(gj_e[0])), root_torsion_spring)
    K = T.T @ K_full @ T
    K = 0.5 * (K + K.T)
    nodes = np.linspace(0.0, length, stations + 1)
    for a in (K, T, nodes):
        a.setflags(write=False)
    return Beam(length=float(length), nodes=nodes, K=K, T=T, states=names)


def mass_matrix(beam: Beam, mass: ArrayLike, static_moment: ArrayLike, inertia: ArrayLike) -> np.ndarray:
    """The consistent mass matrix on the beam's states, ``M = int N^T [[m, -S], [-S, I]] N ds`` with ``N`` the
    rows of (w, theta) (:meth:`Beam.fields`: Hermite bending, linear torsion) [kg per state unit^2].

    Per element (constant over it): ``mass`` m [kg/m], ``static_moment`` S = m x_theta [kg] (x_theta the centre
    of gravity aft of the elastic axis [m]: a nose-up twist lowers it, hence -S) and ``inertia`` I [kg m] about the
    elastic axis, per unit length. Gauss-Legendre with 4 points per element: exact (cubic x cubic). The bending
    block is the textbook m h/420 [[156, 22h, 54, -13h], ...], the torsion block I h/6 [[2, 1], [1, 2]]."""
    N = beam.stations
    h = beam.length / N
    m, sm, i_a = (np.broadcast_to(np.asarray(v, dtype=float), (N,)) for v in (mass, static_moment, inertia))
    xg, wg = np.polynomial.legendre.leggauss(4)
    s = (beam.nodes[:-1, None] + 0.5 * h * (xg[None, :] + 1.0)).ravel()
    w = np.repeat(0.5 * h * wg[None, :], N, axis=0).ravel()
    rows_w, _, rows_t = beam.fields(s)
    m_g, s_g, i_g = (np.repeat(v, xg.size) * w for v in (m, sm, i_a))
    out = rows_w.T @ (m_g[:, None] * rows_w) + rows_t.T @ (i_g[:, None] * rows_t)
    cross = rows_w.T @ (s_g[:, None] * rows_t)
    out = out - cross - cross.T
    return np.asarray(0.5 * (out + out.T))


def modal_beam(beam: Beam) -> Beam:
    """The same beam on its stiffness-normalised modes ``z`` (``x = V Lambda^-1/2 z``, ``K V = V Lambda``):
    ``K = I``, states ``mode_1 ..`` in order of increasing stiffness (module docstring)."""
    if not beam.states:
        return beam
    lam, V = np.linalg.eigh(beam.K)
    if not np.all(lam > 0):
        raise ValueError("the beam stiffness is not positive definite (a free rigid-body motion)")
    Tm = V / np.sqrt(lam)
    K = np.eye(lam.shape[0])
    T = beam.T @ Tm
    for a in (K, T):
        a.setflags(write=False)
    return Beam(length=beam.length, nodes=beam.nodes, K=K, T=T, states=tuple(f"mode_{k + 1}" for k in range(lam.shape[0])))


@dataclass(frozen=True)
class SlopeBeam:
    """Torsion on its modes plus bending by the nodal slopes of the statically determinate cantilever.

    A cantilever's bending moment follows from its loads alone, ``M(s) = int_s^l (t - s) L'(t) dt``, and
    ``EI w'' = M``; integrating the curvature over element e by the midpoint rule gives one equation per
    element, ``EI_e (phi_{e+1} - phi_e) / h = M(s_e + h/2)``, ``phi_0 = 0`` (clamped), second order in h.
    The slope between nodes is interpolated linearly. The states are then the N nodal slopes ``slope_<k>``
    (no deflections: nothing observes them), against 2N for Hermite elements, and the stiffness rows are
    lower bidiagonal (well scaled). The moment rows are q-proportional loads: :meth:`force_rows`.

    Attributes
    ----------
    torsion : Beam          the torsion part (modal), bending removed
    ei : ndarray (N,)       [N m^2], finite
    """

    torsion: Beam
    ei: np.ndarray

    @property
    def length(self) -> float:
        """Length of the elastic axis [m]."""
        return self.torsion.length

    @property
    def nodes(self) -> np.ndarray:
        """Node positions [m]."""
        return self.torsion.nodes

    @property
    def stations(self) -> int:
        """Number of elements."""
        return self.torsion.stations

    @property
    def states(self) -> tuple[str, ...]:
        """Torsion modes, then ``slope_1 .. slope_N``."""
        return self.torsion.states + tuple(f"slope_{k}" for k in range(1, self.stations + 1))

    @property
    def K(self) -> np.ndarray:
        """Block diagonal: the torsion modes' identity, the slopes' bidiagonal EI/h rows [N m]."""
        nt, N = len(self.torsion.states), self.stations
        h = self.length / N
        K = np.zeros((nt + N, nt + N))
        K[:nt, :nt] = self.torsion.K
        for e in range(N):
            K[nt + e, nt + e] = self.ei[e] / h
            if e > 0:
                K[nt + e, nt + e - 1] = -self.ei[e] / h
        return K

    def fields(self, s: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rows of ``w`` (zeros: not represented), ``w'`` (linear between nodal slopes) and ``theta``."""
        sv = np.atleast_1d(np.asarray(s, dtype=float))
        N = self.stations
        h = self.length / N
        _, _, th_t = self.torsion.fields(sv)
        e = np.clip(np.floor(sv / h).astype(int), 0, N - 1)
        xi = sv / h - e
        wp = np.zeros((sv.shape[0], N))
        r = np.arange(sv.shape[0])
        left = e - 1  # slope state of node e (node 0 is clamped: no state)
        ok = left >= 0
        wp[r[ok], left[ok]] = 1 - xi[ok]
        wp[r, e] += xi
        zeros = np.zeros((sv.shape[0], N))
        return (np.concatenate([np.zeros_like(th_t), zeros], axis=1), np.concatenate([np.zeros_like(th_t), wp], axis=1),
                np.concatenate([th_t, zeros], axis=1))

    def force_rows(self, s: ArrayLike) -> np.ndarray:
        """Generalised force on each state per unit upward point force at ``s``: the bending moment it puts
        at each element's midpoint, max(s - s_mid, 0), on the slope rows; 0 on the torsion rows. (np, n)"""
        sv = np.atleast_1d(np.asarray(s, dtype=float))
        nt = len(self.torsion.states)
        mid = 0.5 * (self.nodes[:-1] + self.nodes[1:])
        return np.concatenate([np.zeros((sv.shape[0], nt)), np.maximum(sv[:, None] - mid[None, :], 0.0)], axis=1)


def slope_beam(length: float, stations: int, ei: ArrayLike, gj: ArrayLike,
               root_torsion_spring: float = math.inf) -> SlopeBeam:
    """Torsion (modal, :func:`modal_beam`) with bending by nodal slopes (:class:`SlopeBeam`); EI finite."""
    ei_e = _per_element("ei", ei, stations)
    if not np.all(np.isfinite(ei_e)):
        raise ValueError("slope_beam needs a finite EI (use assemble_beam for a wing rigid in bending)")
    return SlopeBeam(torsion=modal_beam(assemble_beam(length, stations, math.inf, gj, root_torsion_spring)), ei=ei_e)
