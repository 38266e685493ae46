"""Adapter to HiGHS through scipy.optimize (linprog / milp): the cross-check backend."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import Bounds, LinearConstraint, milp

from selftrig.optim.result import OptResult, Status

# scipy.optimize.milp status codes: 0 optimal, 1 limit, 2 infeasible, 3 unbounded, 4 other
_STATUS = {0: Status.OPTIMAL, 1: Status.LIMIT, 2: Status.INFEASIBLE, 3: Status.UNBOUNDED}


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
    """Solve the LP/MILP with ``scipy.optimize.milp`` (HiGHS inside SciPy)."""
    if hessian is not None:
        return OptResult(Status.NUMERICAL_ERROR, None, float("nan"), "scipy",
                         "the scipy backend has no QP solver")
    constraints = [LinearConstraint(A, row_lower, row_upper)] if A.shape[0] else []
    options: dict[str, float] = {}
    if time_limit:
        options["time_limit"] = float(time_limit)
    res = milp(
        c,
        constraints=constraints,
        integrality=None if integrality is None else integrality.astype(int),
        bounds=Bounds(col_lower, col_upper),
        options=options,
    )
    status = _STATUS.get(int(res.status), Status.NUMERICAL_ERROR)
    if status is Status.OPTIMAL and res.x is not None:
        return OptResult(status, np.asarray(res.x, dtype=np.float64), float(res.fun), "scipy",
                         str(res.message))
    return OptResult(status, None, float("nan"), "scipy", str(res.message))
