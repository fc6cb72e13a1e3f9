"""NACA 4-digit section geometry for the panel and NeuralFoil providers.

Coordinates are in chords (``x`` from the leading edge aft, ``y`` up). Stations use cosine (full
Glauert) spacing, ``x = (1 - cos phi) / 2``, split at the hinges so that a deflected surface ends
exactly at a node (:func:`cosine_stations`). Nodes run clockwise, as the Hess-Smith
method expects: from the trailing edge along the lower surface to the leading edge and back along the
upper surface.

The thickness distribution is Abbott & von Doenhoff's, Eq. (6.2):
``y_t = 5 t (0.2969 sqrt(x) - 0.1260 x - 0.3516 x^2 + 0.2843 x^3 + a4 x^4)`` with ``a4 = -0.1015``
(``trailing_edge="open"``, the published sections; TE thickness 0.021 t, i.e. 0.252 % c for
NACA 0012) or ``a4 = -0.1036`` (``"closed"``, zero TE thickness). Thickness is laid off normal to the
mean line (Abbott & von Doenhoff Sec. 6.4).

References
----------
Abbott & von Doenhoff, *Theory of Wing Sections* (1959), Sec. 6.4.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from ..options import TRAILING_EDGES, TrailingEdge

__all__ = ["Naca4", "parse_naca4", "check_panels", "cosine_stations", "SectionNodes", "section_nodes", "MIN_PANELS", "MAX_PANELS"]

MIN_PANELS = 20
#: Upper bound applied by ``go.derivatives`` and the problem file's ``[aero] panels`` (dense N x N
#: influence matrices: 2000 panels is ~100 MB per matrix; far more exhausts memory).
MAX_PANELS = 2000
_A4 = {"open": -0.1015, "closed": -0.1036}


@dataclass(frozen=True)
class Naca4:
    """A NACA 4-digit section.

    Parameters
    ----------
    max_camber : float
        Maximum camber ``m`` [chords], ``0 <= m < 0.1``.
    camber_position : float
        Chordwise position of the maximum camber ``p`` [chords]; ignored when ``m = 0``.
    thickness : float
        Maximum thickness ``t`` [chords], ``0 < t <= 0.4``.
    """

    max_camber: float
    camber_position: float
    thickness: float

    def __post_init__(self) -> None:
        if not (0.0 <= self.max_camber < 0.1):
            raise ValueError(f"max_camber must be in [0, 0.1), got {self.max_camber!r}")
        if self.max_camber > 0 and not (0.0 < self.camber_position < 1.0):
            raise ValueError(f"camber_position must be in (0, 1), got {self.camber_position!r}")
        if not (0.0 < self.thickness <= 0.4):
            raise ValueError(f"thickness must be in (0, 0.4], got {self.thickness!r}")

    def half_thickness(self, x: np.ndarray, trailing_edge: TrailingEdge = "closed") -> np.ndarray:
        """Half thickness ``y_t`` at stations ``x`` [chords]."""
        x = np.asarray(x, dtype=float)
        a4 = _A4[trailing_edge]
        return 5.0 * self.thickness * (
            0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x**2 + 0.2843 * x**3 + a4 * x**4
        )

    def camber(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean-line ordinate and slope ``(y_c, dy_c/dx)`` at stations ``x`` [chords, -]."""
        x = np.asarray(x, dtype=float)
        m, p = self.max_camber, self.camber_position
        if m == 0.0:
            return np.zeros_like(x), np.zeros_like(x)
        fore = x < p
        yc = np.where(fore, m / p**2 * (2 * p * x - x**2), m / (1 - p) ** 2 * (1 - 2 * p + 2 * p * x - x**2))
        dyc = np.where(fore, 2 * m / p**2 * (p - x), 2 * m / (1 - p) ** 2 * (p - x))
        return yc, dyc


def parse_naca4(airfoil: str | Naca4) -> Naca4:
    """Parse ``"naca2412"`` / ``"NACA 0012"`` / ``"0012"`` into a :class:`Naca4`.

    Raises
    ------
    ValueError
        If the code is not a NACA 4-digit designation (the message names it).
    """
    if isinstance(airfoil, Naca4):
        return airfoil
    match = re.fullmatch(r"\s*(?:naca)?\s*(\d)(\d)(\d\d)\s*", str(airfoil), flags=re.IGNORECASE)
    if match is None:
        raise ValueError(
            f"unknown airfoil {airfoil!r}: expected a NACA 4-digit code such as 'naca0012' or 'naca2412'"
        )
    m, p, t = int(match.group(1)), int(match.group(2)), int(match.group(3))
    if t == 0:
        raise ValueError(f"unknown airfoil {airfoil!r}: thickness digits must not be 00")
    if m > 0 and p == 0:
        raise ValueError(f"unknown airfoil {airfoil!r}: a cambered section needs a camber position digit 1-9")
    return Naca4(m / 100.0, p / 10.0, t / 100.0)


def check_panels(panels: object, maximum: int | None = None) -> int:
    """``panels`` as an int if it is an even integer >= MIN_PANELS (and <= ``maximum``), else ValueError."""
    ok = isinstance(panels, (int, np.integer)) and not isinstance(panels, bool)
    if not ok or panels < MIN_PANELS or panels % 2 or (maximum is not None and panels > maximum):  # type: ignore
        bound = f" and <= {maximum}" if maximum is not None else ""
        raise ValueError(f"panels must be an even integer >= {MIN_PANELS}{bound}, got {panels!r}")
    return int(panels)  # type: ignore[call-overload]


def cosine_stations(n_intervals: int, breaks: tuple[float, ...] = ()) -> np.ndarray:
    """Cosine-spaced stations on [0, 1] that include every ``breaks`` point (the hinges).

    The Glauert angle ``phi`` (``x = (1 - cos phi) / 2``) is split at the breaks and each piece gets
    a share of the intervals proportional to its length in ``phi``, spaced uniformly in ``phi``. The
    spacing therefore stays smooth across a hinge (the ratio of neighbouring intervals is
    ``1 + O(1/n)``), which keeps the panel method's convergence with panel count regular.

    Parameters
    ----------
    n_intervals : int
        Number of intervals (stations minus one).
    breaks : tuple of float
        Chordwise positions [chords] that must be stations, each in (0, 1).

    Returns
    -------
    numpy.ndarray
        Increasing stations, ``x[0] = 0`` and ``x[-1] = 1``.
    """
    cuts = sorted({math.acos(1.0 - 2.0 * float(b)) for b in breaks})
    edges = [0.0, *cuts, math.pi]
    widths = np.diff(edges)
    if np.any(widths <= 0):
        raise ValueError(f"hinges {breaks} must lie strictly inside (0, 1) and differ")
    counts = np.maximum(1, np.round(n_intervals * widths / math.pi)).astype(int)
    counts[np.argmax(counts)] += n_intervals - counts.sum()
    if np.any(counts < 2):
        raise ValueError(f"too few panels to place at least two on each side of the hinges {breaks}")
    pieces = [np.linspace(a, b, k + 1)[:-1] for a, b, k in zip(edges[:-1], edges[1:], counts)]
    phi = np.concatenate([*pieces, [math.pi]])
    x = 0.5 * (1.0 - np.cos(phi))
    for k, b in zip(np.cumsum(counts)[:-1], sorted(float(b) for b in set(breaks))):
        x[k] = b  # exactly, so that station comparisons with the hinge are exact
    return x


@dataclass(frozen=True)
class SectionNodes:
    """Panel nodes of a section, clockwise from the trailing edge (lower surface first).

    Attributes
    ----------
    x, y : numpy.ndarray
        Node coordinates [chords], ``panels + 1`` of them.
    station : numpy.ndarray
        Mean-line station ``x`` [chords] each node was laid off from (decides which surface a
        node belongs to).
    hinge_points : dict
        ``{"te": (x, y), "le": (x, y)}`` hinge positions on the mean line [chords].
    """

    x: np.ndarray
    y: np.ndarray
    station: np.ndarray
    hinge_points: dict[str, tuple[float, float]]


def section_nodes(
    airfoil: str | Naca4,
    panels: int,
    trailing_edge: TrailingEdge = "closed",
    le_hinge: float | None = None,
    te_hinge: float | None = None,
) -> SectionNodes:
    """Nodes of a NACA 4-digit section for a panel method.

    Parameters
    ----------
    airfoil : str or Naca4
        NACA 4-digit code (``"naca0012"``) or section.
    panels : int
        Number of panels, even, at least ``MIN_PANELS``.
    trailing_edge : {"closed", "open"}
        Zero-thickness (``a4 = -0.1036``) or the published finite-thickness trailing edge.
    le_hinge, te_hinge : float, optional
        Hinge stations [chords] to place exactly on nodes.

    Returns
    -------
    SectionNodes
    """
    section = parse_naca4(airfoil)
    if trailing_edge not in TRAILING_EDGES:
        raise ValueError(f"trailing_edge must be one of {TRAILING_EDGES}, got {trailing_edge!r}")
    check_panels(panels)
    breaks = tuple(h for h in (le_hinge, te_hinge) if h is not None)
    xs = cosine_stations(panels // 2, breaks)
    yt = section.half_thickness(xs, trailing_edge)
    yc, dyc = section.camber(xs)
    th = np.arctan(dyc)
    xu, yu = xs - yt * np.sin(th), yc + yt * np.cos(th)
    xl, yl = xs + yt * np.sin(th), yc - yt * np.cos(th)
    x = np.concatenate([xl[::-1], xu[1:]])
    y = np.concatenate([yl[::-1], yu[1:]])
    station = np.concatenate([xs[::-1], xs[1:]])
    hinges: dict[str, tuple[float, float]] = {}
    for name, h in (("le", le_hinge), ("te", te_hinge)):
        if h is not None:
            hinges[name] = (float(h), float(section.camber(np.array([h]))[0][0]))
    return SectionNodes(x=x, y=y, station=station, hinge_points=hinges)
