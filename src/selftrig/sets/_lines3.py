"""Vertices of a 3-D polytope from the lines of its row pairs, complete by construction (#16).

Every vertex ``v`` of ``P = {x : A x <= b}`` in R^3 lies on at least three rows of rank
three. For any two independent rows ``i, j`` active at ``v``, ``v`` is an extreme point of
``P`` inside the segment ``L_ij ∩ P`` (``L_ij`` the line of rows i and j), hence one of
its two endpoints; the row that closes the segment there, with ``i`` and ``j``, is a
nonsingular triple whose solution is ``v``. So clipping the line of every pair of rows
against all rows and solving the closing triples lists every vertex: no completeness
proof is needed afterwards, only guards where floating point could lose the argument
(:func:`vertices_3d`'s Notes). This replaces cdd's double description plus a separate
certificate for small 3-D sets (20 rows: one batch of (rows x pairs) arithmetic).

The module sits beside :mod:`selftrig.sets._hv` (it uses nothing above numpy).
"""

from __future__ import annotations

import functools
from types import ModuleType

import numpy as np
from numpy.typing import NDArray

from selftrig.tolerance import Tolerance

_vkernel: ModuleType | None
try:  # the compiled kernel (setup.py, optional): same algorithm, same input record
    from selftrig.sets import _vkernel
except ImportError:  # pragma: no cover - built without a C compiler
    _vkernel = None

#: whether the compiled kernel of :func:`vertices_3d` is available
HAVE_KERNEL = _vkernel is not None

#: pairs of rows with ``|a_i x a_j|`` below this are not clipped (nearly parallel: their
#: line is ill-determined); sound while no three rows are pairwise this parallel
PAIR_SIN_MIN = 1e-3
#: a row closes a pair's line only with ``|det(a_i, a_j, a_l)|`` at least this ("steep");
#: flatter rows must stay clear of the segment, else the route declines
TRIPLE_DET_MIN = 1e-6
#: at most this many rows (pairs x rows arithmetic grows as m^3)
MAX_ROWS = 40
#: the small-set route calls the kernel up to this many rows: beyond, cdd plus the compiled
#: radial certificate costs less (kernel / raw cdd, CPU: 46 / 131 us at 20 rows, 139 / 225
#: at 28, 332 / 371 at 36)
FAST_ROWS = 32
#: listed points are feasible to ``FEAS (1 + |b_i|)`` (the LP route's filter)
FEAS = 1e-10
#: rows within ``ACTIVE (1 + |b|max)`` of a listed point form its signature (merging)
ACTIVE = 1e-9
#: distinct listed points are at least ``SEPARATION (1 + |b|max)`` apart, else decline
SEPARATION = 1e-9
_EPS = float(np.finfo(np.float64).eps)
#: four directions that positively span R^3 (a rotated regular simplex; irrational
#: components so that no box or axis-aligned row lies on a boundary of their cones)
_SPAN = np.array([[0.7548776662466927, 0.5698402909980532, 0.3249197148222245],
                  [-0.6142187183617301, 0.2294715473547196, 0.7550386386893212],
                  [0.1137683706826373, -0.9309617316424612, 0.3469788018212316],
                  [-0.2544273185676000, 0.1316499339302884, -0.9580892513451770]])
_SPAN = _SPAN / np.linalg.norm(_SPAN, axis=1, keepdims=True)
#: the four 3-subsets of the directions and their inverses (the corners of the simplex)
_SPAN_TRIPLES = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])
_SPAN_INV = np.linalg.inv(_SPAN[_SPAN_TRIPLES])


@functools.lru_cache(maxsize=64)
def _pairs(m: int) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]]:
    """Row pairs ``i < j`` of m rows and their flat index ``i m + j`` (cached per m: index
    arithmetic only, nothing about the rows)."""
    ri, rj = np.triu_indices(m, 1)
    F = ri * m + rj
    for a in (ri, rj, F):
        a.setflags(write=False)
    return ri, rj, F


def _cross_table(A: NDArray[np.float64]) -> NDArray[np.float64]:
    """``C[i, j] = a_i x a_j`` for all row pairs, shape (m, m, 3)."""
    B = A[:, [1, 2, 0]]
    D = A[:, [2, 0, 1]]
    return np.asarray(B[:, None, :] * D[None, :, :] - D[:, None, :] * B[None, :, :])


def _has_parallel_triangle(ri: NDArray[np.intp], rj: NDArray[np.intp], A: NDArray[np.float64],
                           b: NDArray[np.float64], radius: float) -> bool:
    """Whether three rows that may be active at one point are pairwise skipped.

    ``(ri[k], rj[k])`` are the skipped pairs. Nearly opposite rows are active together
    only where the set is about flat: at such a point ``|b_i + b_j| <= |a_i + a_j| |x|``
    with ``|x| <= radius``; pairs farther apart cannot share a vertex and do not count.
    """
    c = np.einsum("ij,ij->i", A[ri], A[rj])
    near = np.sqrt(np.maximum(2.0 + 2.0 * c, 0.0))  # |a_i + a_j|
    bsum = b[ri] + b[rj]
    coact = (c > 0.0) | (bsum <= near * radius * (1.0 + 1e-6) + 1e-12 * (1.0 + np.abs(b).max()))
    ri, rj = ri[coact], rj[coact]
    if ri.size < 3:
        return False
    m = A.shape[0]
    S = np.zeros((m, m), dtype=np.int64)
    S[ri, rj] = 1
    S[rj, ri] = 1
    return bool(((S @ S) * S).any())


def vertices_3d(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                ) -> NDArray[np.float64] | None:
    """Vertices of a compact 3-D ``{A x <= b}`` by clipping the lines of row pairs, or None.

    Parameters
    ----------
    A : ndarray, shape (m, 3)
        Unit constraint rows (norms within 1e-12 of 1), 4 <= m <= ``MAX_ROWS``.
    b : ndarray, shape (m,)
        Finite right-hand sides.
    tol : Tolerance
        ``tol.abs / 2`` bounds how far a vertex of the set may lie from its listed point.

    Returns
    -------
    ndarray or None
        The vertices, or ``None`` when a guard declines (the caller takes another route):
        empty, unbounded or sets where rounding could lose a vertex (see Notes).

    Notes
    -----
    Argument (module docstring): every vertex is an endpoint of the segment ``L_ij ∩ P``
    for every independent pair of its active rows, closed by a third active row ``l``
    with ``det(a_i, a_j, a_l) != 0``. For each pair with ``|a_i x a_j| >= PAIR_SIN_MIN``
    the line ``p + t d`` is clipped by the steep rows (``|det| >= TRIPLE_DET_MIN``); every
    steep row whose ratio ``t`` lies within its window of an end gives a candidate
    triple, solved by Cramer's rule and kept when feasible to ``FEAS (1 + |b_i|)``; one
    point per set of active rows is listed. Guards, each a ``None`` (the caller falls
    back):

    * three skipped rows pairwise possibly active at one point (nearly parallel, or
      nearly opposite with ``b_i + b_j <= |a_i + a_j| r``, r a bound of ``|x|`` on the
      set): a vertex could have only skipped pairs;
    * a flat row (``|det| < TRIPLE_DET_MIN``) whose slack at either end of a live segment
      is within the error bound (it could close the segment through an ill-conditioned
      triple), or that cuts the segment in its interior;
    * a line not closed by steep rows on both sides;
    * a candidate dropped by the feasibility filter by no more than its solve error
      bound (it could be a vertex), or a kept one whose bound exceeds ``tol.abs / 2``;
    * merged candidates (same active rows) more than ``1e-11 (1 + |b|)`` apart, fewer
      than four points, or two listed points closer than ``SEPARATION (1 + |b|)``;
    * a direction of ``_SPAN`` (four that positively span R^3) with no candidate triple
      whose rows combine positively into it (Farkas: ``c'x <= λ'b_T`` on the set; with
      all four the set is bounded, and those bounds give r).

    A row's window in ``t`` is four times a first-order bound of the rounding of its
    slack on the computed line (position from the pair's own residuals over the pair's
    smallest singular value, direction ``4 eps / |a_i x a_j|`` per unit of ``t``, the
    products) over its slope, so the exact closing ratio is among the ties. Cramer's
    rule carries at most ``1.01 eps (5 sum |b| + 7 |x|) / |det|``. Direction: every
    vertex of the set is within that bound (at most ``tol.abs / 2``) of a listed point
    (unsafe side); listed points are feasible to ``FEAS (1 + |b_i|)`` (safe side). Cost:
    one (rows x pairs) product and about 20 element-wise passes over it (20 rows: 3,800
    entries), then O(candidates x rows); no LP, no hull, no cdd. This numpy function is
    the specification; :func:`vertices_3d_fast` runs the same steps compiled (and solves
    each triple once, where this one solves it once per pair that ties it).
    """
    # NaN marks a pair's own rows and inf the flat rows' windows: no warning for those
    with np.errstate(divide="ignore", invalid="ignore"):
        return _clip_lines(A, b, tol)


def _clip_lines(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                ) -> NDArray[np.float64] | None:
    """The body of :func:`vertices_3d` (its Notes), run with NaN/inf warnings off."""
    m, n = A.shape
    if n != 3 or m < 4 or m > MAX_ROWS:
        return None
    babs = np.abs(b)
    bmax = float(babs.max())
    ri0, rj0, F0 = _pairs(m)
    Cf = _cross_table(A).reshape(m * m, 3)
    C = Cf.take(F0, axis=0)
    s2 = np.einsum("ij,ij->i", C, C)
    ok = s2 >= PAIR_SIN_MIN * PAIR_SIN_MIN
    if not ok.all():
        ri, rj, C, s2 = ri0[ok], rj0[ok], C[ok], s2[ok]
    else:
        ri, rj = ri0, rj0
    npair = ri.size
    if npair == 0:
        return None
    s = np.sqrt(s2)
    # a point on each line, p = alpha a_i + beta a_j; its accuracy is measured below (the
    # pair's own residuals), not assumed
    G = A @ A.T
    c = G.take(ri * m + rj)
    al = (b[ri] - c * b[rj]) / s2
    be = (b[rj] - c * b[ri]) / s2
    det = A @ C.T  # det(a_i, a_j, a_l) = a_l . (a_i x a_j), shape (m, pairs)
    # slack of row l at p: b_l - a_l'p = b_l - alpha G[l, i] - beta G[l, j]
    R = b[:, None] - G[:, ri] * al - G[:, rj] * be
    k = np.arange(npair)
    res = np.abs(R[ri, k]) + np.abs(R[rj, k])
    det[ri, k] = np.nan  # own rows neither clip nor guard
    det[rj, k] = np.nan
    inv_s = 1.0 / s
    N = det * inv_s  # slope a_l . d
    ratio = R / N
    up = det >= TRIPLE_DET_MIN
    down = det <= -TRIPLE_DET_MIN
    t_hi = np.where(up, ratio, np.inf).min(axis=0)
    t_lo = np.where(down, ratio, -np.inf).max(axis=0)
    if not (np.isfinite(t_hi).all() and np.isfinite(t_lo).all()):
        return None  # a line not closed by steep rows: unbounded or ill-determined
    pn = 1.5 * (np.abs(al) + np.abs(be))  # >= |p|
    T = np.maximum(np.abs(t_hi), np.abs(t_lo))
    # first-order rounding of a row's slack on the computed line: position (the
    # residuals over the smallest singular value s / sqrt 2 of the pair), direction
    # (4 eps / s per unit of t), products; x 4 for the second-order terms
    err = 4.0 * ((2.0 * res + 6.0 * _EPS * (bmax + pn)) * inv_s
                 + T * (4.0 * _EPS * inv_s + 3.0 * _EPS) + 3.0 * _EPS * (bmax + pn + T))
    W = err / np.abs(N)  # a row's window in t (NaN on own rows, inf on flat ones)
    hi_plus = np.where(up, ratio + W, np.inf).min(axis=0)
    lo_minus = np.where(down, ratio - W, -np.inf).max(axis=0)
    tie_hi = up & (ratio - W <= hi_plus)
    tie_lo = down & (ratio + W >= lo_minus)
    # the exact ends lie in [lo_minus, .] and [., hi_plus]: empty only when they cannot meet
    live = lo_minus <= hi_plus
    if not live.any():
        return None
    flat = np.abs(det) < TRIPLE_DET_MIN  # NaN (own rows) compares False
    flat &= live[None, :]
    if flat.any():
        fl, fk = np.nonzero(flat)
        wk = err[fk] * (s[fk] / TRIPLE_DET_MIN)
        thr = err[fk] + np.abs(N[fl, fk]) * 2.0 * wk
        lo = R[fl, fk] - N[fl, fk] * t_lo[fk]
        hi = R[fl, fk] - N[fl, fk] * t_hi[fk]
        clear = (lo > thr) & (hi > thr)
        cut = (lo < -thr) & (hi < -thr)
        if not (clear | cut).all():
            return None
        if cut.any():
            live[fk[cut]] = False  # the line misses the set
            if not live.any():
                return None
    # every row within the window of a closing ratio, at each end of each live pair
    tl, tk = np.nonzero((tie_hi | tie_lo) & live[None, :])
    ti, tj = ri[tk], rj[tk]
    dt = det[tl, tk]
    Cjl = Cf.take(tj * m + tl, axis=0)
    Cli = Cf.take(tl * m + ti, axis=0)
    X = (b[ti, None] * Cjl + b[tj, None] * Cli + b[tl, None] * C[tk]) / dt[:, None]
    # Cramer's rule, rounding bound: each entry of a cross product of unit rows is off by
    # at most 2 eps, so a numerator by 2 eps sum |b| + 3 eps sum |b| |C| <= 5 eps sum |b|
    # and det by 7 eps; then |dx| <= (|dN| + |x| |d det|) / |det|, x 1.01
    xerr = 1.01 * _EPS * (5.0 * (babs[ti] + babs[tj] + babs[tl])
                          + 7.0 * np.abs(X).max(axis=1)) / np.abs(dt)
    h = _bounded((Cjl, Cli, C[tk]), dt, (b[ti], b[tj], b[tl]))
    if h is None:
        return None
    if not ok.all() and _has_parallel_triangle(ri0[~ok], rj0[~ok], A, b, _radius(h)):
        return None
    Rc = X @ A.T - b
    lim = FEAS * (1.0 + babs)
    good = (Rc <= lim).all(axis=1)
    if not good.any():
        return None
    # a candidate outside by more than its error bound is not a vertex (the exact
    # closing point would be infeasible: that line misses the set); one dropped by the
    # filter within its bound might be one: decline
    gray = ~good & (Rc <= lim + (xerr + 4.0 * _EPS * (bmax + 1.0))[:, None]).all(axis=1)
    if gray.any():
        return None
    if not float(xerr[good].max()) <= 0.5 * tol.abs:
        return None
    return _merge(X[good], Rc[good], bmax)


def vertices_3d_fast(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                     ) -> NDArray[np.float64] | None:
    """:func:`vertices_3d` by the compiled kernel (``_vkernel.lines3``), or None.

    Parameters
    ----------
    A : ndarray, shape (m, 3)
        Unit constraint rows, 4 <= m <= ``MAX_ROWS``.
    b : ndarray, shape (m,)
        Finite right-hand sides.
    tol : Tolerance
        As in :func:`vertices_3d`.

    Returns
    -------
    ndarray or None
        The vertices, or ``None`` when the kernel is missing or declines (the same guards
        as :func:`vertices_3d`; tests/sets/test_lines3.py holds the two together).

    Notes
    -----
    The input record is the reference's: C-contiguous float64 ``A`` and ``b`` and
    ``tol.abs``; the kernel writes at most ``2 m - 4`` vertices (a 3-D polytope with m
    facets has no more) into a fresh buffer. Cost: one call, O(m^3) flops, no allocation
    in Python beyond the output.
    """
    m = A.shape[0]
    if _vkernel is None or A.shape[1] != 3 or m < 4 or m > MAX_ROWS:
        return None
    out = np.empty((max(2 * m - 4, 4), 3))
    k = _vkernel.lines3(np.ascontiguousarray(A, dtype=np.float64),
                        np.ascontiguousarray(b, dtype=np.float64), float(tol.abs), out)
    return out[:k] if k >= 4 else None


def _bounded(cols: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
             dt: NDArray[np.float64],
             bT: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
             ) -> NDArray[np.float64] | None:
    """Farkas bounds ``h_d >= max c_d'x`` over the set for the four ``_SPAN`` directions.

    For a triple with ``M' λ = c``, ``λ > 0``: ``c'x = λ' M x <= λ' b_T`` on the set.
    ``M^{-1}`` has the columns ``(a_j x a_l, a_l x a_i, a_i x a_j) / det``, so ``λ =
    M^{-T} c`` is three dot products over ``det``; a margin of ``1e-12 (1 + |λ|)``
    covers their rounding, so the exact ``λ`` is positive too. Returns the smallest
    bound per direction (rounded up by ``1e-9 (1 + |λ| |b|)``), or None when a direction
    has no such triple among the candidates (the set may be unbounded).
    """
    Cjl, Cli, Cij = cols
    bi, bj, bl = bT
    sg = np.sign(dt)[:, None] / np.abs(dt)[:, None]
    l1 = (Cjl @ _SPAN.T) * sg
    l2 = (Cli @ _SPAN.T) * sg
    l3 = (Cij @ _SPAN.T) * sg
    margin = 1e-12 * (1.0 + np.maximum(np.maximum(np.abs(l1), np.abs(l2)), np.abs(l3)))
    covered = (l1 > margin) & (l2 > margin) & (l3 > margin)  # (K, 4)
    if not covered.any(axis=0).all():
        return None
    lb = l1 * bi[:, None] + l2 * bj[:, None] + l3 * bl[:, None]
    lab = l1 * np.abs(bi)[:, None] + l2 * np.abs(bj)[:, None] + l3 * np.abs(bl)[:, None]
    hb = lb + 1e-9 * (1.0 + lab)
    return np.asarray(np.where(covered, hb, np.inf).min(axis=0))


def _radius(h: NDArray[np.float64]) -> float:
    """An upper bound of ``|x|`` on ``{x : _SPAN x <= h}`` (the largest corner, x 1.01)."""
    corners = np.einsum("tij,tj->ti", _SPAN_INV, h[_SPAN_TRIPLES])
    return 1.01 * float(np.sqrt(np.einsum("ij,ij->i", corners, corners)).max())


def _merge(X: NDArray[np.float64], Rc: NDArray[np.float64], bmax: float
           ) -> NDArray[np.float64] | None:
    """One point per active-row signature, or None if the merge is not provably tiny."""
    scale = 1.0 + bmax
    m = Rc.shape[1]
    act = Rc >= -ACTIVE * scale
    if m <= 62:
        key = act.astype(np.int64) @ (np.int64(1) << np.arange(m, dtype=np.int64))
        _, first, inv = np.unique(key, return_index=True, return_inverse=True)
    else:
        _, first, inv = np.unique(act, axis=0, return_index=True, return_inverse=True)
    V = X[first]
    # merged points agree to a few solve errors (same rows of rank 3 active)
    if not float(np.abs(X - V[inv.ravel()]).max()) <= 1e-11 * scale:
        return None
    if V.shape[0] < 4:
        return None
    gap = np.abs(V[:, None, :] - V[None, :, :]).max(axis=2)
    np.fill_diagonal(gap, np.inf)
    if not float(gap.min()) >= SEPARATION * scale:
        return None
    return np.asarray(V)
