"""Minkowski sum of two 3-D polytopes from their facets and edges, without a hull (#16).

A facet of ``P ⊕ Q`` is ``F_P(n) + F_Q(n)`` (the faces maximising ``n``) of dimension 2,
so in 3-D it is a facet of P plus a face of Q, a face of P plus a facet of Q, or an edge
of P plus a non-parallel edge of Q, with ``n`` normal to both edges. The candidates are
therefore the facet normals of the two operands and the cross products of their edge
directions; each gets its exact support ``h_P(n) + h_Q(n)`` from the vertices, and the
ones whose faces are not two-dimensional are dropped. No qhull call, no LP: the cost is
a few products over (edges x edges) candidates.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from selftrig.sets._lines3 import _vkernel

#: float64 unit roundoff
_EPS = float(np.finfo(np.float64).eps)
#: a vertex is on a face when within ``INCIDENT (1 + |h|)`` of its supporting plane
INCIDENT = 1e-9
#: edge pairs with ``|d_1 x d_2| <= PARALLEL |d_1| |d_2|`` give no facet (parallel edges)
PARALLEL = 1e-9
#: the kernel runs while (3 k1)(3 k2)(k1 + k2) dot products (edges <= 3 k, both supports)
#: stay below this; beyond, one hull of the k1 k2 sums is cheaper
SUM_WORK_MAX = 3_000_000


def _faces(A: NDArray[np.float64], V: NDArray[np.float64]
           ) -> tuple[NDArray[np.float64], NDArray[np.intp], NDArray[np.intp]] | None:
    """Facet normals and the edges ``(lo, hi)`` of conv(V), from any rows ``A`` of it.

    A row with three or more vertices on its supporting plane is a facet (no three
    vertices of a polytope are collinear); two vertices on two common facets span an edge
    (every edge of a 3-D polytope is the meet of exactly two facets, and every facet is
    a row of any H-representation). A looser incidence can only add facets and edges
    (candidates the face test below rejects), never lose one.
    """
    S = V @ A.T
    h = S.max(axis=0)
    inc = h - INCIDENT * (1.0 + np.abs(h)) <= S
    facet = inc.sum(axis=0) >= 3
    if not facet.any():
        return None
    F = inc[:, facet].astype(np.int64)
    common = F @ F.T
    lo, hi = np.nonzero(np.triu(common >= 2, 1))
    return A[facet], lo, hi


def sum_3d(A1: NDArray[np.float64], V1: NDArray[np.float64], A2: NDArray[np.float64],
           V2: NDArray[np.float64]
           ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None:
    """Facet rows, offsets and vertices of conv(V1) ⊕ conv(V2) in 3-D, or ``None``.

    Parameters
    ----------
    A1, A2 : ndarray, shapes (m1, 3) and (m2, 3)
        Unit rows of any H-representation of each operand (every facet among them).
    V1, V2 : ndarray, shapes (k1, 3) and (k2, 3)
        The complete vertex lists of the operands (full-dimensional).

    Returns
    -------
    (G, g, W) or None
        Unit facet normals ``G``, offsets ``g`` and the vertices ``W`` of the sum;
        ``None`` when a consistency check fails (the caller takes the hull route).

    Notes
    -----
    Candidates (module docstring): the operands' facet normals and ``±d_1 x d_2`` for
    every edge pair. A candidate ``n`` is kept when both operands' faces in direction
    ``n`` are at least edges with the sum's face two-dimensional: a facet normal of one
    operand always, an edge pair when both endpoints of each edge reach the support
    within ``INCIDENT (1 + |h|)``. Every kept row is a supporting half-space (offset
    ``h_1 + h_2`` from the vertices, rounded outward by ``4 eps`` of the terms' size) and
    every facet of the sum is among them, so ``{G x <= g}`` is the sum (exact; the
    rounding is outward, so it contains the sum). Parallel duplicates (the same facet
    from several candidates) are merged. The vertices are the pairwise sums on three or
    more kept planes (an edge point is on two, a facet point on one). Accepted only when
    every kept plane carries three vertices and every vertex passes every row. Cost:
    O(e1 e2 (k1 + k2)) for e edges and k vertices (12 x 6 points: 30 x 12 candidate
    pairs), no hull.
    """
    f1, f2 = _faces(A1, V1), _faces(A2, V2)
    if f1 is None or f2 is None:
        return None
    N1, lo1, hi1 = f1
    N2, lo2, hi2 = f2
    D1 = V1[hi1] - V1[lo1]
    D2 = V2[hi2] - V2[lo2]
    C = np.cross(D1[:, None, :], D2[None, :, :]).reshape(-1, 3)
    cn = np.sqrt(np.einsum("ij,ij->i", C, C))
    scale_d = (np.sqrt(np.einsum("ij,ij->i", D1, D1))[:, None]
               * np.sqrt(np.einsum("ij,ij->i", D2, D2))[None, :]).reshape(-1)
    ok = cn > PARALLEL * scale_d
    e1 = np.repeat(np.arange(D1.shape[0]), D2.shape[0])[ok]
    e2 = np.tile(np.arange(D2.shape[0]), D1.shape[0])[ok]
    Ne = C[ok] / cn[ok, None]
    # both signs of each edge pair: the face test picks the side(s) that are facets
    S1, S2 = V1 @ Ne.T, V2 @ Ne.T
    k = np.arange(Ne.shape[0])
    keep = []
    for sgn, red in ((1.0, S1.max), (-1.0, S1.min)):
        h1 = red(axis=0)
        h2 = (S2.max if sgn > 0 else S2.min)(axis=0)
        t1 = INCIDENT * (1.0 + np.abs(h1))
        t2 = INCIDENT * (1.0 + np.abs(h2))
        on1 = (np.abs(S1[lo1[e1], k] - h1) <= t1) & (np.abs(S1[hi1[e1], k] - h1) <= t1)
        on2 = (np.abs(S2[lo2[e2], k] - h2) <= t2) & (np.abs(S2[hi2[e2], k] - h2) <= t2)
        keep.append(sgn * Ne[on1 & on2])
    G = np.concatenate([N1, N2, *keep])
    G = _merge_parallel(G)
    pad = 4.0 * _EPS * (2.0 + float(np.abs(V1).max()) + float(np.abs(V2).max()))
    H1, H2 = V1 @ G.T, V2 @ G.T
    g = H1.max(axis=0) + H2.max(axis=0) + pad
    # vertices: pairwise sums on >= 3 kept planes
    P = (V1[:, None, :] + V2[None, :, :]).reshape(-1, 3)
    R = g - P @ G.T
    tol_p = 4.0 * INCIDENT * (1.0 + np.abs(g))
    on = tol_p >= R
    W = P[on.sum(axis=1) >= 3]
    if W.shape[0] < 4:
        return None
    W = _unique_rows(W, 1e-9 * (1.0 + float(np.abs(W).max())))
    RW = g - W @ G.T
    if not (float(RW.min()) >= -pad - 1e-12 and bool(((tol_p >= RW).sum(axis=0) >= 3).all())):
        return None
    return G, g, W


def _merge_parallel(G: NDArray[np.float64]) -> NDArray[np.float64]:
    """One row per direction (unit rows within 1e-12 of each other are one facet).

    Unlike ``_hv._merge_parallel`` there are no offsets to compare: they are computed from
    the vertices after the merge (and ``_vkernel.sum3`` repeats these exact steps).
    """
    key = np.round(G * 1e9)
    _, first = np.unique(key, axis=0, return_index=True)
    G = G[np.sort(first)]
    # rounding can split one direction over two keys: a pairwise check catches those
    dots = G @ G.T
    np.fill_diagonal(dots, 0.0)
    dup = np.triu(dots >= 1.0 - 1e-12, 1).any(axis=0)
    return np.asarray(G[~dup])


def _unique_rows(W: NDArray[np.float64], tol: float) -> NDArray[np.float64]:
    """Points deduplicated within ``tol`` (max norm), the first of each cluster kept.

    Pairwise, not ``_hv._unique_points``' rounding grid: a grid can keep two copies of one
    vertex that straddle a cell boundary, and the sum's check would then refuse it.
    """
    d = np.abs(W[:, None, :] - W[None, :, :]).max(axis=2)
    dup = np.triu(d <= tol, 1).any(axis=0)
    return np.asarray(W[~dup])


def sum_3d_fast(A1: NDArray[np.float64], V1: NDArray[np.float64], A2: NDArray[np.float64],
                V2: NDArray[np.float64]
                ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None:
    """:func:`sum_3d` by the compiled kernel (``_vkernel.sum3``), or None.

    Parameters
    ----------
    A1, A2, V1, V2 : ndarray
        As in :func:`sum_3d` (at most 256 rows and 256 vertices each).

    Returns
    -------
    (G, g, W) or None
        As :func:`sum_3d`; None also when the kernel is not built.

    Notes
    -----
    Same steps in the same order as the reference (tests/sets/test_sum3.py holds the two
    together); the output buffers are sized for the worst case (every edge pair a facet
    on both sides, every pairwise sum a vertex). The kernel declines (None) rather than
    overrun a buffer.
    """
    k1, k2 = V1.shape[0], V2.shape[0]
    if _vkernel is None or A1.shape[0] > 256 or A2.shape[0] > 256 or k1 > 256 or k2 > 256 \
            or 9 * k1 * k2 * (k1 + k2) > SUM_WORK_MAX:
        return None
    c = np.ascontiguousarray
    A1, V1, A2, V2 = c(A1, dtype=np.float64), c(V1, dtype=np.float64), \
        c(A2, dtype=np.float64), c(V2, dtype=np.float64)
    # a 3-D polytope with k vertices has at most 3 k - 6 edges; both signs of each pair
    cap = A1.shape[0] + A2.shape[0] + 2 * (3 * k1) * (3 * k2)
    G = np.empty((cap, 3))
    g = np.empty(cap)
    W = np.empty((k1 * k2, 3))
    nG, nW = _vkernel.sum3(A1, V1, A2, V2, G, g, W)
    if nG <= 0:
        return None
    return G[:nG], g[:nG], W[:nW]
