"""Large sparse LPs over one HiGHS instance (the inner tubes' per-step fits).

:func:`selftrig.optim.solve_lp` takes dense matrices, which is right for the many small LPs
of the online path and the set operations. The LPs of an inner-tube step have thousands of
columns with a few non-zeros each; :class:`SparseLP` passes them to HiGHS in CSC form.
"""

from __future__ import annotations

import highspy
import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from selftrig.optim import _highs
from selftrig.optim.result import Status

__all__ = ["SparseLP"]

#: above this many columns the interior-point method (no crossover) is used: on the inner
#: tube's LPs it is about 3x faster than simplex from a few thousand columns on
IPM_COLUMNS = 6000


class SparseLP:
    """``min c'x`` s.t. ``rl <= A x <= ru``, ``lb <= x <= ub`` with a sparse ``A``.

    Parameters
    ----------
    feasibility_tolerance : float
        HiGHS's primal and dual feasibility tolerances for every solve of this instance.
        Callers that certify the solution afterwards (as the inner tubes do) may use any
        value; the tolerance only decides how close to feasible the returned point is.

    Notes
    -----
    One HiGHS instance per object (not thread-safe); every option is re-applied before
    every solve (:class:`selftrig.optim._highs.Session`), so no solve inherits another's.
    """

    def __init__(self, feasibility_tolerance: float = 1e-9) -> None:
        self._session = _highs.Session()
        self._session.set("primal_feasibility_tolerance", float(feasibility_tolerance))
        self._session.set("dual_feasibility_tolerance", float(feasibility_tolerance))
        self._session.set("presolve", "on")

    def solve(self, c: NDArray[np.float64], A: sp.spmatrix | sp.sparray,  # noqa: PLR0917 - HiGHS order
              rl: NDArray[np.float64], ru: NDArray[np.float64], lb: NDArray[np.float64],
              ub: NDArray[np.float64]) -> tuple[Status, NDArray[np.float64] | None]:
        """Solve once; return the status and, when optimal, the primal point.

        Parameters
        ----------
        c : ndarray, shape (n,)
            Objective coefficients.
        A : scipy.sparse matrix or array, shape (m, n)
            Constraint matrix (converted to CSC).
        rl, ru : ndarray, shape (m,)
            Row bounds ``rl <= A x <= ru`` (``-inf``/``+inf`` for one-sided rows).
        lb, ub : ndarray, shape (n,)
            Column bounds ``lb <= x <= ub``.

        Returns
        -------
        status : Status
            The mapped HiGHS model status (``NUMERICAL_ERROR`` if HiGHS rejects the model).
        x : ndarray of shape (n,) or None
            The primal point when ``status`` is ``OPTIMAL``. With more than
            :data:`IPM_COLUMNS` columns the interior-point method runs without crossover, so
            ``x`` is feasible only to ``feasibility_tolerance``.
        """
        n, m = c.size, A.shape[0]
        ipm = n > IPM_COLUMNS
        self._session.set("solver", "ipm" if ipm else "simplex")
        self._session.set("run_crossover", "off" if ipm else "on")
        csc = sp.csc_matrix(A)
        csc.sort_indices()
        h = self._session.highs
        status = h.passModel(n, m, int(csc.nnz), int(highspy.MatrixFormat.kColwise),
                             int(highspy.ObjSense.kMinimize), 0.0, c, lb, ub, rl, ru,
                             csc.indptr.astype(np.int32), csc.indices.astype(np.int32),
                             csc.data.astype(np.float64), np.zeros(n, np.int32))
        if status == highspy.HighsStatus.kError:
            return Status.NUMERICAL_ERROR, None
        self._session.run()
        st = _highs.map_status(h.getModelStatus())
        if st is not Status.OPTIMAL:
            return st, None
        return st, np.array(h.getSolution().col_value, dtype=np.float64)
