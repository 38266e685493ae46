"""LP kernels over H-representations: support values, feasibility, Chebyshev ball.

These are the only places in ``selftrig.sets`` that call the optimisation layer, so the
meaning of every solver status is fixed here once:

* support: ``UNBOUNDED`` means ``+inf``; ``INFEASIBLE`` means the set is empty;
* feasibility: ``INFEASIBLE`` means empty;
* anything else that is not ``OPTIMAL`` raises :class:`selftrig.errors.SolverError`.
"""

from __future__ import annotations

import functools
import itertools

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


#: :func:`basis_support` enumerates at most this many n-row bases
BASIS_MAX = 2_000

#: ... and at most this many (feasible basis, direction) pairs in one batch
BASIS_WORK = 200_000

#: a basic point is primal feasible when ``A x <= b + BASIS_FEAS (1 + |b|)``
BASIS_FEAS = 1e-10

#: multipliers summing to no less than ``-BASIS_DUAL max(1, |d|_1)`` are rounding of a
#: non-negative solution (their effect is bounded and added to the value)
BASIS_DUAL = 1e-10


@functools.lru_cache(maxsize=64)
def _bases(m: int, n: int) -> NDArray[np.int64]:
    """All n-subsets of range(m) as a read-only (C(m, n), n) array (cached)."""
    idx = np.array(list(itertools.combinations(range(m), n)), dtype=np.int64).reshape(-1, n)
    idx.setflags(write=False)
    return idx


def basis_count(m: int, n: int) -> int:
    """Return ``C(m, n)``, the number of n-row bases of an (m, n) system (0 if m < n)."""
    from math import comb

    return comb(m, n) if m >= n else 0


Bases = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


def feasible_bases(A: NDArray[np.float64], b: NDArray[np.float64]) -> Bases | None:
    """The primal-feasible LP bases of a small {A x <= b}, for :func:`bases_support`.

    Parameters
    ----------
    A : ndarray, shape (m, n)
        Unit constraint rows.
    b : ndarray, shape (m,)
        Right-hand sides.

    Returns
    -------
    (X, Minv_t, b_B) or None
        For every nonsingular n-row subset B (``|det A_B| > 1e-9`` on unit rows) whose
        basic point ``x_B = A_B^{-1} b_B`` satisfies ``A x_B <= b + 1e-10 (1 + |b|)``:
        ``X[c] = x_B``, ``Minv_t[c] = A_B^{-T}`` and ``b_B[c]``. ``None`` when there are
        more than ``BASIS_MAX`` subsets or none is feasible (then the caller uses LPs).

    Notes
    -----
    Depends on the set only, so a polytope caches it. Every vertex of the set is the
    basic point of some basis; a vertex whose bases are all ill-conditioned is missed,
    which :func:`bases_support` detects (an undecided direction), so nothing here is a
    completeness claim. Cost: one batched determinant and one batched solve over the
    C(m, n) subsets.
    """
    m, n = A.shape
    C = basis_count(m, n)
    if C == 0 or C > BASIS_MAX:
        return None
    idx = _bases(m, n)
    M = A[idx]  # (C, n, n): the rows of each basis
    good = np.abs(np.linalg.det(M)) > 1e-9
    idx, M = idx[good], M[good]
    if idx.shape[0] == 0:
        return None
    # one batched solve gives each basic point x_B and A_B^{-1} (for the multipliers)
    S = np.linalg.solve(M, np.concatenate(
        [b[idx][:, :, None], np.broadcast_to(np.eye(n), M.shape)], axis=2))
    X = S[:, :, 0]
    feas = (b + BASIS_FEAS * (1.0 + np.abs(b)) >= (X @ A.T)).all(axis=1)
    if not feas.any():
        return None
    return X[feas], S[feas, :, 1:].transpose(0, 2, 1), b[idx[feas]]


def bases_support(bases: Bases, D: NDArray[np.float64]
                  ) -> tuple[NDArray[np.float64], NDArray[np.bool_]] | None:
    """Support values in the directions ``D`` from :func:`feasible_bases`, each proven.

    Parameters
    ----------
    bases : (X, Minv_t, b_B)
        The output of :func:`feasible_bases` for the set {A x <= b}.
    D : ndarray, shape (k, n)
        Directions.

    Returns
    -------
    (h, ok) or None
        ``h[j] = h_P(d_j)`` where ``ok[j]`` (``nan`` elsewhere: undecided, needs an LP);
        ``None`` when the batch exceeds ``BASIS_WORK`` (basis, direction) pairs.

    Notes
    -----
    No solver and no vertex-completeness argument: LP duality per direction. For a
    direction d, a primal-feasible basis B with multipliers ``y = A_B^{-T} d >= 0`` is
    also dual feasible: ``d'x = y'A_B x <= y'b_B`` for every x in P (weak duality) and
    ``d'x_B = y'b_B`` is attained, so ``h_P(d) = y'b_B`` (P is bounded along d). When P
    is bounded along d, the simplex method's optimal basis is such a B, so a direction
    stays undecided only if that basis was ill-conditioned (dropped by
    :func:`feasible_bases`) or P is unbounded along d. Direction: the value returned is
    the dual bound, on the larger side: rounding can leave multipliers slightly
    negative, so with ``y = y^+ + y^-`` (``|y^-|_1 <= 1e-10 max(1, |d|_1)``, else the
    basis is not dual feasible) the value is ``d'x_B + |y^-|_1 (R + max |b_B|)`` with R =
    1 + the largest basic point coordinate (a first-order bound on the set's radius, as
    in the facet matching of ``_hv``). A value is accepted only when it is within
    ``1e-9 (1 + |h|)`` of the best basic point ``max d'x_B`` (those may be infeasible by
    1e-10 (1 + |b|)).
    Cost: one (bases x directions x n) product; about 0.05 ms for the 50 feasible
    bases of an 8-row 4-D set and 36 directions.
    """
    X, Minv_t, bB = bases
    F, k = X.shape[0], D.shape[0]
    if F * k > BASIS_WORK:
        return None
    Y = Minv_t @ D.T  # Y[c, :, j] = A_B^{-T} d_j, the multipliers of basis c
    P = X @ D.T  # P[c, j] = d_j'x_c = b_B'y (the same solve)
    lower = P.max(axis=0)
    # y = y^+ + y^-: for x in P, d'x = y^+'A_B x + y^-'A_B x <= b_B'y^+ + |y^-|_1 R and
    # b_B'y^+ = d'x_B - b_B'y^- <= d'x_B + |y^-|_1 |b_B|, so h(d) <= d'x_B + |y^-|_1 (R + |b|)
    # with R = 1 + the largest basic point coordinate (unit rows; first order)
    neg = np.minimum(Y, 0.0).sum(axis=1)  # -|y^-|_1, shape (F, k)
    slack = 1.0 + float(np.abs(X).max()) + float(np.abs(bB).max())
    dual_ok = neg >= -BASIS_DUAL * max(1.0, float(np.abs(D).sum(axis=1).max()))
    upper = np.where(dual_ok, P - slack * neg, np.inf).min(axis=0)
    ok = upper - lower <= 1e-9 * (1.0 + np.abs(lower))  # False where upper is inf
    return np.where(ok, np.maximum(upper, lower), np.nan), ok


def basis_support(A: NDArray[np.float64], b: NDArray[np.float64], D: NDArray[np.float64]
                  ) -> tuple[NDArray[np.float64], NDArray[np.bool_]] | None:
    """Support values of a small {A x <= b} by enumerating LP bases, each value proven.

    Parameters
    ----------
    A : ndarray, shape (m, n)
        Unit constraint rows.
    b : ndarray, shape (m,)
        Right-hand sides.
    D : ndarray, shape (k, n)
        Directions.

    Returns
    -------
    (h, ok) or None
        As :func:`bases_support`; ``None`` when :func:`feasible_bases` declines.

    Notes
    -----
    :func:`feasible_bases` then :func:`bases_support`; no LP.
    """
    bases = feasible_bases(A, b)
    return None if bases is None else bases_support(bases, D)
