"""Vertex enumeration at n = 3..6 by one *untriangulated* qhull call on the polar points (#16).

:func:`vertices_4d` is :func:`selftrig.sets._hv.vertices_polar` without qhull's
triangulation and with its post-merge checks switched off: on the degenerate polar of a
simplicial polytope (hulls of points: every vertex on 6-30 rows) qhull spends most of its
time on ``Qt`` and on re-checking merged facets, none of which the proof needs. The
result is proven by :func:`selftrig.sets._hv.radial_certificate` (simplex facets),
:func:`selftrig.sets._hv.certify_complete` (simple vertices) or, when both decline, by the
hull of the list with every facet matched to a row; anything else returns ``None`` and the
caller takes another route. qhull's output is only a proposal.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from selftrig.sets._hv import (
    POLAR_MIN_DEPTH,
    _facets_matched,
    _polish,
    _well_rounded,
    certify_complete,
    qhull_merged,
    radial_check,
)
from selftrig.tolerance import Tolerance

__all__ = ["QHULL_OPTIONS", "vertices_4d"]

#: qhull options of the polar hull: no triangulation (``Qt`` is *not* required), ``Q3``
#: (keep redundant vertices of merged facets), ``Q5`` (no outer-plane check after
#: merging), ``Q8`` (skip near-inside points). Measured round-robin on the facets of the
#: hulls of 12 points of ``benchmarks/bench_vertex_n4.py`` (load 1.3-2, one BLAS thread),
#: qhull alone per raw cdd call: 0.57-0.69 at n = 4 (36 rows; with ``Qt`` and the
#: triangulation of ``vertices_polar``: 0.8), 0.47-0.69 at n = 5 (58-60 rows). No other
#: option set tried (Q0 fails; QJ, Qx, Q4, Q6, Q9, Q12, C-0, Qs ...) was faster and always
#: proven. The checks they skip only concern qhull's own output, which the proof re-derives
QHULL_OPTIONS = b"Q3 Q5 Q8"
#: dimensions the route accepts
MIN_DIM, MAX_DIM = 3, 6


def _interior_centre(A: NDArray[np.float64], b: NDArray[np.float64]
                     ) -> NDArray[np.float64] | None:
    """A point c with ``b - A c > POLAR_MIN_DEPTH max(b - A c)`` found without LP, or None.

    Called when the origin is not clearly inside: the least-squares fit ``A c + t = b``
    (every row at the same distance t from c; exact for a polytope with an inscribed
    sphere touching every facet, a fair guess for round sets). Cost: one
    (n + 1)-square normal-equation solve.
    """
    m, n = A.shape
    M = np.empty((m, n + 1))
    M[:, :n] = A
    M[:, n] = 1.0
    try:
        z = np.linalg.solve(M.T @ M, M.T @ b)
    except np.linalg.LinAlgError:
        return None
    c = np.asarray(z[:n], dtype=np.float64)
    s = b - A @ c
    if float(s.min()) > POLAR_MIN_DEPTH * float(s.max()):
        return c
    return None


def _polar_facets(P: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """Equations ``w'p + o = 0`` (f, n + 1) of qhull's merged facets of conv(P), or None.

    One ``_Qhull`` call with :data:`QHULL_OPTIONS` and no triangulation (scipy's private
    class, as in ``_hv._hull_facets``); ``None`` when qhull fails or the private
    interface is missing (the caller then declines).
    """
    got = qhull_merged(P, QHULL_OPTIONS)
    return None if got is None else got[1]


def vertices_4d(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                ) -> NDArray[np.float64] | None:
    """Vertices of ``{A x <= b}`` by one untriangulated polar hull, proven complete, or ``None``.

    Parameters
    ----------
    A : ndarray, shape (m, n)
        Unit constraint rows (norms within 1e-12 of 1), ``3 <= n <= 6``, ``m > n``.
    b : ndarray, shape (m,)
        Right-hand sides.
    tol : Tolerance
        ``tol.abs`` bounds how far the set may reach beyond the hull of the result (the
        direction of the proofs, see Notes).

    Returns
    -------
    ndarray, shape (k, n), or None
        The vertices when proven complete; ``None`` when no interior point is found
        without LP, qhull fails, or neither proof applies (the caller falls back).

    Notes
    -----
    Polarity about an interior point c (the origin when ``b > 0``, else the mean of the
    least-squares centre of :func:`_interior_centre` when it is clearly inside): the
    vertices of P are ``c + v`` for the facets ``{p : v'p = 1}`` of ``conv{a_i / (b_i -
    a_i'c)}``, so qhull's facet ``w'p + o = 0`` gives ``v = -w / o``. Without ``Qt``, a
    degenerate vertex of P (a non-simplicial polar facet) comes back once, as one merged
    facet.

    *Proof* (qhull's geometry is only a proposal). The points are first filtered and, if
    off by more than ``1e-10 (1 + |b|)``, re-solved on their active rows
    (:func:`~selftrig.sets._hv._polish`); then
    :func:`~selftrig.sets._hv.radial_certificate` (every facet of P a simplex on its row,
    an oriented cycle: ``P ⊆ c' + (1 + η)(conv(V) - c')`` with ``η max |v - c'| <=
    tol.abs / 2``) or, when that declines, :func:`~selftrig.sets._hv.certify_complete`
    (simple vertices closed under edges, or fitted simplex facets matched to rows).
    When both decline (degenerate vertices *and* non-simplex facets, or two copies of a
    vertex that qhull left in unmerged coplanar facets), the hull route of
    :func:`_hull_matched` (every facet of conv(V) implied by a row of P, on a well-rounded
    list). Direction: every
    returned point is feasible to ``1e-10 (1 + |b|)`` (the safe side: conv(V) inside P up
    to that); P reaches at most ``tol.abs (1 + |γ|)`` beyond a facet of conv(V) (the
    unsafe side, as the hull route's facet matching). An unbounded or empty set has no
    such proof and returns None.

    Cost: one qhull call on m points in n-D (untriangulated), one (k x m) product, then
    the radial proof (one determinant per row touching n vertices, one sort of their
    faces) or the simple-vertex proof (one batched solve of k systems), else one hull of
    the k points. No LP, no cdd.
    """
    m, n = A.shape
    if not MIN_DIM <= n <= MAX_DIM or m <= n:
        return None
    c: NDArray[np.float64] | None = None
    if float(b.min()) > POLAR_MIN_DEPTH * float(b.max()):
        s = b  # the origin inside: no shift
    else:
        c = _interior_centre(A, b)
        if c is None:
            return None
        s = b - A @ c
    eq = _polar_facets(A / s[:, None])
    if eq is None or eq.shape[0] <= n:
        return None
    off = eq[:, n]
    # the centre strictly inside every facet (else P is unbounded or qhull is confused);
    # then every point below is finite
    if not float(off.max()) < 0.0:
        return None
    V = eq[:, :n] * (-1.0 / off)[:, None]
    if c is not None:
        V += c
    R = V @ A.T - b
    if not float(R.max()) <= 1e-10:
        V = _polish(V, A, b)
        if V.shape[0] <= n:
            return None
        R = V @ A.T - b
    if radial_check(V, A, b, tol, R):
        return V
    proven = certify_complete(V, A, b, tol)
    if proven is not None:
        return np.asarray(proven, dtype=np.float64)
    # neither combinatorial proof (non-simplex facets at degenerate vertices, or copies of
    # a vertex that qhull left in two unmerged facets): the hull route of
    # _vertices_small_nd -- every facet of conv(V) matched to a row of P, on a well-rounded
    # list (duplicates are coplanar points to qhull, not vertices)
    return _hull_matched(V, A, b, tol)


def _hull_matched(V: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64],
                  tol: Tolerance) -> NDArray[np.float64] | None:
    """The extreme points of V when every facet of conv(V) is implied by a row of P, else None.

    The last proof of :func:`vertices_4d` (the one of ``_hv._vertices_small_nd``'s final
    stage): ``conv(V) ⊆ P`` holds as every point is feasible (the caller's filter), and
    ``P ⊆ conv(V)`` up to ``tol.abs (1 + |γ|)`` per facet by
    :func:`~selftrig.sets._hv._facets_matched`; thin lists are declined
    (:func:`~selftrig.sets._hv._well_rounded`). Cost: one SVD of V, one qhull hull of V,
    one (facets x rows) product.
    """
    n = V.shape[1]
    if V.shape[0] <= n or not _well_rounded(V):
        return None
    try:
        hull = ConvexHull(V)
    except (QhullError, ValueError):
        return None
    W = V[np.sort(hull.vertices)]
    G, g = hull.equations[:, :-1], -hull.equations[:, -1]
    radius = 1.0 + float(np.abs(W).max())
    if W.shape[0] <= n or not np.all(_facets_matched(G, g, A, b, tol, radius=radius)):
        return None
    return np.asarray(W, dtype=np.float64)
