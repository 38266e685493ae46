"""Conversions between H- and V-representations (the only module that talks to qhull/cdd).

Two independent vertex-enumeration backends:

* ``"qhull"`` -- SciPy's ``HalfspaceIntersection`` + ``ConvexHull`` (BSD, always present),
  run in intrinsic coordinates of the affine hull so degenerate sets work;
* ``"cdd"`` -- cddlib's double description through ``pycddlib`` (GPL-2+, optional extra
  ``selftrig[cdd]``), which handles degenerate input natively.

Every result is re-verified against the H-representation before it is returned; a failed
verification raises :class:`selftrig.errors.SolverError` instead of returning a wrong set.

Completeness (every vertex listed) is proven LP-free when possible
(:func:`certify_complete`: simple vertices or simplex facets), else by one hull of the list
and LPs for its facets not matched to a row (:func:`_complete_list`, which also adds the
missed vertices it finds). Direction of the tolerances: a *missing* vertex makes conv(V)
too small, which is the unsafe side for every caller that reads supports from the list
(tightening by a disturbance set), checks containment at the vertices (``P ⊆ Q`` would be
accepted with a vertex outside Q) or certifies a tube step at them; a point slightly
*outside* P only enlarges conv(V), the safe side for those callers (supports over-stated,
containment refused). Hence: listed points are feasible to ``1e-10 (1 + |b|)`` (LP points
that do not re-solve cleanly: ``1e-9``); the LP-free proofs and the facet matching allow
P to reach ``tol.abs (1 + |γ|)`` (1e-9) beyond a facet of conv(V); an LP gap above 1e-9
whose maximiser re-solves to a clean vertex is repaired (or reported), and only a gap no
clean vertex confirms is read as LP noise up to ``tol.feas (1 + |γ|)`` (1e-6, HiGHS's
primal tolerance being 1e-7). That last residual is looser than the exact path's
certificate threshold (2.5e-9); it is reached only through the LP fallback.
"""

from __future__ import annotations

import contextlib
import functools
import itertools
import logging
import math
import threading
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

from selftrig.errors import SolverError
from selftrig.optim import LPModel, Status
from selftrig.sets import _lines3
from selftrig.sets._lp import lp_chebyshev, lp_feasible_point
from selftrig.sets._redundancy import dedupe_rows, normalise_rows
from selftrig.tolerance import Tolerance

_F = TypeVar("_F", bound=Callable[..., Any])
logger = logging.getLogger(__name__)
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
    First the LP-free :func:`certify_complete`; then for every facet ``g'x <= γ`` of
    ``conv(V)``: a row of ``P`` parallel to ``g`` with ``b_i <= γ`` proves ``h_P(g) <= γ``
    at once; the other facets get one LP each (see :func:`_beyond` for the thresholds).
    Cost: one (k x m) product for the certificate; when it declines one hull of V, one
    product (facets x rows), LPs for the unmatched facets only.

    Raises
    ------
    SolverError
        When a vertex is missing (message "missed vertices") or an LP fails.
    """
    if V.shape[0] == 0:
        return
    X, worst = _beyond(V, A, b, tol, backend)
    if X.shape[0] or worst > 0.0:
        raise SolverError(
            f"{backend} vertex enumeration missed vertices: {X.shape[0]} vertices of the "
            f"set lie beyond the hull of the {V.shape[0]} found (worst LP excess "
            f"{worst:.3g} over the tolerance)", backend=backend)


def _basic_point(x: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64]
                 ) -> NDArray[np.float64]:
    """The vertex an LP maximiser x stands for, or NaNs when none is clean.

    The n linearly independent rows of smallest scaled slack at x, solved as equalities
    (the LP's basic solution to machine precision), kept when feasible to ``1e-10 (1 +
    |b|)``; else x itself when it is feasible to ``1e-9 (1 + |b|)`` (adding a point that
    far outside only enlarges the list's hull: the safe side for supports); else NaNs.
    """
    n = A.shape[1]
    scale = 1.0 + np.abs(b)
    order = np.argsort((b - A @ x) / scale)
    basis: list[int] = []
    for i in order[: 8 * n + 8].tolist():
        trial = [*basis, i]
        if np.linalg.matrix_rank(A[trial], tol=1e-9) == len(trial):
            basis = trial
            if len(basis) == n:
                break
    if len(basis) == n:
        z = np.linalg.solve(A[basis], b[basis])
        if np.all(np.isfinite(z)) and np.all(A @ z - b <= 1e-10 * scale):
            return np.asarray(z, dtype=np.float64)
    if np.all(A @ x - b <= 1e-9 * scale):
        return x
    return np.full(n, np.nan)


#: rounds of :func:`_complete_list` (each adds the LP maximisers found beyond the hull)
REPAIR_ROUNDS = 3


def _complete_list(V: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64],
                   tol: Tolerance, backend: str) -> NDArray[np.float64]:
    """``V`` proven complete, after adding the missed vertices the check finds (if any).

    A backend's list that misses a few vertices (qhull on the nearly degenerate 4-D msd4
    set lost 1 of 1,341 after a 1-ulp change of the rows) is repaired instead of
    rejected: every point added is an LP maximiser re-solved to a basic solution and
    feasible to ``1e-10 (1 + |b|)``, so the list only grows by vertices of the set (it
    stays inside it), and it is returned only once :func:`_beyond` finds nothing.
    Raises SolverError after ``REPAIR_ROUNDS`` rounds or when a gap is found that no
    clean vertex explains.
    """
    for _ in range(REPAIR_ROUNDS + 1):
        X, worst = _beyond(V, A, b, tol, backend)
        if X.shape[0] == 0:
            if worst > 0.0:
                raise SolverError(
                    f"{backend} vertex enumeration missed vertices: the set reaches "
                    f"{worst:.3g} beyond the hull of the {V.shape[0]} vertices found",
                    backend=backend)
            return V
        logger.debug("%s vertex list: adding %d missed vertices", backend, X.shape[0])
        V = _unique_points(np.vstack([V, X]), 1e-11 * (1.0 + float(np.abs(X).max())))
    raise SolverError(f"{backend} vertex enumeration missed vertices: still incomplete "
                      f"after {REPAIR_ROUNDS} repair rounds ({V.shape[0]} vertices)",
                      backend=backend)


def _beyond(V: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64],
            tol: Tolerance, backend: str) -> tuple[NDArray[np.float64], float]:
    """Vertices of P found beyond conv(V), and the worst unexplained LP excess.

    Returns ``(X, worst)``: ``X`` (p, n) holds LP maximisers, re-solved on their basis
    (:func:`_basic_point`, feasible to ``1e-10 (1 + |b|)``), that lie beyond a facet of
    conv(V) by more than ``tol.abs (1 + |γ|)`` (1e-9) at the point itself; ``worst`` is
    ``max (h - γ - feas (1 + |γ|))`` over the facets (> 0: a gap beyond the LP's own
    tolerance), where a suspicious batch value is replaced by a second solve's vertex.
    Direction: a missing vertex makes conv(V) too small, which under-states supports
    (unsafe for disturbance sets and containment checks). A gap between 1e-9
    and ``tol.feas`` (1e-6) is therefore still reported whenever its LP maximiser
    polishes to a clean vertex beyond the hull; only a gap that no clean vertex confirms
    is read as LP noise (HiGHS's primal tolerance is 1e-7) up to ``tol.feas``.

    Facets proven without an LP: a parallel row (:func:`_facets_matched`), or all of the
    facet simplex's points on one row (:func:`_facets_on_rows`), also when the exact hull
    fails and a joggled one is taken (its simplices are points of V; only its normals
    are tilted). A batch LP that fails is solved again cold (HiGHS, then SciPy) before
    the check gives up. Cost: one hull of V, one (facets x rows) product, one LP per
    facet proven neither way.
    """
    n = V.shape[1]
    none = np.zeros((0, n))
    if _certified(V, A, b, tol):
        return none, -np.inf
    S: NDArray[np.int64] | None = None
    try:
        G, g, S = _point_hull(V, tol)
    except SolverError:
        # the exact hull failed (near-duplicate points of a degenerate vertex: "dupridge").
        # The joggled hull's normals are tilted (no facet matches a row), but its
        # simplices are points of V: keeping them lets the sliver test below prove the
        # facets lying on a row without LPs (the 4x1x10 tube's X*_4: 16,608 of 17,594
        # facets, 15 s of LPs before). Offsets from the facet's own points of V (a joggle
        # of ~1e-11 may leave other points that far outside): never above the support of
        # conv(V), so a facet proven at this offset only proves more; O(f n^2), where the
        # support over all of V (f x k) took 34 s on a 6-D list of 1,740 points.
        hull = None
        if _well_rounded(V):
            try:
                hull = ConvexHull(V - V.mean(axis=0), qhull_options="QJ")
            except (QhullError, ValueError):
                hull = None
        if hull is None:
            G, g = _joggled_hull_rows(V)
        else:
            G = hull.equations[:, :-1]
            G = G / np.linalg.norm(G, axis=1, keepdims=True)
            S = np.asarray(hull.simplices, dtype=np.int64)
            g = np.einsum("fj,fkj->fk", G, V[S]).max(axis=1)
    matched = _facets_matched(G, g, A, b, tol, radius=1.0 + float(np.abs(V).max()))
    scale = 1.0 + np.abs(g)
    todo = np.flatnonzero(~matched)
    if todo.size and S is not None:
        todo = todo[~_facets_on_rows(V, S[todo], A, b)]
    if todo.size == 0:
        return none, -np.inf
    model = LPModel(A, b)
    h, statuses = model.maximize_many(G[todo])
    fail = [i for i, st in enumerate(statuses) if st is not Status.OPTIMAL]
    if fail:
        # a warm-started batch can stall on one facet ("numerical error" on X*_4 of the
        # 4x1x10 tube, which sent the whole list to cdd and the LP repair, 40 s): solve
        # those facets again cold, by HiGHS then SciPy; fail only if neither answers
        from selftrig.optim import solve_lp

        fresh = LPModel(A, b)
        for i in fail:
            r = fresh.maximize(G[todo[i]])
            if r.status is Status.OPTIMAL:
                h[i] = float(r.fun)
                continue
            r2 = solve_lp(-G[todo[i]], A, b, backend="scipy")
            if r2.status is not Status.OPTIMAL:
                raise SolverError(f"{backend} vertex check: support LP failed "
                                  f"({statuses[i].value}, then {r.status.value} cold, "
                                  f"{r2.status.value} by SciPy)", backend=backend)
            h[i] = -float(r2.fun)
    ex = h - g[todo]
    pos = np.flatnonzero(ex > tol.abs * scale[todo])
    pts: list[NDArray[np.float64]] = []
    if pos.size:
        # re-solve the suspicious facets one by one: a warm-started batch LP once
        # reported 4e-6 beyond a facet where a fresh solve (and its vertex) gave -1e-8
        cand = todo[pos]
        for p_i, c, r in zip(pos, cand, model.solve_many(G[cand], maximize=True),
                             strict=True):
            if r.x is None:
                continue
            z = _basic_point(np.asarray(r.x, dtype=np.float64), A, b)
            if np.all(np.isfinite(z)):
                ex[p_i] = float(G[c] @ z - g[c])  # exact at a vertex of P
                if ex[p_i] > tol.abs * scale[c]:
                    pts.append(z)
            else:
                ex[p_i] = float(r.fun) - g[c]
    worst = float((ex - tol.feas * scale[todo]).max())
    if not pts:
        return none, worst
    X = np.asarray(pts, dtype=np.float64).reshape(-1, n)
    return _unique_points(X, 1e-11 * (1.0 + float(np.abs(X).max()))), worst


def _certified(V: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64],
               tol: Tolerance) -> bool:
    """Whether :func:`certify_complete` proves the list V complete, as given.

    The simple-vertex proof re-solves each point on its active rows; it counts only when
    every point moves by at most ``1e-9 (1 + |x|)`` (supports read from V are then short
    by at most that much). Feasibility of V is not needed: the simplex-facet proof shows
    ``P ⊆ conv(V)`` directly and the simple-vertex proof re-derives the vertices from P.
    """
    k, n = V.shape
    if n < 2 or k <= n or k * A.shape[0] > 20_000_000:
        return False
    X = certify_complete(V, A, b, tol)
    if X is None:
        return False
    if X.shape == V.shape:
        # the simple-vertex proof (row i re-solved from V[i]) or every point a vertex
        return bool(np.all(np.abs(X - V).max(axis=1) <= 1e-9 * (1.0 + np.abs(X).max(axis=1))))
    return True  # the simplex-facet proof: X is the subset of V that are vertices


def _facets_matched(G: NDArray[np.float64], g: NDArray[np.float64], A: NDArray[np.float64],
                    b: NDArray[np.float64], tol: Tolerance, *, radius: float,
                    slack: float | None = None) -> NDArray[np.bool_]:
    """Mask of the facets ``g_j'x <= γ_j`` of conv(V) implied by a parallel row of ``A x <= b``.

    A matched facet needs no LP: for ``x`` in P, ``g_j'x = a_i'x + (g_j - a_i)'x <= b_i +
    |g_j - a_i| R``, so the row must satisfy ``b_i + |g_j - a_i| R <= γ_j + abs (1 + |γ_j|)``
    with ``R = 1 + max |v|`` (``radius``; first order: if P reached much farther than V,
    some facet would fail the test or its LP). A cosine test alone (``cos >= 1 - 1e-9``,
    an angle of 4e-5) would accept tilted facets of thin hulls and hide missing vertices
    by up to 4e-5 R. ``slack`` replaces ``tol.abs`` in that bound (the exact path's
    certificate uses ``tol.feas`` with a rigorous ``radius``). Cost: one (facets x rows)
    product, in chunks of facets.
    """
    out = np.zeros(G.shape[0], dtype=bool)
    step = max(1, 2_000_000 // max(1, A.shape[0]))
    for s in range(0, G.shape[0], step):
        Gs, gs = G[s:s + step], g[s:s + step]
        lim = gs + (tol.abs if slack is None else slack) * (1.0 + np.abs(gs))
        jj, ii = np.nonzero((Gs @ A.T >= 1.0 - 1e-9) & (b[None, :] <= lim[:, None]))
        if jj.size:
            gap = b[ii] + np.linalg.norm(Gs[jj] - A[ii], axis=1) * radius
            ok = jj[gap <= lim[jj]]
            out[s + ok] = True
    return out


#: scaled slack ``(b_i - a_i'v) / (1 + |b_i|)`` up to which row i counts as active at a
#: listed vertex (the incidence of the combinatorial certificates)
INC_ACTIVE = 1e-9
#: a non-member of a fitted facet must lie this far inside it (relative, ``1 + |γ|``), far
#: above the rounding of the fit (1e-15), so the face structure cannot flip by rounding
INC_SEPARATION = 1e-9
#: smallest singular value (relative to the points' radius) of a fitted facet's simplex
#: and of a simple vertex's active rows; below it the fit is ill-conditioned: decline
INC_CONDITION = 1e-6


def _keys(idx: NDArray[np.int64], base: int) -> NDArray[np.int64] | None:
    """Each row of sorted indices (< base) as one int64 (digits in ``base``), or None when
    that could overflow (then the caller declines)."""
    d = idx.shape[1]
    if d * math.log2(max(base, 2)) > 62:
        return None
    return idx @ (base ** np.arange(d, dtype=np.int64))


def _closes(keys: NDArray[np.int64], base: int) -> bool:
    """Whether every (d-1)-subset of the rows of ``keys`` (k, d) occurs in exactly 2 rows.

    ``keys`` are sorted index sets (< ``base``): the vertices of simplex facets (each ridge
    must then lie in two facets) or the active rows of simple vertices (each edge must
    join two vertices). One sort of int64 codes; no hashing, so no collision.
    """
    d = keys.shape[1]
    code = _keys(keys[:, _drop_one(d)].reshape(-1, d - 1), base)
    if code is None or code.size % 2:
        return False
    code.sort()
    # every value exactly twice: equal pairs, and consecutive pairs distinct
    return bool(np.all(code[0::2] == code[1::2]) and np.all(code[2::2] != code[1:-1:2]))


@functools.lru_cache(maxsize=16)
def _drop_one(d: int) -> NDArray[np.int64]:
    """(d, d-1) column indices: row j is range(d) without j (read-only, cached)."""
    out = np.array([[i for i in range(d) if i != j] for j in range(d)], dtype=np.int64)
    out.setflags(write=False)
    return out


def _normals(D: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Unit normals of the hyperplanes spanned by the rows of each D (f, n-1, n), and a lower
    bound of each D's smallest singular value.

    The normal is the generalised cross product (cofactors, ``g_j = (-1)^j det D_{-j}``),
    whose norm is the (n-1)-volume ``prod s_i`` of D; with ``s_max <= |D|_F`` that gives
    ``s_min >= |g| / |D|_F^(n-2)`` (rigorous, no SVD: batched SVDs of small matrices cost
    10x a determinant). Closed forms in 2-D and 3-D.
    """
    n = D.shape[2]
    if n == 2:
        G = D[:, 0, ::-1] * np.array([1.0, -1.0])
    elif n == 3:
        a, c = D[:, 0, :], D[:, 1, :]
        G = a[:, [1, 2, 0]] * c[:, [2, 0, 1]] - a[:, [2, 0, 1]] * c[:, [1, 2, 0]]
    elif n == 4:
        # closed-form 3x3 minors: one LAPACK call per small matrix costs more than the
        # whole vectorised expression
        M = D[:, :, _drop_one(4)]  # (f, 3, 4, 3): row r, minor j, column c
        r0, r1, r2 = M[:, 0], M[:, 1], M[:, 2]
        G = (r0[..., 0] * (r1[..., 1] * r2[..., 2] - r1[..., 2] * r2[..., 1])
             - r0[..., 1] * (r1[..., 0] * r2[..., 2] - r1[..., 2] * r2[..., 0])
             + r0[..., 2] * (r1[..., 0] * r2[..., 1] - r1[..., 1] * r2[..., 0]))
        G = G * np.array([1.0, -1.0, 1.0, -1.0])
    else:
        cols = _drop_one(n)
        G = np.linalg.det(D[:, :, cols].transpose(0, 2, 1, 3)) * (-1.0) ** np.arange(n)
    vol = np.sqrt((G * G).sum(axis=1))
    smin = vol / (D * D).sum(axis=(1, 2)) ** (0.5 * (n - 2)) if n > 2 else vol
    if not vol.min() > 0.0:
        return G, np.zeros_like(vol)  # dependent points: the caller declines
    return G / vol[:, None], smin


def _simplicial_certificate(V: NDArray[np.float64], A: NDArray[np.float64],
                            b: NDArray[np.float64], inc: NDArray[np.bool_], tol: Tolerance,
                            *, radius: float) -> NDArray[np.int64] | None:
    """Indices of the vertices of conv(V) if every facet of conv(V) is a row of P, else None.

    The facet-ridge closure (see :func:`certify_complete`). ``inc`` (k, m) is the
    vertex-row incidence. Only rows touching exactly n listed points are candidate facets
    (a simplex facet); any row touching more declines (a non-simplicial facet, or points
    that are not vertices). Repeated rows of P (the same facet twice) also decline: their
    ridges are counted four times.
    """
    k, n = V.shape
    cnt = inc.sum(axis=0)
    if cnt.max() > n:
        return None
    rows = np.flatnonzero(cnt == n)
    if rows.size < n + 1:
        return None
    member = inc.T[rows]  # (f, k)
    F = np.nonzero(member)[1].reshape(-1, n)  # vertex indices, sorted per facet
    X = V[F]  # (f, n, n): the points of each candidate facet
    G, smin = _normals(X[:, 1:, :] - X[:, :1, :])
    if smin.min() < INC_CONDITION * radius:
        return None  # nearly affinely dependent points: the fitted normal is unreliable
    Ar = A[rows]
    # orient along the row: unit normals, so |g - a| = sqrt(2 - 2 g'a) picks the sign
    ga = (G * Ar).sum(axis=1)
    G *= np.sign(ga)[:, None]
    GV = G @ V.T  # (f, k)
    gam = np.where(member, GV, -np.inf).max(axis=1)
    # non-members strictly inside (so conv(F_i) is exactly the face of conv(V) along g)
    GV[member] = -np.inf
    scale = 1.0 + np.abs(gam)
    if (GV.max(axis=1) - gam + INC_SEPARATION * scale).max() > 0.0:
        return None
    # the facet is implied by its row of P (b_i + |g - a_i| R <= γ + abs (1 + |γ|))
    tilt = np.linalg.norm(G - Ar, axis=1)
    if (b[rows] + tilt * radius - gam - tol.abs * scale).max() > 0.0:
        return None
    if not _closes(F, k):
        return None
    used = np.bincount(F.ravel(), minlength=k) > 0
    return None if not used.any() else np.flatnonzero(used)


def _simple_certificate(V: NDArray[np.float64], A: NDArray[np.float64],
                        b: NDArray[np.float64], inc: NDArray[np.bool_]
                        ) -> NDArray[np.float64] | None:
    """The re-solved vertices if every listed point is a simple vertex whose edges all end
    at listed vertices (the vertex-edge closure of :func:`certify_complete`), else None.

    Repeated points (the same active rows twice) decline: their edges count four times.
    """
    k, n = V.shape
    m = A.shape[0]
    if np.any(inc.sum(axis=1) != n):
        return None
    rows = np.nonzero(inc)[1].reshape(k, n)  # active rows, sorted per vertex
    AI, bI = A[rows], b[rows]
    # s_min >= |det| / s_max^(n-1) and s_max <= |A_I|_F (no SVD, see _normals)
    smin = np.abs(np.linalg.det(AI)) / np.einsum("kij,kij->k", AI, AI) ** (0.5 * (n - 1))
    if not smin.min() >= INC_CONDITION:
        return None
    X = np.linalg.solve(AI, bI[:, :, None])[:, :, 0]
    # |x_true - x| <= |A_I x - b_I| / s_min, plus the rounding of the residual itself
    r = np.einsum("kij,kj->ki", AI, X) - bI
    err = (np.sqrt(np.einsum("ki,ki->k", r, r))
           + 1e-14 * (1.0 + np.abs(X).max(axis=1) + np.abs(bI).max(axis=1))) / smin
    slack = b - X @ A.T
    slack[inc] = np.inf
    anorm = np.sqrt(np.einsum("ij,ij->i", A, A))
    if np.any(slack <= err[:, None] * anorm + 1e-14 * (1.0 + np.abs(b))):
        return None  # an inactive row (nearly) tight: the vertex may be degenerate
    if not _closes(rows, m):
        return None
    return np.asarray(X, dtype=np.float64)


def certify_complete(V: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64],
                     tol: Tolerance) -> NDArray[np.float64] | None:
    """Prove without LP or hull that ``V`` holds every vertex of ``P = {A x <= b}``.

    Parameters
    ----------
    V : ndarray, shape (k, n)
        Candidate vertices (each should satisfy ``A v <= b``; the caller checks).
    A : ndarray, shape (m, n)
        Constraint rows (unit rows expected; the error bounds scale by the row norms).
    b : ndarray, shape (m,)
        Right-hand sides.
    tol : Tolerance
        ``tol.abs`` is the slack allowed when a facet of conv(V) is matched to a row of P
        (the criterion of :func:`_facets_matched`).

    Returns
    -------
    ndarray or None
        The proven vertex list (the points of V that are vertices of conv(V), or for the
        simple-vertex proof the vertices re-solved on their active rows); ``None`` when
        neither proof applies (degenerate vertices and non-simplicial facets together, an
        open edge or ridge, repeated points or rows, ill-conditioned fits): the caller
        then takes the hull/LP proof.

    Notes
    -----
    Two dual combinatorial proofs on the incidence ``{(v, i): b_i - a_i'v <= INC_ACTIVE
    (1 + |b_i|)}``; each needs one (k x m) product and a sort of integer keys.

    *Simplex facets* (P the hull of points in general position). Every row touching
    exactly n points ``F_i`` gets the hyperplane fitted through them; if every other point
    lies strictly inside it, ``conv(F_i)`` is a simplex facet of ``Q = conv(V)``. A ridge
    of Q lies in exactly two facets of Q and the facet-ridge graph of a polytope is
    connected, so when every (n-1)-subset of every ``F_i`` lies in exactly two ``F_j``
    the found facets are *all* facets of Q; each is matched to its row (``b_i + |g - a_i|
    R <= γ + abs (1 + |γ|)``), hence ``P ⊆ Q``.

    *Simple vertices* (generic H-representations, zonotopes). Every point with exactly n
    active rows ``I`` is re-solved on them; when every other row keeps a slack above the
    solve's error bound, it is a non-degenerate vertex ``x_I`` of P up to that bound.
    Dropping row j of I gives an edge of P at ``x_I``; a listed vertex whose rows contain
    ``I \\ {j}`` (and differ from I) lies on that edge and is a vertex, so it is the
    edge's other end. When every edge closes in the list, a simplex path (strictly
    increasing ``c'x`` at non-degenerate vertices) from a listed vertex to any vertex w of
    P, the unique maximiser of some c, never leaves the list: w is listed. The same path
    shows P bounded (no edge of a listed vertex is a ray).

    Direction: the facets are matched with the slack ``tol.abs (1 + |γ|)`` (1e-9 by
    default) of the hull route, so P may reach that far beyond conv(V) along a facet
    normal; simple vertices are exact up to ``|A_I x - b_I| / s_min`` (~1e-15 relative).
    Cost: O(k m n) for the incidence, O(f n^3) for the fits, O(f n log f) for the sort;
    no LP, no hull.
    """
    k, n = V.shape
    m = A.shape[0]
    if n < 2 or k <= n or m <= n:
        return None
    inc = (b - V @ A.T) <= INC_ACTIVE * (1.0 + np.abs(b))
    idx = _simplicial_certificate(V, A, b, inc, tol, radius=1.0 + float(np.abs(V).max()))
    if idx is not None:
        return V[idx]
    return _simple_certificate(V, A, b, inc)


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
    E = np.concatenate((H[1:], H[:1])) - H  # (np.r_ and column_stack cost 3x more)
    G = E[:, ::-1] * _OUTWARD
    norms = np.sqrt((G * G).sum(axis=1))
    if not float(norms.min()) > 1e-12 * (1.0 + float(np.abs(H).max())):
        return None
    G = G / norms[:, None]
    return G, (G * H).sum(axis=1)


#: (e_y, -e_x) is the outward normal of a counter-clockwise edge e
_OUTWARD = np.array([1.0, -1.0])


def _point_hull_rows(V: NDArray[np.float64], tol: Tolerance
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Facets ``G x <= g`` (unit rows) of conv(V): a polygon walk in 2-D, else qhull.

    Full-dimensional point sets take one hull and no SVD (the common case for a vertex
    list that is being checked); lower-dimensional ones go through :func:`hrep_of_points`.
    Raises SolverError when qhull fails.
    """
    G, g, _ = _point_hull(V, tol)
    return G, g


def _point_hull(V: NDArray[np.float64], tol: Tolerance
                ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64] | None]:
    """:func:`_point_hull_rows` plus each facet's vertex indices into V (qhull's simplices,
    ``None`` for the polygon walk and the lower-dimensional route)."""
    k, n = V.shape
    rounded = _well_rounded(V)
    if n == 2 and 3 <= k <= 32 and rounded:
        # a Python walk beats qhull's fixed cost only on a few points (measured: 11 vs 28 us
        # on 12 points, 95 vs 45 us on 144)
        rows = _polygon_rows(V[_polygon_hull(V)])
        if rows is not None:
            return rows[0], rows[1], None
    if k > n and rounded:
        try:
            hull = ConvexHull(V)
        except (QhullError, ValueError):
            hull = None
        if hull is not None:
            G = hull.equations[:, :-1]
            return G, -hull.equations[:, -1], np.asarray(hull.simplices, dtype=np.int64)
    G, g, _ = hrep_of_points(V, tol)
    return G, g, None


def _facets_on_rows(V: NDArray[np.float64], S: NDArray[np.int64], A: NDArray[np.float64],
                    b: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Mask of the hull simplices ``S`` (f, n) whose n points all lie on one row of P.

    qhull triangulates a polygonal facet of conv(V); a sliver triangle of nearly
    collinear points gets a normal tilted by up to 1e-5 from its row (seen on the 3-D
    sets of the projection-blowup regression: 4,100 support LPs), so the normal test of
    :func:`_facets_matched` fails although the triangle lies in the row's plane. Such a
    triangle needs no LP: a ray from an interior point c of conv(V) that leaves conv(V)
    through it crosses row i's plane there (its points are on it within ``INC_ACTIVE (1
    + |b_i|)``, and ``a_i'c < b_i``), so the part of P beyond it is at most that slack
    times ``|x - c| / (b_i - a_i'c)`` away (first order; the hull is well-rounded, see
    :func:`_well_rounded`). Cost: one (k x m) incidence, one gather (f, n, m).
    """
    inc = (b - V @ A.T) <= INC_ACTIVE * (1.0 + np.abs(b))
    return np.asarray(np.logical_and.reduce(inc[S], axis=1).any(axis=1))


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


def flat_polygon_vertices(A: NDArray[np.float64], b: NDArray[np.float64]
                          ) -> NDArray[np.float64] | None:
    """Vertices of a 2-D set lying on a line (a segment or a point), without any LP.

    The line is given by two opposite rows, ``a_j = -a_i`` bit for bit with
    ``0 <= b_i + b_j <= EXACT_FLAT (1 + |b_i|)`` (a width the LP route treats as an
    equality too): the set is ``{x : a_i x = c} ∩ {the other rows}`` up to that width,
    with ``c`` the middle of the slab. On the line ``x = c a_i + t d`` (``d`` the unit
    normal of ``a_i``) every other row bounds ``t`` on one side (or is a constant test);
    the two ends of the interval are the vertices (one when they meet within
    ``1e-12 (1 + |t|)``). Exact up to rounding: the set is that segment. ``None`` when no
    such pair exists, the interval is unbounded or empty, a constant row fails, or a
    vertex is outside a row by more than ``1e-10 (1 + |b|)`` (the LP route decides).

    Parameters
    ----------
    A : ndarray, shape (m, 2)
        Unit constraint rows.
    b : ndarray, shape (m,)
        Right-hand sides.

    Returns
    -------
    ndarray, shape (1, 2) or (2, 2), or None
    """
    m = A.shape[0]
    if A.shape[1] != 2 or m < 3:
        return None
    # Python floats: numpy's per-call cost dominated on the 4-20 rows of a flat set
    # (70 us of numpy calls for 4 rows); every product is one rounding, as written
    ax, ay = A.T.tolist()
    bl = b.tolist()
    pair = _opposite_pair(ax, ay, bl)
    if pair is None:
        return None
    i, j = pair
    a0, a1 = ax[i], ay[i]
    c = 0.5 * (bl[i] - bl[j])  # the middle of the slab  a x in [-b_j, b_i]
    d0, d1 = -a1, a0
    lo, hi = -math.inf, math.inf
    for k in range(m):
        if k in (i, j):
            continue
        g = ax[k] * d0 + ay[k] * d1
        s_k = bl[k] - c * (ax[k] * a0 + ay[k] * a1)
        if abs(g) <= 1e-12:  # parallel to the line: a constant test
            if s_k < -1e-10 * (1.0 + abs(s_k)):
                return None
        elif g > 0.0:
            hi = min(hi, s_k / g)
        else:
            lo = max(lo, s_k / g)
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi + 1e-12 * (1.0 + abs(hi)):
        return None
    ends = [lo, hi] if hi - lo > 1e-12 * (1.0 + abs(lo) + abs(hi)) else [0.5 * (lo + hi)]
    pts = [(c * a0 + t * d0, c * a1 + t * d1) for t in ends]
    for x, y in pts:
        for k in range(m):
            if not ax[k] * x + ay[k] * y - bl[k] <= 1e-10 * (1.0 + abs(bl[k])):
                return None
    return np.array(pts)


def _opposite_pair(ax: list[float], ay: list[float], bl: list[float]
                   ) -> tuple[int, int] | None:
    """The first rows ``i < j`` with ``a_j = -a_i`` exactly and a slab of width at most
    ``EXACT_FLAT (1 + |b_i|)`` between them (the line of a flat 2-D set), else ``None``."""
    m = len(ax)
    for i in range(m - 1):  # small sets only: one pass over the rows per row
        nx, ny = -ax[i], -ay[i]
        for j in range(i + 1, m):
            if ax[j] == nx and ay[j] == ny:
                w = bl[i] + bl[j]
                if 0.0 <= w <= EXACT_FLAT * (1.0 + abs(bl[i])):
                    return i, j
    return None


def vertices_small(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance, *,
                   fast_tried: bool = False) -> NDArray[np.float64] | None:
    """Vertices of a small compact full-dimensional {A x <= b} without any LP, or ``None``.

    Parameters
    ----------
    A : ndarray, shape (m, n)
        Unit constraint rows.
    b : ndarray, shape (m,)
        Right-hand sides.
    tol : Tolerance
        Tolerance policy of the completeness proofs.
    fast_tried : bool
        The caller has already run the compiled route of this shape (3-D lines up to
        ``_lines3.FAST_ROWS`` rows, :func:`vertices_basic` from 4-D) and it declined:
        not run again.

    Returns
    -------
    ndarray or None
        The vertices, proven complete, or ``None`` (the caller takes the LP route).

    Notes
    -----
    2-D sets go straight to :func:`polygon_of_halfplanes` (pure Python: no BLAS limit,
    whose wrapper cost a fifth of a 12-row polygon); the rest to :func:`_vertices_small_nd`.
    """
    if A.shape[1] == 2 and A.shape[0] > 2:
        # the angular sweep proves its own result (thin polygons included); what it
        # declines (empty, unbounded, flat, numerically hard) goes to the LP route
        poly = polygon_of_halfplanes(A, b)
        return None if poly is None else poly[0]
    return _vertices_small_nd(A, b, tol, fast_tried=fast_tried)


@blas1
def _vertices_small_nd(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance, *,
                       fast_tried: bool = False) -> NDArray[np.float64] | None:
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
    The LP-free :func:`certify_complete` (simple vertices or simplex facets, no hull) is
    tried before the hull. From ``POLAR_MIN_DIM`` dimensions (and in any dimension without
    cdd), sets with the origin inside first take :func:`vertices_polar` (one qhull call on
    the polar points, its own proof); cdd's points are first offered to the cheaper
    :func:`radial_certificate`. Cost: one batched solve, one cdd or one qhull call, then
    the certificate's (k x m) product, else one hull of the candidates and one (facets x
    rows) product; no LP.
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

    if n == 3 and _lines3.HAVE_KERNEL and m <= _lines3.FAST_ROWS and not fast_tried:
        # the compiled line clipping lists every vertex by construction (its guards
        # decline what rounding could break): no cdd call and no certificate
        V3 = _lines3.vertices_3d_fast(A, b, tol)
        if V3 is not None:
            return V3
    if n >= 4 and m <= SMALL_ROWS_PER_DIM * n:
        # few rows: every subsystem's solution (compiled), proven by the radial cycle
        V4 = None if fast_tried else vertices_basic(A, b, tol)
        if V4 is not None:
            return V4
        # qhull's merged polar facets as candidates, then the radial / simple-vertex /
        # facet-matching proofs (measured 0.67-1.08 of raw cdd at n = 4-6, the route
        # below 1.07-1.47); lazy import: _vertex4 imports this module. Not on larger
        # sets: on the 164-1,183-row sets of a 4-state tube it declined 13 of 14 times
        # (near-duplicate vertices), 1.4 s of a 15 s tube
        from selftrig.sets._vertex4 import vertices_4d

        V4 = vertices_4d(A, b, tol)
        if V4 is not None:
            return V4
    if n >= POLAR_MIN_DIM or not have_cdd():
        # origin inside (b > 0): one hull of the polar points and its own proof, cheaper
        # than cdd's double description of degenerate sets from 5-D up
        polar = vertices_polar(A, b, tol)
        if polar is not None:
            return polar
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
        try:
            V = _cdd_points(A, b)
        except SolverError:
            return None  # cdd failed, found rays or nothing: the LP route decides
    if V is not None:
        # a tight filter (below tol.abs: a point of a facet shifted out by 1e-9 is not a
        # vertex); candidates off by more (cdd's float pivots: 2.4e-9 seen in 4-D) are
        # re-solved on their active rows first; the completeness check decides the rest
        V = _polish(V, A, b)
        # the LP-free combinatorial proofs first (no hull): the radial one (simplex
        # facets, fewest operations), then simple vertices or fitted simplex facets
        if V.shape[0] > n and radial_check(V, A, b, tol):
            return V
        proven = certify_complete(V, A, b, tol) if V.shape[0] > n else None
        if proven is not None:
            return proven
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


# ------------------------------------------------------------------ the polar route (#16)

#: smallest dimension in which :func:`_vertices_small_nd` tries :func:`vertices_polar`
#: before cdd (any dimension without cdd). Measured round-robin against raw cdd on the
#: 12-vertex hulls of ``benchmarks/bench_vertex_cdd.py`` (CPU time, load 6-8, three
#: inputs per n, per-round ratio to raw cdd): polar / cdd route 3.0 / 2.6 at n = 3,
#: 1.7 / 1.7 at n = 4, 1.2 / 1.3 at n = 5. qhull's polar hull alone costs 0.6-0.8 of a
#: cdd call on these degenerate sets (each vertex on 5-25 facets); the rest is the
#: numpy calls of the proof
POLAR_MIN_DIM = 5
#: smallest ``min_i b_i / max_i b_i`` of :func:`vertices_polar`: the origin strictly inside,
#: with polar points ``a_i / b_i`` of comparable size (qhull's precision is relative)
POLAR_MIN_DEPTH = 1e-3
#: bound on the rounding of a computed determinant of n <= 6 rows of norm <= 1 + 1e-12
#: (the Laplace expansion of :func:`_dets`: n! terms of n factors, about 2 n! n eps:
#: 2.6e-13 at n = 5, 1.9e-12 at n = 6; LU in ``np.linalg.det`` is no worse)
DET_ROUNDING = 1e-11
#: |det| above which the proof of :func:`vertices_polar` takes a simplex's orientation as
#: known (1000 times the rounding bound)
SIGN_DET = 1e-8
#: generic weights that turn a row of numbers (a qhull facet equation, a rounded point)
#: into one sortable number: equal rows give equal keys; a collision of two different
#: rows merges two groups, which the tightness test of the proof then rejects
_ROW_KEY = np.sqrt(np.arange(2.0, 40.0))


@functools.lru_cache(maxsize=8)
def _laplace_tables(n: int) -> tuple[tuple[NDArray[np.int64], NDArray[np.int64],
                                           NDArray[np.float64]], ...]:
    """Index tables of the row-by-row Laplace expansion of an n x n determinant.

    Step r (r = 2..n) maps the minors of the first r - 1 rows (one per (r-1)-subset of
    columns, in ``itertools.combinations`` order) to those of the first r rows:
    ``minor(C) = sum_k (-1)^k M[r-1, C_k] minor(C without C_k)``, C sorted. Returns per
    step ``(J, Ic, sign)``, each of shape (C(n, r), r). Read-only, cached.
    """
    out = []
    prev = {c: i for i, c in enumerate(itertools.combinations(range(n), 1))}
    for r in range(2, n + 1):
        combos = list(itertools.combinations(range(n), r))
        J = np.array(combos, dtype=np.int64)
        Ic = np.array([[prev[c[:k] + c[k + 1:]] for k in range(r)] for c in combos],
                     dtype=np.int64)
        # expansion along the last row r-1: its entry in column C_k has cofactor sign
        # (-1)^((r-1) + k) in the r x r minor on columns C
        sign = np.array([[(-1.0) ** (r - 1 + k) for k in range(r)]] * len(combos))
        for a in (J, Ic, sign):
            a.setflags(write=False)
        out.append((J, Ic, sign))
        prev = {c: i for i, c in enumerate(combos)}
    return tuple(out)


def _dets(M: NDArray[np.float64]) -> NDArray[np.float64]:
    """Determinants of a stack of small square matrices (f, n, n), n <= 8.

    Closed forms for n <= 3; for n >= 4 the row-by-row Laplace expansion (minors of the
    first r rows for every column subset, vectorised over the stack): one LAPACK call per
    matrix (``np.linalg.det``) costs 0.5 us each, 10x this. Rounding: about ``n! n eps``
    times the product of the row norms (:data:`DET_ROUNDING` bounds it for unit rows).
    """
    n = M.shape[1]
    if n == 1:
        return np.asarray(M[:, 0, 0])
    if n == 2:
        return np.asarray(M[:, 0, 0] * M[:, 1, 1] - M[:, 0, 1] * M[:, 1, 0])
    if n == 3:
        a, c, d = M[:, 0], M[:, 1], M[:, 2]
        return np.asarray(a[:, 0] * (c[:, 1] * d[:, 2] - c[:, 2] * d[:, 1])
                          - a[:, 1] * (c[:, 0] * d[:, 2] - c[:, 2] * d[:, 0])
                          + a[:, 2] * (c[:, 0] * d[:, 1] - c[:, 1] * d[:, 0]))
    minor = M[:, 0, :]
    for r, (J, Ic, sign) in enumerate(_laplace_tables(n), start=1):
        minor = np.einsum("fck,fck,ck->fc", M[:, r, :][:, J], minor[:, Ic], sign)
    return np.asarray(minor[:, 0])


#: qhull runs on points of magnitude at most this; larger clouds are first scaled by a
#: power of two (exact). Measured with scipy 1.17's qhull on 12-30 random points: typed
#: precision errors from ~1e60 in 4-D, a segmentation fault from ~1e120 in 4-D and 5-D
QHULL_MAGNITUDE = 2.0 ** 64


def qhull_scale(P: NDArray[np.float64]) -> float:
    """The power of two ``s`` by which ``P`` is divided before a qhull call (1.0 if none).

    ``s`` is the smallest power of two above ``max |P|`` when that exceeds
    :data:`QHULL_MAGNITUDE`, so ``P / s`` has entries in [-1, 1]. Dividing by a power of
    two is exact (an entry below ``s`` times the smallest subnormal becomes 0, far below
    the rounding of the largest ones), so qhull sees the same geometry: facet normals are
    unchanged and offsets scale back by ``s``. NaN or inf are left to the caller's checks.
    """
    return pow2_above(float(np.abs(P).max()) if P.size else 0.0)


def pow2_above(big: float) -> float:
    """:func:`qhull_scale` of a cloud whose largest magnitude ``big`` is known."""
    if not QHULL_MAGNITUDE < big < math.inf:
        return 1.0
    return math.ldexp(1.0, math.frexp(big)[1])


def _hull_facets(P: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """qhull's triangulated facets of conv(P): simplices (f, n) and equations (f, n + 1).

    Merged facets (degenerate polar facets) come back as runs of simplices with equal
    equations (qhull's ``Qt``; ``QJ`` was measured faster on 20 points in 3-D, slower from
    4-D, and leaves flat simplices in the true data). Calls scipy's ``_Qhull`` directly
    when its private interface is there (skipping the area, volume and extreme-point passes of
    ``ConvexHull``: 30-40 us of a 60-120 us hull of 12-60 points), else ``ConvexHull``.
    Raises QhullError or ValueError on failure.
    """
    try:
        from scipy.spatial._qhull import _Qhull
    except ImportError:  # pragma: no cover - a scipy without the private class
        _Qhull = None
    sc = qhull_scale(P)
    if sc != 1.0:  # huge polar points (a facet very close to the origin)
        S, eq = _hull_facets(P / sc)
        eq[:, -1] *= sc
        return S, eq
    if _Qhull is not None:
        try:
            q = _Qhull(b"i", np.ascontiguousarray(P), b"", required_options=b"Qt")
        except TypeError:  # pragma: no cover - another private signature
            q = None
        if q is not None:
            try:
                q.triangulate()
                S, _, eq, _, _ = q.get_simplex_facet_array()
            finally:
                q.close()
            return np.asarray(S, dtype=np.int64), np.asarray(eq, dtype=np.float64)
    hull = ConvexHull(P)  # pragma: no cover - fallback of the private path
    return np.asarray(hull.simplices, dtype=np.int64), np.asarray(hull.equations)


@functools.lru_cache(maxsize=16)
def _alternating(d: int) -> NDArray[np.int64]:
    """``(-1)^k`` for k < d as a read-only (1, d) array (face signs of an ordered simplex)."""
    out = np.array([[1 - 2 * (k % 2) for k in range(d)]], dtype=np.int64)
    out.setflags(write=False)
    return out


def _oriented_closure(S: NDArray[np.int64], sgn: NDArray[np.int64], base: int) -> bool:
    """Whether signs ``eps`` (+-1), equal to ``sgn`` where ``sgn != 0``, make the chain
    ``sum_j eps_j [S_j]`` a cycle (no boundary), each face in exactly two simplices.

    ``S`` (f, d) holds sorted index sets (< ``base``); face k of ``S_j`` (``S_j`` without
    its k-th entry) carries ``(-1)^k`` in the boundary of the ordered simplex, so the two
    occurrences of a face must have opposite signs ``eps_j (-1)^k``. Free signs (``sgn ==
    0``: orientation not known) are propagated across shared faces from the known ones (a
    component with none is oriented from one member). One sort of int64 codes; with every
    sign known, the sign rides in the code's last bit and the check is one comparison.
    """
    f, d = S.shape
    code = _keys(S[:, _drop_one(d)].reshape(-1, d - 1), base)
    if code is None or code.size % 2:
        return False
    if sgn.all():
        # a face c occurs as 2c (negative) and 2c + 1 (positive): sorted, the codes must
        # be the pairs (2c, 2c + 1) of distinct faces (2c + 1 < 2c' for c < c')
        c2 = 2 * code + ((sgn[:, None] * _alternating(d)).reshape(-1) > 0)
        c2.sort()
        # y ^ 1 == x with x <= y (sorted) forces y odd and x = y - 1
        return bool(np.array_equal(c2[1::2] ^ 1, c2[0::2]))
    order = np.argsort(code)
    c = code[order]
    if not (np.all(c[0::2] == c[1::2]) and np.all(c[2::2] != c[1:-1:2])):
        return False
    occ = np.broadcast_to(_alternating(d), (f, d)).reshape(-1)[order]
    j1, j2 = order[0::2] // d, order[1::2] // d
    # eps_j1 s1 + eps_j2 s2 = 0  <=>  eps_j2 = rel eps_j1 (s = +-1)
    rel = -occ[0::2] * occ[1::2]
    eps = sgn.astype(np.int64)
    for _ in range(f + 1):
        # one pass sets every free sign next to a known one (last write wins: the final
        # test catches a conflict); usually no second pass is needed
        e1, e2 = eps[j1], eps[j2]
        to2 = (e2 == 0) & (e1 != 0)
        to1 = (e1 == 0) & (e2 != 0)
        eps[j2[to2]] = rel[to2] * e1[to2]
        eps[j1[to1]] = rel[to1] * e2[to1]
        if eps.all():
            break
        if not (to2.any() or to1.any()):
            eps[np.flatnonzero(eps == 0)[0]] = 1  # a component without any known sign
    return bool(eps.all() and np.all(eps[j2] == rel * eps[j1]))


def radial_certificate(V: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64],
                       tol: Tolerance, R: NDArray[np.float64] | None = None) -> bool:
    """Prove without LP or hull that ``V`` lists every vertex of a set with simplex facets.

    Parameters
    ----------
    V : ndarray, shape (k, n)
        Candidate vertices, n >= 2.
    A : ndarray, shape (m, n)
        Unit constraint rows (norms within 1e-12 of 1).
    b : ndarray, shape (m,)
        Right-hand sides.
    tol : Tolerance
        ``tol.abs`` bounds how far P may reach beyond conv(V) (see Notes).
    R : ndarray, shape (k, m), optional
        ``V A' - b`` when the caller has it.

    Returns
    -------
    bool
        True when proven: every listed point is feasible to ``1e-10`` and
        ``P ⊆ c + (1 + η) (conv(V) - c)`` with ``η max |v - c| <= tol.abs / 2``, ``c``
        the mean of V. False when the proof does not apply (a facet of conv(V) that is
        not a simplex on a row, a point that is not a vertex, thin or ill-conditioned
        sets): the caller then takes another proof.

    Notes
    -----
    Each row touching exactly n listed points (within ``INC_ACTIVE (1 + |b_i|)``) gives a
    simplex ``σ_i`` of those points, oriented by ``sign det(V_{F_i} - c)`` (kept only when
    ``|det|`` is far above its rounding). If the simplices form a cycle (every (n-1)-face
    in exactly two, with opposite orientations; :func:`_oriented_closure`), the radial map
    from c has degree 1: every ray from c meets some ``σ_i`` at q, a point of conv(V) with
    ``a_i'q >= b_i - δ_i`` (``δ_i`` the largest slack of its points on row i). As
    ``a_i'x <= b_i`` on P and ``a_i'c = b_i - D_i``, the ray leaves P before ``c + (q -
    c) D_i / (D_i - δ_i)``, so ``P ⊆ c + (1 + η)(conv(V) - c)`` with ``η = max δ_i / (D_i
    - δ_i)``. This is the facet-ridge proof of :func:`certify_complete` without fitted
    normals or separation tests (the orientation does their work), on the rows of the
    set (the bench's hulls of points: 20-60 simplices where the polar hull has 36-800).
    Direction: P may reach ``η max |v - c| <= tol.abs / 2`` beyond conv(V) (unsafe side,
    below the facet matching's ``tol.abs (1 + |γ|)``); the listed points are inside P up
    to ``1e-10`` (safe side). Cost: one (k x m) product (or R), one
    determinant per row touching n points, one sort of their faces.
    """
    k, n = V.shape
    m = A.shape[0]
    if n < 2 or k <= n or m <= n:
        return False
    if R is None:
        R = V @ A.T - b
    bmax = float(np.abs(b).max())
    vmax = float(np.abs(V).max())
    # feasible to 1e-10, stricter than 1e-10 (1 + |b_i|) row by row (fewer operations)
    if not float(R.max()) <= 1e-10:
        return False
    # incidence: a looser threshold than INC_ACTIVE (1 + |b_i|) can only add points to a
    # row (which then no longer counts), never weaken the bound, which uses the slacks
    inc = -INC_ACTIVE * (1.0 + bmax) <= R
    rows = np.flatnonzero(inc.sum(axis=0) == n)
    if rows.size <= n:
        return False
    F = np.nonzero(inc.T[rows])[1].reshape(-1, n)  # point indices, sorted per row
    Y = V - V.sum(axis=0) * (1.0 / k)  # about the mean c of V
    # D_i = b_i - a_i'c is minus the mean of R's column i (c is the mean of V)
    D = R[:, rows].sum(axis=0) * (-1.0 / k)
    rv = math.sqrt(n) * float(np.abs(Y).max())  # >= max |v - c|
    X = Y[F]
    det = np.linalg.det(X) if F.shape[0] <= 64 else _dets(X)
    # the largest slack of a simplex's points on its row, rounded up (product errors)
    delta = (max(-float(R[F, rows[:, None]].min()), 0.0)
             + 1e-15 * (1.0 + bmax + n * vmax))
    dlo = float(D.min()) - delta  # a lower bound of min D_i (D rounds like R)
    if not dlo > delta:
        return False
    eta = delta / (dlo - delta)
    if not eta * rv <= 0.5 * tol.abs:
        return False
    # the determinant of n vectors of length <= rv rounds by at most DET_ROUNDING rv^n;
    # a degenerate simplex (a row through n points of a lower face) is left out and the
    # cycle test decides (a proof from fewer simplices is still a proof)
    known = np.abs(det) >= SIGN_DET * rv ** n
    if not known.all():
        F, det = F[known], det[known]
        if F.shape[0] <= n:
            return False
    # every listed point a vertex of the cycle (no stray point in the list)
    if not np.bincount(F.ravel(), minlength=k).all():
        return False
    return _oriented_closure(F, np.sign(det).astype(np.int64), k)


def radial_check(V: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64],
                 tol: Tolerance, R: NDArray[np.float64] | None = None) -> bool:
    """:func:`radial_certificate` by the compiled kernel when it is built, else numpy.

    Parameters
    ----------
    V, A, b, tol, R
        As in :func:`radial_certificate` (the kernel recomputes ``R`` itself).

    Returns
    -------
    bool
        The certificate's answer (tests/sets/test_radial_kernel.py holds the kernel and
        the numpy specification together).

    Notes
    -----
    The kernel (``_vkernel.radial``, n <= 8) runs the same tests in the same order with
    an LU determinant per simplex instead of numpy's; its cost is a few microseconds
    against the specification's 25 numpy calls (about 0.3 of a cdd call at n = 4).
    """
    kern = _lines3._vkernel
    if kern is None or V.shape[1] > 8:
        return radial_certificate(V, A, b, tol, R)
    c = np.ascontiguousarray
    return bool(kern.radial(c(V, dtype=np.float64), c(A, dtype=np.float64),
                            c(b, dtype=np.float64), V.shape[1], float(tol.abs)))


#: :func:`vertices_basic` runs for sets with at most this many n-row subsystems (the
#: compiled enumeration costs about 0.1 us per subsystem)
BASIC_MAX = 3000


def vertices_basic(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                   ) -> NDArray[np.float64] | None:
    """Vertices of a small ``{A x <= b}`` from every n-row subsystem, proven by the radial
    certificate, or ``None`` (kernel missing, too many subsystems, or no proof).

    Parameters
    ----------
    A : ndarray, shape (m, n)
        Unit constraint rows, ``n <= 8``.
    b : ndarray, shape (m,)
        Right-hand sides.
    tol : Tolerance
        As in :func:`radial_certificate`.

    Returns
    -------
    ndarray or None
        The vertices when :func:`radial_check` proves the candidates complete.

    Notes
    -----
    The compiled ``_vkernel.basic`` solves each of the C(m, n) subsystems by LU with
    partial pivoting (pivots below 1e-9 skipped), keeps the solutions feasible to
    ``1e-10 (1 + |b|)`` and merges those within ``1e-9 (1 + |b|)``. The candidates
    carry no guarantee; the radial certificate is the proof (a vertex missed through a
    skipped ill-conditioned subsystem leaves the cycle open, so the list is refused).
    Direction: the certificate's (``P ⊆ c + (1 + η)(conv(V) - c)``, ``η max |v - c| <=
    tol.abs / 2``; listed points feasible to ``1e-10``). Cost: O(C(m, n) n^3), a few
    microseconds for the 8-14 rows of a small subtrahend in 4-D.
    """
    kern = _lines3._vkernel
    m, n = A.shape
    if kern is None or n > 8 or m <= n:
        return None
    count = math.comb(m, n)
    if count > BASIC_MAX:
        return None
    out = np.empty((count, n))
    c = np.ascontiguousarray
    k = kern.basic(c(A, dtype=np.float64), c(b, dtype=np.float64), n, out)
    if k <= n:
        return None
    V = out[:k]
    return V if radial_check(V, A, b, tol) else None


def _polar_certificate(S: NDArray[np.int64], g: NDArray[np.int64], V: NDArray[np.float64],
                       A: NDArray[np.float64], b: NDArray[np.float64], *, tol: Tolerance,
                       det: NDArray[np.float64] | None = None,
                       R: NDArray[np.float64] | None = None) -> bool:
    """Whether the simplices ``S`` (f, n) of polar points prove ``V`` (k, n) complete for
    ``{A x <= b}`` (the proof of :func:`vertices_polar`); ``g[j]`` is simplex j's vertex.

    Parameters
    ----------
    S : ndarray of int, shape (f, n)
        Row indices of each simplex, sorted per row.
    g : ndarray of int, shape (f,)
        Index into V of the vertex each simplex stands for.
    V : ndarray, shape (k, n)
        The candidate vertex list.
    A, b : ndarray
        Unit rows (norms within 1e-12 of 1) and right-hand sides; ``b > 0`` is required.
    tol : Tolerance
        ``tol.abs / 2`` bounds the relative slack of the simplices' rows at their vertex.
    det : ndarray, optional
        ``det A[S]`` (rows in the order of S) when the caller has it.
    R : ndarray, shape (k, m), optional
        ``V A' - b`` when the caller has it.

    Returns
    -------
    bool
        True when proven: every listed point feasible to ``1e-10 (1 + min b)``, every row
        of simplex j tight at ``V[g[j]]`` to the relative slack ``η <= tol.abs / 2``, the
        oriented cycle of :func:`_oriented_closure` with ``eps_j = sign det A_{S_j}``
        wherever ``|det| >= SIGN_DET`` (1000 times the rounding bound ``DET_ROUNDING``),
        and (if some sign is unknown) the known simplices' solid angle larger than all
        the others could cancel.
    """
    f, n = S.shape
    bmin = float(b.min())
    if f <= n or not bmin > 0.0:
        return False
    if R is None:
        R = V @ A.T - b
    # feasible to 1e-10 (1 + b_min): stricter than 1e-10 (1 + |b_i|) row by row
    if not float(R.max()) <= 1e-10 * (1.0 + bmin):
        return False
    # the largest slack b_i - a_i'v of a simplex row at its vertex, rounded up by the
    # error of the product (eps (|b| + |a| |v|) per term), over the smallest b
    vmax = float(np.abs(V).max())
    eta = (max(-float(R[g[:, None], S].min()), 0.0)
           + 1e-15 * (1.0 + float(b.max()) + n * vmax)) / bmin
    if not eta <= 0.5 * tol.abs:
        return False
    if det is None:
        det = _dets(A[S])
    ad = np.abs(det)
    known = ad >= SIGN_DET
    sgn = np.sign(det).astype(np.int64)
    every = bool(known.all())
    if not every:
        if not known.any():
            return False
        sgn[~known] = 0
    if not _oriented_closure(S, sgn, A.shape[0]):
        return False
    if not every:
        # deg |S^(n-1)| >= (solid angle of the known simplices) - (that of the others):
        # a known one covers >= |det p_S| / D^n, any other <= |det p_S| / dist^n (both
        # over (n-1)!), with |det p_S| = |det A_S| / prod b_S, D = max |p_i| <= (1 +
        # 1e-12) / min b_S and dist >= (1 - η) / |v| (each point p of the simplex has
        # v'p >= 1 - η)
        bS = b[S]
        pb = bS.prod(axis=1)
        dmax = (1.0 + 1e-12) / bS.min(axis=1)
        lo = (ad[known] - DET_ROUNDING) / pb[known] / dmax[known] ** n
        vr = np.sqrt(np.einsum("ij,ij->i", V, V))[g[~known]] / (1.0 - eta)
        hi = (ad[~known] + DET_ROUNDING) / pb[~known] * vr ** n
        if not float(lo.sum()) > float(hi.sum()):
            return False
    return True


@blas1
def vertices_polar(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                   ) -> NDArray[np.float64] | None:
    """Vertices of ``{A x <= b}`` with the origin strictly inside, by one hull of the polar
    points ``a_i / b_i``, proven complete; ``None`` when the route declines.

    Parameters
    ----------
    A : ndarray, shape (m, n)
        Unit constraint rows (norms within 1e-12 of 1), n >= 3.
    b : ndarray, shape (m,)
        Right-hand sides; the route needs ``min b > POLAR_MIN_DEPTH max b`` (so ``b > 0``:
        the origin is an interior point).
    tol : Tolerance
        ``tol.abs`` bounds the relative slack of a hull simplex's rows at its vertex.

    Returns
    -------
    ndarray, shape (k, n), or None
        The vertices (one per facet of the polar hull) when proven complete; ``None``
        when the origin is not clearly inside, qhull fails, or a check fails (the caller
        then takes another route).

    Notes
    -----
    Polarity: with 0 interior, the vertices of P are the facets ``{p : v'p = 1}`` of
    ``P° = conv{a_i / b_i}``: qhull's facet ``w'p + c = 0`` gives ``v = -w / c``.
    qhull triangulates the boundary of P°; each simplex is a basis (n rows) of a vertex,
    and the simplices of a degenerate (non-simple) vertex form one merged facet (bitwise
    equal equations), listed once. When the hull has more simplices than P has rows
    (degenerate vertices, as in hulls of points) the list is proven by the primal
    :func:`radial_certificate` (one simplex per row); otherwise, or when that declines, by
    the polar proof below, which uses only the rows, the listed points, the signs of
    ``det A_S`` and the combinatorics -- qhull's geometry is a proposal either way:

    *Proof.* Let ``σ_j = conv{p_i : i in S_j}`` (``p_i = a_i / b_i`` exactly). If the
    chain ``sum_j eps_j σ_j`` is a cycle whose simplices of known orientation all map
    with the same orientation onto the sphere under ``p -> p / |p|`` (``eps_j = sign det
    A_{S_j}``, as ``b > 0``) and cover more solid angle than the others could cancel, the
    radial map has degree >= 1, so every ray from 0 meets some ``σ_j`` at a point
    ``q``. ``q`` is in P° (a mean of polar points) and ``v_j'q >= 1 - η`` (the rows of
    ``S_j`` are tight at the listed ``v_j`` up to the relative slack ``η``). So a point
    p with ``v'p <= 1`` for every listed v lies on ``[0, q / (1 - η)]``: ``{p : V p <= 1}
    ⊆ P° / (1 - η)``, and by polarity ``P ⊆ conv(V) / (1 - η)`` (scaled about the
    origin). Direction: with ``η <= tol.abs / 2`` the set reaches at most ``tol.abs |γ|``
    beyond a facet ``γ`` of conv(V) (the slack of the hull route's facet matching, on
    the unsafe side); every listed point is feasible to ``1e-10 (1 + min b)``, so conv(V)
    is inside P up to that (the safe side). No LP and no hull of the vertices.

    Cost: one qhull call on m points in n-D, one (k x m) product, then the radial proof
    (one determinant per row touching n vertices) or one determinant per polar simplex
    (vectorised Laplace expansion) and one sort of the simplices' faces.
    """
    m, n = A.shape
    if n < 3 or m <= n:
        return None
    if not float(b.min()) > POLAR_MIN_DEPTH * float(b.max()):
        return None
    try:
        S, eq = _hull_facets(A / b[:, None])
    except (QhullError, ValueError):
        return None
    if S.shape[0] <= n:
        return None
    # the simplices of one merged facet (a degenerate vertex) share qhull's equation
    # bitwise and come in one run; v = -w / c from the equation w'p + c = 0 (its
    # tightness on every row of the facet is part of either proof)
    X = eq[:, :n] / -eq[:, n:]
    key = eq @ _ROW_KEY[: n + 1]
    new = np.empty(key.shape[0], dtype=bool)
    new[0] = True
    np.not_equal(key[1:], key[:-1], out=new[1:])
    first = np.flatnonzero(new)
    kf = np.sort(key[first])
    if np.all(kf[1:] > kf[:-1]):
        g = np.cumsum(new) - 1
    else:  # a facet in two runs: group by value
        _, first, g = np.unique(key, return_index=True, return_inverse=True)
        g = g.reshape(-1)
    V = X[first]
    R = V @ A.T - b
    # degenerate vertices (more polar simplices than rows): the primal proof on the rows
    # is the smaller one; simple vertices: the polar proof (one simplex per vertex)
    if S.shape[0] > m and radial_check(V, A, b, tol, R):
        return np.asarray(V, dtype=np.float64)
    S.sort(axis=1)
    if not _polar_certificate(S, g, V, A, b, tol=tol, R=R):
        return None
    return np.asarray(V, dtype=np.float64)


#: smallest sine of the turn between consecutive edges of the LP-free polygon route (a
#: vertex of two lines at angle θ carries rounding ~eps |b| / sin θ; below it: decline)
POLYGON_SIN_MIN = 1e-7

#: most rows the compiled sweep takes (``POLY_MAX`` in ``_vkernel.c``; above, the Python)
POLYGON_KERNEL_ROWS = 256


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
    kern = _lines3._vkernel
    if kern is not None and m <= POLYGON_KERNEL_ROWS:
        # this routine compiled: same formulas in the same order, so the same bits and
        # the same decisions (tests/sets/test_polygon_kernel.py); what it does not take
        # (a non-finite entry) runs below
        Vk = np.empty((m, 2))
        rows_k = np.empty(m, dtype=np.int64)
        c = np.ascontiguousarray
        k = kern.polygon(c(A, dtype=np.float64), c(b, dtype=np.float64), Vk, rows_k)
        if k > 0:
            if k < m:
                Vk.resize((k, 2), refcheck=False)
                rows_k.resize(k, refcheck=False)
            return Vk, rows_k
        if k == 0:
            return None
    # pure-Python floats: numpy's per-call overhead dominates on the 4-50 rows of a set
    ax_all, ay_all = A.T.tolist()
    b_all = b.tolist()
    ang = list(map(math.atan2, ay_all, ax_all))
    if m <= 64:
        # optimistic: no row redundant (facets of a hull, edges of two summands); the
        # proof decides (it implies the gap test below), the sweep below handles the
        # rest. Its turn test (sine >= POLYGON_SIN_MIN between unit neighbours) fails on
        # any two angles within the 1e-12 of the merge below, so a success is also what
        # the order by (angle, b), the merge and the proof would return. Sorted by the
        # angle alone, gathered by map: half the cost of sorting tuples (12 rows)
        first = sorted(range(m), key=ang.__getitem__)
        V0 = _polygon_certify(A, b, (list(map(ax_all.__getitem__, first)),
                                     list(map(ay_all.__getitem__, first)),
                                     list(map(b_all.__getitem__, first))), b_all)
        if V0 is not None:
            return V0, np.asarray(first, dtype=np.int64)
    # sorted by angle, then b: of parallel rows with the same direction the tightest binds
    srt_ang, bb, order, ax, ay = zip(*sorted(zip(ang, b_all, range(m), ax_all, ay_all,
                                                 strict=True)), strict=True)
    if min(map(float.__sub__, srt_ang[1:], srt_ang[:-1])) <= 1e-12:
        # (nearly) parallel rows: keep the first, tightest row of each direction
        keep: list[int] = []
        last = -10.0
        for j, t in enumerate(srt_ang):
            if t - last > 1e-12:
                keep.append(j)
                last = t
        srt_ang, bb, order, ax, ay = (tuple(c[j] for j in keep)
                                      for c in (srt_ang, bb, order, ax, ay))
        k_rows = len(order)
        if k_rows < 3:
            return None
        if k_rows <= 64:
            V0 = _polygon_certify(A, b, (ax, ay, bb), b_all)
            if V0 is not None:
                return V0, np.asarray(order, dtype=np.int64)
    k_rows = len(order)
    gap = max(map(float.__sub__, srt_ang[1:], srt_ang[:-1]))
    if max(gap, srt_ang[0] + 2.0 * math.pi - srt_ang[-1]) >= math.pi - 1e-9:
        return None  # a gap of pi or more between normals: unbounded (or a strip)
    eps_in = 1e-13 * (1.0 + abs(max(b_all, key=abs)))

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
    V = _polygon_certify(A, b, tuple(tuple(c[i] for i in dq) for c in (ax, ay, bb)), b_all)
    return None if V is None else (V, np.asarray(rows, dtype=np.int64))


def _polygon_certify(A: NDArray[np.float64], b: NDArray[np.float64],
                     kept: tuple[list[float] | tuple[float, ...], ...],
                     b_all: list[float]) -> NDArray[np.float64] | None:
    """Vertices of the polygon cut by the kept rows (counter-clockwise), if provably the set.

    ``kept = (ax, ay, bb)`` holds the kept rows (normals and right-hand sides, Python
    floats) in increasing angle order; ``b_all`` is ``b`` as a list. The proof of
    :func:`polygon_of_halfplanes`: consecutive normals turn by an angle in
    (0, π) with sine >= ``POLYGON_SIN_MIN`` and a total of 2π (the rows come in increasing
    angle order, cyclically, from both callers: the turns then sum to exactly one
    revolution, so no angle is accumulated), each row carries an edge of
    positive length (so the polygon is the intersection of the kept half-planes, which
    contains the set; edges shorter than ``1e-12 (1 + |b|)`` are refused), and every
    vertex satisfies every row of ``A x <= b`` within ``1e-10 (1 + |b|)`` (so the polygon
    is in the set). Python floats for the O(k) walk (one pass for the vertices and the
    edges; numpy's per-call cost dominates at k <= 64), one product for the O(k m) check.
    """
    # vertex j is the meet of rows j and j + 1; the edge of row j runs from vertex j - 1
    # to vertex j along (-a_y, a_x): an edge shorter than 1e-12 (1 + |b|) is a tangent row
    # or a flat set (decline). The last vertex first, so that the walk checks each edge
    # as soon as its second vertex is known.
    ax, ay, bb = kept
    min_len = 1e-12 * (1.0 + abs(max(bb, key=abs)))
    x1, y1, c1, x2, y2, c2 = ax[-1], ay[-1], bb[-1], ax[0], ay[0], bb[0]
    sn = x1 * y2 - y1 * x2
    if sn < POLYGON_SIN_MIN:
        return None  # a turn of pi or more, or nearly parallel neighbours
    xl, yl = (c1 * y2 - c2 * y1) / sn, (x1 * c2 - x2 * c1) / sn
    x0, y0 = xl, yl
    xy: list[float] = []  # x_0, y_0, x_1, y_1, ... (one flat list: the cheapest array)
    app = xy.append
    rows = zip(ax, ay, bb, strict=True)
    x1, y1, c1 = next(rows)
    for x2, y2, c2 in rows:  # (x1, y1, c1): row j; (x2, y2, c2): row j + 1
        sn = x1 * y2 - y1 * x2
        if sn < POLYGON_SIN_MIN:
            return None
        x = (c1 * y2 - c2 * y1) / sn
        y = (x1 * c2 - x2 * c1) / sn
        if not (y - y0) * x1 - (x - x0) * y1 > min_len:
            return None
        app(x)
        app(y)
        x0, y0, x1, y1, c1 = x, y, x2, y2, c2
    # the last row's edge, from vertex k - 2 to vertex k - 1
    if not (yl - y0) * x1 - (xl - x0) * y1 > min_len:
        return None
    app(xl)
    app(yl)
    V = np.array(xy)
    # in place, not a reshape: a view's writeable base would outlive the caller's freeze
    V.resize((V.size // 2, 2), refcheck=False)
    # feasible to 1e-10 (1 + min |b|): stricter than row by row, three numpy calls
    if not float(np.maximum.reduce(V.dot(A.T) - b, None)) \
            <= 1e-10 * (1.0 + min(map(abs, b_all))):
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
    each of its edge normals, so the stacked rows with ``g = h_1 + h_2`` (supports from
    the vertices, rounded outward by ``4 eps`` of the terms' size) describe the sum;
    every row is a supporting half-plane of the sum whatever the rows are, so the result
    contains the sum. :func:`polygon_of_halfplanes` then drops the redundant rows and
    proves its vertices. The result is accepted only when every vertex is within
    ``1e-9 (1 + max |W|)`` of the pairwise sum ``v_i + w_j`` that maximises the bisector
    of its two rows (the vertex of the sum in that normal cone), so the rows add nothing
    beyond that distance. Cost: O((m1 + m2)(k1 + k2)) for the supports and the check
    (the earlier check against all k1 k2 sums cost as much as a hull), O(m log m) for
    the sweep.
    """
    # ufunc reductions called directly and the max |v| in Python floats: on inputs this
    # small the cost is the number of numpy calls (ndarray.max's wrapper doubles its own)
    mx = np.maximum.reduce
    G = np.concatenate((A1, A2))
    pad = 4.0 * _EPS * (2.0 + max(map(abs, V1.ravel().tolist() + V2.ravel().tolist())))
    g = mx(G @ V1.T, axis=1) + mx(G @ V2.T, axis=1) + pad
    res = polygon_of_halfplanes(G, g)
    if res is None:
        return None
    W, rows = res
    Gr = G[rows]
    # W[i] lies on rows[i] and rows[i + 1]: their bisector is interior to its normal cone
    Dv = Gr + np.concatenate((Gr[1:], Gr[:1]))
    S = V1[(Dv @ V1.T).argmax(axis=1)] + V2[(Dv @ V2.T).argmax(axis=1)]
    if float(mx(np.abs(W - S), None)) > 1e-9 * (1.0 + float(mx(np.abs(W), None))):
        return None
    return Gr, g[rows], W


#: float64 unit roundoff
_EPS = float(np.finfo(np.float64).eps)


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


def _halfspace_intersection(Ar: NDArray[np.float64], br: NDArray[np.float64],
                            cz: NDArray[np.float64]) -> HalfspaceIntersection:
    """qhull's intersection of ``Ar z <= br`` from the interior point ``cz``.

    Retried once with joggling (``QJ``) when the exact run fails on a nearly degenerate
    dual hull; joggled intersections are vertices of slightly moved half-spaces, which
    the caller's polishing and completeness checks then decide.
    """
    H = np.hstack([Ar, -br[:, None]])
    try:
        return HalfspaceIntersection(H, cz)
    except QhullError:
        return HalfspaceIntersection(H, cz, qhull_options="QJ")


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
    set that is thin but not flat would silently drop vertices near its rim. qhull runs
    from the Chebyshev centre (retried with joggling when the exact run fails); the
    merged intersections of a full-dimensional set are first offered to the LP-free
    :func:`certify_complete`, else their extreme points go through
    :func:`_complete_list` (hull check, LPs, repair of missed vertices).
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
                Vr = _complete_list(Vr, A, b, tol, "qhull")
            return Vr
        if not rz > 0.0:
            raise SolverError("qhull needs an interior point; the reduced set has none",
                              backend="qhull")
        try:
            hs = _halfspace_intersection(Ar, br, cz)
        except (QhullError, ValueError) as exc:
            raise SolverError(f"qhull halfspace intersection failed: {exc}",
                              backend="qhull") from exc
        if _depth == 0 and radius > FLAT_WIDTH:
            # full-dimensional (T = I): the LP-free proof on the merged intersections
            # first, which needs no hull of them (extreme_points and the hull check do)
            scale_z = 1.0 + float(np.abs(hs.intersections).max())
            Vp = _polish(x0[None, :] + _unique_points(hs.intersections, 1e-9 * scale_z), A, b)
            proven = certify_complete(Vp, A, b, tol) if Vp.shape[0] > n else None
            if proven is not None:
                return proven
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
        V = _complete_list(V, A, b, tol, "qhull")
    return V


@blas1
def vertices_cdd(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                 ) -> NDArray[np.float64]:
    """Vertices of the bounded non-empty {A x <= b} with cddlib (double description).

    Parameters
    ----------
    A : ndarray, shape (m, n)
        Constraint rows.
    b : ndarray, shape (m,)
        Right-hand sides.
    tol : Tolerance
        Tolerance policy of the checks.

    Returns
    -------
    ndarray, shape (k, n)
        The vertices, proven complete (missed vertices found by the check are added).

    Raises
    ------
    SolverError
        When cdd fails (its ``RuntimeError``/``ValueError``, e.g. "GMP exact" or a
        numerical inconsistency, is wrapped), finds rays, or the list cannot be proven
        complete.

    Notes
    -----
    One double description; the raw points are polished (:func:`_polish`) and proven
    complete LP-free by :func:`radial_certificate` or :func:`certify_complete` when one
    applies, else by the hull and LP check of :func:`_complete_list`.
    """
    gen = _cdd_points(A, b)
    V = _polish(gen, A, b)
    if V.shape[0] > A.shape[1]:
        if radial_check(V, A, b, tol):
            return V
        proven = certify_complete(V, A, b, tol)
        if proven is not None:
            return proven
    V = extreme_points(gen)
    _verify(V, A, b, tol, "cdd")
    return _complete_list(V, A, b, tol, "cdd")


def _cdd_points(A: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """cdd's generators of the bounded {A x <= b} as points (k, n); SolverError on failure."""
    import cdd

    try:
        mat = cdd.matrix_from_array(np.hstack([b[:, None], -A]).tolist(),
                                    rep_type=cdd.RepType.INEQUALITY)
        gen = np.array(cdd.copy_generators(cdd.polyhedron_from_matrix(mat)).array,
                       dtype=float)
    except (RuntimeError, ValueError) as exc:  # e.g. "GMP exact", inconsistent pivots
        raise SolverError(f"cdd double description failed: {exc}", backend="cdd") from exc
    if gen.size == 0:
        raise SolverError("cdd returned no generator for a non-empty set", backend="cdd")
    gen = gen.reshape(-1, A.shape[1] + 1)
    if np.any(np.abs(gen[:, 0]) < 0.5):
        raise SolverError("cdd found rays: the set is unbounded", backend="cdd")
    return gen[:, 1:] / gen[:, :1]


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

    try:
        mat = cdd.matrix_from_array(np.hstack([b[:, None], -A]).tolist(),
                                    rep_type=cdd.RepType.INEQUALITY)
        gen_mat = cdd.copy_generators(cdd.polyhedron_from_matrix(mat))
    except (RuntimeError, ValueError) as exc:  # e.g. "GMP exact", inconsistent pivots
        raise SolverError(f"cdd double description failed: {exc}", backend="cdd") from exc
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


def _gram_round(Vc: NDArray[np.float64], k: int, n: int, scale: float) -> bool:
    """Whether the centred points ``Vc`` are well rounded: the smallest eigenvalue of their
    Gram matrix exceeds ``1e-6 max(largest, 1e-12 scale^2)`` (and 0).

    In 3-D a sufficient test in Python floats first, with no LAPACK call: the smallest
    eigenvalue is at least ``det / tr^2`` (the other two are at most the trace) and the
    largest at most ``tr``; only when that bound is not conclusive is ``eigvalsh`` asked
    (the same answer, 15-30 us more on the small sums this route is for).
    """
    if not k > n >= 2:
        return False
    G = Vc.T @ Vc
    floor = scale * scale * 1e-12
    if n == 3:
        (a, b, c), (_, d, e), (_, _, f) = G.tolist()
        tr = a + d + f
        det = a * (d * f - e * e) - b * (b * f - e * c) + c * (b * e - d * c)
        if det > 0.0 and tr > 0.0 and det > 1e-6 * max(tr, floor) * tr * tr:
            return True
    elif n <= 6:
        # the same bound from LAPACK's determinant (3.6 us against eigvalsh's 8.3 on a
        # 4 x 4 Gram matrix): smallest eigenvalue >= det / tr^(n-1), on G / tr (entries
        # at most 1: tr^(n-1) itself overflows for coordinates of ~1e70 in 4-D)
        tr = float(np.trace(G))
        if 0.0 < tr < math.inf:
            det = float(np.linalg.det(G / tr))
            if det > 1e-6 * max(1.0, floor / tr):
                return True
    ev = np.linalg.eigvalsh(G)
    return bool(ev[0] > 1e-6 * max(ev[-1], floor) and ev[0] > 0.0)


def qhull_merged(P: NDArray[np.float64], options: bytes
                 ) -> tuple[list[list[int]], NDArray[np.float64]] | None:
    """qhull's merged (untriangulated) facets of conv(P): vertex lists and equations.

    One call of scipy's private ``_Qhull`` with ``options`` and no ``Qt``, so a
    non-simplicial facet comes back once (its equation ``w'x + o = 0``). No BLAS limit:
    qhull makes no BLAS call (the limit's get/set calls were 5% of a 4-D sum); ``None`` when
    qhull fails or the private interface is missing (the callers then take another
    route). Shared by the hull of points (:func:`hrep_of_points`) and the 4-D vertex
    route (``_vertex4``).
    """
    try:
        from scipy.spatial._qhull import _Qhull
    except ImportError:  # pragma: no cover - a scipy without the private class
        return None
    sc = qhull_scale(P)
    if sc != 1.0:  # qhull fails or crashes on huge coordinates: the same hull at 1/sc
        got = qhull_merged(P / sc, options)
        if got is not None:
            got[1][:, -1] *= sc
        return got
    try:
        q = _Qhull(b"i", np.ascontiguousarray(P), options, required_options=b"")
    except (QhullError, ValueError, TypeError):
        return None
    try:
        facets, eq = q.get_hull_facets()
    except (QhullError, ValueError):  # pragma: no cover - qhull built the hull already
        return None
    finally:
        q.close()
    return facets, np.asarray(eq, dtype=np.float64)


def _merged_hull(V: NDArray[np.float64]
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]] | None:
    """qhull's merged facets of full-dimensional points: rows, offsets, extreme mask.

    One ``_Qhull`` call without ``Qt`` (``Qx`` from 4-D, qhull's own choice there), so a
    non-simplicial facet comes back once; the extreme points are the union of the facets'
    vertex lists (qhull's combinatorics, no tolerance). Near-parallel rows that qhull left
    unmerged are merged by :func:`_merge_parallel`. ``None`` when qhull fails or the
    private interface is missing (the caller then takes ``ConvexHull``).
    """
    got = qhull_merged(V, b"Qx" if V.shape[1] >= 4 else b"")
    if got is None:
        return None
    facets, eq = got
    used = np.zeros(V.shape[0], dtype=bool)
    used[np.fromiter(itertools.chain.from_iterable(facets), dtype=np.intp)] = True
    A, b = _merge_parallel(eq[:, :-1], -eq[:, -1])
    return A, b, used


def hrep_of_points(V: NDArray[np.float64], tol: Tolerance
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Return ``(A, b, extreme)``: an H-representation of conv(V) and its extreme points.

    Degenerate point sets get equality rows (as pairs of inequalities) for their affine hull.
    Cost: a few planar points take the monotone chain; a well-rounded cloud (Gram test,
    :func:`_gram_round`) one qhull call in the ambient coordinates for its merged facets
    (:func:`_merged_hull`); anything else one economy SVD
    (only the n x n factor is formed) and one qhull call in the intrinsic dimension.
    The hull's vertices are the extreme points (no second hull).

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
    big = float(np.abs(V).max())
    sc = pow2_above(big)
    if sc != 1.0:
        # huge coordinates: the hull of V / sc (exact scaling, so the same normals), its
        # offsets scaled back and rounded outward over the original points
        A, b, ext = hrep_of_points(V / sc, tol)
        return A, np.maximum(b * sc, _max_dot(A, V)), ext * sc
    if n == 2 and 3 <= k <= 32:
        # a few planar points: the monotone chain beats qhull's fixed cost (11 vs 28 us on
        # 12 points); offsets from every point, so conv(V) is contained (outward)
        idx = _polygon_hull(V)
        if idx.size >= 3:
            ext = V[idx]
            edges = _polygon_rows(ext)
            if edges is not None:
                A2, _ = edges
                return A2, (A2 @ V.T).max(axis=1), ext
    c = V.sum(axis=0) / k
    scale = max(1.0, big)
    # a well-rounded cloud (the n x n Gram matrix's eigenvalues, s^2, far from 0) needs no
    # SVD and no rotation; the Gram test cannot resolve s below ~1e-8 scale, so anything
    # less clear-cut goes through the SVD
    if _gram_round(V - c, k, n, scale):
        # full-dimensional: one hull in the ambient coordinates; its facet normals are
        # unit already (no rotation, no renormalisation: the fixed cost of small sums)
        # qhull's merged facets (no triangulation: no parallel duplicates to merge) by
        # scipy's private _Qhull when present; ConvexHull's triangulated facets, area and
        # volume passes cost 1.3-1.7x as much on 72 points in 3-5-D
        got = _merged_hull(V)
        if got is not None:
            A, b, used = got
            ext = V[used]
            # outward rounding: no point of V beyond a row (every point, not only the
            # extreme ones: a merged facet's plane may pass a coplanar point by an ulp)
            hx = (A @ V.T).max(axis=1) if A.shape[0] * k <= 2_000_000 else _max_dot(A, V)
            return A, np.maximum(b, hx), ext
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
    """:func:`dedupe_rows` (same 1e-12 grid, smallest b kept, order kept), no np.unique.

    np.unique(axis=0) cost 0.17 ms on a 30-row hull, as much as the hull itself. Exact:
    of two rows with the same normal only the tighter one binds. The common case, no two
    rows in one grid cell, is decided by one sort of a scalar hash of the cells (equal
    cells hash equal; a collision of different cells only sends the set to the lexsort of
    :func:`_merge_cells`): 6 us against 25 for the lexsort of 106 4-D rows.
    """
    m, n = A.shape
    if m <= 1:
        return A, b
    cells = np.rint(A * 1e12).astype(np.int64)  # np.round's values, without its wrapper
    if n <= _CELL_KEY.size:
        hs = cells @ _CELL_KEY[:n]
        hs.sort()
        if bool((hs[1:] != hs[:-1]).all()):
            return A, b
    return _merge_cells(A, b, cells)


def merge_identical_rows(A: NDArray[np.float64], b: NDArray[np.float64]
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Rows with bit-identical normals merged, the smallest ``b`` kept, order kept.

    Exactly the same set (of two rows ``a x <= b1``, ``a x <= b2`` only the tighter one
    binds), unlike :func:`_merge_parallel`'s 1e-12 grid. One lexsort by a hash of the
    bits and the offset; neighbours are compared bitwise (a hash collision can only leave
    copies unmerged). ``(A, b)`` itself when no two normals are identical.
    """
    m, n = A.shape
    if m <= 1 or n > _CELL_KEY.size:
        return A, b
    bits = np.ascontiguousarray(A).view(np.int64)
    h = bits @ _CELL_KEY[:n]
    # by hash, then by offset: copies of one normal come in one run, tightest first (two
    # normals whose hashes collide may interleave: then nothing of theirs is merged)
    order = np.lexsort((b, h))
    bo = bits[order]
    later = (bo[1:] == bo[:-1]).all(axis=1)
    if not later.any():
        return A, b
    keep = np.ones(m, dtype=bool)
    keep[order[1:][later]] = False
    return A[keep], b[keep]


def _merge_cells(A: NDArray[np.float64], b: NDArray[np.float64], key: NDArray[np.int64]
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The rows of ``A`` with distinct grid cells ``key``, smallest ``b`` kept, in order."""
    n = A.shape[1]
    order = np.lexsort((b, *(key[:, j] for j in range(n - 1, -1, -1))))
    ks = key[order]
    first = order[np.concatenate([[True], np.any(ks[1:] != ks[:-1], axis=1)])]
    first.sort()
    return A[first], b[first]


#: fixed odd multipliers of the grid-cell hash (int64 products wrap: still a hash)
_CELL_KEY = np.random.default_rng(20261225).integers(1, 2 ** 62, size=64,
                                                     dtype=np.int64) | 1
