"""Redundancy removal and Fourier-Motzkin elimination on H-representations."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from selftrig.errors import SolverError
from selftrig.optim import Status, solve_lp
from selftrig.tolerance import Tolerance


def normalise_rows(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], bool]:
    """Scale rows to unit 2-norm, drop ``0 <= b`` rows; return ``(A, b, trivially_empty)``.

    A row with norm <= ``tol.zero`` is read as ``0 x <= b``: dropped when ``b >= -tol.zero``,
    otherwise the set is empty.
    """
    norms = np.linalg.norm(A, axis=1)
    zero = norms <= tol.zero
    empty = bool(np.any(b[zero] < -tol.zero))
    keep = ~zero
    A = A[keep] / norms[keep, None]
    b = b[keep] / norms[keep]
    return A, b, empty


def dedupe_rows(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Merge rows with the same (normalised) normal, keeping the smallest right-hand side.

    Exact: of two parallel constraints with the same direction only the tighter binds.
    """
    if A.shape[0] <= 1:
        return A, b
    # a 1e-12 grid on unit rows: only numerical duplicates are merged (near-parallel rows
    # are left to the LP test, since merging them could enlarge a large set)
    key = np.round(A * 1e12).astype(np.int64)
    _, inverse = np.unique(key, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    n_groups = int(inverse.max()) + 1
    best_b = np.full(n_groups, np.inf)
    np.minimum.at(best_b, inverse, b)
    first = np.full(n_groups, -1)
    order = np.argsort(b, kind="stable")
    for idx in order[::-1]:
        first[inverse[idx]] = idx  # ends at the index of the smallest b in each group
    return A[first], best_b


def bounding_box(A: NDArray[np.float64], b: NDArray[np.float64]
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Return ``(lower, upper)`` of the smallest box around {A x <= b} (inf where unbounded).

    Returns ``None`` when the set is empty.
    """
    n = A.shape[1]
    lower = np.empty(n)
    upper = np.empty(n)
    for j in range(n):
        for sign, out in ((1.0, upper), (-1.0, lower)):
            c = np.zeros(n)
            c[j] = -sign
            res = solve_lp(c, A, b)
            if res.status is Status.OPTIMAL:
                out[j] = -res.fun * sign
            elif res.status is Status.UNBOUNDED:
                out[j] = np.inf * sign
            elif res.status is Status.INFEASIBLE:
                return None
            else:
                raise SolverError(f"bounding-box LP failed: {res.status.value}",
                                  status=res.status, backend=res.backend)
    return lower, upper


def remove_redundant(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Return a minimal H-representation of {A x <= b}, or ``None`` if it is empty.

    Notes
    -----
    Rows are normalised and deduplicated first. A cheap outer filter then drops every row
    that the bounding box already implies (``b_i >= h_box(a_i)``, exact: the box contains the
    set). The remaining rows are tested one LP each: row i is redundant if
    ``max a_i'x`` subject to the other kept rows is ``<= b_i + tol.abs (1 + |b_i|)``.
    Cost: ``2 n`` LPs for the box plus one LP per surviving row.
    Direction: a removed row can enlarge the set by at most ``tol.abs (1 + |b_i|)`` along
    its normal (1e-9 by default), far below the membership tolerance ``tol.feas``.
    """
    A, b = dedupe_rows(A, b, tol)
    m, n = A.shape
    if m == 0:
        return A, b
    box = bounding_box(A, b)
    if box is None:
        return None
    lower, upper = box
    with np.errstate(invalid="ignore"):
        hbox = np.where(A > 0, A * upper, A * lower)
    hbox = np.where(A == 0, 0.0, hbox).sum(axis=1)
    keep = ~(b >= hbox + tol.abs * (1 + np.abs(b)))
    # a row strictly inactive on the whole set is redundant (convexity), even several at once
    idx = list(np.flatnonzero(keep))
    i = 0
    while i < len(idx):
        row = idx[i]
        others = [r for r in idx if r != row]
        if not others:
            break
        c = -A[row]
        Ab = np.vstack([A[others], A[row][None, :]])
        bb = np.concatenate([b[others], [b[row] + 1.0 + abs(b[row])]])
        res = solve_lp(c, Ab, bb)
        if res.status is Status.OPTIMAL:
            if -res.fun <= b[row] + tol.abs * (1.0 + abs(b[row])):
                idx.pop(i)
                continue
        elif res.status is Status.INFEASIBLE:
            return None
        elif res.status is not Status.UNBOUNDED:
            raise SolverError(f"redundancy LP failed: {res.status.value} ({res.message})",
                              status=res.status, backend=res.backend)
        i += 1
    sel = np.array(idx, dtype=int)
    return A[sel], b[sel]


def fourier_motzkin(A: NDArray[np.float64], b: NDArray[np.float64], j: int, tol: Tolerance
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Eliminate variable ``j`` from {A x <= b} (exact projection; no redundancy removal).

    Notes
    -----
    Rows with positive and negative coefficient of x_j are combined pairwise, so ``p``
    positive and ``q`` negative rows give ``p q`` new rows plus the rows free of x_j.
    """
    col = A[:, j]
    pos = col > tol.zero
    neg = col < -tol.zero
    zero = ~(pos | neg)
    Ap, bp = A[pos] / col[pos, None], b[pos] / col[pos]
    An, bn = A[neg] / (-col[neg, None]), b[neg] / (-col[neg])
    new_A = (Ap[:, None, :] + An[None, :, :]).reshape(-1, A.shape[1])
    new_b = (bp[:, None] + bn[None, :]).reshape(-1)
    A_out = np.vstack([A[zero], new_A])
    b_out = np.concatenate([b[zero], new_b])
    A_out = np.delete(A_out, j, axis=1)
    A_out[np.abs(A_out) <= tol.zero * 1e-2] = 0.0
    return A_out, b_out
