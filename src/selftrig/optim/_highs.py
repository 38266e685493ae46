"""Adapter to HiGHS through highspy (direct models, low per-call overhead).

One ``Highs`` instance per thread is reused: constructing a new one costs more than
solving a tiny LP. The adapter reads the *model* status, never only the call status.
"""

from __future__ import annotations

import threading

import highspy
import numpy as np
from numpy.typing import NDArray

from selftrig.optim.result import OptResult, Status

_INF = highspy.kHighsInf
_local = threading.local()
_MS = highspy.HighsModelStatus
_STATUS = {
    _MS.kOptimal: Status.OPTIMAL,
    _MS.kInfeasible: Status.INFEASIBLE,
    _MS.kUnbounded: Status.UNBOUNDED,
    _MS.kUnboundedOrInfeasible: Status.INFEASIBLE,  # resolved below by a feasibility re-solve
    _MS.kTimeLimit: Status.LIMIT,
    _MS.kIterationLimit: Status.LIMIT,
    _MS.kSolutionLimit: Status.LIMIT,
    _MS.kObjectiveBound: Status.LIMIT,
    _MS.kObjectiveTarget: Status.LIMIT,
}


def _solver() -> highspy.Highs:
    h = getattr(_local, "highs", None)
    if h is None:
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        _local.highs = h
    return h


def _colwise(A: NDArray[np.float64]) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.float64]]:
    mask = A != 0.0
    counts = mask.sum(axis=0)
    start = np.zeros(A.shape[1] + 1, dtype=np.int32)
    np.cumsum(counts, out=start[1:])
    rows, cols = np.nonzero(mask.T)  # column-major order
    return start, cols.astype(np.int32), A.T[mask.T].astype(np.float64)


def solve(
    c: NDArray[np.float64],
    A: NDArray[np.float64],
    row_lower: NDArray[np.float64],
    row_upper: NDArray[np.float64],
    col_lower: NDArray[np.float64],
    col_upper: NDArray[np.float64],
    *,
    integrality: NDArray[np.bool_] | None = None,
    hessian: NDArray[np.float64] | None = None,
    time_limit: float | None = None,
) -> OptResult:
    """Solve ``min c'x (+ x'Hx/2)  s.t.  row_lower <= A x <= row_upper, bounds``."""
    h = _solver()
    h.clearModel()
    h.setOptionValue("time_limit", float(time_limit) if time_limit else _INF)
    lp = highspy.HighsLp()
    n = c.size
    m = A.shape[0]
    lp.num_col_ = n
    lp.num_row_ = m
    lp.col_cost_ = c
    lp.col_lower_ = np.where(np.isfinite(col_lower), col_lower, -_INF)
    lp.col_upper_ = np.where(np.isfinite(col_upper), col_upper, _INF)
    lp.row_lower_ = np.where(np.isfinite(row_lower), row_lower, -_INF)
    lp.row_upper_ = np.where(np.isfinite(row_upper), row_upper, _INF)
    start, index, value = _colwise(A) if m else (np.zeros(n + 1, dtype=np.int32),
                                                  np.zeros(0, dtype=np.int32), np.zeros(0))
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = start
    lp.a_matrix_.index_ = index
    lp.a_matrix_.value_ = value
    lp.a_matrix_.num_col_ = n
    lp.a_matrix_.num_row_ = m
    if integrality is not None and integrality.any():
        lp.integrality_ = [highspy.HighsVarType.kInteger if i else highspy.HighsVarType.kContinuous
                           for i in integrality]
    h.passModel(lp)
    if hessian is not None:
        Hl = np.tril(hessian)
        hs, hi, hv = _colwise(Hl)
        h.passHessian(n, int(hv.size), highspy.HessianFormat.kTriangular, hs, hi, hv)
    h.run()
    ms = h.getModelStatus()
    status = _STATUS.get(ms, Status.NUMERICAL_ERROR)
    if ms == _MS.kUnboundedOrInfeasible:
        status = _resolve_unbounded_or_infeasible(A, row_lower, row_upper, col_lower, col_upper)
    if status is Status.OPTIMAL:
        x = np.array(h.getSolution().col_value, dtype=np.float64)
        fun = float(h.getInfo().objective_function_value)
        return OptResult(Status.OPTIMAL, x, fun, "highspy", h.modelStatusToString(ms))
    return OptResult(status, None, float("nan"), "highspy", h.modelStatusToString(ms))


def _resolve_unbounded_or_infeasible(A: NDArray[np.float64], rl: NDArray[np.float64],
                                     ru: NDArray[np.float64], cl: NDArray[np.float64],
                                     cu: NDArray[np.float64]) -> Status:
    # HiGHS may say "unbounded or infeasible" after presolve; a zero-objective solve decides.
    res = solve(np.zeros(A.shape[1]), A, rl, ru, cl, cu)
    if res.status is Status.OPTIMAL:
        return Status.UNBOUNDED
    return res.status
