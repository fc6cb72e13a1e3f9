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

import numpy as np
from scipy import sparse

from ..options import Backend

__all__ = ["BlockLP", "LPSolution", "solve_block_lp", "Backend", "LPSolverError", "STATUS_MAP", "package_status", "block_diag"]

#: Clarabel tolerances: tight enough that the certification (1e-7) and the HiGHS agreement (1e-6)
#: hold with margin; the LPs are tiny and well scaled (every limit row's bound is 1). 1e-10 makes
#: the tie-break stage (a thin slab around the optimum) stop at "AlmostSolved".
_TOL = 1e-9


#: the one translation of solver words into the package's vocabulary (a solver's own status name never
#: reaches a user's table): ``optimal``, ``optimal-inaccurate`` (accepted only where certification
#: passes), ``infeasible``, ``unbounded``, ``solver-failed``
STATUS_MAP: dict[str, str] = {
    # Clarabel
    "Solved": "optimal", "AlmostSolved": "optimal-inaccurate",
    "PrimalInfeasible": "infeasible", "AlmostPrimalInfeasible": "infeasible",
    "DualInfeasible": "unbounded", "AlmostDualInfeasible": "unbounded",
    "MaxIterations": "solver-failed", "MaxTime": "solver-failed", "NumericalError": "solver-failed",
    "InsufficientProgress": "solver-failed", "CallbackTerminated": "solver-failed", "Unsolved": "solver-failed",
    # cvxpy
    "optimal": "optimal", "optimal_inaccurate": "optimal-inaccurate", "infeasible": "infeasible",
    "infeasible_inaccurate": "infeasible", "unbounded": "unbounded", "unbounded_inaccurate": "unbounded",
    # IPOPT (casadi's return_status)
    "Solve_Succeeded": "optimal", "Solved_To_Acceptable_Level": "optimal-inaccurate",
    "Infeasible_Problem_Detected": "infeasible", "Maximum_Iterations_Exceeded": "solver-failed",
    "Maximum_CpuTime_Exceeded": "solver-failed", "Restoration_Failed": "solver-failed",
    "Error_In_Step_Computation": "solver-failed", "Not_Enough_Degrees_Of_Freedom": "solver-failed",
    "Invalid_Number_Detected": "solver-failed", "Diverging_Iterates": "unbounded",
    "User_Requested_Stop": "solver-failed", "Search_Direction_Becomes_Too_Small": "optimal-inaccurate",
    "Feasible_Point_Found": "optimal-inaccurate",
}


def package_status(solver_word: str) -> str:
    """A solver's status word in the package's vocabulary (:data:`STATUS_MAP`; unknown words: ``solver-failed``)."""
    return STATUS_MAP.get(solver_word, "solver-failed")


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
    status : "solved" | "almost" | "infeasible"   ("almost": the solver's reduced-accuracy stop; the
                                   caller accepts its points only where certification passes)
    x : ndarray (n, nv)            NaN when infeasible
    z : ndarray (n, mi)            inequality duals (>= 0)
    zc : ndarray (mc,)             coupling duals
    iterations : int
    solve_time : float             solver time [s]
    solver_status : str            the status in the package's vocabulary (:data:`STATUS_MAP`)
    """

    status: str
    x: np.ndarray
    z: np.ndarray
    zc: np.ndarray
    iterations: int
    solve_time: float
    solver_status: str


def block_diag(m: np.ndarray) -> sparse.csc_matrix:
    """Sparse block-diagonal matrix of the stacked blocks ``m`` (n, rows, cols)."""
    n, r, c = m.shape
    rows = np.broadcast_to((np.arange(n)[:, None, None] * r + np.arange(r)[None, :, None]), m.shape)
    cols = np.broadcast_to((np.arange(n)[:, None, None] * c + np.arange(c)[None, None, :]), m.shape)
    keep = m != 0.0
    return sparse.csc_matrix((m[keep], (rows[keep], cols[keep])), shape=(n * r, n * c))


def _assemble(lp: BlockLP) -> tuple[sparse.csc_matrix, np.ndarray, np.ndarray, int, int]:
    n, nv, mi, me = lp.shape
    blocks = [block_diag(lp.E)] if me else []
    blocks.append(block_diag(lp.G))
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


def solve_block_lp(lp: BlockLP, backend: Backend = "clarabel", retry_almost: bool = False) -> LPSolution:
    """Solve a batch of LPs in one call.

    Returns ``status="infeasible"`` on a primal-infeasibility certificate; raises
    :class:`LPSolverError` on any other failure (iteration limit, numerical error). ``retry_almost``
    (Clarabel): a reduced-accuracy stop is solved once more with equilibration and iterative refinement
    (the guarded stage 2 of :mod:`gearing_opt.optimise.guard`, whose floors leave a slab ~1e-7 wide).
    """
    if backend == "clarabel":
        sol = _solve_clarabel(lp)
        if retry_almost and sol.status == "almost":
            try:
                again = _clarabel_once(lp, careful=True)
            except LPSolverError:
                return sol
            if again.status == "solved":
                return again
        return sol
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
    """Clarabel on the assembled LP; on a stall (InsufficientProgress, NumericalError, ...) once more with
    Clarabel's own equilibration and iterative refinement (rows whose bounds span many decades, e.g. a
    torque limit of 1e-12 N m next to O(1) rows, need them)."""
    try:
        return _clarabel_once(lp, careful=False)
    except LPSolverError:
        return _clarabel_once(lp, careful=True)


def _clarabel_once(lp: BlockLP, careful: bool) -> LPSolution:
    import clarabel

    a, b, q, n_eq, n_in = _assemble(lp)
    nvar = q.shape[0]
    col = np.ones(nvar)
    if careful:
        # column scaling x = D y (D = 1 / the column's largest |coefficient|): rows normalised by a tiny
        # bound (a 1e-12 N m torque limit) give columns of 1e12 that Clarabel's own equilibration (bounded
        # to 1e4) cannot undo; the objective is renormalised to a largest |c| of 1 (duals scale with it)
        big = np.asarray(abs(a).max(axis=0).todense()).ravel()
        col = np.where(big > 0, 1.0 / np.where(big > 0, big, 1.0), 1.0)
        a = (a @ sparse.diags(col)).tocsc()
        q = q * col
    qs = float(np.max(np.abs(q))) if careful and q.size and np.max(np.abs(q)) > 0 else 1.0
    q = q / qs
    p = sparse.csc_matrix((nvar, nvar))
    cones = ([clarabel.ZeroConeT(n_eq)] if n_eq else []) + [clarabel.NonnegativeConeT(n_in)]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = _TOL
    settings.tol_gap_rel = _TOL
    settings.tol_feas = _TOL
    # rows arrive normalised, so equilibration buys nothing; iterative refinement costs ~40 % of the
    # time and changes the optimum by < 1e-11 relative on these LPs (measured, benchmarks/bench_convex.py)
    settings.equilibrate_enable = careful
    settings.iterative_refinement_enable = careful
    if hasattr(settings, "max_threads"):  # clarabel >= 0.10
        settings.max_threads = 1
    t0 = time.perf_counter()
    sol = clarabel.DefaultSolver(p, q, a, b, cones, settings).solve()
    t = time.perf_counter() - t0
    word = package_status(str(sol.status).split(".")[-1])
    x = np.asarray(sol.x) * col
    if word in ("optimal", "optimal-inaccurate") and np.all(np.isfinite(x)):
        return _split(lp, np.asarray(sol.z) * qs, x, "solved" if word == "optimal" else "almost", sol.iterations,
                      t, word)
    if word == "infeasible":
        nanx = np.full(nvar, np.nan)
        return _split(lp, np.zeros(a.shape[0]), nanx, "infeasible", sol.iterations, t, word)
    raise LPSolverError(f"the LP solver stopped without an answer ({word}) after {sol.iterations} iterations")


def _solve_cvxpy(lp: BlockLP) -> LPSolution:
    import cvxpy as cp

    n, nv, mi, me = lp.shape
    x = cp.Variable(n * nv)
    g = block_diag(lp.G)
    cons = [g @ x <= lp.h.ravel()]
    if me:
        cons.append(block_diag(lp.E) @ x == lp.f.ravel())
    if lp.coupling is not None:
        cons.append(sparse.csc_matrix(lp.coupling[0]) @ x <= np.asarray(lp.coupling[1], float))
    prob = cp.Problem(cp.Minimize(lp.c.ravel() @ x), cons)
    t0 = time.perf_counter()
    prob.solve(solver=cp.CLARABEL, tol_gap_abs=_TOL, tol_gap_rel=_TOL, tol_feas=_TOL)
    t = time.perf_counter() - t0
    if prob.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        return LPSolution(status="infeasible", x=np.full((n, nv), np.nan), z=np.zeros((n, mi)),
                          zc=np.zeros(0 if lp.coupling is None else lp.coupling[0].shape[0]),
                          iterations=prob.solver_stats.num_iters or 0, solve_time=t,
                          solver_status=package_status(prob.status))
    if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        raise LPSolverError(f"the LP solver stopped without an answer ({package_status(prob.status)})")
    zc = np.asarray(cons[-1].dual_value) if lp.coupling is not None else np.zeros(0)
    return LPSolution(status="solved" if prob.status == cp.OPTIMAL else "almost", x=np.asarray(x.value).reshape(n, nv),
                      z=np.asarray(cons[0].dual_value).reshape(n, mi), zc=zc,
                      iterations=prob.solver_stats.num_iters or 0, solve_time=t,
                      solver_status=package_status(prob.status))
