"""Adapter to HiGHS through ``scipy.optimize.milp``: the cross-check backend.

SciPy wraps its own copy of HiGHS, so agreement between this backend and ``_highs`` checks
our model construction and status mapping, not HiGHS itself. Its per-call overhead (about
1 ms, mostly SciPy's argument processing) makes it unsuitable for the hot path.
"""

from __future__ import annotations

import re

import highspy
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import Bounds, LinearConstraint, OptimizeResult, milp

from selftrig.optim import _highs
from selftrig.optim.result import OptResult, Status

# scipy.optimize.milp status codes: 0 optimal, 1 iteration/time limit, 2 infeasible,
# 3 unbounded, 4 other (which includes HiGHS's "unbounded or infeasible", decided below).
_STATUS = {0: Status.OPTIMAL, 1: Status.LIMIT, 2: Status.INFEASIBLE, 3: Status.UNBOUNDED}

#: Same MILP gap as the highspy backend (HiGHS's default 1e-4 is too loose).
MIP_REL_GAP = 1e-6


# SciPy's own codes are too coarse (it reports HiGHS's "Model error" as 2 = infeasible), so
# the HiGHS model status quoted in the message ("... (HiGHS Status 7: Optimal)") is read
# first; HiGHS numbers its model statuses identically in every build.
_HIGHS_CODE = re.compile(r"HiGHS Status (\d+)")
_BY_CODE = {int(ms): status for ms, status in _highs.STATUS.items()}
_UNBOUNDED_OR_INFEASIBLE = int(highspy.HighsModelStatus.kUnboundedOrInfeasible)


def _highs_code(message: str) -> int | None:
    match = _HIGHS_CODE.search(message)
    return int(match.group(1)) if match else None


def _status(res: OptimizeResult) -> Status:
    code = _highs_code(str(res.message))
    if code is not None:
        return _BY_CODE.get(code, Status.NUMERICAL_ERROR)
    return _STATUS.get(int(res.status), Status.NUMERICAL_ERROR)


def _is_unbounded_or_infeasible(res: OptimizeResult) -> bool:
    return _highs_code(str(res.message)) == _UNBOUNDED_OR_INFEASIBLE


def solve(  # noqa: PLR0917 - positional order mirrors scipy.optimize (public contract)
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
    """Solve the LP/MILP with ``scipy.optimize.milp`` (HiGHS inside SciPy)."""
    if hessian is not None:
        return OptResult(Status.NUMERICAL_ERROR, None, float("nan"), "scipy",
                         "the scipy backend has no QP solver")
    constraints = [LinearConstraint(A, row_lower, row_upper)] if A.shape[0] else []
    options: dict[str, float] = {}
    if time_limit is not None:
        options["time_limit"] = float(time_limit)
    is_mip = integrality is not None and bool(integrality.any())
    if is_mip:
        options["mip_rel_gap"] = MIP_REL_GAP
    integ = integrality.astype(int) if is_mip and integrality is not None else None
    res = milp(c, constraints=constraints, integrality=integ,
               bounds=Bounds(col_lower, col_upper), options=options)
    message = str(res.message)
    status = _status(res)
    if _is_unbounded_or_infeasible(res):
        # A zero objective cannot be unbounded: feasible then means the original was.
        feas = milp(np.zeros(c.size), constraints=constraints, integrality=integ,
                    bounds=Bounds(col_lower, col_upper), options=options)
        feas_status = _status(feas)
        if feas_status is Status.OPTIMAL:
            status = Status.UNBOUNDED
        elif feas_status is Status.INFEASIBLE or _is_unbounded_or_infeasible(feas):
            status = Status.INFEASIBLE
        else:
            status = feas_status
        message += f"; feasibility re-solve says {status.value}"
    if status is Status.OPTIMAL and res.x is not None:
        return OptResult(status, np.asarray(res.x, dtype=np.float64), float(res.fun), "scipy",
                         message)
    if status is Status.OPTIMAL:  # pragma: no cover - SciPy always returns x when optimal
        status = Status.NUMERICAL_ERROR
    return OptResult(status, None, float("nan"), "scipy", message)
