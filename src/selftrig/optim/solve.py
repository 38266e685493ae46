"""One small interface for LP, MILP and convex QP.

All problems are stated as::

    minimise    c' x  (+ 1/2 x' H x)
    subject to  A_ub x <= b_ub,   A_eq x = b_eq,   lb <= x <= ub,   x_i integer for i in I

Backends: ``"highspy"`` (default; direct HiGHS models, one reused solver per thread) and
``"scipy"`` (``scipy.optimize.milp``, HiGHS inside SciPy; used to cross-check in tests).
The per-call overhead of both is measured by ``benchmarks/bench_optim.py``.

Callers give the :class:`Status` its meaning explicitly; nothing here turns "not optimal"
into a value.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_matrix, as_vector
from selftrig.errors import DimensionMismatchError, InvalidInputError
from selftrig.optim import _highs, _scipy
from selftrig.optim.result import OptResult

__all__ = ["Backend", "solve_lp", "solve_milp", "solve_qp"]

Backend = Literal["highspy", "scipy"]
_BACKENDS = {"highspy": _highs.solve, "scipy": _scipy.solve}


def _assemble(
    c: ArrayLike,
    A_ub: ArrayLike | None,
    b_ub: ArrayLike | None,
    A_eq: ArrayLike | None,
    b_eq: ArrayLike | None,
    bounds: tuple[ArrayLike, ArrayLike] | None,
) -> tuple[NDArray[np.float64], ...]:
    cv = as_vector(c, "c")
    n = cv.size
    blocks, lower, upper = [], [], []
    if A_ub is not None:
        Aub = as_matrix(A_ub, "A_ub", cols=n)
        bub = as_vector(b_ub if b_ub is not None else [], "b_ub", size=Aub.shape[0])
        blocks.append(Aub)
        lower.append(np.full(Aub.shape[0], -np.inf))
        upper.append(bub)
    if A_eq is not None:
        Aeq = as_matrix(A_eq, "A_eq", cols=n)
        beq = as_vector(b_eq if b_eq is not None else [], "b_eq", size=Aeq.shape[0])
        blocks.append(Aeq)
        lower.append(beq)
        upper.append(beq)
    A = np.vstack(blocks) if blocks else np.zeros((0, n))
    rl = np.concatenate(lower) if lower else np.zeros(0)
    ru = np.concatenate(upper) if upper else np.zeros(0)
    if bounds is None:
        lb, ub = np.full(n, -np.inf), np.full(n, np.inf)
    else:
        lb = np.broadcast_to(np.asarray(bounds[0], dtype=np.float64), (n,)).copy()
        ub = np.broadcast_to(np.asarray(bounds[1], dtype=np.float64), (n,)).copy()
        if np.any(np.isnan(lb)) or np.any(np.isnan(ub)):
            raise InvalidInputError("`bounds` contain NaN")
    return cv, A, rl, ru, lb, ub


def _backend(name: str):  # type: ignore[no-untyped-def]
    try:
        return _BACKENDS[name]
    except KeyError:
        raise InvalidInputError(
            f"unknown backend {name!r}; choose one of {sorted(_BACKENDS)}"
        ) from None


def solve_lp(
    c: ArrayLike,
    A_ub: ArrayLike | None = None,
    b_ub: ArrayLike | None = None,
    A_eq: ArrayLike | None = None,
    b_eq: ArrayLike | None = None,
    bounds: tuple[ArrayLike, ArrayLike] | None = None,
    *,
    backend: Backend = "highspy",
) -> OptResult:
    """Solve a linear program; variables are free unless ``bounds`` are given.

    Notes
    -----
    Cost: one HiGHS simplex solve plus the model set-up (tens of microseconds for tiny LPs
    with ``highspy``; see ``benchmarks/bench_optim.py``).
    """
    parts = _assemble(c, A_ub, b_ub, A_eq, b_eq, bounds)
    return _backend(backend)(*parts)


def solve_milp(
    c: ArrayLike,
    A_ub: ArrayLike | None = None,
    b_ub: ArrayLike | None = None,
    A_eq: ArrayLike | None = None,
    b_eq: ArrayLike | None = None,
    bounds: tuple[ArrayLike, ArrayLike] | None = None,
    *,
    integrality: ArrayLike,
    backend: Backend = "highspy",
    time_limit: float | None = None,
) -> OptResult:
    """Solve a mixed-integer linear program; ``integrality`` marks the integer variables.

    Notes
    -----
    Cost: branch and bound in HiGHS; exponential in the worst case. ``time_limit`` gives
    ``Status.LIMIT`` rather than a made-up incumbent.
    """
    parts = _assemble(c, A_ub, b_ub, A_eq, b_eq, bounds)
    integ = np.asarray(integrality, dtype=bool).reshape(-1)
    if integ.size != parts[0].size:
        raise DimensionMismatchError(
            f"`integrality` must have length {parts[0].size}; got {integ.size}"
        )
    return _backend(backend)(*parts, integrality=integ, time_limit=time_limit)


def solve_qp(
    H: ArrayLike,
    c: ArrayLike,
    A_ub: ArrayLike | None = None,
    b_ub: ArrayLike | None = None,
    A_eq: ArrayLike | None = None,
    b_eq: ArrayLike | None = None,
    bounds: tuple[ArrayLike, ArrayLike] | None = None,
) -> OptResult:
    """Solve a convex QP ``min 1/2 x'Hx + c'x`` with HiGHS's QP solver (H symmetric PSD).

    Notes
    -----
    Cost: one active-set QP solve in HiGHS. Only the ``highspy`` backend solves QPs.
    """
    parts = _assemble(c, A_ub, b_ub, A_eq, b_eq, bounds)
    n = parts[0].size
    Hm = as_matrix(H, "H", rows=n, cols=n)
    Hm = 0.5 * (Hm + Hm.T)
    return _highs.solve(*parts, hessian=Hm)
