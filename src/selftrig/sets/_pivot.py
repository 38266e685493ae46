"""Vertices by a walk on the edge graph of ``P = {x : A x <= b}`` (#16).

From a point strictly inside P (the origin: tube sets contain the equilibrium), n ray
shots reach a vertex; from there a breadth-first search follows every edge. A vertex is
reached on a basis (n rows), re-solved on it and classified: the other rows within the
solve's error bound or the incidence window ``INC_ACTIVE (1 + |b_i|)`` are *active*.

*Simple vertices* (exactly n active rows): leaving row ``j`` moves along the direction
``d`` with ``A_I d = -e_j``; the first row hit (the ratio test) closes the edge at the
neighbour with rows ``I - {j} + {i*}``. When every vertex met is simple and well
conditioned (``s_min >= INC_CONDITION``), that is the simple-vertex proof of
:func:`selftrig.sets._hv.certify_complete`: each verified vertex is a non-degenerate
vertex of P, each of its edges ends at a verified listed vertex, and a list closed under
edges holds every vertex (a simplex path from a listed vertex to any vertex, the unique
maximiser of some c, never leaves it). The walk then returns the list as *proven*.

*Degenerate vertices* (more active rows, as in the sets of exact tubes and the facets of
a hull): listed once per active set, left along every edge of the cone ``{d : A_I d <=
0}`` (the null direction of each (n - 1)-subset of the active rows with every other one
on one side, or with many rows the vertices of the cone's section, an inner walk in
n - 1 dimensions); an ill-conditioned basis, or one whose solution violates a row, is
re-chosen greedily among the rows near its point. The list is then a *candidate* list,
which :func:`selftrig.sets._pulled.pulled_certificate` proves or refuses. The ratio
test only guides the search: a wrong guess fails the verification or the certificate.

Cost: O(k n (n^2 + m)) for k simple vertices, no LP, no hull: ``Polytope.vertices()``
by this route on the random 4-D sets of ``benchmarks/bench_zoo.py`` (16-24 rows, 40-52
vertices) takes 50-90 us, raw cdd (unchecked) 220-310 us.

:func:`vertices_walk` is the plain reference (the specification); the compiled kernel
``_vkernel.walk`` follows it step by step on the same input record (A, b, the inside
point x0, the walk direction c, cap) and :func:`vertices_walk_fast` calls it
(``tests/sets/test_pulled.py`` and ``tests/sets/test_pivot.py`` hold the two
together). :func:`vertices_pivot` and :func:`vertices_pivot_fast` are their proven
results only (None unless every vertex was simple).
"""

from __future__ import annotations

import functools
import math
from itertools import combinations

import numpy as np
from numpy.typing import NDArray

from selftrig.sets import _lines3

#: largest dimension walked (the kernel's fixed-size arrays)
PIVOT_MAX_DIM = 8
#: x0 must be inside every row by this (relative, ``1 + |b_i|``)
PIVOT_INTERIOR = 1e-9
#: a vertex's rows must have ``s_min >= INC_CONDITION`` (as the simple-vertex proof)
INC_CONDITION = 1e-6
#: an inactive row must be slack by more than this (relative), as the proof's incidence
INC_ACTIVE = 1e-9
#: the window of the second attempt of the certificate (then of the walk), when a listed
#: point lay within INC_ACTIVE (1 + |b_i|) of a row it is not on: 1,000x tighter, still
#: 100x above the rounding of an exact vertex's slacks
WALK_FINE_WINDOW = 1e-12
#: the walk declines when more vertices are found
PIVOT_CAP = 4096

#: most rows the walk handles (its row sets are 128-bit masks)
WALK_MAX_ROWS = 128
#: the walk declines at a vertex on more rows (a hull's facets from 5-D: 33-44 rows at
#: each vertex, where qhull's polar hull is cheaper than the cones' sections)
WALK_MAX_ACTIVE = 24
#: most (n - 1)-subsets of a degenerate vertex's active rows that the walk tries; with
#: more, the edges come from the vertices of the cone's section (the vertices of a hull's
#: facets lie on 14-40 rows: C(14, 3) = 364 subsets each in 4-D)
WALK_MAX_SUBSETS = 128
#: a row of the cone's section whose normal has a smaller part orthogonal to x is left
#: out (it bounds nothing)
WALK_SECTION_ROW = 1e-12
#: an active row with ``a_j'd`` above minus this contains a section's edge d
WALK_SECTION_TIGHT = 1e-9
#: an edge direction (the null direction of n - 1 active rows) is taken only when the
#: rows and the walk direction are this well conditioned (``s_min``)
WALK_RAY_CONDITION = 1e-9
#: another active row with ``|a_j'd|`` below this contains the edge (it neither blocks
#: nor opens it)
WALK_TANGENT = 1e-12
#: rows hit within this (relative) of the first one tie in the walk's ratio test
WALK_TIE = 1e-9
#: a listed point may violate a row by at most this (absolute: the certificate's test)
WALK_FEAS = 1e-10
#: an ill-conditioned basis is re-chosen among the rows this close (relative) to the
#: point predicted for it
WALK_POOL = 1e-8
#: a greedy basis row must stand this far out of the span of those chosen before it
WALK_BASIS_RESIDUAL = 1e-6


@functools.lru_cache(maxsize=16)
def walk_direction(n: int) -> NDArray[np.float64]:
    """The fixed direction of the walk to the first vertex (generic: irrational, distinct
    components, so that no axis-aligned or symmetric row set gives a tie; read-only,
    cached)."""
    c = np.sqrt(np.arange(2.0, n + 2.0)) % 1.0 + 0.1 * np.arange(1.0, n + 1.0)
    # the norm as a plain sum of squares in order (the kernel builds the direction of a
    # cone's section the same way)
    c /= math.sqrt(sum(float(v) * float(v) for v in c))
    c.setflags(write=False)
    return c


def _first_hit(slack: NDArray[np.float64], ad: NDArray[np.float64], skip: list[int]
               ) -> tuple[float, int]:
    """The ratio test: the least ``slack_i / ad_i`` over the rows not in ``skip`` with
    ``ad_i > 0`` (the first row that a ray along d meets) and that row (the first on
    ties); ``(inf, -1)`` when no row stops the ray."""
    best, arg = math.inf, -1
    for i in range(slack.size):
        if i not in skip and ad[i] > 0.0 and slack[i] / ad[i] < best:
            best, arg = float(slack[i] / ad[i]), i
    return best, arg


def _first_hit_steep(slack: NDArray[np.float64], ad: NDArray[np.float64], skip: list[int]
                     ) -> int:
    """The walk's ratio test: the row of :func:`_first_hit`, replaced by the row with the
    largest ``ad_i`` among those hit within ``WALK_TIE (1 + t)`` of the least step t (at
    a degenerate vertex the steepest row gives the best-conditioned basis with the edge's
    rows); -1 when no row stops the ray."""
    best, arg = _first_hit(slack, ad, skip)
    if arg < 0:
        return -1
    reach = best + WALK_TIE * (1.0 + abs(best))
    for i in range(slack.size):
        if i not in skip and ad[i] > ad[arg] and slack[i] / ad[i] <= reach:
            arg = i
    return arg


def _first_vertex(A: NDArray[np.float64], b: NDArray[np.float64], x0: NDArray[np.float64],
                  c: NDArray[np.float64]) -> tuple[list[int], NDArray[np.float64]] | None:
    """The rows of the vertex reached from x0 by n ray shots (each along c projected off
    the rows hit so far), sorted, and the point reached; None on a ray or a degenerate
    step."""
    n = A.shape[1]
    x = x0.copy()
    hit: list[int] = []
    Q: list[NDArray[np.float64]] = []  # orthonormal basis of the rows hit
    for _ in range(n):
        d = c.copy()
        for q in Q:
            d = d - (q @ d) * q
        if not np.linalg.norm(d) > 1e-9:
            return None
        ad = A @ d
        # a row with a_i'd ~ 0 is parallel to the ray (rounding decides its sign): a row
        # through x that depends on the rows hit must not stop it
        ad[np.abs(ad) <= WALK_TANGENT * float(np.sqrt(d @ d))] = 0.0
        best, arg = _first_hit(b - A @ x, ad, hit)
        if arg < 0:
            return None  # a ray: unbounded
        x = x + best * d
        u = A[arg].copy()
        for q in Q:
            u = u - (q @ u) * q
        nu = float(np.linalg.norm(u))
        if not nu > 1e-9:
            return None
        Q.append(u / nu)
        hit.append(arg)
    return sorted(hit), x


def vertices_pivot(A: NDArray[np.float64], b: NDArray[np.float64], x0: NDArray[np.float64],
                   cap: int = PIVOT_CAP) -> NDArray[np.float64] | None:
    """Every vertex of the simple polytope ``{A x <= b}`` by the proven edge walk, or None.

    Parameters
    ----------
    A, b, x0, cap
        As in :func:`vertices_walk`.

    Returns
    -------
    ndarray, shape (k, n), or None
        The vertices in the order of the search (each re-solved on its n rows), complete
        by the simple-vertex proof; None when x0 is not inside, at a ray (unbounded), a
        degenerate or ill-conditioned vertex, or beyond ``cap`` vertices.

    Notes
    -----
    :func:`vertices_walk` when it returns a proven list (module docstring). Direction:
    each vertex is exact up to ``|A_I x - b_I| / s_min`` plus ``1e-14`` relative.
    """
    walk = vertices_walk(A, b, x0, cap)
    return walk[0] if walk is not None and walk[1] else None


def _top_product(fro2: float, n: int) -> float:
    """An upper bound of the product of the n - 1 largest singular values of an n x n
    matrix with squared Frobenius norm ``fro2``: their squares sum to at most fro2, so
    by the AM-GM inequality the product is at most ``(fro2 / (n - 1))^((n - 1) / 2)``
    (``|det| /`` this bounds s_min from below; ``fro2^((n - 1) / 2)``, the bound of
    ``_hv._simple_certificate``, is ``(n - 1)^((n - 1) / 2)`` times looser)."""
    return float((fro2 / (n - 1)) ** (0.5 * (n - 1)))


def _edge_rays(A: NDArray[np.float64], rows: list[int], c: NDArray[np.float64]
               ) -> list[tuple[list[int], NDArray[np.float64]]]:
    """The edge directions at a degenerate vertex with the active rows ``rows`` (more
    than n): for every (n - 1)-subset S, the unit null direction d of ``A_S`` (solved
    with c as the last row) when every other active row has ``a_j'd <= WALK_TANGENT``,
    or -d when every one has ``a_j'd >= -WALK_TANGENT``; in subset order."""
    n = A.shape[1]
    e = np.zeros(n)
    e[-1] = 1.0
    out = []
    for S in combinations(rows, n - 1):
        M = np.vstack([A[list(S)], c])
        det = float(np.linalg.det(M))
        smin = abs(det) / _top_product(float((M * M).sum()), n)
        if not smin >= WALK_RAY_CONDITION:
            continue
        d = np.linalg.solve(M, e)
        d = d / float(np.sqrt(d @ d))
        g = A[[j for j in rows if j not in S]] @ d
        if np.all(g <= WALK_TANGENT):
            out.append((list(S), d))
        elif np.all(g >= -WALK_TANGENT):
            out.append((list(S), -d))
    return out


def _householder_complement(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """An orthonormal basis (n, n - 1) of the plane orthogonal to x != 0: the last n - 1
    columns of the Householder reflection that maps x to a multiple of e_1."""
    n = x.size
    v = [float(t) for t in x]
    v[0] += math.copysign(math.sqrt(sum(t * t for t in x.tolist())), v[0])
    f = 2.0 / sum(t * t for t in v)  # sums in order, as the kernel's
    H = np.eye(n) - f * np.outer(v, v)
    return np.asarray(H[:, 1:], dtype=np.float64)


def _section_rays(A: NDArray[np.float64], rows: list[int], x: NDArray[np.float64],
                  window: float) -> list[tuple[list[int], NDArray[np.float64]]] | None:
    """The edge directions at a degenerate vertex x (n >= 3) with many active rows, from
    the vertices of the cone's section.

    ``w = sum_I a_i`` is negative on the cone ``C = {d : A_I d <= 0}`` but at 0 (the
    rows have rank n), so ``{d in C : w'd = -1}`` is bounded; ``d0 = -x / (w'x)`` lies in
    it strictly inside every row (``a_i'x = b_i > 0``: the origin is inside P). With U
    an orthonormal basis of the plane orthogonal to w, ``d = d0 + U z`` is in C when
    ``(A_I U) z <= b_I / (w'x)``: an (n - 1)-dimensional polytope around z = 0 (rows
    scaled to unit norm; a row along w, which bounds nothing, left out) whose vertices
    z are the edges. They come from the walk itself (candidates: the certificate judges
    the outer list); each edge gets the n - 1 rows of I it lies on (within
    ``WALK_SECTION_TIGHT``, greedily). None when the inner walk declines.
    """
    n = A.shape[1]
    AI = A[rows]
    w = AI.sum(axis=0)
    wx = float(w @ x)
    if not (float(np.sqrt(w @ w)) > WALK_SECTION_ROW and wx > 0.0):
        return None
    U = _householder_complement(w)
    G, h = AI @ U, (AI @ x) / wx
    norm = np.sqrt((G * G).sum(axis=1))
    keep = norm > WALK_SECTION_ROW
    inner = vertices_walk(G[keep] / norm[keep, None], h[keep] / norm[keep], np.zeros(n - 1),
                          window=window)
    if inner is None:
        return None
    out = []
    for z in inner[0]:
        d = U @ z - x / wx
        d = d / float(np.sqrt(d @ d))
        on = [j for j in rows if float(A[j] @ d) >= -WALK_SECTION_TIGHT]
        S = _greedy_basis(A, on, -1, n - 1)
        if S is not None:
            out.append((S, d))
    return out


def _solve_basis(A: NDArray[np.float64], b: NDArray[np.float64], anorm: NDArray[np.float64],
                 rows: list[int], window: float = INC_ACTIVE
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                            list[int]] | None:
    """``(x, slack, A_B, near)`` of the basic solution on ``rows`` (n rows, s_min >=
    INC_CONDITION; None below), with ``near`` the other rows whose slack is below the
    solve's error bound or ``window (1 + |b_i|)`` (violated rows included)."""
    n = A.shape[1]
    AI, bI = A[rows], b[rows]
    det = float(np.linalg.det(AI))
    if det == 0.0:
        return None
    fro2 = float((AI * AI).sum())
    smin = abs(det) / _top_product(fro2, n)
    if not smin >= INC_CONDITION:
        # s_min = 1 / |A_B^-1|_2 >= 1 / |A_B^-1|_F (within sqrt(n) of it, where the bound
        # by the determinant can be off by the spread of the singular values); the
        # computed inverse is the exact one of A_B + E, |E| <= n eps |A_B| (column by
        # column), hence the relative 1e-12 and the absolute 1e-13 n |A_B|_F taken off
        X = np.linalg.inv(AI)
        smin = (1.0 / (float(np.sqrt((X * X).sum())) * (1.0 + 1e-12))
                - 1e-13 * n * math.sqrt(fro2))
    if not smin >= INC_CONDITION:
        return None
    x = np.asarray(np.linalg.solve(AI, bI), dtype=np.float64)
    r = AI @ x - bI
    err = (float(np.sqrt(r @ r)) + 1e-14 * (1.0 + float(np.abs(x).max())
                                            + float(np.abs(bI).max()))) / smin
    slack = b - A @ x
    need = np.maximum(err * anorm + 1e-14 * (1.0 + np.abs(b)), window * (1.0 + np.abs(b)))
    near = slack <= need
    near[rows] = False
    return x, slack, AI, [int(i) for i in np.flatnonzero(near)]


def _greedy_basis(A: NDArray[np.float64], pool: list[int], first: int,
                  count: int = 0) -> list[int] | None:
    """``count`` (default n) rows of ``pool`` (ascending), starting with ``first`` (when
    >= 0), each the one farthest from the span of those chosen (Gram-Schmidt, first on
    ties); sorted, or None when the farthest is within ``WALK_BASIS_RESIDUAL`` of the
    span."""
    n = count or A.shape[1]
    chosen: list[int] = []
    Q: list[NDArray[np.float64]] = []
    if first >= 0:
        chosen.append(first)
        Q.append(A[first] / float(np.sqrt(A[first] @ A[first])))
    while len(chosen) < n:
        best, arg, bu = 0.0, -1, np.zeros(A.shape[1])
        for i in pool:
            if i in chosen:
                continue
            u = A[i].copy()
            for q in Q:
                u = u - (q @ u) * q
            nu = float(np.sqrt(u @ u))
            if nu > best:
                best, arg, bu = nu, i, u
        if not best >= WALK_BASIS_RESIDUAL:
            return None
        chosen.append(arg)
        Q.append(bu / best)
    return sorted(chosen)


def _rebased(A: NDArray[np.float64], b: NDArray[np.float64], anorm: NDArray[np.float64],
             rows: list[int], y: NDArray[np.float64], *, window: float
             ) -> tuple[list[int], tuple[NDArray[np.float64], NDArray[np.float64],
                                         NDArray[np.float64], list[int]]] | None:
    """The basis popped and its solution, re-chosen where it fails: an ill-conditioned
    basis is replaced by a greedy one among the rows within ``WALK_POOL (1 + |b_i|)`` of
    the point y predicted for it; a solution violating a row by more than ``WALK_FEAS``
    by a greedy basis of its rows and near rows that starts with the most violated
    (once each). None when that fails too."""
    sol = _solve_basis(A, b, anorm, rows, window)
    if sol is None:
        sy = b - A @ y
        pool = [int(i) for i in np.flatnonzero(sy <= WALK_POOL * (1.0 + np.abs(b)))]
        nb = _greedy_basis(A, pool, -1)
        if nb is None:
            return None
        rows, sol = nb, _solve_basis(A, b, anorm, nb, window)
        if sol is None:
            return None
    slack, near = sol[1], sol[3]
    if near and float(slack[near].min()) < -WALK_FEAS:
        worst = near[int(np.argmin(slack[near]))]
        nb = _greedy_basis(A, sorted(rows + near), worst)
        if nb is None:
            return None
        rows, sol = nb, _solve_basis(A, b, anorm, nb, window)
        if sol is None or (sol[3] and float(sol[1][sol[3]].min()) < -WALK_FEAS):
            return None
    return rows, sol


def vertices_walk(A: NDArray[np.float64], b: NDArray[np.float64], x0: NDArray[np.float64],
                  cap: int = PIVOT_CAP, *, window: float = INC_ACTIVE
                  ) -> tuple[NDArray[np.float64], bool] | None:
    """The vertices of ``{A x <= b}`` by the edge walk through degenerate vertices too.

    Parameters
    ----------
    A : ndarray, shape (m, n)
        Unit constraint rows, ``2 <= n <= PIVOT_MAX_DIM``, ``m <= WALK_MAX_ROWS``.
    b : ndarray, shape (m,)
        Finite right-hand sides.
    x0 : ndarray, shape (n,)
        A point inside every row by ``PIVOT_INTERIOR (1 + |b_i|)``.
    cap : int
        Most vertices listed (more: None); at most :func:`max_vertices` ``(m, n)``.
    window : float
        A row within ``window (1 + |b_i|)`` (or the solve's error bound) of a basic
        solution is active there.

    Returns
    -------
    (V, proven) or None
        The vertices in the order of the search. ``proven``: every basis met was
        well conditioned and every vertex simple and verified, so V is complete by
        the simple-vertex proof (the vertices of :func:`vertices_pivot`). Otherwise
        V are *candidates*: a degenerate vertex (rows within the bound of its basis
        beyond the n of it) is listed once per active set and left along every edge of its cone
        (:func:`_edge_rays`), and the caller proves the list
        (:func:`selftrig.sets._pulled.pulled_certificate`); an ill-conditioned basis,
        or one whose solution violates a row by more than ``WALK_FEAS``, is re-chosen
        once (:func:`_rebased`) or skipped. None: x0 not inside,
        a ray, a vertex on more than ``WALK_MAX_ACTIVE`` rows, a cone's section that
        the inner walk declines (beyond
        ``WALK_MAX_SUBSETS`` (n - 1)-subsets of the active rows; in 2-D there is none),
        more than ``cap`` vertices or ``4 n cap`` bases.

    Notes
    -----
    The plain specification of ``_vkernel.walk``: the same steps in the same order.
    """
    m, n = A.shape
    if not 2 <= n <= PIVOT_MAX_DIM or not n < m <= WALK_MAX_ROWS:
        return None
    if not np.all(b - A @ x0 > PIVOT_INTERIOR * (1.0 + np.abs(b))):
        return None
    cap = min(cap, max_vertices(m, n))
    first = _first_vertex(A, b, x0, walk_direction(n))
    if first is None:
        return None
    c = walk_direction(n)
    anorm = np.sqrt((A * A).sum(axis=1))
    queue = [first]
    queued = {frozenset(first[0])}
    done: set[frozenset[int]] = set()
    out: list[NDArray[np.float64]] = []
    proven = True
    near_seen = False  # a degenerate vertex listed: bases inside its rows are skipped
    head = 0
    listed: list[frozenset[int]] = []  # the active sets of the vertices listed, in order
    while head < len(queue):
        rows, y = queue[head]
        head += 1
        if near_seen and any(frozenset(rows) <= act for act in listed):
            continue  # a basis of a listed degenerate vertex: the same point
        again = _rebased(A, b, anorm, rows, y, window=window)
        if again is None or again[0] != rows:
            # an ill-conditioned basis or a violated row (a degenerate vertex reached
            # on the wrong rows): re-chosen or skipped, no longer proven by the walk
            proven = False
        if again is None:
            continue
        rows, (x, slack, AI, near) = again
        key = frozenset(rows + near)
        if key in done:
            continue
        if len(out) >= cap:
            return None
        done.add(key)
        listed.append(key)
        out.append(x)
        nxt: list[tuple[list[int], NDArray[np.float64]]] = []
        if not near:
            for p in range(n):
                e = np.zeros(n)
                e[p] = -1.0
                d = np.linalg.solve(AI, e)  # along the rows I - {I[p]}, off row I[p]
                ad = A @ d
                arg = _first_hit_steep(slack, ad, rows)
                if arg < 0:
                    return None  # a ray: unbounded
                nxt.append((sorted(rows[:p] + rows[p + 1:] + [arg]),
                            x + (slack[arg] / ad[arg]) * d))
        else:
            proven = False
            near_seen = True
            active = sorted(rows + near)
            if len(active) > WALK_MAX_ACTIVE:
                return None
            if math.comb(len(active), n - 1) <= WALK_MAX_SUBSETS:
                rays = _edge_rays(A, active, c)
            elif n >= 3:
                got = _section_rays(A, active, x, window)
                if got is None:
                    return None
                rays = got
            else:
                return None
            for S, d in rays:
                ad = A @ d
                arg = _first_hit_steep(slack, ad, active)
                if arg < 0:
                    return None
                nxt.append((sorted([*S, arg]), x + (slack[arg] / ad[arg]) * d))
        for r, yr in nxt:
            if frozenset(r) not in queued:
                if len(queued) >= 4 * n * cap:
                    return None
                queued.add(frozenset(r))
                queue.append((r, yr))
    return np.array(out), proven


def max_vertices(m: int, n: int) -> int:
    """McMullen's upper bound: the most vertices of an n-polytope with m facets (the
    cyclic polytope's dual), ``C(m - ceil(n/2), floor(n/2)) + C(m - floor(n/2) - 1,
    ceil(n/2) - 1)``; a set with m rows, redundant or not, has no more."""
    h, f = (n + 1) // 2, n // 2
    return math.comb(m - h, f) + math.comb(m - f - 1, h - 1)


@functools.lru_cache(maxsize=16)
def origin(n: int) -> NDArray[np.float64]:
    """The origin of R^n (read-only, cached): the walk's usual start (tube sets contain
    the equilibrium; the kernel declines at once when it is not inside)."""
    z = np.zeros(n)
    z.setflags(write=False)
    return z


def vertices_pivot_fast(A: NDArray[np.float64], b: NDArray[np.float64],
                        x0: NDArray[np.float64], cap: int = PIVOT_CAP
                        ) -> NDArray[np.float64] | None:
    """:func:`vertices_pivot` by the compiled walk (``_vkernel.walk``), or None.

    Parameters
    ----------
    A, b, x0, cap
        As in :func:`vertices_walk_fast`.

    Returns
    -------
    ndarray or None
        As :func:`vertices_pivot` (None also when the kernel is not built).
    """
    walk = vertices_walk_fast(A, b, x0, cap)
    return walk[0] if walk is not None and walk[1] else None


def vertices_walk_fast(A: NDArray[np.float64], b: NDArray[np.float64],
                       x0: NDArray[np.float64], cap: int = PIVOT_CAP, *,
                       window: float = INC_ACTIVE
                       ) -> tuple[NDArray[np.float64], bool] | None:
    """:func:`vertices_walk` by the compiled kernel (``_vkernel.walk``), or None.

    Parameters
    ----------
    A : ndarray, shape (m, n)
        Unit constraint rows.
    b : ndarray, shape (m,)
        Finite right-hand sides.
    x0 : ndarray, shape (n,)
        A point strictly inside (see :func:`vertices_walk`).
    cap : int
        Most vertices listed.
    window : float
        As in :func:`vertices_walk`.

    Returns
    -------
    (V, proven) or None
        As :func:`vertices_walk` (None also when the kernel is not built).
    """
    kern = _lines3._vkernel
    m, n = A.shape
    if kern is None or not 2 <= n <= PIVOT_MAX_DIM or not n < m <= WALK_MAX_ROWS:
        return None
    out = np.empty((min(cap, max_vertices(m, n)), n))
    info = np.zeros(1, dtype=np.int64)
    c = np.ascontiguousarray
    k = kern.walk(c(A, dtype=np.float64), c(b, dtype=np.float64),
                  c(x0, dtype=np.float64), walk_direction(n), out, info, float(window))
    if k <= n:
        return None
    out.resize((k, n), refcheck=False)
    return out, bool(info[0])
