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

import contextlib
import functools
import itertools
import math
import threading
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

from selftrig.errors import SolverError
from selftrig.optim import LPModel, Status
from selftrig.sets._lp import lp_chebyshev, lp_feasible_point
from selftrig.sets._redundancy import dedupe_rows, normalise_rows
from selftrig.tolerance import Tolerance

_F = TypeVar("_F", bound=Callable[..., Any])
_BLAS = threading.local()
_CONTROLLER: list[list[Any]] = []  # [[BLAS lib controllers]] once looked up


def _blas_libs() -> list[Any]:
    """threadpoolctl's controllers of the loaded BLAS libraries ([] without threadpoolctl)."""
    if not _CONTROLLER:
        try:
            from threadpoolctl import ThreadpoolController
            libs = [c for c in ThreadpoolController().lib_controllers if c.user_api == "blas"]
        except ImportError:  # pragma: no cover - optional speed-up only
            libs = []
        _CONTROLLER.append(libs)
    return list(_CONTROLLER[0])


@contextlib.contextmanager
def single_blas() -> Iterator[None]:
    """Run the enclosed dense kernels with one BLAS thread, then restore the user's setting.

    Notes
    -----
    The geometry kernels multiply tall, thin matrices (inner dimension n <= 10): BLAS
    gains nothing from a second thread there, and when the other core is busy a split
    product waits for it (measured: a (500 x 4)(4 x 800) product took 16 ms with two
    OpenBLAS threads against 0.45 ms with one; ``benchmarks/bench_peers.py --threads``).
    Uses ``threadpoolctl``'s library handles when installed (a no-op otherwise); one
    get/set call per library on the outermost entry (about 1 us), re-entrant. The limit is
    process-wide while inside, so other threads' numpy calls in that window also run on
    one BLAS thread; the previous thread counts are restored on exit.
    """
    if getattr(_BLAS, "depth", 0):
        yield
        return
    libs = _blas_libs()
    old = [c.get_num_threads() for c in libs]
    _BLAS.depth = 1
    try:
        for c, k in zip(libs, old, strict=True):
            if k != 1:
                c.set_num_threads(1)
        yield
    finally:
        _BLAS.depth = 0
        for c, k in zip(libs, old, strict=True):
            if k != 1:
                c.set_num_threads(k)


#: inputs of at most this many numbers run without the thread limit: their products stay
#: below OpenBLAS's own threading threshold (m n k >= 2^18), so the limit's get/set calls
#: (about 10 us per call, a fifth of a 2-D vertex enumeration) would buy nothing
BLAS_SMALL = 256


def _input_size(args: tuple[Any, ...]) -> int:
    """Largest number of entries among the array and polytope arguments (rows of A)."""
    size = 0
    for a in args:
        if isinstance(a, np.ndarray):
            size = max(size, a.size)
        else:
            A = getattr(a, "_A", None)  # a Polytope (duck-typed: no import cycle)
            if isinstance(A, np.ndarray):
                size = max(size, A.size)
    return size


def blas1(fn: _F) -> _F:
    """Decorator form of :func:`single_blas`, skipped for small inputs (``BLAS_SMALL``)."""
    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        if getattr(_BLAS, "depth", 0) or _input_size(args) <= BLAS_SMALL:
            return fn(*args, **kwargs)
        with single_blas():
            return fn(*args, **kwargs)
    return wrapper  # type: ignore[return-value]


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


@blas1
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


@blas1
def _verify_complete(V: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64],
                     tol: Tolerance, backend: str) -> None:
    """Check that no vertex is missing: ``{A x <= b}`` must lie inside ``conv(V)``.

    ``_verify`` only proves ``conv(V) ⊆ P``; a backend that drops vertices (cdd on a
    degenerate 4-D set with 868 rows returned 39 of its 1,434 vertices) passes it, and
    supports read from such a list are too small -- an unsafe error for a disturbance set.
    For every facet ``g'x <= γ`` of ``conv(V)``: a row of ``P`` parallel to ``g`` with
    ``b_i <= γ`` proves ``h_P(g) <= γ`` at once; the other facets get one LP each
    (``h_P(g) <= γ + feas (1 + |γ|)`` required). Cost: one hull of V, one product
    (facets x rows), LPs for the unmatched facets only.
    """
    if V.shape[0] == 0:
        return
    try:
        G, g = _point_hull_rows(V, tol)
    except SolverError:
        G, g = _joggled_hull_rows(V)
    matched = _facets_matched(G, g, A, b, tol, radius=1.0 + float(np.abs(V).max()))
    scale = 1.0 + np.abs(g)
    todo = np.flatnonzero(~matched)
    if todo.size == 0:
        return
    h, statuses = LPModel(A, b).maximize_many(G[todo])
    bad = [st for st in statuses if st is not Status.OPTIMAL]
    if bad:
        raise SolverError(f"{backend} vertex check: support LP failed ({bad[0].value})",
                          backend=backend)
    excess = h - g[todo] - tol.feas * scale[todo]
    if np.any(excess > 0.0):
        raise SolverError(
            f"{backend} vertex enumeration missed vertices: the set reaches "
            f"{float(excess.max()):.3g} beyond the hull of the {V.shape[0]} vertices found",
            backend=backend)


def _facets_matched(G: NDArray[np.float64], g: NDArray[np.float64], A: NDArray[np.float64],
                    b: NDArray[np.float64], tol: Tolerance, *, radius: float
                    ) -> NDArray[np.bool_]:
    """Mask of the facets ``g_j'x <= γ_j`` of conv(V) implied by a parallel row of ``A x <= b``.

    A matched facet needs no LP: for ``x`` in P, ``g_j'x = a_i'x + (g_j - a_i)'x <= b_i +
    |g_j - a_i| R``, so the row must satisfy ``b_i + |g_j - a_i| R <= γ_j + abs (1 + |γ_j|)``
    with ``R = 1 + max |v|`` (``radius``; first order: if P reached much farther than V,
    some facet would fail the test or its LP). A cosine test alone (``cos >= 1 - 1e-9``,
    an angle of 4e-5) would accept tilted facets of thin hulls and hide missing vertices
    by up to 4e-5 R. Cost: one (facets x rows) product, in chunks of facets.
    """
    out = np.zeros(G.shape[0], dtype=bool)
    step = max(1, 2_000_000 // max(1, A.shape[0]))
    for s in range(0, G.shape[0], step):
        Gs, gs = G[s:s + step], g[s:s + step]
        lim = gs + tol.abs * (1.0 + np.abs(gs))
        jj, ii = np.nonzero((Gs @ A.T >= 1.0 - 1e-9) & (b[None, :] <= lim[:, None]))
        if jj.size:
            gap = b[ii] + np.linalg.norm(Gs[jj] - A[ii], axis=1) * radius
            ok = jj[gap <= lim[jj]]
            out[s + ok] = True
    return out


def _polish(V: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64]
            ) -> NDArray[np.float64]:
    """Keep the candidates with ``A v <= b + 1e-10 (1 + |b|)``, re-solving the others once.

    A candidate outside by more is re-solved by least squares on its rows active within
    ``1e-6 (1 + |b|)`` (when they have rank n) and kept only if it then passes; anything
    else is dropped (the caller's completeness check then decides, so dropping is safe).
    """
    lim = 1e-10 * (1.0 + np.abs(b))
    R = V @ A.T - b
    ok = np.all(lim >= R, axis=1)
    bad = np.flatnonzero(~ok)
    if bad.size == 0:
        return V
    V = V.copy()
    n = A.shape[1]
    for j in bad:
        act = np.abs(R[j]) <= 1e-6 * (1.0 + np.abs(b))
        if act.sum() < n:
            continue
        x, _, rank, _ = np.linalg.lstsq(A[act], b[act], rcond=None)
        if rank == n and np.all(A @ x - b <= lim):
            V[j], ok[j] = x, True
    return V[ok]


#: smallest ratio of the point cloud's singular values for the LP-free completeness proof
ROUNDNESS = 1e-3


def _well_rounded(V: NDArray[np.float64]) -> bool:
    """Whether conv(V) is full-dimensional and not thin (``s_min >= ROUNDNESS s_max``).

    The facet-matching proof tolerates ``abs (1 + |γ|)`` per facet; on a thin hull the
    facets meet at tiny angles and that slack moves the hull's rim by slack / angle (a
    flat simplex of 5 of 9 vertices of a 3-D set in R^4 passed every facet test), so thin
    point sets take the route with LPs. Cost: one economy SVD of (k, n).
    """
    if V.shape[0] <= V.shape[1]:
        return False
    s = np.linalg.svd(V - V.mean(axis=0), compute_uv=False)
    return bool(s[-1] >= ROUNDNESS * s[0] and s[-1] > 1e-9 * (1.0 + float(np.abs(V).max())))


def _max_dot(G: NDArray[np.float64], V: NDArray[np.float64]) -> NDArray[np.float64]:
    """``max_v g_j'v`` for each row of ``G``, chunked over the points (bounded memory)."""
    out = np.full(G.shape[0], -np.inf)
    step = max(1, 2_000_000 // max(1, G.shape[0]))
    for s in range(0, V.shape[0], step):
        np.maximum(out, (G @ V[s:s + step].T).max(axis=1), out=out)
    return out


def _polygon_hull(V: NDArray[np.float64]) -> NDArray[np.int64]:
    """Indices of the extreme points of planar points, counter-clockwise (monotone chain).

    Exact up to the sign of each 2x2 cross product; points within ``1e-12`` (relative) of
    an edge are dropped as collinear (they are not vertices). O(k log k).
    """
    order = np.lexsort((V[:, 1], V[:, 0]))
    scale = 1e-12 * (1.0 + float(np.abs(V).max())) ** 2
    P = V.tolist()

    def chain(idx: list[int]) -> list[int]:
        out: list[int] = []
        for i in idx:
            px, py = P[i]
            while len(out) >= 2:
                ax, ay = P[out[-2]]
                bx, by = P[out[-1]]
                if (bx - ax) * (py - ay) - (by - ay) * (px - ax) > scale:
                    break
                out.pop()
            out.append(i)
        return out

    idx = order.tolist()
    lower = chain(idx)
    upper = chain(idx[::-1])
    return np.asarray(lower[:-1] + upper[:-1], dtype=np.int64)


def _polygon_rows(H: NDArray[np.float64]
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Edge half-planes (unit outward normals) of the convex polygon H (counter-clockwise)."""
    if H.shape[0] < 3:
        return None
    E = H[np.r_[1:H.shape[0], 0]] - H
    G = np.column_stack([E[:, 1], -E[:, 0]])
    norms = np.linalg.norm(G, axis=1)
    if not np.all(norms > 1e-12 * (1.0 + float(np.abs(H).max()))):
        return None
    G = G / norms[:, None]
    return G, np.einsum("ij,ij->i", G, H)


def _point_hull_rows(V: NDArray[np.float64], tol: Tolerance
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Facets ``G x <= g`` (unit rows) of conv(V): a polygon walk in 2-D, else qhull.

    Full-dimensional point sets take one hull and no SVD (the common case for a vertex
    list that is being checked); lower-dimensional ones go through :func:`hrep_of_points`.
    Raises SolverError when qhull fails.
    """
    k, n = V.shape
    rounded = _well_rounded(V)
    if n == 2 and 3 <= k <= 32 and rounded:
        # a Python walk beats qhull's fixed cost only on a few points (measured: 11 vs 28 us
        # on 12 points, 95 vs 45 us on 144)
        rows = _polygon_rows(V[_polygon_hull(V)])
        if rows is not None:
            return rows
    if k > n and rounded:
        try:
            hull = ConvexHull(V)
        except (QhullError, ValueError):
            hull = None
        if hull is not None:
            G = hull.equations[:, :-1]
            return G, -hull.equations[:, -1]
    G, g, _ = hrep_of_points(V, tol)
    return G, g


@functools.lru_cache(maxsize=64)
def _row_subsets(m: int, n: int) -> NDArray[np.int64]:
    """All n-subsets of range(m) as a read-only (C(m, n), n) array (cached)."""
    idx = np.array(list(itertools.combinations(range(m), n)), dtype=np.int64).reshape(-1, n)
    idx.setflags(write=False)
    return idx


#: the LP-free route of :func:`vertices_small` is tried up to this many row subsets
SMALL_BASES = 4_000
#: ... and with cdd up to this many rows per dimension (cdd's cost grows with the vertex
#: count; beyond it the LP + qhull route of :func:`vertices_qhull` is the cheaper one)
SMALL_ROWS_PER_DIM = 16


@blas1
def vertices_small(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                   ) -> NDArray[np.float64] | None:
    """Vertices of a small compact full-dimensional {A x <= b} without any LP, or ``None``.

    Notes
    -----
    For the fixed costs of small sets (n <= 6). In 2-D: :func:`polygon_of_halfplanes`
    (an angular sweep with its own proof, thin polygons included). Otherwise candidates
    come from cdd's double
    description when it is installed (m <= 16 n; 0.06 ms for 12 rows in 2-D), otherwise
    from the solutions of every well-conditioned n x n row subsystem (all C(m, n) of them,
    batched, when at most ``SMALL_BASES``); the feasible ones
    (``A v <= b + 1e-10 (1 + |b|)``, :func:`_polish`) are the vertex candidates. The
    result is returned only when it is *proven* to be the whole set: ``conv(V) ⊆ P``
    (every point feasible) and every facet of conv(V) is a row of ``P`` (:func:`_facets_matched`, so
    ``P ⊆ conv(V)``, which also proves the set bounded and non-empty), on a well-rounded
    hull (:func:`_well_rounded`). Anything else -- empty, unbounded, thin sets, an
    unmatched facet -- returns ``None`` and the caller takes the LP route. Direction: as
    the LP route's completeness check, a facet may be off by ``abs (1 + |γ|)`` (1e-9).
    Cost: one batched solve or one cdd call, one hull of the candidates, one
    (facets x rows) product; no LP.
    """
    m, n = A.shape
    if n < 2 or n > 6 or m <= n:
        return None
    if n == 2:
        # the angular sweep proves its own result (thin polygons included); what it
        # declines (empty, unbounded, flat, numerically hard) goes to the LP route
        poly = polygon_of_halfplanes(A, b)
        return None if poly is None else poly[0]
    from math import comb

    V: NDArray[np.float64] | None = None
    cdd_ok = m <= SMALL_ROWS_PER_DIM * n and have_cdd()
    if not cdd_ok and comb(m, n) <= SMALL_BASES:
        idx = _row_subsets(m, n)
        M = A[idx]
        det = np.linalg.det(M)
        ok = np.abs(det) > 1e-9
        if ok.any():
            X = np.linalg.solve(M[ok], b[idx[ok]][:, :, None])[:, :, 0]
            V = X
    elif cdd_ok:
        import cdd

        try:
            mat = cdd.matrix_from_array(np.hstack([b[:, None], -A]).tolist(),
                                        rep_type=cdd.RepType.INEQUALITY)
            gen = np.array(cdd.copy_generators(cdd.polyhedron_from_matrix(mat)).array,
                           dtype=float)
        except (RuntimeError, ValueError):
            return None
        if gen.size == 0 or np.any(np.abs(gen[:, 0]) < 0.5):
            return None
        V = gen[:, 1:] / gen[:, :1]
    if V is not None:
        # a tight filter (below tol.abs: a point of a facet shifted out by 1e-9 is not a
        # vertex); candidates off by more (cdd's float pivots: 2.4e-9 seen in 4-D) are
        # re-solved on their active rows first; the completeness check decides the rest
        V = _polish(V, A, b)
    # duplicates (a degenerate vertex found once per basis) need no merging: the polygon
    # walk pops them as collinear and qhull reports them as coplanar, not as vertices
    if V is None or V.shape[0] <= n or not _well_rounded(V):
        return None
    try:
        if n == 2 and V.shape[0] <= 32:
            V = V[_polygon_hull(V)]
            rows = _polygon_rows(V)
            if rows is None:
                return None
            G, g = rows
        else:
            hull = ConvexHull(V)
            V = V[np.sort(hull.vertices)]
            G, g = hull.equations[:, :-1], -hull.equations[:, -1]
    except (QhullError, ValueError, SolverError):
        return None
    radius = 1.0 + float(np.abs(V).max())
    if V.shape[0] <= n or not np.all(_facets_matched(G, g, A, b, tol, radius=radius)):
        return None
    # no _verify here: every point left passed _polish's filter (1e-10 (1 + |b|)), which
    # is tighter than _verify's
    return V


#: smallest sine of the turn between consecutive edges of the LP-free polygon route (a
#: vertex of two lines at angle θ carries rounding ~eps |b| / sin θ; below it: decline)
POLYGON_SIN_MIN = 1e-7


def polygon_of_halfplanes(A: NDArray[np.float64], b: NDArray[np.float64]
                          ) -> tuple[NDArray[np.float64], NDArray[np.int64]] | None:
    """Vertices (counter-clockwise) and irredundant rows of a compact 2-D {A x <= b}, or None.

    Parameters
    ----------
    A : ndarray, shape (m, 2)
        Unit rows.
    b : ndarray, shape (m,)
        Right-hand sides.

    Returns
    -------
    (V, rows) or None
        ``V[i]`` is the intersection of the lines of ``rows[i]`` and ``rows[i + 1]``
        (cyclically); ``None`` when the set is empty, unbounded, a segment or a point, or
        when a numerical check fails (the caller then takes the LP route).

    Notes
    -----
    The half-plane intersection by angular sweep, no LP: sort the normals by angle, keep
    the tightest of parallel rows, and walk them with a deque, dropping a line whose
    vertex with its predecessor is not strictly inside the next half-plane.
    O(m log m). The result is returned only with a proof that it is the whole set:
    every vertex satisfies every row of ``A x <= b`` within ``1e-10 (1 + |b|)`` (so
    conv(V) is in the set), every kept row carries an edge of positive length and
    consecutive kept normals turn by an angle in (0, π) whose sine is at least
    ``POLYGON_SIN_MIN``, with a total turn of 2π (so conv(V) is the intersection of the
    kept half-planes, which contains the set). Direction: the dropped rows are implied
    up to ``1e-10 (1 + |b_i|)`` (below ``tol.abs``), the vertices carry the rounding of
    2x2 solves (at most ``1e-16 |b| / POLYGON_SIN_MIN`` = 1e-9 relative).
    """
    m = A.shape[0]
    if m < 3:
        return None
    ax_all = A[:, 0].tolist()
    ay_all = A[:, 1].tolist()
    b_all = b.tolist()
    scale = 1.0 + max(abs(v) for v in b_all)
    # pure-Python floats: numpy's per-call overhead dominates on the 4-50 rows of a set
    ang = [math.atan2(y, x) for x, y in zip(ax_all, ay_all, strict=True)]
    srt = sorted(range(m), key=lambda i: (ang[i], b_all[i]))
    order: list[int] = []
    for i in srt:  # parallel rows with the same direction: the tightest (first) binds
        if not order or ang[i] - ang[order[-1]] > 1e-12:
            order.append(i)
    k_rows = len(order)
    if k_rows < 3:
        return None
    gap = max(ang[order[j + 1]] - ang[order[j]] for j in range(k_rows - 1))
    if max(gap, ang[order[0]] + 2.0 * math.pi - ang[order[-1]]) >= math.pi - 1e-9:
        return None  # a gap of pi or more between normals: unbounded (or a strip)
    if k_rows <= 64:
        # optimistic: no row redundant (facets of a hull, edges of two summands); the
        # proof decides, the sweep below handles the rest
        V0 = _polygon_certify(A, b, order, (ax_all, ay_all, b_all))
        if V0 is not None:
            return V0, np.asarray(order, dtype=np.int64)
    ax = [ax_all[i] for i in order]
    ay = [ay_all[i] for i in order]
    bb = [b_all[i] for i in order]
    eps_in = 1e-13 * scale

    def meet(i: int, j: int) -> tuple[float, float] | None:
        det = ax[i] * ay[j] - ay[i] * ax[j]
        if abs(det) < 1e-14:
            return None
        return ((bb[i] * ay[j] - bb[j] * ay[i]) / det, (ax[i] * bb[j] - ax[j] * bb[i]) / det)

    def out(k: int, p: tuple[float, float]) -> bool:
        # not strictly inside line k: the last line adds no edge (redundant or degenerate)
        return ax[k] * p[0] + ay[k] * p[1] >= bb[k] - eps_in

    dq: list[int] = []
    for k in range(k_rows):
        while len(dq) >= 2:
            p = meet(dq[-2], dq[-1])
            if p is None:
                return None
            if not out(k, p):
                break
            dq.pop()
        while len(dq) >= 2:
            p = meet(dq[0], dq[1])
            if p is None:
                return None
            if not out(k, p):
                break
            dq.pop(0)
        dq.append(k)
    while len(dq) >= 3:
        p = meet(dq[-2], dq[-1])
        if p is None:
            return None
        if not out(dq[0], p):
            break
        dq.pop()
    while len(dq) >= 3:
        p = meet(dq[0], dq[1])
        if p is None:
            return None
        if not out(dq[-1], p):
            break
        dq.pop(0)
    if len(dq) < 3:
        return None
    rows = [order[i] for i in dq]
    V = _polygon_certify(A, b, rows, (ax_all, ay_all, b_all))
    return None if V is None else (V, np.asarray(rows, dtype=np.int64))


def _polygon_certify(A: NDArray[np.float64], b: NDArray[np.float64], rows: list[int],
                     lists: tuple[list[float], list[float], list[float]]
                     ) -> NDArray[np.float64] | None:
    """Vertices of the polygon cut by ``rows`` (counter-clockwise), if it is provably the set.

    The proof of :func:`polygon_of_halfplanes`: consecutive normals turn by an angle in
    (0, π) with sine >= ``POLYGON_SIN_MIN`` and a total of 2π, each row carries an edge of
    positive length (so the polygon is the intersection of the kept half-planes, which
    contains the set; edges shorter than ``1e-12 (1 + |b|)`` are refused), and every
    vertex satisfies every row of ``A x <= b`` within ``1e-10 (1 + |b|)`` (so the polygon
    is in the set). Python floats for the O(k) walk
    (numpy's per-call cost dominates at k <= 64), one product for the O(k m) check.
    """
    k = len(rows)
    ax_all, ay_all, b_all = lists  # A[:, 0], A[:, 1] and b as Python lists
    ax = [ax_all[i] for i in rows]
    ay = [ay_all[i] for i in rows]
    bb = [b_all[i] for i in rows]
    verts: list[tuple[float, float]] = []
    turn = 0.0
    for j in range(k):
        j2 = (j + 1) % k
        sn = ax[j] * ay[j2] - ay[j] * ax[j2]
        if sn < POLYGON_SIN_MIN:
            return None  # a turn of pi or more, or nearly parallel neighbours
        turn += math.atan2(sn, ax[j] * ax[j2] + ay[j] * ay[j2])
        verts.append(((bb[j] * ay[j2] - bb[j2] * ay[j]) / sn,
                      (ax[j] * bb[j2] - ax[j2] * bb[j]) / sn))
    if abs(turn - 2.0 * math.pi) > 1e-6:
        return None  # the kept normals wind more than once
    # the edge of row j runs from verts[j-1] to verts[j] along (-a_y, a_x); an edge
    # shorter than 1e-12 (1 + |b|) is a tangent row or a flat set: decline
    min_len = 1e-12 * (1.0 + max(abs(v) for v in bb))
    for j in range(k):
        (x0, y0), (x1, y1) = verts[j - 1], verts[j]
        if not (y1 - y0) * ax[j] - (x1 - x0) * ay[j] > min_len:
            return None
    V = np.array(verts)
    if bool(((V @ A.T - b) > 1e-10 * (1.0 + np.abs(b))).any()):
        return None
    return V


def polygon_sum(A1: NDArray[np.float64], V1: NDArray[np.float64], A2: NDArray[np.float64],
                V2: NDArray[np.float64]
                ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None:
    """Rows, right-hand sides and vertices of conv(V1) ⊕ conv(V2) in 2-D, or ``None``.

    Parameters
    ----------
    A1, A2 : ndarray, shapes (m1, 2) and (m2, 2)
        Unit rows of any H-representation of each operand.
    V1, V2 : ndarray, shapes (k1, 2) and (k2, 2)
        The complete vertex lists of the operands.

    Returns
    -------
    (G, g, W) or None
        The irredundant rows ``G x <= g`` of the sum and its vertices ``W``
        (counter-clockwise); ``None`` when a check fails or the sum is flat (the caller
        then takes the hull route).

    Notes
    -----
    No hull of the k1 k2 pairwise sums: every edge of a sum of polygons is parallel to
    an edge of an operand, and every H-representation of an operand has a row along
    each of its edge normals, so the stacked rows with ``g = h_1 + h_2`` (exact supports
    from the vertices) describe the sum; :func:`polygon_of_halfplanes` then drops the
    redundant ones and proves its vertices. The result is accepted only when every
    vertex is within ``1e-9 (1 + |x|)`` of a pairwise sum ``v_i + w_j`` (so the rows
    cut nothing off and add nothing: the set is the sum up to that distance, outward).
    Cost: O((m1 + m2)(k1 + k2)) for the supports, O(m log m) for the sweep,
    O(k k1 k2) for the final check.
    """
    G = np.vstack([A1, A2])
    g = (G @ V1.T).max(axis=1) + (G @ V2.T).max(axis=1)
    res = polygon_of_halfplanes(G, g)
    if res is None:
        return None
    W, rows = res
    S = (V1[:, None, :] + V2[None, :, :]).reshape(-1, 2)
    gap = np.abs(W[:, None, :] - S[None, :, :]).max(axis=2).min(axis=1)
    if np.any(gap > 1e-9 * (1.0 + np.abs(W).max(axis=1))):
        return None
    return G[rows], g[rows], W


def _joggled_hull_rows(V: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Supporting half-spaces ``g'x <= max_v g'v`` of conv(V) from a joggled hull (qhull QJ).

    For point sets on which the exact hull fails (near-duplicate ridges of degenerate
    vertices). Each row is a valid supporting half-space of conv(V) (the offsets are
    recomputed from V itself); together they describe conv(V) up to the joggle (~1e-11).
    """
    c = V.mean(axis=0)
    try:
        hull = ConvexHull(V - c, qhull_options="QJ")
    except (QhullError, ValueError) as exc:
        raise SolverError(f"qhull failed on {V.shape[0]} points even with joggling: {exc}",
                          backend="qhull") from exc
    G = hull.equations[:, :-1]
    G = G / np.linalg.norm(G, axis=1, keepdims=True)
    return G, _max_dot(G, V)  # chunked: (829500 x 4981) was 30.8 GiB (issue #11)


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


@blas1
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
        if radius > FLAT_WIDTH:
            # T = I, x0 = centre: the shifted set's Chebyshev ball is known (no second LP)
            cz, rz = np.zeros(n), radius
        else:
            cz, rz = lp_chebyshev(Ar, br)
        if rz <= FLAT_WIDTH and T is not None and _depth < n:
            # still thin after one stretch (LP widths near HiGHS's tolerance): recurse
            Vr = x0[None, :] + vertices_qhull(Ar, br, tol, _depth + 1) @ T.T
            _verify(Vr, A, b, tol, "qhull")
            if _depth == 0:
                _verify_complete(Vr, A, b, tol, "qhull")
            return Vr
        if not rz > 0.0:
            raise SolverError("qhull needs an interior point; the reduced set has none",
                              backend="qhull")
        try:
            hs = HalfspaceIntersection(np.hstack([Ar, -br[:, None]]), cz)
        except QhullError as exc:
            raise SolverError(f"qhull halfspace intersection failed: {exc}",
                              backend="qhull") from exc
        try:
            Z = extreme_points(hs.intersections)
        except SolverError:
            # a degenerate vertex comes back once per simplicial facet of the dual hull and
            # the near-duplicates can break qhull's hull ("dupridge"); every intersection
            # is a vertex, so merging duplicates is enough (the checks below decide)
            scale_z = 1.0 + float(np.abs(hs.intersections).max())
            Z = _unique_points(hs.intersections, 1e-9 * scale_z)
    V = x0[None, :] + Z @ T.T
    _verify(V, A, b, tol, "qhull")
    if _depth == 0:
        _verify_complete(V, A, b, tol, "qhull")
    return V


@blas1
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
    _verify_complete(V, A, b, tol, "cdd")
    return V


@blas1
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


@blas1
def hrep_of_points(V: NDArray[np.float64], tol: Tolerance
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Return ``(A, b, extreme)``: an H-representation of conv(V) and its extreme points.

    Degenerate point sets get equality rows (as pairs of inequalities) for their affine hull.
    Cost: one SVD (economy size: only the n x n factor is formed) and one qhull call in the
    intrinsic dimension, whose vertices are the extreme points (no second hull).

    Parameters
    ----------
    V : ndarray, shape (k, n)
        The points (k >= 1, finite).
    tol : Tolerance
        Tolerance policy of the row normalisation of lower-dimensional hulls (directions
        flat to within ``1e-10`` of the points' scale become slabs [min, max]).

    Returns
    -------
    A : ndarray, shape (m, n)
        Unit-norm constraint rows of conv(V).
    b : ndarray, shape (m,)
        Right-hand sides, recomputed from the extreme points and rounded outward, so that
        conv(V) is contained in the result.
    extreme : ndarray, shape (p, n)
        The extreme points of conv(V) (a subset of the rows of V).
    """
    k, n = V.shape
    if n == 2 and 3 <= k <= 32:
        # a few planar points: the monotone chain beats qhull's fixed cost (11 vs 28 us on
        # 12 points); offsets from every point, so conv(V) is contained (outward)
        idx = _polygon_hull(V)
        if idx.size >= 3:
            ext = V[idx]
            edges = _polygon_rows(ext)
            if edges is not None:
                A2, _ = edges
                return A2, _max_dot(A2, V), ext
    c = V.mean(axis=0)
    scale = max(1.0, float(np.abs(V).max()))
    # a well-rounded cloud (the n x n Gram matrix's eigenvalues, s^2, far from 0) needs no
    # SVD and no rotation; the Gram test cannot resolve s below ~1e-8 scale, so anything
    # less clear-cut goes through the SVD
    ev = np.linalg.eigvalsh((V - c).T @ (V - c)) if k > n >= 2 else np.zeros(n)
    if ev[0] > 1e-6 * max(ev[-1], scale * scale * 1e-12) and ev[0] > 0.0:
        # full-dimensional: one hull in the ambient coordinates; its facet normals are
        # unit already (no rotation, no renormalisation: the fixed cost of small sums)
        try:
            hull = ConvexHull(V)
        except QhullError:
            hull = None
        if hull is not None:
            A = hull.equations[:, :-1]
            ext = V[np.sort(hull.vertices)]
            b = np.maximum(-hull.equations[:, -1], _max_dot(A, ext))  # outward rounding
            if n >= 3:
                A, b = _merge_parallel(A, b)
            return A, b, ext
    # only vt (n x n) is needed: full U would be k x k (0.14 GB for 4,000 points)
    _, s, vt = np.linalg.svd(V - c, full_matrices=k < n)
    r = int(np.sum(s > 1e-10 * scale))
    U = vt[:r].T
    N = vt[r:].T
    rows = []
    rhs = []
    ext = V[:1]
    if r >= 1:
        Z = (V - c) @ U
        if r == 1:
            Ar = np.array([[1.0], [-1.0]])
            br = np.array([Z[:, 0].max(), -Z[:, 0].min()])
            ext = V[[int(np.argmin(Z[:, 0])), int(np.argmax(Z[:, 0]))]]
        else:
            try:
                hull = ConvexHull(Z)
            except QhullError as exc:
                raise SolverError(f"qhull failed on {k} points in dimension {r}: {exc}",
                                  backend="qhull") from exc
            Ar = hull.equations[:, :-1]
            br = -hull.equations[:, -1]
            ext = V[np.sort(hull.vertices)]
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
    # qhull's offsets carry ~1e-15 rounding: recompute them from the extreme points (a
    # linear function peaks at one of them), so that conv(V) is contained in the result
    # (rounding outward, toward the safe side)
    b = np.maximum(b, _max_dot(A, ext))
    if r >= 3 or N.shape[1]:
        # qhull triangulates non-simplicial facets (parallel duplicates); 2-D hulls have none
        A, b = _merge_parallel(A, b)
    return A, b, ext


def _merge_parallel(A: NDArray[np.float64], b: NDArray[np.float64]
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`dedupe_rows` (same 1e-12 grid, smallest b kept) by one lexsort, no np.unique.

    np.unique(axis=0) cost 0.17 ms on a 30-row hull, as much as the hull itself. Exact:
    of two rows with the same normal only the tighter one binds.
    """
    m, n = A.shape
    if m <= 1:
        return A, b
    key = np.round(A * 1e12).astype(np.int64)
    order = np.lexsort((b, *(key[:, j] for j in range(n - 1, -1, -1))))
    ks = key[order]
    first = order[np.concatenate([[True], np.any(ks[1:] != ks[:-1], axis=1)])]
    first.sort()
    return A[first], b[first]
