"""Is a linear objective bounded on symmetric limits? The n-dimensional recession test.

At one dynamic pressure the feasible set of the commands ``u`` (m of them) is

    P = { u : |r_k . u| <= b_k for every limit k,  e_j . u = f_j for every held output j }.

Its recession cone is ``{d : r_k . d = 0, e_j . d = 0}``, the null space ``N`` of the stacked rows (a
two-sided bound admits no one-sided direction). So, where ``P`` is not empty, ``max c . u`` over ``P``
is finite exactly when ``c`` is orthogonal to ``N``, i.e. ``c`` lies in the row space of the limits and
equalities: a rank test, by the singular value decomposition of the normalised rows. When it is
not, the projection of ``c`` on ``N`` is a direction along which every limit stays fixed and the
objective grows without bound. It generalised the former 2-D test of ``optimise/bounded.py`` (now
:mod:`gearing_opt.system.bounded`, which the problem loader calls).

Exact in exact arithmetic; numerically the rank uses a relative singular-value threshold (1e-9 of
the largest, on rows of unit norm) and the objective's projection a relative threshold (1e-9 of
``|c|``), as the former 2-D test did.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Recession", "recession", "clearly_full_rank", "RANK_RTOL"]

#: relative thresholds of the rank and of the objective's projection on the null space
RANK_RTOL = 1e-9


def clearly_full_rank(rows: np.ndarray) -> np.ndarray:
    """(n,) bool: rows (n, k, m) whose singular values are all above 1e-3 of the largest (a cheap screen by
    the eigenvalues of the m x m Gram matrix; False means "not clearly", not "rank deficient")."""
    n, k, m = rows.shape
    if k < m:
        return np.zeros(n, dtype=bool)
    gram = np.swapaxes(rows, 1, 2) @ rows
    w = np.linalg.eigvalsh(gram)
    return w[:, 0] > 1e-6 * np.maximum(w[:, -1], 1e-300)


@dataclass(frozen=True, eq=False)  # holds arrays: identity equality, hashable
class Recession:
    """Result of :func:`recession` at n points.

    Attributes
    ----------
    unbounded : ndarray (n,) bool    the objective has no finite maximum (where the set is not empty)
    direction : ndarray (n, m)       unit direction of unbounded growth (rows . d = 0, c . d > 0); 0 where bounded
    rank : ndarray (n,) int          rank of the stacked rows
    """

    unbounded: np.ndarray
    direction: np.ndarray
    rank: np.ndarray


def recession(rows: np.ndarray, objective: np.ndarray, equalities: np.ndarray | None = None,
              rtol: float = RANK_RTOL) -> Recession:
    """The recession test at each of n points.

    Parameters
    ----------
    rows : ndarray (n, k, m)          limit rows (any scale; each is normalised; both signs may repeat)
    objective : ndarray (n, m)        the maximised map c
    equalities : ndarray (n, e, m)    rows of held outputs, optional
    rtol : float                      relative thresholds (module docstring)
    """
    n, _, m = rows.shape
    stack = rows if equalities is None else np.concatenate([rows, equalities], axis=1)
    if stack.shape[1] == 0:  # no rows: every direction recedes
        cn = np.linalg.norm(objective, axis=1)
        unb = cn > 0
        return Recession(unbounded=unb, direction=np.where(unb[:, None], objective / np.where(unb, cn, 1.0)[:, None],
                                                           0.0), rank=np.zeros(n, dtype=int))
    norm = np.linalg.norm(stack, axis=2, keepdims=True)
    big = np.max(norm, axis=1, keepdims=True)
    keep = norm > 1e-14 * np.where(big > 0, big, 1.0)
    unit = np.where(keep, stack / np.where(norm > 0, norm, 1.0), 0.0)
    easy = clearly_full_rank(unit)  # rank m: bounded, no SVD needed
    unbounded = np.zeros(n, dtype=bool)
    direction = np.zeros((n, m))
    rank = np.full(n, m)
    hard = np.flatnonzero(~easy)
    if hard.size:
        unb, dirs, rk = _svd_test(unit[hard], objective[hard], rtol)
        unbounded[hard], direction[hard], rank[hard] = unb, dirs, rk
    return Recession(unbounded=unbounded, direction=direction, rank=rank)


def _svd_test(unit: np.ndarray, objective: np.ndarray, rtol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The exact test on unit rows: (unbounded, direction, rank)."""
    n, _, m = unit.shape
    _, s, vt = np.linalg.svd(unit, full_matrices=True)
    smax = s[:, :1]
    nonzero = np.zeros((n, m), dtype=bool)
    nonzero[:, : s.shape[1]] = s > rtol * np.maximum(smax, 1e-300)
    nonzero &= smax > 0
    rank = nonzero.sum(axis=1)
    coef = np.einsum("njm,nm->nj", vt, objective)
    proj = np.einsum("nj,njm->nm", np.where(nonzero, 0.0, coef), vt)
    pn = np.linalg.norm(proj, axis=1)
    cn = np.linalg.norm(objective, axis=1)
    unbounded = pn > rtol * np.maximum(cn, 1e-300)
    direction = np.where(unbounded[:, None], proj / np.where(pn > 0, pn, 1.0)[:, None], 0.0)
    return unbounded, direction, rank
