"""Conversions between H- and V-representations (the only module that talks to qhull/cdd).

Two independent vertex-enumeration backends:

* ``"qhull"`` -- SciPy's ``HalfspaceIntersection`` + ``ConvexHull`` (BSD, always present),
  run in intrinsic coordinates of the affine hull so degenerate sets work;
* ``"cdd"`` -- cddlib's double description through ``pycddlib`` (GPL-2+, optional extra
  ``selftrig[cdd]``), which handles degenerate input natively.

Every result is re-verified against the H-representation before it is returned; a failed
verification raises :class:`selftrig.errors.SolverError` instead of returning a wrong set.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

from selftrig.errors import SolverError
from selftrig.optim import LPModel, Status
from selftrig.sets._lp import lp_chebyshev, lp_feasible_point
from selftrig.sets._redundancy import dedupe_rows, normalise_rows
from selftrig.tolerance import Tolerance

#: thickness below which a set is handled as lower-dimensional (absolute, in state units)
FLAT_WIDTH = 1e-8


def have_cdd() -> bool:
    """Return whether the optional cdd backend can be imported."""
    try:
        import cdd  # noqa: F401
    except ImportError:
        return False
    return True


#: width below which a flat direction is an exact (numerical) equality and may be sliced
EXACT_FLAT = 1e-12


def affine_hull(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                           NDArray[np.float64]]:
    """Return ``(x0, N, U, w)`` for the non-empty thin set {A x <= b}.

    ``U`` (orthonormal rows) are the directions in which the set has width ``w <=
    FLAT_WIDTH``; ``N`` spans their orthogonal complement and ``x0`` is a point of the set.

    Notes
    -----
    Candidate directions come from the SVD of the nearly implicit equalities (rows whose
    minimum over the set is within ``FLAT_WIDTH`` of ``b_i``); each candidate is then
    *validated* by its width ``h(u) + h(-u)`` (2 LPs), because nearly parallel facets of a
    thin set make the SVD rank meaningless (a thin polygon in 3-D has many top facets
    tilted by ~1e-9 whose normals span R^3). Cost: m + 2 r warm-started LPs and one SVD.
    """
    n = A.shape[1]
    model = LPModel(A, b)
    x0 = lp_feasible_point(A, b)
    if x0 is None:
        raise SolverError("affine_hull called on an empty set")
    lo, statuses = model.minimize_many(A)
    for st in statuses:
        if st not in (Status.OPTIMAL, Status.UNBOUNDED):
            raise SolverError(f"affine-hull LP failed: {st.value}", status=st,
                              backend="highspy")
    eq_rows = np.flatnonzero(lo >= b - FLAT_WIDTH)
    if eq_rows.size == 0:
        return x0, np.eye(n), np.zeros((0, n)), np.zeros(0)
    _, s, vt = np.linalg.svd(A[eq_rows])
    rank = int(np.sum(s > 1e-9))
    cand = vt[:rank]
    hi, _ = model.maximize_many(np.vstack([cand, -cand]))
    width = hi[:rank] + hi[rank:]
    flat = width <= FLAT_WIDTH
    U, w = cand[flat], np.maximum(width[flat], 0.0)
    N = np.vstack([cand[~flat], vt[rank:]]).T.reshape(n, -1)
    return x0, N, U, w


def facet_rows_dual_hull(A: NDArray[np.float64], b: NDArray[np.float64],
                         center: NDArray[np.float64], tol: Tolerance
                         ) -> NDArray[np.bool_] | None:
    """Return a mask of the irredundant rows of the compact {A x <= b}, or ``None``.

    Parameters
    ----------
    A, b : unit rows and right-hand sides (deduplicated)
    center : a point with ``A center < b`` (the Chebyshev centre)

    Notes
    -----
    Polarity: with ``beta = b - A c > 0`` row i is irredundant iff ``a_i / beta_i`` is a
    vertex of the convex hull of all such points (the set is bounded iff the origin is
    interior to that hull). One qhull call, O(m log m) in 2-3-D. Each facet of the polar
    hull is a vertex ``c - w / off`` of the polytope of the kept rows; every dropped row
    is verified at all of them (``a_i'v <= b_i + tol.abs (1 + |b_i|)``, the same criterion
    as the LP test), and a row failing the check is kept. Returns ``None`` (caller falls
    back to LPs) when qhull fails or the origin is not clearly interior (unbounded or
    nearly unbounded sets).
    """
    m, n = A.shape
    beta = b - A @ center
    if m <= n or np.any(beta <= 0.0):
        return None
    pts = A / beta[:, None]
    try:
        hull = ConvexHull(pts)
    except (QhullError, ValueError):
        return None
    W = hull.equations[:, :-1]
    off = hull.equations[:, -1]
    if np.any(off >= -1e-9 * (1.0 + np.abs(pts).max())):
        return None
    V = center[None, :] - W / off[:, None]
    keep = np.zeros(m, dtype=bool)
    keep[hull.vertices] = True
    drop = np.flatnonzero(~keep)
    if drop.size:
        # chunked over the polar facets: V can have 1e5+ rows (the 6-D, 70 GiB failure)
        Ad, bd = A[drop], b[drop]
        viol = np.full(drop.size, -np.inf)
        step = max(1, 4_000_000 // drop.size)
        for s in range(0, V.shape[0], step):
            np.maximum(viol, (V[s:s + step] @ Ad.T - bd).max(axis=0), out=viol)
        keep[drop[viol > tol.abs * (1.0 + np.abs(b[drop]))]] = True
    return keep


def _verify(V: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64],
            tol: Tolerance, backend: str) -> None:
    if V.shape[0] == 0:
        raise SolverError(f"{backend} vertex enumeration returned no vertex for a non-empty set",
                          backend=backend)
    viol = (V @ A.T - b[None, :]).max(initial=-np.inf)
    scale = 1.0 + np.abs(b).max(initial=0.0)
    if viol > 1e3 * tol.feas * scale:
        raise SolverError(
            f"{backend} vertex enumeration produced a point violating the H-representation "
            f"by {viol:.3g}", backend=backend)


def _unique_points(P: NDArray[np.float64], tol: float) -> NDArray[np.float64]:
    if P.shape[0] <= 1:
        return P
    key = np.round(P / tol).astype(np.int64)
    _, idx = np.unique(key, axis=0, return_index=True)
    return P[np.sort(idx)]


def extreme_points(P: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the extreme points among ``P`` (any dimension, degenerate allowed)."""
    P = _unique_points(P, 1e-11)
    k = P.shape[0]
    if k <= 1:
        return P
    c = P.mean(axis=0)
    _, s, vt = np.linalg.svd(P - c, full_matrices=False)
    scale = max(1.0, float(np.abs(P).max()))
    r = int(np.sum(s > 1e-10 * scale))
    if r == 0:
        return P[:1]
    Z = (P - c) @ vt[:r].T
    if r == 1:
        return P[[int(np.argmin(Z[:, 0])), int(np.argmax(Z[:, 0]))]]
    try:
        hull = ConvexHull(Z)
    except QhullError as exc:
        raise SolverError(f"qhull failed on {k} points in dimension {r}: {exc}",
                          backend="qhull") from exc
    return P[np.sort(hull.vertices)]


def vertices_qhull(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance,
                   _depth: int = 0) -> NDArray[np.float64]:
    """Vertices of the bounded non-empty {A x <= b} with qhull, in intrinsic coordinates.

    Notes
    -----
    Full-dimensional sets: one Chebyshev LP and one ``HalfspaceIntersection``. Thin sets
    (Chebyshev radius <= ``FLAT_WIDTH``): directions of width <= ``EXACT_FLAT`` are exact
    equalities and are sliced away; the other thin directions are *stretched* by their
    width (an exact change of variables) so qhull sees a well-rounded set. Slicing a
    set that is thin but not flat would silently drop vertices near its rim.
    """
    n = A.shape[1]
    center, radius = lp_chebyshev(A, b)
    if radius > FLAT_WIDTH:
        x0, T = center, np.eye(n)
    else:
        x0, N, U, w = affine_hull(A, b, tol)
        exact = w <= EXACT_FLAT * (1.0 + float(np.abs(x0).max()))
        T = np.hstack([N, U[~exact].T * w[~exact]]) if N.size or (~exact).any() else N
        if T.shape[1] and (~exact).any():
            # re-centre inside the stretched set (x0 may sit on its boundary)
            Ar0, br0, _ = normalise_rows(A @ T, b - A @ x0, tol)
            z0, _ = lp_chebyshev(Ar0, br0)
            x0 = x0 + T @ z0
    r = T.shape[1]
    if r == 0:
        return x0[None, :]
    Ar = A @ T
    br = b - A @ x0
    Ar, br, _ = normalise_rows(Ar, br, tol)
    Ar, br = dedupe_rows(Ar, br, tol)
    if r == 1:
        a = Ar[:, 0]
        hi = np.min(br[a > 0] / a[a > 0])
        lo = np.max(br[a < 0] / a[a < 0])
        Z = np.array([[lo], [hi]]) if hi - lo > 1e-12 else np.array([[0.5 * (lo + hi)]])
    else:
        cz, rz = lp_chebyshev(Ar, br)
        if rz <= FLAT_WIDTH and T is not None and _depth < n:
            # still thin after one stretch (LP widths near HiGHS's tolerance): recurse
            Vr = x0[None, :] + vertices_qhull(Ar, br, tol, _depth + 1) @ T.T
            _verify(Vr, A, b, tol, "qhull")
            return Vr
        if not rz > 0.0:
            raise SolverError("qhull needs an interior point; the reduced set has none",
                              backend="qhull")
        try:
            hs = HalfspaceIntersection(np.hstack([Ar, -br[:, None]]), cz)
        except QhullError as exc:
            raise SolverError(f"qhull halfspace intersection failed: {exc}",
                              backend="qhull") from exc
        Z = extreme_points(hs.intersections)
    V = x0[None, :] + Z @ T.T
    _verify(V, A, b, tol, "qhull")
    return V


def vertices_cdd(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                 ) -> NDArray[np.float64]:
    """Vertices of the bounded non-empty {A x <= b} with cddlib (double description)."""
    import cdd

    mat = cdd.matrix_from_array(np.hstack([b[:, None], -A]).tolist(),
                                rep_type=cdd.RepType.INEQUALITY)
    poly = cdd.polyhedron_from_matrix(mat)
    gen = np.array(cdd.copy_generators(poly).array, dtype=float)
    if gen.size == 0:
        raise SolverError("cdd returned no generator for a non-empty set", backend="cdd")
    if np.any(np.abs(gen[:, 0]) < 0.5):
        raise SolverError("cdd found rays: the set is unbounded", backend="cdd")
    V = extreme_points(gen[:, 1:] / gen[:, :1])
    _verify(V, A, b, tol, "cdd")
    return V


def generators_cdd(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return ``(vertices, rays)`` of the non-empty {A x <= b} (Minkowski-Weyl) with cdd.

    Lines (the lineality space) are returned as pairs of opposite rays, so that
    ``P = conv(vertices) + cone(rays)``. Rays are scaled to unit 2-norm. For a set with
    lines, the "vertices" are points of a minimal face (not unique). Verified: every point
    satisfies the H-representation and every ray its recession cone ``A r <= 0``.
    """
    import cdd

    mat = cdd.matrix_from_array(np.hstack([b[:, None], -A]).tolist(),
                                rep_type=cdd.RepType.INEQUALITY)
    gen_mat = cdd.copy_generators(cdd.polyhedron_from_matrix(mat))
    gen = np.array(gen_mat.array, dtype=float).reshape(-1, A.shape[1] + 1)
    lin = np.zeros(gen.shape[0], dtype=bool)
    lin[list(gen_mat.lin_set)] = True
    is_pt = np.abs(gen[:, 0]) > 0.5
    V = extreme_points(gen[is_pt, 1:] / gen[is_pt, :1])
    R = gen[~is_pt, 1:]
    R = np.vstack([R, -gen[lin & ~is_pt, 1:]])
    norms = np.linalg.norm(R, axis=1)
    R = R[norms > 0] / norms[norms > 0, None]
    _verify(V, A, b, tol, "cdd")
    if R.size and float((R @ A.T).max()) > 1e3 * tol.feas:
        raise SolverError("cdd produced a ray outside the recession cone", backend="cdd")
    return V, R


def hrep_of_points(V: NDArray[np.float64], tol: Tolerance
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Return ``(A, b, extreme)``: an H-representation of conv(V) and its extreme points.

    Degenerate point sets get equality rows (as pairs of inequalities) for their affine hull.
    Cost: one SVD and one qhull call in the intrinsic dimension.
    """
    k = V.shape[0]
    c = V.mean(axis=0)
    _, s, vt = np.linalg.svd(V - c, full_matrices=True)
    scale = max(1.0, float(np.abs(V).max()))
    r = int(np.sum(s > 1e-10 * scale))
    U = vt[:r].T
    N = vt[r:].T
    rows = []
    rhs = []
    if r >= 1:
        Z = (V - c) @ U
        if r == 1:
            Ar = np.array([[1.0], [-1.0]])
            br = np.array([Z[:, 0].max(), -Z[:, 0].min()])
        else:
            try:
                hull = ConvexHull(Z)
            except QhullError as exc:
                raise SolverError(f"qhull failed on {k} points in dimension {r}: {exc}",
                                  backend="qhull") from exc
            Ar = hull.equations[:, :-1]
            br = -hull.equations[:, -1]
        rows.append(Ar @ U.T)
        rhs.append(br + (Ar @ U.T) @ c)
    if N.shape[1]:
        # a slab [min, max] rather than an equality: points that are flat only up to
        # rounding (s <= 1e-10 scale) stay inside, so conv(V) is always contained
        proj = V @ N
        rows.extend([N.T, -N.T])
        rhs.extend([proj.max(axis=0), -proj.min(axis=0)])
    A = np.vstack(rows)
    b = np.concatenate(rhs)
    A, b, _ = normalise_rows(A, b, tol)
    A, b = dedupe_rows(A, b, tol)
    return A, b, extreme_points(V)
