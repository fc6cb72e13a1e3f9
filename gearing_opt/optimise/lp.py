"""A batch of small linear programs, one per schedule point, solved as one sparse LP by Clarabel.

The points of a schedule are independent (unless a rate limit couples neighbours), so the batch
is block-diagonal: each point ``k`` has the same number of variables ``nv``, inequality rows ``mi``
and equality rows ``me``, and only the numbers differ. :func:`solve_block_lp` builds the sparse
matrix from the stacked dense blocks in one vectorised step (no per-point Python work) and makes
a single Clarabel call; ``backend="cvxpy"`` solves the same data through cvxpy (Clarabel again),
the modelling path kept as a cross-check and for the benchmark.

Form (per point ``k``; all points together, plus optional coupling rows ``C x <= d``)::

    minimise    c[k] @ x[k]
    subject to  G[k] x[k] <= h[k],   E[k] x[k] = f[k]

Duals: ``z`` (inequalities, >= 0) are the sensitivities ``-d(optimum)/dh`` of the minimum.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import sparse

__all__ = ["BlockLP", "LPSolution", "solve_block_lp", "Backend", "LPSolverError"]

Backend = Literal["clarabel", "cvxpy"]

#: Clarabel tolerances: tight enough that the certification (1e-7) and the HiGHS agreement (1e-6)
#: hold with margin; the LPs are tiny and well scaled (every limit row's bound is 1). 1e-10 makes
#: the tie-break stage (a thin slab around the optimum) stop at "AlmostSolved".
_TOL = 1e-9


class LPSolverError(RuntimeError):
    """The solver stopped without a usable answer (not an infeasibility certificate)."""


@dataclass(frozen=True)
class BlockLP:
    """Stacked per-point LP data (see the module docstring).

    Parameters
    ----------
    c : ndarray (n, nv)
    G : ndarray (n, mi, nv)
    h : ndarray (n, mi)
    E : ndarray (n, me, nv)   ``me`` may be 0
    f : ndarray (n, me)
    coupling : (csr matrix (mc, n nv), ndarray (mc,)) or None
        Rows ``C x <= d`` on the flattened variables ``x.ravel()`` (point-major).
    """

    c: np.ndarray
    G: np.ndarray
    h: np.ndarray
    E: np.ndarray
    f: np.ndarray
    coupling: tuple[sparse.spmatrix, np.ndarray] | None = None

    @property
    def shape(self) -> tuple[int, int, int, int]:
        """(n, nv, mi, me)."""
        n, mi, nv = self.G.shape
        return n, nv, mi, self.E.shape[1]


@dataclass(frozen=True)
class LPSolution:
    """Solution of a :class:`BlockLP`.

    Attributes
    ----------
    status : "solved" | "infeasible"
    x : ndarray (n, nv)            NaN when infeasible
    z : ndarray (n, mi)            inequality duals (>= 0)
    zc : ndarray (mc,)             coupling duals
    iterations : int
    solve_time : float             solver time [s]
    solver_status : str            the solver's own status name
    """

    status: str
    x: np.ndarray
    z: np.ndarray
    zc: np.ndarray
    iterations: int
    solve_time: float
    solver_status: str


def _block_diag(m: np.ndarray) -> sparse.csc_matrix:
    """Sparse block-diagonal matrix of the stacked blocks ``m`` (n, rows, cols)."""
    n, r, c = m.shape
    rows = np.broadcast_to((np.arange(n)[:, None, None] * r + np.arange(r)[None, :, None]), m.shape)
    cols = np.broadcast_to((np.arange(n)[:, None, None] * c + np.arange(c)[None, None, :]), m.shape)
    keep = m != 0.0
    return sparse.csc_matrix((m[keep], (rows[keep], cols[keep])), shape=(n * r, n * c))


def _assemble(lp: BlockLP) -> tuple[sparse.csc_matrix, np.ndarray, np.ndarray, int, int]:
    n, nv, mi, me = lp.shape
    blocks = [_block_diag(lp.E)] if me else []
    blocks.append(_block_diag(lp.G))
    rhs = [lp.f.ravel()] if me else []
    rhs.append(lp.h.ravel())
    mc = 0
    if lp.coupling is not None:
        cmat, d = lp.coupling
        blocks.append(sparse.csc_matrix(cmat))
        rhs.append(np.asarray(d, float))
        mc = cmat.shape[0]
    a = sparse.vstack(blocks, format="csc")
    return a, np.concatenate(rhs), lp.c.ravel().astype(float), n * me, n * mi + mc


def solve_block_lp(lp: BlockLP, backend: Backend = "clarabel") -> LPSolution:
    """Solve a batch of LPs in one call.

    Returns ``status="infeasible"`` on a primal-infeasibility certificate; raises
    :class:`LPSolverError` on any other failure (iteration limit, numerical error).
    """
    if backend == "clarabel":
        return _solve_clarabel(lp)
    if backend == "cvxpy":
        return _solve_cvxpy(lp)
    raise ValueError(f"backend must be 'clarabel' or 'cvxpy', got {backend!r}")


def _split(lp: BlockLP, z_all: np.ndarray, x: np.ndarray, status: str, iters: int, t: float,
           solver_status: str) -> LPSolution:
    n, nv, mi, me = lp.shape
    z_in = z_all[n * me:]
    return LPSolution(status=status, x=x.reshape(n, nv), z=z_in[: n * mi].reshape(n, mi), zc=z_in[n * mi:],
                      iterations=iters, solve_time=t, solver_status=solver_status)


def _solve_clarabel(lp: BlockLP) -> LPSolution:
    import clarabel

    a, b, q, n_eq, n_in = _assemble(lp)
    nvar = q.shape[0]
    p = sparse.csc_matrix((nvar, nvar))
    cones = ([clarabel.ZeroConeT(n_eq)] if n_eq else []) + [clarabel.NonnegativeConeT(n_in)]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = _TOL
    settings.tol_gap_rel = _TOL
    settings.tol_feas = _TOL
    # rows arrive normalised, so equilibration buys nothing; iterative refinement costs ~40 % of the
    # time and changes the optimum by < 1e-11 relative on these LPs (measured, benchmarks/bench_convex.py)
    settings.equilibrate_enable = False
    settings.iterative_refinement_enable = False
    settings.max_threads = 1
    t0 = time.perf_counter()
    sol = clarabel.DefaultSolver(p, q, a, b, cones, settings).solve()
    t = time.perf_counter() - t0
    name = str(sol.status).split(".")[-1]
    if sol.status == clarabel.SolverStatus.Solved:
        return _split(lp, np.asarray(sol.z), np.asarray(sol.x), "solved", sol.iterations, t, name)
    if sol.status in (clarabel.SolverStatus.PrimalInfeasible, clarabel.SolverStatus.AlmostPrimalInfeasible):
        nanx = np.full(nvar, np.nan)
        return _split(lp, np.zeros(a.shape[0]), nanx, "infeasible", sol.iterations, t, name)
    raise LPSolverError(f"Clarabel stopped with status {name} after {sol.iterations} iterations")


def _solve_cvxpy(lp: BlockLP) -> LPSolution:
    import cvxpy as cp

    n, nv, mi, me = lp.shape
    x = cp.Variable(n * nv)
    g = _block_diag(lp.G)
    cons = [g @ x <= lp.h.ravel()]
    if me:
        cons.append(_block_diag(lp.E) @ x == lp.f.ravel())
    if lp.coupling is not None:
        cons.append(sparse.csc_matrix(lp.coupling[0]) @ x <= np.asarray(lp.coupling[1], float))
    prob = cp.Problem(cp.Minimize(lp.c.ravel() @ x), cons)
    t0 = time.perf_counter()
    prob.solve(solver=cp.CLARABEL, tol_gap_abs=_TOL, tol_gap_rel=_TOL, tol_feas=_TOL)
    t = time.perf_counter() - t0
    if prob.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        return LPSolution(status="infeasible", x=np.full((n, nv), np.nan), z=np.zeros((n, mi)),
                          zc=np.zeros(0 if lp.coupling is None else lp.coupling[0].shape[0]),
                          iterations=prob.solver_stats.num_iters or 0, solve_time=t, solver_status=prob.status)
    if prob.status != cp.OPTIMAL:
        raise LPSolverError(f"cvxpy/Clarabel stopped with status {prob.status}")
    zc = np.asarray(cons[-1].dual_value) if lp.coupling is not None else np.zeros(0)
    return LPSolution(status="solved", x=np.asarray(x.value).reshape(n, nv),
                      z=np.asarray(cons[0].dual_value).reshape(n, mi), zc=zc,
                      iterations=prob.solver_stats.num_iters or 0, solve_time=t, solver_status=prob.status)
