"""LP kernels over H-representations: support values, feasibility, Chebyshev ball.

These are the only places in ``selftrig.sets`` that call the optimisation layer, so the
meaning of every solver status is fixed here once:

* support: ``UNBOUNDED`` means ``+inf``; ``INFEASIBLE`` means the set is empty;
* feasibility: ``INFEASIBLE`` means empty;
* anything else that is not ``OPTIMAL`` raises :class:`selftrig.errors.SolverError`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from selftrig.errors import EmptySetError, SolverError
from selftrig.optim import LPModel, Status, feasible_point, solve_lp


def _support_failure(status: Status) -> SolverError:
    return SolverError(f"support LP failed: {status.value}", status=status, backend="highspy")


def lp_support(A: NDArray[np.float64], b: NDArray[np.float64], D: NDArray[np.float64], *,
               want_x: bool = False) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return ``(h, X)``: h_i = max d_i'x over {A x <= b} and the maximisers (nan rows if inf).

    Notes
    -----
    One :class:`selftrig.optim.LPModel` for all directions: the constraints are loaded once
    and every direction is a warm-started simplex solve. The maximisers ``X`` are only
    extracted when ``want_x`` is set (otherwise ``X`` is all ``nan``). Values carry HiGHS's
    primal feasibility tolerance (1e-7) in either direction.

    Raises
    ------
    EmptySetError
        If the polyhedron is empty.
    SolverError
        On any other non-optimal status.
    """
    k, n = D.shape
    X = np.full((k, n), np.nan)
    model = LPModel(A, b)
    if not want_x:
        h, statuses = model.maximize_many(D)
        for st in statuses:
            if st is Status.INFEASIBLE:
                raise EmptySetError("support function of an empty polytope is undefined")
            if st not in (Status.OPTIMAL, Status.UNBOUNDED):
                raise _support_failure(st)
        return np.asarray(h, dtype=np.float64), X
    h = np.empty(k)
    for i in range(k):
        res = model.maximize(D[i])
        if res.status is Status.OPTIMAL and res.x is not None:
            h[i] = res.fun
            X[i] = res.x
        elif res.status is Status.UNBOUNDED:
            h[i] = np.inf
        elif res.status is Status.INFEASIBLE:
            raise EmptySetError("support function of an empty polytope is undefined")
        else:
            raise _support_failure(res.status)
    return h, X


def lp_feasible_point(A: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """Return a point of {A x <= b}, or ``None`` if it is empty."""
    return feasible_point(A, b)


def lp_chebyshev(A: NDArray[np.float64], b: NDArray[np.float64]
                 ) -> tuple[NDArray[np.float64], float]:
    """Return the Chebyshev centre and radius of {A x <= b} (rows of unit norm).

    The radius is ``inf`` for sets that contain arbitrarily large balls.
    """
    m, n = A.shape
    c = np.zeros(n + 1)
    c[-1] = -1.0
    Aub = np.hstack([A, np.ones((m, 1))])
    lb = np.full(n + 1, -np.inf)
    lb[-1] = 0.0
    res = solve_lp(c, Aub, b, bounds=(lb, np.full(n + 1, np.inf)))
    if res.status is Status.OPTIMAL and res.x is not None:
        return res.x[:n], float(res.x[-1])
    if res.status is Status.UNBOUNDED:
        point = lp_feasible_point(A, b)
        assert point is not None
        return point, float("inf")
    if res.status is Status.INFEASIBLE:
        raise EmptySetError("the Chebyshev ball of an empty polytope is undefined")
    raise SolverError(f"Chebyshev LP failed: {res.status.value} ({res.message})",
                      status=res.status, backend=res.backend)


def lp_has_positive_dual(A: NDArray[np.float64]) -> bool:
    """Return whether some y >= 1 satisfies A' y = 0 (rows positively span their span)."""
    m, n = A.shape
    res = solve_lp(np.zeros(m), A_eq=A.T, b_eq=np.zeros(n),
                   bounds=(np.ones(m), np.full(m, np.inf)))
    if res.status is Status.OPTIMAL:
        return True
    if res.status is Status.INFEASIBLE:
        return False
    raise SolverError(f"boundedness LP failed: {res.status.value} ({res.message})",
                      status=res.status, backend=res.backend)
