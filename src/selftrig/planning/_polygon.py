"""Convex polygons as counter-clockwise vertex arrays: the planar backward step, fast.

The task compiler evaluates a few hundred backward steps of Lemma 4.1 while it searches
the arrival times. The general H-representation step of :mod:`selftrig.reachability`
(Fourier-Motzkin plus one redundancy LP per row) costs tens of milliseconds per step; in
the plane the same sets follow from vertex arithmetic in microseconds:

* ``S ⊖ W`` (6a, erratum 2): shift each edge of S by the support of W in its normal,
  then clip S by the shifted half-planes (exact);
* ``A^{-1}(Q ⊕ (-B U))`` (6b): convex hull of the pairwise vertex sums, mapped by A^{-1}
  (A must be invertible);
* ``∩ X_k``: Sutherland-Hodgman clipping by the rows of X_k.

Rounding direction: every set returned by :func:`backward_step` is offset *inwards* by
``delta`` (1e-9 by default) per edge, far above the ~1e-15 rounding of the vertex
arithmetic, so each computed set is a subset of the exact one (sound for an inner
approximation). Sets whose area is below ``_AREA_EPS`` are returned as empty: dropping a
measure-zero set is also an inner approximation.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from selftrig.sets import Polytope

Poly = NDArray[np.float64]  # (m, 2) counter-clockwise vertices, m >= 3; (0, 2) = empty

EMPTY: Poly = np.zeros((0, 2))
_AREA_EPS = 1e-16
_DUP_EPS = 1e-13


def _next(V: NDArray[np.float64]) -> NDArray[np.float64]:
    # np.roll is ~10x slower on these tiny arrays
    return np.concatenate([V[1:], V[:1]])


def _prev(V: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.concatenate([V[-1:], V[:-1]])


def area(V: Poly) -> float:
    """Return the (shoelace) area of a CCW polygon (0 for the empty polygon)."""
    if V.shape[0] < 3:
        return 0.0
    W = _next(V)
    return 0.5 * float(np.dot(V[:, 0], W[:, 1]) - np.dot(W[:, 0], V[:, 1]))


def hull(P: NDArray[np.float64]) -> Poly:
    """Return the CCW convex hull of points (monotone chain; collinear points dropped)."""
    pts = np.unique(np.round(P, 15), axis=0)
    if pts.shape[0] < 3:
        return EMPTY
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))]

    def cross(o: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    lower: list[NDArray[np.float64]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[NDArray[np.float64]] = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    V = np.array(lower[:-1] + upper[:-1])
    return V if V.shape[0] >= 3 and area(V) > _AREA_EPS else EMPTY


def from_polytope(P: Polytope) -> Poly:
    """Return the CCW vertex polygon of a bounded 2-D Polytope (empty if degenerate)."""
    if P.is_empty():
        return EMPTY
    return hull(np.asarray(P.vertices(), dtype=np.float64))


def hrep(V: Poly) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return unit outward normals and offsets ``(A, b)`` of the edges of a CCW polygon."""
    E = _next(V) - V
    N = np.column_stack([E[:, 1], -E[:, 0]])
    N /= np.linalg.norm(N, axis=1)[:, None]
    return N, np.einsum("ij,ij->i", N, V)


def _clean(V: Poly) -> Poly:
    if V.shape[0] < 3:
        return EMPTY
    keep = np.linalg.norm(V - _prev(V), axis=1) > _DUP_EPS * (1 + np.abs(V).max())
    V = V[keep]
    if V.shape[0] < 3:
        return EMPTY
    # drop vertices on a straight edge so that the H-representation stays minimal
    a, b = _prev(V), _next(V)
    cr = (V[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1]) - (V[:, 1] - a[:, 1]) * (b[:, 0] - a[:, 0])
    V = V[np.abs(cr) > 1e-18]
    return V if V.shape[0] >= 3 and area(V) > _AREA_EPS else EMPTY


def clip(V: Poly, A: NDArray[np.float64], b: NDArray[np.float64]) -> Poly:
    """Return ``V ∩ {x : A x <= b}`` (Sutherland-Hodgman, one pass per row)."""
    cut = False
    for a, c in zip(A, b, strict=True):
        if V.shape[0] == 0:
            return EMPTY
        s = V @ a - c
        inside = s <= 0
        if inside.all():
            continue
        if not inside.any():
            return EMPTY
        out: list[NDArray[np.float64]] = []
        m = V.shape[0]
        for i in range(m):
            j = (i + 1) % m
            if inside[i]:
                out.append(V[i])
            if inside[i] != inside[j]:
                t = s[i] / (s[i] - s[j])
                out.append(V[i] + t * (V[j] - V[i]))
        if len(out) < 3:
            return EMPTY
        V = np.array(out)
        cut = True
    return _clean(V) if cut else V


def shrink(V: Poly, delta: float) -> Poly:
    """Return V with every edge moved inwards by ``delta`` (a subset of V)."""
    if V.shape[0] == 0 or delta <= 0:
        return V
    A, b = hrep(V)
    return clip(V, A, b - delta)


def erode(V: Poly, Wv: NDArray[np.float64]) -> Poly:
    """Return the Pontryagin difference ``V ⊖ conv(Wv)`` (exact)."""
    if V.shape[0] == 0:
        return EMPTY
    A, b = hrep(V)
    return clip(V, A, b - np.max(Wv @ A.T, axis=0))


def predecessor(Q: Poly, A_inv: NDArray[np.float64], BUv: NDArray[np.float64]) -> Poly:
    """Return ``A^{-1}(Q ⊕ (-B U))`` from the vertices ``BUv`` of ``B U``."""
    if Q.shape[0] == 0:
        return EMPTY
    S = (Q[:, None, :] - BUv[None, :, :]).reshape(-1, 2)
    return hull(S @ A_inv.T)


def contains(V: Poly, x: NDArray[np.float64]) -> bool:
    """Exact membership (no tolerance) of a point in a polygon."""
    if V.shape[0] == 0:
        return False
    A, b = hrep(V)
    return bool(np.all(A @ x <= b))


def to_polytope(V: Poly) -> Polytope:
    """Return the Polytope with the edge rows of V (minimal H-representation)."""
    A, b = hrep(V)
    return Polytope(A, b)
