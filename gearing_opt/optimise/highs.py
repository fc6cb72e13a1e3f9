"""One LP kept in HiGHS (highspy) between objectives: ``min c @ x`` s.t. ``A x <= b``, ``Aeq x = beq``, ``x`` free.

The rows are passed once; each further objective is a change of the costs, solved from the last optimal basis
(which stays primal feasible) by the primal simplex; a re-solve that stops short of optimal is retried from
scratch with the dual simplex. ``scipy.optimize.linprog(method="highs")`` (the same solver) builds, presolves and
solves the model from scratch on every call: on the range LPs of :mod:`.tie_break` (2,200 rows, 12 objectives on
one set of rows) that is 6-10 ms a call, against about 0.6 ms for a re-solve here. highspy is HiGHS' own Python
interface (a core dependency); it is imported on first use only.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

__all__ = ["KeptLP"]


class KeptLP:
    """The rows ``A x <= b`` and ``Aeq x = beq`` (sparse; ``Aeq`` may have no rows) on free variables, in one
    ``highspy.Highs`` model; :meth:`minimise` solves it for an objective. Feasibility tolerances ``tol``."""

    def __init__(self, A: sparse.spmatrix, b: np.ndarray, Aeq: sparse.spmatrix, beq: np.ndarray, tol: float
                 ) -> None:
        import highspy

        self._hs = highspy
        rows = sparse.vstack([A, Aeq], format="csc") if Aeq.shape[0] else sparse.csc_matrix(A)
        n = rows.shape[1]
        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = n, rows.shape[0]
        lp.col_cost_ = np.zeros(n)
        lp.col_lower_, lp.col_upper_ = np.full(n, -highspy.kHighsInf), np.full(n, highspy.kHighsInf)
        beq = np.asarray(beq, dtype=float)
        lp.row_lower_ = np.r_[np.full(A.shape[0], -highspy.kHighsInf), beq]
        lp.row_upper_ = np.r_[np.asarray(b, dtype=float), beq]
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_, lp.a_matrix_.index_ = rows.indptr, rows.indices
        lp.a_matrix_.value_ = rows.data
        h = highspy.Highs()  # type: ignore[no-untyped-call]
        h.setOptionValue("output_flag", False)
        h.setOptionValue("primal_feasibility_tolerance", tol)
        h.setOptionValue("dual_feasibility_tolerance", tol)
        h.passModel(lp)
        self._h, self._n = h, n

    def add_rows(self, A: sparse.spmatrix, b: np.ndarray) -> None:
        """Append the rows ``A x <= b`` (on the same variables); the last basis stays a starting point."""
        a = sparse.csr_matrix(A)
        self._h.addRows(a.shape[0], np.full(a.shape[0], -self._hs.kHighsInf), np.asarray(b, dtype=float), a.nnz,
                        a.indptr[:-1].astype(np.int32), a.indices.astype(np.int32), a.data)

    def minimise(self, c: np.ndarray) -> tuple[np.ndarray | None, int]:
        """(x, simplex iterations of this solve); x None unless HiGHS reports the model optimal."""
        h = self._h
        h.changeColsCost(self._n, np.arange(self._n, dtype=np.int32), np.asarray(c, dtype=float))
        h.run()
        iters = int(h.getInfo().simplex_iteration_count)  # this run's
        if h.getModelStatus() != self._hs.HighsModelStatus.kOptimal:  # a warm start can stop short (kUnknown:
            h.clearSolver()  # primal infeasibilities above the tolerance): once more from scratch, dual simplex
            h.setOptionValue("simplex_strategy", 1)
            h.run()
            iters += int(h.getInfo().simplex_iteration_count)
        h.setOptionValue("simplex_strategy", 4)  # later objectives: the primal simplex from this basis
        if h.getModelStatus() != self._hs.HighsModelStatus.kOptimal:
            return None, iters
        return np.array(h.getSolution().col_value), iters
