"""Redundancy removal and Fourier-Motzkin elimination on H-representations."""

from __future__ import annotations

import logging

import numpy as np
from numpy.typing import NDArray

from selftrig.errors import EmptySetError
from selftrig.optim import LPModel, Status, solve_lp
from selftrig.sets._lp import lp_chebyshev
from selftrig.tolerance import Tolerance


def row_norms(A: NDArray[np.float64]) -> NDArray[np.float64]:
    """Euclidean norms of the rows of ``A`` (m, n >= 1), the squares summed column by column.

    The order is fixed (``a_1^2 + a_2^2 + ...``, each term rounded, left to right), so the
    norms are the same bits on every machine and in the compiled constructor kernel
    (``_vkernel.unit_rows``); numpy's ``einsum`` sums in SIMD lanes whose width depends on
    the CPU. Overflows to inf for entries beyond ~1e154 (callers rescale those rows).
    """
    with np.errstate(over="ignore", invalid="ignore"):  # inf / NaN are the callers' test
        s = A[:, 0] * A[:, 0]
        for j in range(1, A.shape[1]):
            s += A[:, j] * A[:, j]
        return np.sqrt(s)


def normalise_rows(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], bool]:
    """Scale rows to unit 2-norm, drop ``0 <= b`` rows; return ``(A, b, trivially_empty)``.

    A row with norm <= ``tol.zero`` is read as ``0 x <= b``: dropped when ``b >= -tol.zero``,
    otherwise the set is empty. Norms of rows with entries beyond ~1e154 are computed on the
    row scaled by its largest entry (the plain sum of squares overflows).
    """
    norms = row_norms(A) if A.shape[1] else np.zeros(A.shape[0])
    if not np.all(np.isfinite(norms)):
        # squares above ~1e308 overflow (rows of norm >~ 1e154): an inf norm would turn the
        # row into 0 x <= 0 and drop a real constraint (a set too large); scale first
        big = ~np.isfinite(norms)
        scale = np.abs(A[big]).max(axis=1)
        norms = norms.copy()
        norms[big] = scale * np.linalg.norm(A[big] / scale[:, None], axis=1)
    zero = norms <= tol.zero
    if not zero.any():  # the common case: no row to drop, no mask copies
        return A / norms[:, None], b / norms, False
    empty = bool(np.any(b[zero] < -tol.zero))
    keep = ~zero
    A = A[keep] / norms[keep, None]
    b = b[keep] / norms[keep]
    return A, b, empty


def dedupe_rows(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Merge rows with the same (normalised) normal, keeping the smallest right-hand side.

    Notes
    -----
    Exact: of two parallel constraints with the same direction only the tighter binds.
    Normals are compared on a 1e-12 grid, so only numerical duplicates are merged
    (near-parallel rows are left to the LP test, since merging them could enlarge a large
    set). Vectorised: one ``np.unique`` and one ``lexsort``, O(m log m).
    """
    if A.shape[0] <= 1:
        return A, b
    key = np.round(A * 1e12).astype(np.int64)
    _, inverse = np.unique(key, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    order = np.lexsort((b, inverse))  # by group, then by increasing b
    grp = inverse[order]
    first = order[np.concatenate([[True], grp[1:] != grp[:-1]])]
    first.sort()  # keep the original row order of the survivors
    return A[first], b[first]


#: right-hand side that HiGHS reads as +inf (its ``infinite_bound`` is 1e20): a dropped row
_FREE_ROW = 1e30

logger = logging.getLogger(__name__)


def retry_max(c: NDArray[np.float64], A: NDArray[np.float64], rhs: NDArray[np.float64]
              ) -> tuple[Status, float]:
    """Re-solve ``max c'x s.t. A x <= rhs`` (rows with ``rhs >= _FREE_ROW`` omitted) cold.

    Used when the warm-started HiGHS model reports a numerical failure: the same LP is
    re-solved from scratch with HiGHS, then with the SciPy backend, on the active rows only
    (the 1e30 "free" rows of the warm model are a frequent cause of HiGHS trouble), and
    rescaled so that the largest |rhs| is 1. Returns ``(status, max)``; the status is
    ``NUMERICAL_ERROR`` when every attempt failed (the caller must then *keep* the row
    it was testing: keeping an unproven row is safe, dropping it is not).
    """
    act = rhs < _FREE_ROW
    Aa, ba = A[act], rhs[act]
    scale = max(1.0, float(np.abs(ba).max(initial=0.0)))
    for backend in ("highspy", "scipy"):
        res = solve_lp(-c, Aa, ba / scale, backend=backend)
        if res.status is Status.OPTIMAL:
            return res.status, -res.fun * scale
        if res.status in (Status.INFEASIBLE, Status.UNBOUNDED):
            return res.status, float("nan")
    return Status.NUMERICAL_ERROR, float("nan")


def bounding_box(A: NDArray[np.float64], b: NDArray[np.float64]
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Return ``(lower, upper)`` of the smallest box around {A x <= b} (inf where unbounded).

    Returns ``None`` when the set is empty. Cost: 2n warm-started LPs over one model.
    """
    n = A.shape[1]
    h, statuses = LPModel(A, b).maximize_many(np.vstack([np.eye(n), -np.eye(n)]))
    D = np.vstack([np.eye(n), -np.eye(n)])
    h = np.array(h, dtype=np.float64)
    for i, st in enumerate(statuses):
        if st is Status.INFEASIBLE:
            return None
        if st not in (Status.OPTIMAL, Status.UNBOUNDED):
            st2, val = retry_max(D[i], A, b)
            if st2 is Status.INFEASIBLE:
                return None
            # an unknown bound is +inf: a larger box only prunes fewer rows (safe)
            h[i] = val if st2 is Status.OPTIMAL else np.inf
            logger.debug("bounding-box LP %d failed (%s); re-solved: %s", i, st.value, st2.value)
    return -h[n:], h[:n]


def _interval(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
              ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Closed-form minimal H-rep of a 1-D set (unit rows are +1 or -1)."""
    a = A[:, 0]
    pos, neg = np.flatnonzero(a > 0), np.flatnonzero(a < 0)
    rows = []
    if pos.size:
        rows.append(int(pos[np.argmin(b[pos])]))
    if neg.size:
        rows.append(int(neg[np.argmin(b[neg])]))
    if pos.size and neg.size:
        hi, lo = b[rows[0]], -b[rows[1]]
        if lo > hi + tol.abs * (1.0 + max(abs(hi), abs(lo))):
            return None
    sel = np.array(rows, dtype=int)
    return A[sel], b[sel]


def _polar_hull_pays(m: int, n: int) -> bool:
    """Whether the qhull polar-hull path is expected to beat one LP per row.

    Measured (``benchmarks/bench_projection.py``): qhull's hull cost grows like the number
    of hull facets, about m^(n/2); in 8-D a 130-row set took 2.0 s (130 LPs: 0.1 s) and a
    1484-row set did not finish in 3 min (LPs: 3.9 s); in 6-D the polar points of
    projected sets are nearly degenerate and qhull often fails after a second of work.
    """
    return n <= 4 or (n <= 6 and m <= 300)


def remove_redundant(
        A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance, *,
                     method: str = "auto"
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Return a minimal H-representation of {A x <= b}, or ``None`` if it is empty.

    Notes
    -----
    Rows are normalised and deduplicated first; 1-D sets are reduced in closed form.

    Fast path (compact sets with a Chebyshev radius above ``1e-7``): one Chebyshev LP
    and one qhull call on the polar points ``a_i / (b_i - a_i'c)``
    (:func:`selftrig.sets._hv.facet_rows_dual_hull`); every row it drops is then *verified*
    redundant by checking it at every vertex of the kept rows' polytope, so a qhull
    rounding error can only keep a row, never lose one.

    LP path (unbounded, lower-dimensional or thin sets, or when qhull declines): a
    bounding box (2n LPs) drops every row the box already implies with margin
    ``tol.abs (1 + |b_i|)`` (exact: a row strictly inactive on the set is redundant, even
    several at once). Each remaining row is then tested by one warm-started LP over a
    single :class:`selftrig.optim.LPModel` (rows are toggled through their right-hand
    sides): row i is redundant if ``max a_i'x`` subject to the other kept rows is
    ``<= b_i + tol.abs (1 + |b_i|)``.

    ``method="lp"`` forces the LP path (used to cross-check the fast path in tests).

    Inside a :func:`selftrig.sets._projection.time_budget` scope (a tube step with
    ``budget_seconds``) the LP loop raises
    :class:`selftrig.sets._projection.ProjectionBudgetError` before it starts when its
    estimate (:func:`selftrig.sets._projection.estimate_lp_seconds`, one LP per candidate
    row) exceeds the time left, and between LPs once the time has run out.

    Direction: a removed row can enlarge the set by at most ``tol.abs (1 + |b_i|)`` along
    its normal (1e-9 by default), far below the membership tolerance ``tol.feas``.
    """
    A, b = dedupe_rows(A, b, tol)
    m, n = A.shape
    if m == 0:
        return A, b
    if n == 1:
        return _interval(A, b, tol)
    from selftrig.sets import _hv  # _hv imports this module

    try:
        center, radius = lp_chebyshev(A, b)
    except EmptySetError:
        return None
    thick = radius > 1e-7 * (1.0 + float(np.abs(center).max()))
    if method == "auto" and np.isfinite(radius) and thick and _polar_hull_pays(m, n):
        keep = _hv.facet_rows_dual_hull(A, b, center, tol)
        if keep is not None:
            return A[keep], b[keep]
    box = bounding_box(A, b)
    if box is None:
        return None
    lower, upper = box
    with np.errstate(invalid="ignore"):
        hbox = np.where(A > 0, A * upper, A * lower)
    hbox = np.where(A == 0, 0.0, hbox).sum(axis=1)
    cand = np.flatnonzero(~(b >= hbox + tol.abs * (1 + np.abs(b))))
    if cand.size <= 1:
        return A[cand], b[cand]
    Ac, bc = A[cand], b[cand]
    # inside a tube step's time budget: the loop is refused before it starts when its
    # estimate exceeds the time left, and stopped between LPs once the time has run out
    from selftrig.sets._projection import check_time, estimate_lp_seconds, guard_time

    what = f"the redundancy LPs of {cand.size:,} rows in {n}-D"
    guard_time(estimate_lp_seconds(cand.size, cand.size), what,
               why="so the loop was not started")
    model = LPModel(Ac, bc)
    rhs = bc.copy()
    kept = np.ones(cand.size, dtype=bool)
    for i in range(cand.size):
        if kept.sum() <= 1:
            break
        if i % 64 == 63:
            check_time(what)
        rhs[i] = bc[i] + 1.0 + abs(bc[i])  # relaxed, so that the LP stays bounded
        model.set_rhs(rhs)
        res = model.maximize(Ac[i])
        if res.status is Status.OPTIMAL:
            if res.fun <= bc[i] + tol.abs * (1.0 + abs(bc[i])):
                kept[i] = False
                rhs[i] = _FREE_ROW
                continue
        elif res.status is Status.INFEASIBLE:
            return None
        elif res.status is not Status.UNBOUNDED:
            # numerical failure of the warm model: re-solve cold / other backend; a row
            # that cannot be proven redundant is kept (toward safety: the set never grows)
            st2, val = retry_max(Ac[i], Ac, rhs)
            logger.debug("redundancy LP of row %d failed (%s); re-solved: %s", i,
                         res.status.value, st2.value)
            model = LPModel(Ac, bc)  # a fresh instance: the failed basis is not reused
            if st2 is Status.OPTIMAL and val <= bc[i] + tol.abs * (1.0 + abs(bc[i])):
                kept[i] = False
                rhs[i] = _FREE_ROW
                continue
        rhs[i] = bc[i]
    return Ac[kept], bc[kept]
