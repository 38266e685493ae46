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
import math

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
    return math.comb(m, n) if m >= n else 0


def _cyc(n: int, j: int, k: int) -> int:
    """Flat index of entry (j mod n, k mod n) of an n x n matrix stored row by row."""
    return (j % n) * n + (k % n)


#: gather orders of the closed-form 3 x 3 adjugate: for a matrix with rows r_0, r_1, r_2,
#: entry (j, l) of adj(M)^T is component l of r_{j+1} x r_{j+2}
_ADJ3 = tuple(np.array([f(j, c) for j in range(3) for c in range(3)]) for f in (
    lambda j, c: _cyc(3, j + 1, c + 1), lambda j, c: _cyc(3, j + 2, c + 2),
    lambda j, c: _cyc(3, j + 1, c + 2), lambda j, c: _cyc(3, j + 2, c + 1)))


@functools.lru_cache(maxsize=64)
def _basis_gather(m: int, n: int) -> NDArray[np.int64]:
    """Flat indices into ``A.ravel()`` of the entries of every basis matrix, (C, n * n)."""
    idx = _bases(m, n)
    T = (n * idx[:, :, None] + np.arange(n)[None, None, :]).reshape(idx.shape[0], n * n)
    T.setflags(write=False)
    return T


#: signs of the closed-form 2 x 2 adjugate: adj(M)^T = (d, -c; -b, a) for M = (a, b; c, d)
_ADJ2 = (np.array([3, 2, 1, 0]), np.array([1.0, -1.0, -1.0, 1.0]))


def _adjugates(A: NDArray[np.float64], m: int, n: int
               ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(M, det, adj^T)`` of every n-row basis matrix of A, flat (n = 2, 3: closed form).

    ``M`` and ``adj^T`` have shape (C, n * n) (row-major n x n blocks), ``det`` (C,), with
    ``M^{-T} = adj^T / det``. The closed forms are a few elementwise products (LAPACK's
    batched solve costs about 0.6 us per matrix in 2-3-D: 37 us for the 56 bases of an
    8-row 3-D set).
    """
    M = A.ravel()[_basis_gather(m, n)]  # (C, n * n)
    if n == 2:
        adj = M[:, _ADJ2[0]] * _ADJ2[1]
        det = M[:, 0] * M[:, 3] - M[:, 1] * M[:, 2]
    else:  # n == 3
        p, q, r, s = _ADJ3
        adj = M[:, p] * M[:, q] - M[:, r] * M[:, s]
        det = (M[:, :3] * adj[:, :3]).sum(axis=1)
    return M, det, adj


Bases = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
              NDArray[np.float64]]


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
    (X, Minv_t, b_B, aux) or None
        For every nonsingular n-row subset B (``|det A_B| > 1e-9`` on unit rows) whose
        basic point ``x_B = A_B^{-1} b_B`` satisfies ``A x_B <= b + 1e-10 (1 + |b|)``:
        ``X[c] = x_B``, ``Minv_t[c] = A_B^{-T}`` (as computed: the certificate of
        :func:`bases_support` bounds its error), ``b_B[c]`` and the constants of that
        bound, ``aux[c] = (n (e R + rounding), n (R + max |b_B|))`` with
        ``|d - A_B' (A_B^{-T} d)|_inf <= e |d|_inf`` (the measured residual of the
        inverse plus rounding) and R the radius of the basic points. ``None`` when there
        are more than ``BASIS_MAX`` subsets or none is feasible (then the caller uses
        LPs).

    Notes
    -----
    Depends on the set only, so a polytope caches it. Every vertex of the set is the
    basic point of some basis; a vertex whose bases are all ill-conditioned is missed,
    which :func:`bases_support` detects (an undecided direction), so nothing here is a
    completeness claim. Cost: closed-form adjugates in 2-D and 3-D (a few elementwise
    products over the C(m, n) subsets), one batched determinant and solve beyond; one
    (C, m) feasibility product and one batched (F, n, n) product for the residuals of
    the F feasible bases.
    """
    m, n = A.shape
    C = basis_count(m, n)
    if C == 0 or C > BASIS_MAX:
        return None
    idx = _bases(m, n)
    if 2 <= n <= 3:
        Mf, det, adj = _adjugates(A, m, n)
        good = np.abs(det) > 1e-9
        # singular bases get a dummy divisor and are dropped with the infeasible ones
        # below (no division by zero, one pass over all C bases)
        Minv_t = (adj / np.where(good, det, 1.0)[:, None]).reshape(C, n, n)
        M = Mf.reshape(C, n, n)
        bB = b[idx]
        X = np.einsum("ci,cij->cj", bB, Minv_t)  # x_B = A_B^{-1} b_B = sum_i b_i (A_B^{-T})_i
    else:
        M = A[idx]  # (C, n, n): the rows of each basis
        good = np.abs(np.linalg.det(M)) > 1e-9
        if not good.any():
            return None
        idx, M = idx[good], M[good]
        good = good[good]
        bB = b[idx]
        # one batched LAPACK solve gives each basic point and A_B^{-1}
        S = np.linalg.solve(M, np.concatenate(
            (bB[:, :, None], np.broadcast_to(np.eye(n), M.shape)), axis=2))
        X, Minv_t = S[:, :, 0], S[:, :, 1:].transpose(0, 2, 1)
    bound = b + BASIS_FEAS * (1.0 + np.abs(b))
    feas = good & (bound >= X @ A.T).all(axis=1)
    keep = np.flatnonzero(feas)
    if keep.size == 0:
        return None
    Minv_t, M = Minv_t[keep], M[keep]
    # what the certificate needs about each inverse, once per set: the residual of
    # A_B' (A_B^{-T} d) = d (row-sum norm of I - A_B' A_B^{-T}, plus the rounding of that
    # norm and of the product y = A_B^{-T} d: 2 n^3 eps |A_B^{-T}|), so that
    # |d - A_B' y|_inf <= e |d|_inf, and max |A_B^{-T}| for the rounding of d'x_B
    X, bB = X[keep], bB[keep]
    size = np.abs(Minv_t).max(axis=(1, 2))
    R = M.transpose(0, 2, 1) @ Minv_t
    R -= np.eye(n)
    # row-sum norm <= n max |entry|, plus the rounding of y = A_B^{-T} d: 2 n^3 eps size
    E = np.abs(R, out=R).max(axis=(1, 2))
    # the set's constants of the bound of bases_support, folded in once: R, max |b_B|
    radius = math.sqrt(n) * (1.0 + float(np.abs(X).max()))
    bmax = float(np.abs(bB).max())
    aux = np.empty((keep.size, 2))
    # per |d|_inf: the residual term n e R and the rounding of d'x_B against y'b_B
    aux[:, 0] = E * (n * n * radius) + size * (
        n * radius * 2.0 * n ** 3 * _EPS + 8.0 * (n + 2) * n * n * _EPS * (bmax + radius))
    aux[:, 1] = n * (bmax + radius)  # per unit of negative multiplier
    return X, Minv_t, bB, aux


#: float64 unit roundoff
_EPS = float(np.finfo(np.float64).eps)


def bases_support(bases: Bases, D: NDArray[np.float64]
                  ) -> tuple[NDArray[np.float64], NDArray[np.bool_]] | None:
    """Support values in the directions ``D`` from :func:`feasible_bases`, each proven.

    Parameters
    ----------
    bases : (X, Minv_t, b_B, aux)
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
    basis B with multipliers ``y = A_B^{-T} d`` (as computed), every x in P satisfies
    ``d'x = y^+'A_B x + y^-'A_B x + r'x <= y'b_B + n (|r|_inf R + |y^-|_inf (R + |b|))``
    with the residual ``r = d - A_B' y`` bounded through the *measured* residual of the
    inverse (``aux``; an inaccurate inverse cannot certify a wrong value) and R a bound
    on |x| (unit rows); ``y'b_B`` is evaluated as ``d'x_B`` plus the rounding between
    the two. The least such bound over the bases with ``y >= -1e-10 max(1, n max |d_i|)``
    (dual feasible up to rounding) is the value returned: an upper bound of
    ``h_P(d)``, on the larger side (a too-small support makes a Pontryagin difference
    too large). R = ``sqrt(n) (1 + max |x_B|)``, the basic points' radius, is a
    first-order bound as in the facet matching of ``_hv``; it enters only through
    terms of 1e-10 and below. The best basic point ``max d'x_B`` is a lower bound
    (feasible to 1e-10 (1 + |b|)); a value is accepted only when the two are within
    ``1e-9 (1 + |h|)``. When P is bounded along d, the simplex method's optimal basis
    is such a B, so a direction stays undecided only if that basis was ill-conditioned
    (dropped by :func:`feasible_bases`) or P is unbounded along d.
    Cost: one (bases x directions x n) product and a few (bases x directions)
    operations, about 15 numpy calls (their fixed cost dominates on small sets).
    """
    X, Minv_t, _, aux = bases  # b_B enters through X and aux
    F, n = X.shape
    k = D.shape[0]
    if F * k > BASIS_WORK:
        return None
    Dt = D.T
    dmax = float(np.abs(D).max())
    tol_neg = BASIS_DUAL * max(1.0, n * dmax)  # |d|_1 <= n max |d_i|
    Y = Minv_t @ Dt  # (F, n, k): Y[c, :, j] = A_B^{-T} d_j, the multipliers of basis c
    Ymin = Y.min(axis=1)
    P = X @ Dt  # d'x_B = y'b_B up to the rounding bounded in aux
    # per basis: the residual |d - A_B' y|_inf <= e |d|_inf times n R, the rounding of
    # d'x_B against y'b_B (aux[:, 0], per |d|_inf) and n (R + |b|) per unit of y^-
    bound = P + (np.maximum(-Ymin, 0.0) * aux[:, 1:] + dmax * aux[:, :1])
    upper = np.where(Ymin >= -tol_neg, bound, np.inf).min(axis=0)
    lower = P.max(axis=0)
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
