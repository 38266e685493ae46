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

from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_matrix, as_vector
from selftrig.errors import DimensionMismatchError, InvalidInputError, SolverError
from selftrig.optim import _highs, _scipy
from selftrig.optim.result import OptResult, Status

__all__ = ["Backend", "feasible_point", "solve_lp", "solve_milp", "solve_qp"]

Backend = Literal["highspy", "scipy"]
_BACKENDS = {"highspy": _highs.solve, "scipy": _scipy.solve}


def constraints(  # noqa: PLR0917 - positional order mirrors scipy.optimize (public contract)
    n: int,
    A_ub: ArrayLike | None,
    b_ub: ArrayLike | None,
    A_eq: ArrayLike | None,
    b_eq: ArrayLike | None,
    bounds: tuple[ArrayLike, ArrayLike] | None,
) -> tuple[NDArray[np.float64], ...]:
    """Validate the constraints of an ``n``-variable problem; return ``(A, rl, ru, lb, ub)``.

    Rows are stacked as ``[A_ub; A_eq]`` with ``rl <= A x <= ru``. Matrices and right-hand
    sides must be finite; bounds may be infinite (``-inf`` lower, ``+inf`` upper) but not NaN.
    """
    blocks, lower, upper = [], [], []
    for A_name, b_name, Am, bv, eq in (("A_ub", "b_ub", A_ub, b_ub, False),
                                        ("A_eq", "b_eq", A_eq, b_eq, True)):
        if Am is None:
            if bv is not None:
                raise InvalidInputError(f"`{b_name}` was given without `{A_name}`")
            continue
        if bv is None:
            raise InvalidInputError(f"`{A_name}` was given without `{b_name}`")
        M = as_matrix(Am, A_name, cols=n)
        rhs = as_vector(bv, b_name, size=M.shape[0]) if M.shape[0] else _empty_rhs(bv, b_name)
        blocks.append(M)
        lower.append(rhs if eq else np.full(M.shape[0], -np.inf))
        upper.append(rhs)
    A = (blocks[0] if len(blocks) == 1 else np.vstack(blocks)) if blocks else np.zeros((0, n))
    rl = (lower[0] if len(lower) == 1 else np.concatenate(lower)) if lower else np.zeros(0)
    ru = (upper[0] if len(upper) == 1 else np.concatenate(upper)) if upper else np.zeros(0)
    lb, ub = _bounds(bounds, n)
    return A, rl, ru, lb, ub


def _empty_rhs(value: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.size:
        raise DimensionMismatchError(f"`{name}` must have length 0; got {arr.size}")
    return np.zeros(0)


def _bounds(bounds: tuple[ArrayLike, ArrayLike] | None,
            n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    if bounds is None:
        return np.full(n, -np.inf), np.full(n, np.inf)
    try:
        lo, hi = bounds
    except (TypeError, ValueError):
        raise InvalidInputError("`bounds` must be a pair (lower, upper)") from None
    out = []
    for name, value in (("bounds[0] (lower)", lo), ("bounds[1] (upper)", hi)):
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise InvalidInputError(f"`{name}` must be numeric") from None
        try:
            arr = np.broadcast_to(arr, (n,)).copy()
        except ValueError:
            raise DimensionMismatchError(
                f"`{name}` must be a scalar or have length {n}; got shape {arr.shape}"
            ) from None
        if np.isnan(arr).any():
            raise InvalidInputError(f"`{name}` contains NaN")
        out.append(arr)
    lb, ub = out
    if np.isposinf(lb).any():
        raise InvalidInputError("`bounds[0] (lower)` contains +inf")
    if np.isneginf(ub).any():
        raise InvalidInputError("`bounds[1] (upper)` contains -inf")
    return lb, ub


def _assemble(  # noqa: PLR0917 - positional order mirrors scipy.optimize (public contract)
    c: ArrayLike,
    A_ub: ArrayLike | None,
    b_ub: ArrayLike | None,
    A_eq: ArrayLike | None,
    b_eq: ArrayLike | None,
    bounds: tuple[ArrayLike, ArrayLike] | None,
) -> tuple[NDArray[np.float64], ...]:
    cv = as_vector(c, "c")
    if cv.size == 0:
        raise DimensionMismatchError("`c` must have at least one entry")
    return (cv, *constraints(cv.size, A_ub, b_ub, A_eq, b_eq, bounds))


def _crossed_bounds(lb: NDArray[np.float64], ub: NDArray[np.float64],
                    backend: str) -> OptResult | None:
    # lower > upper is an infeasible problem, not bad input; answered here so that both
    # backends agree (scipy raises on it, HiGHS reports infeasible).
    bad = np.flatnonzero(lb > ub)
    if bad.size:
        return OptResult(Status.INFEASIBLE, None, float("nan"), backend,
                         f"bounds cross (lower > upper) at variable {int(bad[0])}")
    return None


def _backend(name: object) -> Any:
    try:
        return _BACKENDS[name]  # type: ignore[index]
    except (KeyError, TypeError):
        raise InvalidInputError(
            f"unknown `backend` {name!r}; choose one of {sorted(_BACKENDS)}"
        ) from None


def solve_lp(  # noqa: PLR0917 - positional order mirrors scipy.optimize (public contract)
    c: ArrayLike,
    A_ub: ArrayLike | None = None,
    b_ub: ArrayLike | None = None,
    A_eq: ArrayLike | None = None,
    b_eq: ArrayLike | None = None,
    bounds: tuple[ArrayLike, ArrayLike] | None = None,
    *,
    backend: Backend = "highspy",
) -> OptResult:
    """Solve ``min c'x  s.t.  A_ub x <= b_ub, A_eq x = b_eq, lb <= x <= ub``.

    Variables are free unless ``bounds`` are given.

    Parameters
    ----------
    c : array_like, shape (n,)
        Objective; finite.
    A_ub, b_ub : array_like, shapes (m, n) and (m,), optional
        Inequality rows; finite. Each needs the other.
    A_eq, b_eq : array_like, shapes (p, n) and (p,), optional
        Equality rows; finite.
    bounds : (lower, upper), optional
        Scalars or length-``n`` arrays; ``-inf``/``+inf`` allowed, NaN not.
    backend : {"highspy", "scipy"}
        ``"highspy"`` is the fast path; ``"scipy"`` is the cross-check.

    Returns
    -------
    OptResult
        ``x`` and ``fun`` only when ``status is Status.OPTIMAL``. ``x`` satisfies the
        constraints to HiGHS's primal feasibility tolerance (1e-7, absolute, on the unscaled
        rows): callers that need a guarantee must re-check against exact right-hand sides.

    Raises
    ------
    InvalidInputError, DimensionMismatchError
        On NaN/inf data, wrong shapes or an unknown backend (never on an infeasible problem).

    Notes
    -----
    Cost: one dual simplex solve plus set-up. For a 2-variable LP about 40-70 us with
    ``highspy`` (most of it HiGHS's fixed per-``run`` cost) and about 1 ms with ``"scipy"``;
    see ``benchmarks/bench_optim.py``. For many LPs over the same constraints use
    :class:`selftrig.optim.LPModel`.
    """
    solver = _backend(backend)
    parts = _assemble(c, A_ub, b_ub, A_eq, b_eq, bounds)
    crossed = _crossed_bounds(parts[4], parts[5], backend)
    if crossed is not None:
        return crossed
    return solver(*parts)


def solve_milp(  # noqa: PLR0917 - positional order mirrors scipy.optimize (public contract)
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
    """Solve a mixed-integer LP; ``integrality`` (length n, bool or 0/1) marks integer variables.

    Parameters
    ----------
    c : array_like, shape (n,)
        Objective; finite.
    A_ub, b_ub : array_like, shapes (m, n) and (m,), optional
        Inequality rows ``A_ub x <= b_ub``; finite. Each needs the other.
    A_eq, b_eq : array_like, shapes (p, n) and (p,), optional
        Equality rows ``A_eq x = b_eq``; finite.
    bounds : (lower, upper), optional
        Scalars or length-``n`` arrays; ``-inf``/``+inf`` allowed, NaN not. Variables are
        free without it.
    integrality : array_like of bool or {0, 1}, shape (n,)
        True (1) for the variables that must take integer values.
    backend : {"highspy", "scipy"}
        ``"highspy"`` is the fast path; ``"scipy"`` (``scipy.optimize.milp``) the cross-check.
    time_limit : float, optional
        Wall-clock limit of the branch and bound in seconds (finite, > 0); none by default.

    Returns
    -------
    OptResult
        ``OPTIMAL`` means proven optimal to a relative gap of ``1e-6`` (tighter than HiGHS's
        default 1e-4). A MILP stopped by ``time_limit`` (seconds, > 0) is ``Status.LIMIT``
        with ``x=None`` even if an incumbent exists: an unproven incumbent is never reported
        as optimal.

    Notes
    -----
    Cost: branch and bound in HiGHS (with presolve); exponential in the worst case.

    Raises
    ------
    InvalidInputError, DimensionMismatchError
        On NaN/inf data, wrong shapes, an ``integrality`` that is not bool or 0/1 of length
        n, a non-positive ``time_limit`` or an unknown backend.
    """
    solver = _backend(backend)
    parts = _assemble(c, A_ub, b_ub, A_eq, b_eq, bounds)
    n = parts[0].size
    try:
        raw = np.asarray(integrality)
    except (TypeError, ValueError):  # pragma: no cover - numpy accepts nearly anything
        raise InvalidInputError("`integrality` must be an array of bool or 0/1") from None
    raw = raw.reshape(-1)
    if raw.size != n:
        raise DimensionMismatchError(f"`integrality` must have length {n}; got {raw.size}")
    if raw.dtype != np.bool_ and not (
        np.issubdtype(raw.dtype, np.number) and np.isin(raw, (0, 1)).all()
    ):
        raise InvalidInputError("`integrality` must contain only bool or 0/1 values")
    integ = raw.astype(bool)
    if time_limit is not None and not (np.isfinite(time_limit) and time_limit > 0):
        raise InvalidInputError(
            f"`time_limit` must be a positive finite number; got {time_limit!r}"
        )
    crossed = _crossed_bounds(parts[4], parts[5], backend)
    if crossed is not None:
        return crossed
    return solver(*parts, integrality=integ,
                  time_limit=time_limit)


def solve_qp(  # noqa: PLR0917 - positional order mirrors scipy.optimize (public contract)
    H: ArrayLike,
    c: ArrayLike,
    A_ub: ArrayLike | None = None,
    b_ub: ArrayLike | None = None,
    A_eq: ArrayLike | None = None,
    b_eq: ArrayLike | None = None,
    bounds: tuple[ArrayLike, ArrayLike] | None = None,
) -> OptResult:
    """Solve the convex QP ``min 1/2 x'Hx + c'x`` (same constraints as :func:`solve_lp`).

    ``H`` must be symmetric positive semidefinite; only its symmetric part enters the
    objective, so ``(H + H')/2`` is used. A matrix with an eigenvalue below
    ``-1e-9 * max(1, |H|_2)`` is rejected, since HiGHS's active-set method would otherwise
    return a local point of a non-convex problem.

    Parameters
    ----------
    H : array_like, shape (n, n)
        Hessian of the objective; symmetric positive semidefinite (its symmetric part is used).
    c : array_like, shape (n,)
        Linear term of the objective; finite.
    A_ub, b_ub : array_like, shapes (m, n) and (m,), optional
        Inequality rows ``A_ub x <= b_ub``; finite. Each needs the other.
    A_eq, b_eq : array_like, shapes (p, n) and (p,), optional
        Equality rows ``A_eq x = b_eq``; finite.
    bounds : (lower, upper), optional
        Scalars or length-``n`` arrays; ``-inf``/``+inf`` allowed, NaN not.

    Returns
    -------
    OptResult
        ``x`` and ``fun`` only when ``status is Status.OPTIMAL``; ``backend`` is ``"highspy"``.

    Raises
    ------
    InvalidInputError, DimensionMismatchError
        On NaN/inf data, wrong shapes, or an ``H`` with an eigenvalue below the threshold.

    Notes
    -----
    Cost: an eigenvalue check (O(n^3)) and one active-set QP solve in HiGHS. Only the
    ``highspy`` backend solves QPs.
    """
    parts = _assemble(c, A_ub, b_ub, A_eq, b_eq, bounds)
    n = parts[0].size
    Hm = as_matrix(H, "H", rows=n, cols=n)
    Hm = 0.5 * (Hm + Hm.T)
    eig = np.linalg.eigvalsh(Hm)
    if eig[0] < -1e-9 * max(1.0, float(np.abs(eig).max())):
        raise InvalidInputError(
            f"`H` must be positive semidefinite; smallest eigenvalue is {eig[0]:.3g}"
        )
    crossed = _crossed_bounds(parts[4], parts[5], "highspy")
    if crossed is not None:
        return crossed
    return _highs.solve(*parts, hessian=Hm)


def feasible_point(A_ub: ArrayLike, b_ub: ArrayLike, *, what: str = "feasibility LP"
                   ) -> NDArray[np.float64] | None:
    """Return a point of ``{x : A_ub x <= b_ub}``, or ``None`` if the LP says it is empty.

    ``INFEASIBLE`` means empty; any other non-optimal status raises SolverError naming
    ``what``. With no rows the origin is returned.

    Parameters
    ----------
    A_ub : array_like, shape (m, n)
        Constraint rows; finite.
    b_ub : array_like, shape (m,)
        Right-hand sides; finite.
    what : str, default "feasibility LP"
        What the LP decides, quoted in the SolverError message.

    Returns
    -------
    ndarray of shape (n,) or None
        A feasible point (within HiGHS's 1e-7), or None when the set is empty.

    Raises
    ------
    SolverError
        The LP ended neither optimal nor infeasible (limit, numerical error).

    Notes
    -----
    Cost: one zero-objective LP (the point is HiGHS's, feasible within its 1e-7).
    """
    A = as_matrix(A_ub, "A_ub")
    if A.shape[0] == 0:
        return np.zeros(A.shape[1])
    res = solve_lp(np.zeros(A.shape[1]), A, b_ub)
    if res.status is Status.OPTIMAL and res.x is not None:
        return res.x
    if res.status is Status.INFEASIBLE:
        return None
    raise SolverError(f"{what} failed: {res.status.value} ({res.message})",
                      status=res.status, backend=res.backend)
