"""The radial proof for sets with degenerate vertices and non-simplex facets (#16).

:func:`selftrig.sets._hv.radial_certificate` proves a vertex list complete when every
facet is a simplex (a row touching exactly n listed points). The sets of exact tubes
have facets with many points and vertices on many rows; there the proof runs on a
*pulling triangulation* of every facet, built from the incidence alone: a d-face with
more than d + 1 points is the cone from its first point over its own facets (the largest
sets of its points shared with another row) that do not contain that point, down to the
edges. The degree argument of the radial proof does not need the triangulation to be a
true one: any family of oriented simplices, each with its points on one row, whose
boundaries cancel (every (n-1)-face twice, with opposite orientations) and whose
orientations seen from the centre c are all known, covers every ray from c, so
``P ⊆ c + (1 + η)(conv(V) - c)`` with the same ``η`` as there. A wrong incidence or a
sliver simplex breaks the cycle or the orientation test, and the proof declines.

Two more tests make the list *exactly* the vertex set: every listed point's rows have
rank n (``s_min > INC_CONDITION``, so it is not inside an edge or facet), and no two
points have the same rows (a vertex listed twice).

:func:`facet_simplices` is the triangulation and :func:`pulled_certificate` the proof
(plain numpy and Python: the specification; cost O(k m n) for the incidence and a few
small sets per face).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from selftrig.sets import _hv, _lines3
from selftrig.tolerance import Tolerance

#: the pulling triangulation declines beyond this many simplices (a face lattice that
#: large is cheaper for the hull routes)
PULLED_MAX_SIMPLICES = 20_000


def _maximal(sets: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The distinct rows of the boolean (r, p) ``sets`` that are not strictly contained
    in another row, in their first order."""
    uniq = np.unique(sets, axis=0)
    if uniq.shape[0] <= 1:
        return uniq
    S = uniq.astype(np.int64)
    inside = S.sum(axis=1)[:, None] == (S @ S.T)  # row r inside row q
    np.fill_diagonal(inside, False)
    return uniq[~inside.any(axis=1)]


def _pull(pts: NDArray[np.int64], d: int, inc: NDArray[np.bool_], out: list[tuple[int, ...]]
          ) -> bool:
    """Append the pulling triangulation of the d-face on the points ``pts`` (sorted) to
    ``out`` as sorted tuples of d + 1 points; False when the face lattice is not one of a
    polytope (an edge with more than two points, a face with too few)."""
    p = pts.size
    if p < d + 1:
        return False
    if p == d + 1:
        out.append(tuple(int(i) for i in pts))
        return True
    if d == 1:
        return False
    sub = inc[pts]
    cnt = sub.sum(axis=0)
    cols = np.flatnonzero((cnt >= d) & (cnt < p))
    if cols.size == 0:
        return False
    start = len(out)
    for s in _maximal(sub[:, cols].T):
        if s[0]:
            continue  # contains the apex pts[0]: not in the cone
        mark = len(out)
        if not _pull(pts[s], d - 1, inc, out):
            return False
        if len(out) > PULLED_MAX_SIMPLICES:
            return False
        head = int(pts[0])
        out[mark:] = [(head, *t) for t in out[mark:]]
    return len(out) > start


def facet_simplices(inc: NDArray[np.bool_], n: int
                    ) -> tuple[NDArray[np.int64], NDArray[np.int64]] | None:
    """A pulling triangulation of the facets of the incidence ``inc`` in dimension n.

    Parameters
    ----------
    inc : ndarray of bool, shape (k, m)
        ``inc[p, i]``: listed point p lies on row i.
    n : int
        The dimension (each simplex has n points).

    Returns
    -------
    (F, rows) or None
        ``F`` (f, n) sorted point indices per simplex, ``rows`` (f,) the row each simplex
        lies on; None when the incidence is not a polytope's (see :func:`_pull`) or the
        triangulation exceeds ``PULLED_MAX_SIMPLICES``.

    Notes
    -----
    The facets are the rows touching at least n points whose point set is not strictly
    inside another row's (a row touching a lower face is left out), one row per point
    set (nearly parallel rows through the same points count once).
    """
    cnt = inc.sum(axis=0)
    cand = np.flatnonzero(cnt >= n)
    if cand.size <= n:
        return None
    sets = inc[:, cand].T
    uniq, first = np.unique(sets, axis=0, return_index=True)
    S = uniq.astype(np.int64)
    inside = S.sum(axis=1)[:, None] == (S @ S.T)
    np.fill_diagonal(inside, False)
    keep = ~inside.any(axis=1)
    simplices: list[tuple[int, ...]] = []
    rows: list[int] = []
    for s, j in zip(uniq[keep], cand[first[keep]], strict=False):
        mark = len(simplices)
        if not _pull(np.flatnonzero(s), n - 1, inc, simplices):
            return None
        if len(simplices) > PULLED_MAX_SIMPLICES:
            return None
        rows.extend([int(j)] * (len(simplices) - mark))
    if len(simplices) <= n:
        return None
    return np.array(simplices, dtype=np.int64), np.array(rows, dtype=np.int64)


def _rank_n(G: NDArray[np.float64]) -> bool:
    """Whether the symmetric n x n ``G - INC_CONDITION^2 I`` has a Cholesky factor (all
    pivots positive): ``λ_min(G) > INC_CONDITION^2`` up to rounding (the kernel runs the
    same loop)."""
    n = G.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        s = G[j, j] - _hv.INC_CONDITION ** 2 - float(L[j, :j] @ L[j, :j])
        if not s > 0.0:
            return False
        L[j, j] = math.sqrt(s)
        for i in range(j + 1, n):
            L[i, j] = (G[i, j] - float(L[i, :j] @ L[j, :j])) / L[j, j]
    return True


def _distinct_vertices(inc: NDArray[np.bool_], A: NDArray[np.float64]) -> bool:
    """Whether every point's rows ``A_I`` have ``s_min > INC_CONDITION`` (so it is not
    inside an edge or a facet) and no two points lie on the same rows (a vertex twice)."""
    for on in inc:
        AI = A[on]
        if not _rank_n(AI.T @ AI):
            return False
    return bool(np.unique(inc, axis=0).shape[0] == inc.shape[0])


def pulled_certificate(V: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64],
                       tol: Tolerance, window: float = _hv.INC_ACTIVE) -> bool:
    """Prove without LP or hull that ``V`` is the vertex set of ``P = {A x <= b}``.

    Parameters
    ----------
    V : ndarray, shape (k, n)
        Candidate vertices, n >= 2.
    A : ndarray, shape (m, n)
        Unit constraint rows.
    b : ndarray, shape (m,)
        Right-hand sides.
    tol : Tolerance
        ``tol.abs`` bounds how far P may reach beyond conv(V).
    window : float
        A point within ``window (1 + max |b|)`` of a row lies on it (the incidence; the
        proof holds for any, its bounds use the slacks themselves).

    Returns
    -------
    bool
        True when proven: every listed point is feasible to ``1e-10``, is a vertex (rank-n
        rows, no repeat), and every point of P lies within ``tol.abs / 2`` of conv(V).
        False when the proof does not apply; the caller then takes another route.

    Notes
    -----
    The proof of :func:`selftrig.sets._hv.radial_certificate` (see its Notes) on the
    simplices of :func:`facet_simplices` instead of the simplex rows, with the bounds
    taken per simplex s: it lies on its row j within ``δ_s`` (the largest slack of its
    points), its orientation ``sign det(V_s - c)`` must be known (``|det| >= SIGN_DET
    r_s^n``, r_s the largest ``|v - c|`` of its points, which bounds the determinant's
    rounding as ``rv`` does there; every simplex: a sliver declines), and the oriented
    simplices must form a cycle. A ray from c meets some simplex s at q (in conv(V),
    ``|q - c| <= r_s``) and leaves P before ``c + (1 + η_s)(q - c)``, ``η_s = δ_s /
    (D_j - 2 δ_s)`` (``D_j = b_j - a_j'c``, lowered by δ_s for its rounding), so every
    point of P lies within ``max_s η_s r_s`` of conv(V); that must be at most
    ``tol.abs / 2``. Direction: P may reach ``tol.abs / 2`` beyond conv(V) (unsafe
    side); the listed points are inside P up to ``1e-10``.
    """
    k, n = V.shape
    m = A.shape[0]
    if n < 2 or k <= n or m <= n:
        return False
    R = V @ A.T - b
    if not float(R.max()) <= 1e-10:
        return False
    bmax = float(np.abs(b).max())
    vmax = float(np.abs(V).max())
    inc = -window * (1.0 + bmax) <= R
    if not _distinct_vertices(inc, A):
        return False
    tri = facet_simplices(inc, n)
    if tri is None:
        return False
    F, rows = tri
    Y = V - V.sum(axis=0) * (1.0 / k)
    # D_j = b_j - a_j'c per row, delta_s the largest slack of simplex s's points on its
    # row, r_s the largest |v - c| of its points (each rounded up)
    D = R.sum(axis=0) * (-1.0 / k)
    margin = 1e-15 * (1.0 + bmax + n * vmax)
    delta = np.maximum(-R[F, rows[:, None]].min(axis=1), 0.0) + margin
    dlo = D[rows] - delta
    if not np.all(dlo > delta):
        return False
    radius = np.sqrt((Y * Y).sum(axis=1)) * (1.0 + 1e-12) + margin
    r = radius[F].max(axis=1)
    if not float((delta / (dlo - delta) * r).max()) <= 0.5 * tol.abs:
        return False
    X = Y[F]
    det = np.linalg.det(X) if F.shape[0] <= 64 else _hv._dets(X)
    if not np.all(np.abs(det) >= _hv.SIGN_DET * r ** n):
        return False
    if not np.bincount(F.ravel(), minlength=k).all():
        return False
    return _hv._oriented_closure(F, np.sign(det).astype(np.int64), k)


def pulled_check(V: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64],
                 tol: Tolerance, window: float = _hv.INC_ACTIVE) -> bool:
    """:func:`pulled_certificate` by the compiled kernel when it is built, else numpy.

    Parameters
    ----------
    V, A, b, tol, window
        As in :func:`pulled_certificate`.

    Returns
    -------
    bool
        The certificate's answer (``tests/sets/test_pulled.py`` holds the kernel and the
        specification together).
    """
    kern = _lines3._vkernel
    n = V.shape[1]
    if kern is None or n > 8:
        return pulled_certificate(V, A, b, tol, window)
    c = np.ascontiguousarray
    return bool(kern.pulled(c(V, dtype=np.float64), c(A, dtype=np.float64),
                            c(b, dtype=np.float64), n, float(tol.abs), float(window)))
