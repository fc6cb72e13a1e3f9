"""Certification of optimiser output, and the feasibility screen of the held-TE objectives.

:func:`certify` re-evaluates returned commands with the model layer and raises
:class:`CertificationError` unless every limit holds to :data:`~gearing_opt.optimise.limits.CHECK_TOL`
(relative to its bound). :func:`held_te_screen` decides, before any solve, which points of a
held-TE objective (max-control-power, min-effort) are feasible at all, and names the limits
that conflict where one is not: with actual beta fixed, the commands are an affine function of
the actual LE deflection g, ``u = U_b b + U_g g``, so each limit is an interval of g and the point
is feasible iff the intervals intersect. The two limits whose intervals are disjoint (or the one
limit that the held TE alone violates, e.g. a torque limit below the held TE's hinge moment) are
the conflict.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..model.equilibrium import SectionModel, system_matrices
from .limits import CHECK_TOL, LimitRow, check_limits

if TYPE_CHECKING:
    from collections.abc import Sequence

    from ..model.response import StaticResponse
    from ..spec import Problem
    from ..system.limits import OutputLimit
    from ..system.linear import LinearAeroelasticSystem

__all__ = ["CertificationError", "certify", "certify_outputs", "HeldScreen", "held_te_screen", "held_te_basis"]


class CertificationError(RuntimeError):
    """A returned point violates a limit (a solver failure, never silently passed on)."""


def certify_outputs(system: "LinearAeroelasticSystem", q: np.ndarray, y: np.ndarray,
                    limits: "Sequence[OutputLimit]", what: str = "the LP's point") -> None:
    """Raise :class:`CertificationError` where an output ``y`` (n, p) of ``system`` at pressures ``q`` [Pa]
    breaks its limit by more than :data:`CHECK_TOL` (relative); ``what`` names the point in the message."""
    for lim in limits:
        v = np.abs(y[:, system.find_output(lim.output)])
        bad = np.flatnonzero(v > lim.bound * (1.0 + CHECK_TOL))
        if bad.size:
            i = bad[0]
            raise CertificationError(f"{what} at q = {q[i]:.6g} Pa violates the limit on {lim.output!r}: "
                                     f"|y| = {v[i]:.9g} > {lim.bound:.9g} (relative tolerance {CHECK_TOL:g})")


def certify(problem: "Problem", resp: "StaticResponse", label: str = "", tol: float = CHECK_TOL) -> None:
    """Raise :class:`CertificationError` if any limit is violated at any (non-NaN) point of ``resp``."""
    bad = check_limits(problem, resp, tol)
    for i, names in enumerate(bad):
        if names:
            raise CertificationError(
                f"{problem.name}: the solver's point at lambda = {float(np.atleast_1d(resp.lam)[i]):.6g}"
                f"{' (' + label + ')' if label else ''} violates {', '.join(names)} by more than {tol:g} "
                "(relative); not reported")


def held_te_basis(m: SectionModel, lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``U_b, U_g`` (n, 2): commands per unit actual beta and per unit actual gamma [rad/rad].

    With (beta, gamma) actual fixed, the pitch row of ``A x = B u`` gives alpha and the two
    actuator rows give the commands (``B`` is the identity there), as in
    :func:`gearing_opt.model.response.commands_for_gearing`.
    """
    a, _ = system_matrices(m, lam)
    xb = np.stack([-a[:, 0, 1] / a[:, 0, 0], np.ones_like(lam), np.zeros_like(lam)], axis=-1)
    xg = np.stack([-a[:, 0, 2] / a[:, 0, 0], np.zeros_like(lam), np.ones_like(lam)], axis=-1)
    ub = np.einsum("nij,nj->ni", a[:, 1:3, :], xb)
    ug = np.einsum("nij,nj->ni", a[:, 1:3, :], xg)
    return ub, ug


@dataclass(frozen=True)
class HeldScreen:
    """Feasible range of the actual LE deflection g [rad] at each point, TE held.

    Attributes
    ----------
    lo, hi : ndarray (n,)        [rad]; lo > hi where infeasible
    feasible : ndarray (n,) bool
    conflicts : list[list[str]]  limit names in conflict where infeasible, else []
    """

    lo: np.ndarray
    hi: np.ndarray
    feasible: np.ndarray
    conflicts: list[list[str]]


def held_te_screen(m: SectionModel, lam: np.ndarray, rows: list[LimitRow], b_held: float) -> HeldScreen:
    """Which points admit any command with actual beta = ``b_held`` [rad] inside every limit."""
    n = lam.shape[0]
    ub, ug = held_te_basis(m, lam)
    lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
    name_lo, name_hi = [""] * n, [""] * n
    alone: list[list[str]] = [[] for _ in range(n)]
    for row in rows:
        p = np.einsum("ni,ni->n", row.coef, ub) * b_held
        s = np.einsum("ni,ni->n", row.coef, ug)
        flat = np.abs(s) * row.bound <= 1e-14 * np.maximum(np.abs(p), row.bound)
        with np.errstate(divide="ignore", invalid="ignore"):
            a1, a2 = (-row.bound - p) / s, (row.bound - p) / s
        rlo, rhi = np.minimum(a1, a2), np.maximum(a1, a2)
        for i in range(n):
            if flat[i]:
                if abs(p[i]) > row.bound[i] * (1 + CHECK_TOL):
                    alone[i].append(row.name)
                continue
            if rlo[i] > lo[i]:
                lo[i], name_lo[i] = rlo[i], row.name
            if rhi[i] < hi[i]:
                hi[i], name_hi[i] = rhi[i], row.name
    conflicts: list[list[str]] = []
    feasible = np.ones(n, dtype=bool)
    for i in range(n):
        tol = CHECK_TOL * max(1.0, abs(lo[i]) if np.isfinite(lo[i]) else 1.0) * 1e-3
        if alone[i]:
            feasible[i] = False
            conflicts.append(sorted(set(alone[i]), key=alone[i].index))
        elif lo[i] > hi[i] + tol:
            feasible[i] = False
            conflicts.append(sorted({name_lo[i], name_hi[i]}))
        else:
            conflicts.append([])
    return HeldScreen(lo=lo, hi=hi, feasible=feasible, conflicts=conflicts)
