"""The immutable polyhedron type {x : A x <= b} (H-representation first, V lazily)."""

from __future__ import annotations

import functools
import itertools
import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_matrix, as_points, as_vector, freeze
from selftrig.errors import (
    DimensionMismatchError,
    EmptySetError,
    InvalidInputError,
    SolverError,
    UnboundedSetError,
)
from selftrig.sets import _hv, _lines3, _pivot, _pulled, _sum3
from selftrig.sets._lp import (
    BASIS_MAX,
    Bases,
    bases_support,
    basis_count,
    feasible_bases,
    lp_chebyshev,
    lp_feasible_point,
    lp_has_positive_dual,
    lp_support,
)
from selftrig.sets._projection import DEFAULT_ROW_LIMIT, adjacency_eliminate, fm_eliminate
from selftrig.sets._redundancy import normalise_rows, remove_redundant, row_norms
from selftrig.tolerance import DEFAULT_TOL, Tolerance, resolve

__all__ = ["AUTO_FM_MAX_DIM", "Polytope", "support_of_vertices"]

_LOG = logging.getLogger(__name__)

VertexBackend = Literal["auto", "qhull", "cdd"]
ProjectionMethod = Literal["auto", "adjacency", "fourier-motzkin", "vertices"]


def support_of_vertices(V: ArrayLike, directions: ArrayLike) -> NDArray[np.float64]:
    """Return ``max_i d'v_i`` for each direction (support function of conv(V)).

    Parameters
    ----------
    V : array_like, shape (k, n)
        The points (k >= 1).
    directions : array_like, shape (n,) or (m, n)
        One direction or one per row (need not be normalised).

    Returns
    -------
    ndarray, shape (m,)
        ``h_conv(V)(d)`` for each direction (a length-1 array for a single direction).

    Notes
    -----
    Exact; cost O(k n) per direction for k points.
    """
    Vm = np.asarray(V, dtype=np.float64)
    D = np.atleast_2d(np.asarray(directions, dtype=np.float64))
    return np.asarray((D @ Vm.T).max(axis=1), dtype=np.float64)


#: ``eliminate(method="auto")`` uses Fourier-Motzkin up to this (lifted) dimension
AUTO_FM_MAX_DIM = 5

#: ``support`` of an H-only set with at most this many rows per dimension first tries the
#: LP-free vertex list (:func:`selftrig.sets._hv.vertices_small`)
SUPPORT_VERTEX_ROWS = 8

#: ``eliminate(method="auto")`` projects *known* vertices (one hull) up to this many
VERTEX_PROJECTION_MAX = 5_000


#: :meth:`Polytope.prepare` enumerates the vertices of compact sets up to this dimension
#: (beyond it the vertex count can explode and support queries stay on warm-started LPs)
PREPARE_VERTEX_MAX_DIM = 4

#: ... and with at most this many rows per dimension
PREPARE_VERTEX_ROWS = 64

#: a subtrahend of the Pontryagin difference in 3-D+ with at most this many n-row bases
#: takes the basis route before the LP-free vertex list (:meth:`Polytope._many_supports`)
BASIS_FIRST = 100

#: a subtrahend of the Pontryagin difference with many directions to evaluate has its
#: vertices enumerated (and cached) up to this dimension
DIFF_VERTEX_MAX_DIM = 5


@dataclass(frozen=True, slots=True)
class _Facts:
    """The facts derived about one polytope's *set*, beyond its rows (a frozen record).

    ``None`` (``False`` for the flags) means "not decided yet". Each field is a property of
    the set, not of a computation, so it only ever goes from undecided to decided: a
    :class:`Polytope` replaces its record as a whole in :meth:`Polytope._learn` (the one
    write after construction), which keeps the first decided value of every field.

    Attributes
    ----------
    empty, bounded : bool or None
        Emptiness and boundedness (the empty set is bounded).
    minimal : bool
        True when the rows are known to be irredundant.
    vertices : ndarray (k, n) or None
        The complete, verified vertex list (read-only).
    generators : ndarray or None
        Points whose convex hull is the set (may include non-extreme points; read-only).
    box : (lower, upper) or None
        Bounds when the set was built as an axis-aligned box (closed-form support).
    cheap_tried : bool
        The LP-free vertex route declined this set once (not retried on every support call).
    bases : (X, Minv_t, b_B, aux) or None
        The primal-feasible LP bases of a set with few rows
        (:func:`selftrig.sets._lp.feasible_bases`; read-only), for proven LP-free supports.
    prepared : bool
        :meth:`Polytope.prepare` ran: the support route is fixed.
    """

    empty: bool | None = None
    bounded: bool | None = None
    minimal: bool = False
    vertices: NDArray[np.float64] | None = None
    generators: NDArray[np.float64] | None = None
    box: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
    cheap_tried: bool = False
    bases: Bases | None = None
    prepared: bool = False

    def mapped(self, pts: Callable[[NDArray[np.float64]], NDArray[np.float64]],
               box: tuple[NDArray[np.float64], NDArray[np.float64]] | None) -> _Facts:
        """The facts of the image under an affine bijection that maps points by ``pts``.

        Emptiness, boundedness, minimality and extreme points are invariant under affine
        bijections; the box (if any) is given by the caller. ``cheap_tried`` and ``bases``
        are not carried (they belong to one row set and are cheap to redo).
        """
        return _Facts(empty=self.empty, bounded=self.bounded, minimal=self.minimal,
                      vertices=None if self.vertices is None else freeze(pts(self.vertices)),
                      generators=(None if self.generators is None
                                  else freeze(pts(self.generators))),
                      box=box, prepared=self.prepared)

    def frozen(self) -> _Facts:
        """This record with every array marked read-only (after unpickling)."""
        box = None if self.box is None else (freeze(self.box[0]), freeze(self.box[1]))
        bases = None if self.bases is None else (
            freeze(self.bases[0]), freeze(self.bases[1]), freeze(self.bases[2]),
            freeze(self.bases[3]))
        return replace(self,
                       vertices=None if self.vertices is None else freeze(self.vertices),
                       generators=None if self.generators is None else freeze(self.generators),
                       box=box, bases=bases)


#: the undecided value of every fact (``None`` or ``False``; compared by identity)
_UNDECIDED = {f.name: f.default for f in fields(_Facts)}
#: the field names of :class:`_Facts`, in declaration (positional) order
_FIELDS = tuple(_UNDECIDED)
#: the record of a new set with no fact decided (frozen, so one instance serves every new
#: polytope; :meth:`Polytope._learn` replaces it, never mutates it)
_FRESH = _Facts()
#: ... and of a new set known to be bounded (shared the same way)
_BOUNDED = _Facts(bounded=True)


def _canonical_empty(n: int) -> tuple[NDArray[np.float64], NDArray[np.float64], _Facts]:
    """Rows ``x_0 <= -1, -x_0 <= -1`` and the facts of the empty set of R^n."""
    A = np.zeros((2, n))
    A[0, 0], A[1, 0] = 1.0, -1.0
    return A, np.array([-1.0, -1.0]), _Facts(empty=True, bounded=True, minimal=True,
                                             vertices=freeze(np.zeros((0, n))),
                                             prepared=True)


#: :class:`Polytope` normalises the rows of a 2-D set with at most this many rows in Python
#: floats (below it the loop costs less than the numpy calls; measured round-robin beside
#: cdd: 6 rows 13.6 -> 9.0 us, 12 rows 14.2 -> 11.3 us, even at about 20 rows, 40 rows 19 ->
#: 26 us)
UNIT_ROWS_PY = 16


def _unit_rows_2d(A: NDArray[np.float64], b: NDArray[np.float64], zero: float
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """``normalise_rows``' common case for a 2-D row set, bit for bit, or ``None``.

    ``None`` when a row has a norm ``<= zero``, or a norm or right-hand side that is not
    finite (NaN or inf in the input, or an overflow): the caller then takes the exact
    tests. Bit for bit: ``normalise_rows`` takes the norm of ``(x, y)`` as
    ``sqrt(x*x + y*y)`` with both squares rounded (:func:`row_norms`), and ``sqrt`` and
    the divisions are correctly rounded in numpy and in Python alike
    (``tests/sets/test_overhead.py`` checks it on extreme values).
    """
    sqrt, finite = math.sqrt, math.isfinite
    xy: list[float] = []
    bn: list[float] = []
    xs, ys = A.T.tolist()
    for x, y, c in zip(xs, ys, b.tolist(), strict=True):
        r = sqrt(x * x + y * y)
        if not (r > zero and finite(r + c)):
            return None
        xy += (x / r, y / r)
        bn.append(c / r)
    An = np.array(xy)
    # in place, not a reshape: a view's writeable base would outlive _init's freeze
    An.resize((len(bn), 2), refcheck=False)
    return An, np.array(bn)


def _unit_rows_numpy(A: NDArray[np.float64], b: NDArray[np.float64], zero: float) -> bool:
    """``normalise_rows``' common case in place, bit for bit: whether it applied.

    True when every row has a norm above ``zero`` and the norms and the scaled ``b`` are
    finite; then ``A`` and ``b`` (fresh copies) are divided by the norms (the same norms
    and divisions as ``normalise_rows``). False, with nothing written, sends the caller
    to the exact tests. The specification of the compiled ``_vkernel.unit_rows``
    (tests/sets/test_unit_rows_kernel.py: the same bits, and the same decisions except
    that a sum of finite values beyond the float range declines here, where the kernel
    tests entry by entry; the exact tests then give the same bits).
    """
    norms = row_norms(A)
    nl = norms.tolist()
    # NaN or inf in A or b makes this sum NaN or inf (sqrt keeps both), so can an
    # overflow of finite data, which then takes the exact tests (no error); Python sums
    # of m floats cost less than two numpy reductions
    if not (math.isfinite(sum(nl) + sum(b.tolist())) and min(nl) > zero):
        return False
    with np.errstate(over="ignore"):
        bn = b / norms
    if not math.isfinite(sum(bn.tolist())):  # an offset beyond the float range
        return False
    np.divide(A, norms[:, None], out=A)
    b[:] = bn
    return True


_EPS = float(np.finfo(np.float64).eps)


@functools.lru_cache(maxsize=16)
def _corner_bits(k: int) -> NDArray[np.bool_]:
    """Row c is the binary digits of c (least significant first): the 2^k corner choices."""
    bits = ((np.arange(2 ** k)[:, None] >> np.arange(k)[None, :]) & 1).astype(bool)
    bits.setflags(write=False)
    return bits


def _box_corners(lo: NDArray[np.float64], hi: NDArray[np.float64]) -> NDArray[np.float64]:
    """The 2^n corners of [lo, hi] (degenerate sides merged)."""
    free = hi > lo
    k = int(np.count_nonzero(free))
    if k == 0:  # a point
        return lo[None, :].copy()
    if k == lo.size:
        return np.where(_corner_bits(k), hi, lo)
    # a degenerate side (lo_i = hi_i) has one value: the corners of the free sides only
    # (np.unique over all 2^n corners was 55 us of a 2-D point)
    C = np.repeat(lo[None, :], 2 ** k, axis=0)
    C[:, free] = np.where(_corner_bits(k), hi[free], lo[free])
    return C


#: a box with other rows (each proven redundant) is recognised up to this many entries
BOX_OTHERS_ENTRIES = 256


def _axis_box(A: NDArray[np.float64], b: NDArray[np.float64], *, empty_ok: bool = False,
              others: bool = False) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """``(lo, hi)`` when the set is the box of its ``+-e_i`` rows, else ``None``.

    The rows are unit, so an axis row is exactly one ``+-1.0`` and zeros: one
    ``count_nonzero`` decides the common case (not a box) in about 0.5 us. The tightest
    row of each side gives the bound (exactly the same set). With ``others``, rows that
    are not axis rows are allowed when each is proven redundant for the box of the axis
    rows (:func:`_box_implies`; a box with redundant rows is still that box), on sets of
    at most ``BOX_OTHERS_ENTRIES`` entries. ``None``
    for any other row set, an unbounded coordinate, or (unless ``empty_ok``) ``lo > hi``
    somewhere (an empty box: the set is empty whatever the other rows). Python floats:
    numpy's per-call cost dominated on the 4-30 rows of a zoo set.
    """
    m, n = A.shape
    if m < 2 * n:
        return None
    nz = np.count_nonzero(A)
    pure = nz == m
    # a rows of one non-zero and m - a of at most n: nz <= a + n (m - a), so at least 2n
    # axis rows need n m - nz >= 2n (n - 1) zeros (a dense set is refused here). Other
    # rows only on small sets: a tube set has the box rows of X and hundreds of others,
    # and the Python pass over them cost 24 of 720 ms of a 4x3x10 tube
    if not pure and (not others or m * n > BOX_OTHERS_ENTRIES
                     or n * m - nz < 2 * n * (n - 1)):
        return None
    rows, bl = A.tolist(), b.tolist()
    if pure:
        bounds = _axis_bounds(rows, bl, n)
        rest: list[int] = []
    else:
        axis = [r.count(0.0) == n - 1 for r in rows]
        if sum(axis) < 2 * n:
            return None
        bounds = _axis_bounds(list(itertools.compress(rows, axis)),
                              list(itertools.compress(bl, axis)), n)
        rest = [i for i, a in enumerate(axis) if not a]
    if bounds is None:
        return None
    lo, hi = bounds
    if any(map(float.__gt__, lo, hi)):
        return (np.array(lo), np.array(hi)) if empty_ok else None
    if rest and not _box_implies(lo, hi, [rows[i] for i in rest], [bl[i] for i in rest]):
        return None
    return np.array(lo), np.array(hi)


def _axis_bounds(rows: list[list[float]], bl: list[float], n: int
                 ) -> tuple[list[float], list[float]] | None:
    """The tightest bounds ``(lo, hi)`` of axis rows (each exactly one ``+-1.0``), or
    None when a coordinate is not bounded both ways."""
    hi = [math.inf] * n
    lo = [-math.inf] * n
    for row, bi in zip(rows, bl, strict=True):
        for c, v in enumerate(row):
            if v > 0.0:
                hi[c] = min(hi[c], bi)
            elif v < 0.0:
                lo[c] = max(lo[c], -bi)
    if not (all(map(math.isfinite, hi)) and all(map(math.isfinite, lo))):
        return None
    return lo, hi


def _box_implies(lo: list[float], hi: list[float], G: list[list[float]], g: list[float]
                 ) -> bool:
    """Whether every row ``G_i x <= g_i`` holds on all of [lo, hi], proven in floating point.

    The support of a box is ``sum_j max(G_ij lo_j, G_ij hi_j)``; its computed value is
    within ``(n + 1) eps sum_j |G_ij| max(|lo_j|, |hi_j|)`` of the true one (one rounding
    per product, n - 1 additions). Rounded toward safety: a row is accepted only when the
    computed support plus four times that bound is at most ``g_i``, so a row that touches
    the box (a tangent row, support equal to ``g_i``) or cuts it is refused. Stops at the
    first row refused (in a tube set with box rows, usually the first).
    """
    k = 4.0 * (len(lo) + 1) * _EPS
    big = list(map(max, map(abs, lo), map(abs, hi)))
    for row, gi in zip(G, g, strict=True):
        h = mag = 0.0
        for a, lj, uj, w in zip(row, lo, hi, big, strict=True):
            p, q = a * lj, a * uj
            h += p if p > q else q
            mag += abs(a) * w
        if not h + k * mag + 1e-300 <= gi:
            return False
    return True


#: the edge walk (:mod:`selftrig.sets._pivot`) is tried on sets with at most this many rows
PIVOT_MAX_ROWS = 128
#: in 3-D the lines kernel comes first up to this many rows (12 rows: 8 against 16 us;
#: 20 rows: 27 against 20 us, session 8's simple walk; the lines kernel needs no
#: certificate at degenerate vertices, the walk does)
PIVOT_AFTER_LINES = 16
#: from 4-D the basic solutions come first when there are at most this many subsystems
#: (a few us, and they prove simplicial sets with the cheaper radial certificate)
BASIC_BEFORE_WALK = 256


def _pivot_vertices(A: NDArray[np.float64], b: NDArray[np.float64], t: Tolerance
                    ) -> NDArray[np.float64] | None:
    """The vertices by the compiled edge walk from the origin, when it applies and they
    are proven (``_pivot.vertices_walk_fast``, ``_pulled.pulled_check``), else ``None``."""
    m, n = A.shape
    if not _lines3.HAVE_KERNEL or n > _pivot.PIVOT_MAX_DIM or m > PIVOT_MAX_ROWS:
        return None
    # from the origin (the kernel tests it first and declines in about 1 us when it is
    # not inside); the list is proven by the walk itself when every vertex was simple,
    # else by the radial certificate on a pulling triangulation of the facets
    walk = _pivot.vertices_walk_fast(A, b, _pivot.origin(n))
    if walk is None:
        return None
    W, proven = walk
    if proven or _pulled.pulled_check(W, A, b, t):
        return W
    # a listed point within the incidence window of a row it is not on bounds P only to
    # a few times that window beyond conv(W): the proof once more with a window 1,000x
    # tighter (the point then off that row), then the walk too (its bases then re-solved
    # where such a row was taken as active)
    fine = _pivot.WALK_FINE_WINDOW
    if _pulled.pulled_check(W, A, b, t, window=fine):
        return W
    walk = _pivot.vertices_walk_fast(A, b, _pivot.origin(n), window=fine)
    if walk is not None and _pulled.pulled_check(walk[0], A, b, t, window=fine):
        return walk[0]
    return None


def _kernel_vertices(A: NDArray[np.float64], b: NDArray[np.float64], t: Tolerance
                     ) -> tuple[bool, NDArray[np.float64] | None]:
    """``(tried, V)``: the compiled small-set route of this shape, if there is one.

    3-D: the lines kernel up to ``_lines3.FAST_ROWS`` rows; 4-6-D: the basic solutions
    proven by the radial certificate, up to ``SMALL_ROWS_PER_DIM`` rows per dimension.
    ``tried`` is False when no kernel applies (not built, another shape); ``V`` is None
    when it declined.
    """
    m, n = A.shape
    if not _lines3.HAVE_KERNEL or m <= n:
        return False, None
    if n == 3 and m <= _lines3.FAST_ROWS:
        return True, _lines3.vertices_3d_fast(A, b, t)
    if 4 <= n <= 6 and m <= _hv.SMALL_ROWS_PER_DIM * n:
        return True, _hv.vertices_basic(A, b, t)
    return False, None


def _cond_below(M: NDArray[np.float64], limit: float) -> bool:
    """``np.linalg.cond(M) < limit`` for a finite square M, the same test bit for bit.

    ``cond`` is ``s_max / s_min`` of the singular values (inf for a singular M; ``0 / 0``
    becomes inf too); called directly, without its error-state contexts and NaN masks
    (2x2: 14 -> 7 us, warm).
    """
    s = np.linalg.svd(M, compute_uv=False).tolist()
    return s[-1] > 0.0 and s[0] / s[-1] < limit


def _projection_probe_ok(lifted: Polytope, keep: list[int], A: NDArray[np.float64],
                         b: NDArray[np.float64]) -> bool:
    """Whether the candidate projection {A z <= b} is no larger than the true projection.

    Every row of a projection candidate is a valid inequality (a non-negative combination),
    so the candidate contains the true projection; a missed facet would make it larger.
    Compare support values along the axes and 16 seeded random directions: the candidate's
    (LP on its rows) must not exceed the true one (LP over the lifted set).
    """
    n = len(keep)
    rng = np.random.default_rng(n)
    D = np.vstack([np.eye(n), -np.eye(n), rng.normal(size=(16, n))])
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    cand, _ = lp_support(A, b, D)
    Dl = np.zeros((D.shape[0], lifted.dim))
    Dl[:, keep] = D
    true, _ = lp_support(np.asarray(lifted.A), np.asarray(lifted.b), Dl)
    return bool(np.all(cand <= true + 1e-7 * (1.0 + np.abs(true))))



def _hull_volume(V: NDArray[np.float64]) -> float:
    """Volume of conv(V) by qhull: exact hull, else near-duplicates merged, else joggled."""
    from scipy.spatial import ConvexHull, QhullError

    sc = _hv.qhull_scale(V)
    if sc != 1.0:  # huge coordinates (qhull fails or crashes): scale by 1/sc^n back
        vol = _hull_volume(V / sc)
        try:
            return math.ldexp(vol, math.frexp(sc)[1] * V.shape[1] - V.shape[1])
        except OverflowError:
            return math.inf
    try:
        return float(ConvexHull(V).volume)
    except (QhullError, ValueError):
        pass  # near-duplicate vertices (dupridge): merge them, then joggle
    merged = _hv._unique_points(V, 1e-9 * (1.0 + float(np.abs(V).max())))
    for opts in (None, "QJ"):
        try:
            return float(ConvexHull(merged, qhull_options=opts).volume)
        except (QhullError, ValueError) as exc:
            last = exc
    raise SolverError(f"volume(): qhull failed on {V.shape[0]} vertices in {V.shape[1]}-D "
                      f"even after merging near-duplicates and joggling: "
                      f"{str(last).splitlines()[0]}", backend="qhull")

class Polytope:
    """A convex polyhedron {x in R^n : A x <= b}, immutable.

    Parameters
    ----------
    A : array_like, shape (m, n)
        Constraint normals; rows are normalised to unit 2-norm on construction.
    b : array_like, shape (m,)
        Right-hand sides (scaled with their rows, so the set is unchanged).
    tol : Tolerance, optional
        Tolerance policy used to normalise the rows (rows of norm below ``tol.zero`` are
        dropped when trivially satisfied and make the set empty otherwise);
        :data:`selftrig.tolerance.DEFAULT_TOL` when None.

    Notes
    -----
    The H-representation is primary and every operation the paper needs (Lemma 4.1:
    Pontryagin difference, pre-image, projection of the input coordinates, intersection)
    works on it directly. Vertices are computed on first use and cached. The set may be
    empty, unbounded (pre-images under singular maps) or lower-dimensional (points,
    segments): every operation handles those cases or raises a typed error.
    Properties are cheap; anything that solves an LP is a method.

    What is immutable and what is a cache: the *set* -- the rows ``A`` and ``b``
    (read-only arrays, set once at construction) -- never changes, and neither does any
    public answer about it (``is_empty()``, ``is_bounded()``, ``vertices()``, ``support``
    up to solver tolerance). Facts derived from the rows (emptiness, boundedness,
    minimality, the vertex list, box bounds) live in one frozen record that is replaced as
    a whole when a new fact is learned; a fact is never revised once decided. Attribute
    assignment raises ``AttributeError``.

    "Prepared" is the named state in which support queries need no further set-level
    work (as shapely's ``prepare``): :meth:`prepare` decides emptiness and boundedness
    and, for small compact sets, enumerates the vertices so that every later
    :meth:`support` is a matrix product instead of an LP. Boxes, point sets
    (:meth:`from_vertices`) and the empty set are born prepared; see :attr:`is_prepared`.
    Operations return new polytopes and carry over the facts that still hold (a
    translate of a prepared set is prepared).

    Examples
    --------
    >>> from selftrig.sets import Polytope
    >>> P = Polytope.box([-1.0, -1.0], [1.0, 1.0])
    >>> P.dim, P.n_constraints
    (2, 4)
    >>> sorted(map(tuple, P.vertices().tolist()))
    [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
    >>> P.support([1.0, 2.0])  # h_P(d) = max over P of d'x
    3.0
    >>> P.contains([0.5, 0.5]), P.contains([[0.0, 0.0], [2.0, 0.0]]).tolist()
    (True, [True, False])
    >>> W = Polytope.box([-0.5, -0.5], [0.5, 0.5])
    >>> S = P + W  # Minkowski sum P ⊕ W, its offsets rounded outward by a few ulps
    >>> round(S.support([1.0, 0.0]), 12), len(S.vertices())
    (1.5, 4)
    >>> S.pontryagin_difference(W).is_equivalent(P)  # (P ⊕ W) ⊖ W = P
    True
    """

    # _A, _b: the set (written once, in _init); _facts: the derived-facts record (replaced
    # as a whole, in _learn). __setattr__ refuses every other write.
    __slots__ = ("_A", "_b", "_facts")
    _A: NDArray[np.float64]
    _b: NDArray[np.float64]
    _facts: _Facts
    __array_ufunc__ = None  # so that ``M @ P`` with an ndarray M calls __rmatmul__

    def __init__(self, A: ArrayLike, b: ArrayLike, *, tol: Tolerance | None = None) -> None:
        t = resolve(tol)
        # one copy of each array and one pass over the norms for both finiteness tests
        # (as_matrix would copy again): the constructor is part of the fixed cost of every
        # small operation (2-D, 12 rows, A/B in one process at load 2: 17.9 -> 12.6 us,
        # beside 77 us for cdd's vertex enumeration; benchmarks/bench_overhead.py)
        try:
            Am = np.array(A, dtype=np.float64, order="C")
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(
                f"`A` must be numeric; got {type(A).__name__}") from exc
        if Am.ndim != 2 or Am.shape[1] < 1:
            raise DimensionMismatchError(
                f"`A` must be a 2-D array of shape (m, n) with n >= 1; got shape {Am.shape}")
        m = Am.shape[0]
        if m:
            try:
                bv = np.array(b, dtype=np.float64)
            except (TypeError, ValueError):
                bv = None  # the checks below raise the typed error
            kern = _lines3._vkernel
            if bv is None or bv.ndim != 1 or bv.shape[0] != m:
                pass  # the checks below raise the typed error
            elif kern is not None:
                # the compiled common case (one pass, in the fresh copies: 1.3 us against
                # 8 for the numpy calls of an 8 x 3 set); what it declines (a non-finite
                # entry, an overflow, a zero row) takes the exact tests below
                if kern.unit_rows(Am, bv, Am.shape[1], t.zero):
                    self._init(Am, bv, _FRESH)
                    return
            elif Am.shape[1] == 2 and m <= UNIT_ROWS_PY:
                unit = _unit_rows_2d(Am, bv, t.zero)
                if unit is not None:
                    self._init(unit[0], unit[1], _FRESH)
                    return
                # a non-finite entry, an overflow or a zero row: the exact tests below
            elif _unit_rows_numpy(Am, bv, t.zero):
                self._init(Am, bv, _FRESH)
                return
        if not np.isfinite(Am).all():
            raise InvalidInputError("`A` contains NaN or inf")
        bv = as_vector(b, "b", size=m) if m else np.zeros(0)
        An, bn, trivially_empty = normalise_rows(Am, bv, t)
        if trivially_empty:
            self._init(*_canonical_empty(Am.shape[1]))
        else:
            self._init(An, bn, _Facts(empty=False) if An.shape[0] == 0 else _FRESH)

    # ------------------------------------------------------------------ the two writes
    def _init(self, A: NDArray[np.float64], b: NDArray[np.float64], facts: _Facts) -> None:
        """Set the rows and the first facts record: the only write of ``_A`` and ``_b``."""
        if hasattr(self, "_A"):  # a fresh object only: the set is written once
            raise AttributeError("Polytope is immutable: its rows are already set")
        A = np.ascontiguousarray(A)
        b = np.ascontiguousarray(b)
        A.setflags(write=False)
        b.setflags(write=False)
        object.__setattr__(self, "_A", A)
        object.__setattr__(self, "_b", b)
        object.__setattr__(self, "_facts", facts)

    def _learn(self, **known: Any) -> None:
        """Record newly derived facts by replacing the record (the only write after _init).

        A field already decided keeps its value: a second derivation could differ only by
        solver tolerance, and every caller must see the one answer given first. Two threads
        learning at once may lose one of the two facts (harmless: it is derived again).
        """
        f = self._facts
        if f is _FRESH:  # nothing decided yet (a new set): every given fact is new
            new = {k: v for k, v in known.items() if v is not _UNDECIDED[k]}
            rec = _Facts(**new) if new else None
        else:
            new = {k: v for k, v in known.items()
                   if v is not _UNDECIDED[k] and getattr(f, k) is _UNDECIDED[k]}
            # the record's fields by position (dataclasses.replace cost 5 us of a 2-D
            # vertex enumeration's 80: it walks the fields with their metadata)
            rec = _Facts(*[new[k] if k in new else getattr(f, k)
                           for k in _FIELDS]) if new else None
        if rec is not None:
            object.__setattr__(self, "_facts", rec)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"Polytope is immutable: cannot set {name!r}")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"Polytope is immutable: cannot delete {name!r}")

    def __getstate__(self) -> tuple[NDArray[np.float64], NDArray[np.float64], _Facts]:
        return self._A, self._b, self._facts

    def __setstate__(self, state: tuple[NDArray[np.float64], NDArray[np.float64], _Facts]
                     ) -> None:
        # unpickled arrays come back writeable: freeze them again
        A, b, facts = state
        self._init(A, b, facts.frozen())

    # ------------------------------------------------------------------ constructors
    @classmethod
    def _raw(cls, A: NDArray[np.float64], b: NDArray[np.float64], *,
             unit_rows: bool = False, **facts: Any) -> Polytope:
        """Build from already validated arrays with the known ``facts`` (fields of _Facts).

        Rows are normalised unless ``unit_rows`` (rows known to be unit and non-zero: hull
        facets, or the rows of an existing polytope). A trivially empty row set gives the
        canonical empty set whatever ``facts`` say.
        """
        P = cls.__new__(cls)
        unit = None
        if not unit_rows and A.shape[1] == 2 and A.shape[0] <= UNIT_ROWS_PY:
            unit = _unit_rows_2d(A, b, DEFAULT_TOL.zero)  # normalise_rows' common case
            if unit is not None:
                A, b = unit
        if not unit_rows and unit is None:
            An, bn, trivially_empty = normalise_rows(A, b, DEFAULT_TOL)
            if trivially_empty:
                P._init(*_canonical_empty(A.shape[1]))
                return P
            A, b = An, bn
        if A.shape[0] == 0:
            facts["empty"] = False
        # no fact given: the shared record of a new set (the fast path of _learn)
        P._init(A, b, _Facts(**facts) if facts else _FRESH)
        return P

    @classmethod
    @_hv.blas1
    def from_vertices(cls, V: ArrayLike, *, tol: Tolerance | None = None) -> Polytope:
        """Return conv(V) for points V of shape (k, n).

        Parameters
        ----------
        V : array_like, shape (k, n)
            The points (k >= 1, finite); duplicates and interior points are allowed.
        tol : Tolerance, optional
            Tolerance policy; :data:`selftrig.tolerance.DEFAULT_TOL` when None.

        Returns
        -------
        Polytope
            conv(V), minimal, with its extreme points as cached vertices.

        Raises
        ------
        InvalidInputError
            If ``V`` is empty or not finite.

        Notes
        -----
        Cost: one SVD and one qhull convex hull in the intrinsic dimension of the points.
        Lower-dimensional point sets get explicit equality rows. Exact up to qhull's
        floating-point facet computation; the given points are kept as generators, so
        ``support`` of the result is exact.
        """
        Vm = as_matrix(V, "V")
        if Vm.shape[0] == 0:
            raise InvalidInputError("`V` must contain at least one point; use Polytope.empty")
        return cls._hull(Vm, tol)

    @classmethod
    def _hull(cls, V: NDArray[np.float64], tol: Tolerance | None = None) -> Polytope:
        """conv(V) for finite points ``V`` (k >= 1) computed internally (no validation)."""
        A, b, ext = _hv.hrep_of_points(V, resolve(tol))
        # ext is a fresh array (fancy-indexed from V): no copy needed before freezing
        return cls._raw(A, b, unit_rows=True, empty=False, bounded=True, minimal=True,
                        vertices=freeze(ext))

    @classmethod
    def box(cls, lower: ArrayLike, upper: ArrayLike) -> Polytope:
        """Return the box {x : lower <= x <= upper} (degenerate when lower_i = upper_i).

        Parameters
        ----------
        lower, upper : array_like, shape (n,)
            Finite bounds with ``lower <= upper`` element-wise.

        Returns
        -------
        Polytope
            The box (2n rows), with its bounds kept for closed-form support and vertices.

        Raises
        ------
        InvalidInputError
            If a bound is not finite or ``lower_i > upper_i``.
        """
        lo = as_vector(lower, "lower")
        hi = as_vector(upper, "upper", size=lo.size)
        if np.any(lo > hi):
            i = int(np.argmax(lo > hi))
            raise InvalidInputError(
                f"`lower` must be <= `upper`; got lower[{i}] = {lo[i]} > upper[{i}] = {hi[i]}")
        return cls._box_of(lo, hi)

    @classmethod
    def _box_of(cls, lo: NDArray[np.float64], hi: NDArray[np.float64], **facts: Any
                ) -> Polytope:
        """The box [lo, hi] from validated bounds (rows +-e_i are unit already)."""
        n = lo.size
        return cls._raw(np.vstack([np.eye(n), -np.eye(n)]), np.concatenate([hi, -lo]),
                        unit_rows=True, empty=False, bounded=True,
                        minimal=bool(np.all(hi > lo)),
                        box=(freeze(lo.copy()), freeze(hi.copy())), **facts)

    @classmethod
    def point(cls, x: ArrayLike) -> Polytope:
        """Return the singleton {x} (a degenerate, zero-volume polytope).

        Parameters
        ----------
        x : array_like, shape (n,)
            The point (finite).

        Returns
        -------
        Polytope
            The degenerate box [x, x] with vertex ``x``.
        """
        xv = as_vector(x, "x")
        return cls._box_of(xv, xv, vertices=freeze(xv[None, :].copy()))

    @classmethod
    def empty(cls, dim: int) -> Polytope:
        """Return the empty set of dimension ``dim``.

        Parameters
        ----------
        dim : int
            Ambient dimension n (>= 1).

        Returns
        -------
        Polytope
            A canonical empty set of R^dim.
        """
        if int(dim) != dim or dim < 1:
            raise InvalidInputError(f"`dim` must be an integer >= 1; got {dim!r}")
        P = cls.__new__(cls)
        P._init(*_canonical_empty(int(dim)))
        return P

    @classmethod
    def universe(cls, dim: int) -> Polytope:
        """Return R^dim (no constraints; unbounded).

        Parameters
        ----------
        dim : int
            Ambient dimension n (>= 1).

        Returns
        -------
        Polytope
            R^dim, with zero rows.
        """
        if int(dim) != dim or dim < 1:
            raise InvalidInputError(f"`dim` must be an integer >= 1; got {dim!r}")
        return cls._raw(np.zeros((0, int(dim))), np.zeros(0), bounded=False, minimal=True,
                        prepared=True)

    # ------------------------------------------------------------------ cheap properties
    @property
    def dim(self) -> int:
        """The ambient dimension n."""
        return int(self._A.shape[1])

    @property
    def A(self) -> NDArray[np.float64]:
        """The constraint normals (read-only, unit rows)."""
        return self._A

    @property
    def b(self) -> NDArray[np.float64]:
        """The right-hand sides (read-only)."""
        return self._b

    @property
    def n_constraints(self) -> int:
        """The number of rows of the current H-representation."""
        return int(self._A.shape[0])

    @property
    def has_vrep(self) -> bool:
        """Whether the vertices are already computed (no LP is run)."""
        return self._facts.vertices is not None

    @property
    def is_box(self) -> bool:
        """Whether the set was built as an axis-aligned box (closed-form support)."""
        return self._facts.box is not None

    @property
    def is_prepared(self) -> bool:
        """Whether support queries need no further set-level work (no LP to decide facts).

        True for the empty set, boxes, sets whose vertices or generators are known, and
        after :meth:`prepare`. Cheap: reads the facts record.
        """
        f = self._facts
        return bool(f.prepared or f.empty is True or f.box is not None
                    or f.vertices is not None or f.generators is not None)

    def prepare(self) -> Polytope:
        """Make the set ready for repeated support queries; return ``self`` (idempotent).

        Returns
        -------
        Polytope
            ``self`` (the same object, now :attr:`is_prepared`); the set is unchanged.

        Raises
        ------
        SolverError
            If an emptiness or boundedness LP fails (a failed vertex enumeration is not
            an error: the set then stays on the LP route).

        Notes
        -----
        Decides emptiness and boundedness once, then picks the support route: closed
        form for boxes; the LP-free vertex list (:func:`selftrig.sets._hv.vertices_small`)
        when it is provable; for compact sets of dimension <= ``PREPARE_VERTEX_MAX_DIM``
        with at most ``PREPARE_VERTEX_ROWS`` rows per dimension, one verified vertex
        enumeration (:meth:`vertices`), after which :meth:`support` is an exact max over
        the vertices (no LP; more exact than an LP, which carries HiGHS's 1e-7). Other
        sets keep one warm-started LP batch per :meth:`support` call (no HiGHS model is
        kept: it is not thread-safe and a prepared set may be shared). Cost: at most
        two LPs plus one vertex enumeration, paid once; a second call costs nothing.
        Use it for a set queried many times (a disturbance set W_k in eq. (6a), a
        target set tested by containment).
        """
        if self.is_prepared:
            return self
        if self._small_vertices() is None and not self.is_empty() and self.is_bounded():
            n, m = self.dim, self.n_constraints
            if n <= PREPARE_VERTEX_MAX_DIM and m <= PREPARE_VERTEX_ROWS * n:
                try:
                    self.vertices()
                except SolverError as exc:  # verified enumeration failed: LPs stay exact
                    _LOG.debug("prepare(): vertex enumeration failed (%s); LP support", exc)
        self._learn(prepared=True)
        return self

    def __repr__(self) -> str:
        V = self._facts.vertices
        v = "<not computed>" if V is None else f"{V.shape[0]} vertices"
        return f"Polytope(dim={self.dim}, hrep={self.n_constraints} rows, vrep={v})"

    # ------------------------------------------------------------------ LP-based queries
    def is_empty(self) -> bool:
        """Return whether the set is empty (one feasibility LP, cached).

        Notes
        -----
        A set is non-empty when HiGHS finds a point within its primal feasibility
        tolerance (1e-7); sets thinner than that may be reported non-empty.
        """
        if self._facts.empty is None:
            # one non-zero row (the constructor drops zero rows): a half-space, not empty
            self._learn(empty=self._A.shape[0] > 1
                        and lp_feasible_point(self._A, self._b) is None)
        return bool(self._facts.empty)

    def is_bounded(self) -> bool:
        """Return whether the set is bounded (the empty set is bounded).

        Notes
        -----
        Bounded iff the recession cone {d : A d <= 0} is {0}, i.e. rank A = n and some
        y > 0 has A'y = 0. Cost: one SVD and one LP.
        """
        if self._facts.bounded is None:
            if self.is_empty():
                self._learn(bounded=True)
            elif self.n_constraints < self.dim + 1 or np.linalg.matrix_rank(self._A) < self.dim:
                self._learn(bounded=False)
            else:
                self._learn(bounded=lp_has_positive_dual(self._A))
        return bool(self._facts.bounded)

    def _require_compact(self, what: str) -> None:
        if self.is_empty():
            raise EmptySetError(f"{what} requires a non-empty set; this polytope is empty")
        if not self.is_bounded():
            raise UnboundedSetError(f"{what} requires a bounded set; this polytope is unbounded")

    def support(self, directions: ArrayLike) -> Any:
        """Return the support function h(d) = max_{x in P} d'x for one or many directions.

        Parameters
        ----------
        directions : array_like, shape (n,) or (k, n)
            One direction, or one per row (need not be normalised).

        Returns
        -------
        float or ndarray of shape (k,)
            A float for one direction; ``+inf`` where the set is unbounded in that direction.

        Raises
        ------
        EmptySetError
            If the set is empty (the support function is -inf / undefined).

        Notes
        -----
        Closed form for boxes (``sum`` of ``d_i`` times the bound of matching sign), exact
        max over the generators when the vertices are known or, for small sets (at most
        ``SUPPORT_VERTEX_ROWS`` rows per dimension), obtainable without LP; otherwise one
        LP per direction. Serves the Pontryagin difference (6a) and the containment test
        (erratum 3).
        """
        D, single = as_points(directions, "directions", self.dim)
        h = self._support(D)
        return float(h[0]) if single else h

    def _support(self, D: NDArray[np.float64]) -> NDArray[np.float64]:
        f = self._facts
        if f.empty is True:
            raise EmptySetError("support function of an empty polytope is undefined")
        if f.box is not None:
            lo, hi = f.box
            return np.asarray(np.where(D > 0, D * hi, D * lo).sum(axis=1), dtype=np.float64)
        gens = f.generators if f.generators is not None else f.vertices
        if gens is None:
            # small sets: an LP-free vertex list (proven complete) costs less than one LP
            gens = self._small_vertices()
        if gens is not None and gens.shape[0] > 0:
            return support_of_vertices(gens, D)
        h, _ = lp_support(self._A, self._b, D)
        self._learn(empty=False)
        return h

    def contains(self, points: ArrayLike, tol: Tolerance | None = None) -> Any:
        """Return whether each point lies in the set (``A x <= b + feas (1 + |b|)``).

        Parameters
        ----------
        points : array_like, shape (n,) or (k, n)
            One point, or one per row.
        tol : Tolerance, optional
            Its ``feas`` is the slack allowed on every row;
            :data:`selftrig.tolerance.DEFAULT_TOL` (1e-6) when None.

        Returns
        -------
        bool or ndarray of bool, shape (k,)
            A bool for one point. The empty set contains no point.

        Notes
        -----
        Vectorised, no LP: O(k m n). Lenient by ``feas (1 + |b|)``: a verdict, never used to
        inflate a computed set.
        """
        X, single = as_points(points, "points", self.dim)
        t = resolve(tol)
        if self._facts.empty is True:
            out = np.zeros(X.shape[0], dtype=bool)
        else:
            out = np.all(self._b + t.slack(self._b) >= X @ self._A.T, axis=1)
        return bool(out[0]) if single else out

    def __contains__(self, x: object) -> bool:
        return bool(self.contains(np.asarray(x, dtype=np.float64)))

    def violation(self, points: ArrayLike) -> Any:
        """Return the largest constraint violation ``max_i (a_i'x - b_i)`` of each point.

        Negative values are margins (distance to the nearest facet for unit rows).

        Parameters
        ----------
        points : array_like, shape (n,) or (k, n)
            One point, or one per row.

        Returns
        -------
        float or ndarray of shape (k,)
            A float for one point; ``-inf`` when the set has no rows (R^n).
        """
        X, single = as_points(points, "points", self.dim)
        if self.n_constraints == 0:
            out = np.full(X.shape[0], -np.inf)
        else:
            out = (X @ self._A.T - self._b).max(axis=1)
        return float(out[0]) if single else out

    def chebyshev_ball(self) -> tuple[NDArray[np.float64], float]:
        """Return the centre and radius of the largest inscribed Euclidean ball.

        Notes
        -----
        One LP. The radius is 0 for lower-dimensional sets and ``inf`` when the set
        contains arbitrarily large balls. Raises EmptySetError for the empty set.
        """
        if self.n_constraints == 0:
            return np.zeros(self.dim), float("inf")
        if self._facts.empty is True:
            raise EmptySetError("the Chebyshev ball of an empty polytope is undefined")
        c, r = lp_chebyshev(self._A, self._b)
        self._learn(empty=False)
        return c, r

    def minimal(self, tol: Tolerance | None = None) -> Polytope:
        """Return the same set with every redundant row removed.

        Parameters
        ----------
        tol : Tolerance, optional
            Tolerance policy; :data:`selftrig.tolerance.DEFAULT_TOL` when None.

        Returns
        -------
        Polytope
            ``self`` if already minimal, else a new minimal representation of the same set.

        Notes
        -----
        Cost: 2n LPs (bounding box prefilter) plus one LP per remaining row. Compact
        2-D sets take an LP-free route instead: the angular sweep
        :func:`selftrig.sets._hv.polygon_of_halfplanes`, O(m log m), which also caches
        the vertices. Rows that are all ``+-e_i`` (a box, degenerate or not, also with
        other rows proven redundant on small sets), one row and two rows are minimal in
        closed form. An empty set returns :meth:`empty`.
        Direction: a removed row can enlarge the set by at most ``tol.abs (1 + |b_i|)``
        (1e-9 by default) along its normal.
        """
        f = self._facts
        if f.minimal:
            return self
        if self._A.shape[0] == 1:
            # one non-zero row: a half-space, minimal. Nothing learnt: this test is
            # cheaper than the record's constructor (2 of 3 us), and is_empty() and
            # is_bounded() decide a one-row set in closed form too
            return self
        t = resolve(tol)
        if self._A.shape[0] == 2 and self.dim > 1:
            return self._minimal_two_rows(t)
        if self.dim == 2 and f.empty is not True and f.bounded is not False and t.abs >= 1e-10:
            # LP-free: the angular sweep keeps exactly the rows that carry an edge and drops
            # rows implied within 1e-10 (1 + |b|) <= tol.abs (its own proof, no LP)
            poly = _hv.polygon_of_halfplanes(self._A, self._b)
            if poly is not None:
                V, rows = poly
                self._learn(empty=False, bounded=True, vertices=freeze(V))
                return Polytope._raw(self._A[rows], self._b[rows], unit_rows=True,
                                     empty=False, bounded=True, minimal=True,
                                     vertices=self._facts.vertices, generators=f.generators,
                                     box=f.box, prepared=f.prepared)
        boxed = self._minimal_box()  # after the 2-D sweep, which is faster on boxes
        if boxed is not None:
            return boxed
        return self._minimal_by_lp(t)

    @_hv.blas1
    def _minimal_by_lp(self, t: Tolerance) -> Polytope:
        """:meth:`minimal` by one LP per row (after the closed forms; the BLAS limit only
        here: the closed forms make no BLAS call worth limiting)."""
        f = self._facts
        red = remove_redundant(self._A, self._b, t)
        if red is None:
            return Polytope.empty(self.dim)
        # the same set: every fact but the rows carries over
        return Polytope._raw(*red, empty=False, minimal=True, bounded=f.bounded,
                             vertices=f.vertices, generators=f.generators, box=f.box,
                             prepared=f.prepared)

    def _minimal_two_rows(self, t: Tolerance) -> Polytope:
        """:meth:`minimal` of two rows, exactly: the same normal keeps the tighter row;
        otherwise, unless the normals are exactly opposite with ``b_1 + b_2 < 0`` (empty
        or, within HiGHS's feasibility tolerance, not: the LP route decides, as
        :meth:`is_empty` does), neither row implies the other (``a_1 x <= b_1`` follows
        from ``a_2 x <= b_2`` only for ``a_1 = λ a_2``, λ > 0: for unit rows, the same
        row), so both stay."""
        (a1, a2), (b1, b2) = self._A.tolist(), self._b.tolist()
        if a1 == a2:
            i = 0 if b1 <= b2 else 1
            return Polytope._raw(self._A[i:i + 1], self._b[i:i + 1], unit_rows=True,
                                 empty=False, bounded=False, minimal=True)
        if b1 + b2 < 0.0 and all(u == -v for u, v in zip(a1, a2, strict=True)):
            return self._minimal_by_lp(t)
        self._learn(minimal=True)
        return self

    def _minimal_box(self) -> Polytope | None:
        """:meth:`minimal` of a set whose rows are all ``+-e_i`` (a box), else ``None``."""
        f = self._facts
        box = (f.box if f.box is not None
               else _axis_box(self._A, self._b, empty_ok=True, others=True))
        if box is None:
            return None
        # rows +-e_i only: the tightest bound of each side, the same set; each of the 2n
        # rows is the only bound of its side, so none is redundant (also when a side is
        # degenerate, lo_i = hi_i)
        lo, hi = box
        if np.any(lo > hi):
            return Polytope.empty(self.dim)
        n = self.dim
        if self._A.shape[0] == 2 * n and f.box is not None:
            return self
        return Polytope._raw(np.vstack([np.eye(n), -np.eye(n)]), np.concatenate([hi, -lo]),
                             unit_rows=True, empty=False, bounded=True, minimal=True,
                             box=(freeze(np.array(lo)), freeze(np.array(hi))))

    def vertices(self, backend: VertexBackend = "auto",
                 tol: Tolerance | None = None) -> NDArray[np.float64]:
        """Return the vertices, shape (k, n) (computed once and cached).

        Parameters
        ----------
        backend : {"auto", "qhull", "cdd"}
            ``"auto"`` uses qhull and falls back to cdd (if installed) on failure, and
            caches the result; ``"qhull"``/``"cdd"`` always enumerate anew (no cache).
        tol : Tolerance, optional
            Tolerance policy of the enumeration; :data:`selftrig.tolerance.DEFAULT_TOL`
            when None. A given ``tol`` skips the LP-free closed forms (boxes, small sets);
            ``"auto"`` still returns vertices already cached.

        Returns
        -------
        ndarray, shape (k, n)
            The vertices (read-only); ``(0, n)`` for the empty set.

        Raises
        ------
        UnboundedSetError
            If the set is unbounded.

        Notes
        -----
        Requires a bounded set (UnboundedSetError otherwise); the empty set has no vertex.
        Degenerate sets are enumerated in intrinsic coordinates of their affine hull.
        The result is verified against the H-representation. Cost: exponential in n in the
        worst case; meant for plotting and low-dimensional checks.
        """
        if backend == "auto" and tol is None:
            cheap = self._cheap_vertices()
            if cheap is not None:
                return cheap
        elif self._facts.vertices is not None and backend == "auto":
            return self._facts.vertices
        # the BLAS thread limit only around the enumeration: the LP-free routes above are
        # pure Python in 2-D and limit themselves in n-D (``_hv._vertices_small_nd``)
        return self._enumerate(backend, tol)

    @_hv.blas1
    def _enumerate(self, backend: VertexBackend, tol: Tolerance | None
                   ) -> NDArray[np.float64]:
        """:meth:`vertices` by qhull or cdd (after the cached and LP-free routes)."""
        sc = _hv.qhull_scale(self._b)
        if sc != 1.0:
            # a set reaching beyond 2^64: the vertices of the set scaled by 1/sc (the same
            # rows, offsets divided exactly), scaled back; qhull fails or crashes there,
            # and HiGHS rejects the emptiness LP's bounds from 1e20
            V = freeze(np.ascontiguousarray(self._scaled_down(sc)._enumerate(backend, tol) * sc))
            if backend == "auto" and V.shape[0]:
                self._learn(vertices=V, empty=False, bounded=True)
            return V
        if self.is_empty():
            return freeze(np.zeros((0, self.dim)))
        if not self.is_bounded():
            raise UnboundedSetError("vertices() requires a bounded polytope; this one is unbounded")
        t = resolve(tol)
        if backend == "cdd":
            V = _hv.vertices_cdd(self._A, self._b, t)
        elif backend == "qhull":
            V = _hv.vertices_qhull(self._A, self._b, t)
        elif backend == "auto":
            try:
                V = _hv.vertices_qhull(self._A, self._b, t)
            except SolverError:
                if not _hv.have_cdd():
                    raise
                V = _hv.vertices_cdd(self._A, self._b, t)
        else:
            raise InvalidInputError(f"unknown vertex backend {backend!r}; use auto, qhull or cdd")
        V = freeze(np.ascontiguousarray(V))
        if backend == "auto":
            self._learn(vertices=V, empty=False, bounded=True)
        return V

    def _scaled_down(self, sc: float) -> Polytope:
        """The set divided by the power of two ``sc`` (same rows, ``b / sc``, exact)."""
        return Polytope._raw(self._A, self._b / sc, unit_rows=True)

    def _small_vertices(self) -> NDArray[np.float64] | None:
        """:meth:`_cheap_vertices`, tried only on small sets (``SUPPORT_VERTEX_ROWS`` per dim)."""
        f = self._facts
        if f.vertices is not None or f.box is not None:
            return self._cheap_vertices()
        if f.empty is True or self.n_constraints > SUPPORT_VERTEX_ROWS * self.dim:
            return None
        return self._cheap_vertices()

    def _cheap_vertices(self) -> NDArray[np.float64] | None:
        """The vertices if cached or obtainable without LP (cached then), else ``None``."""
        f = self._facts
        if f.vertices is not None:
            return f.vertices
        if f.empty is True or f.cheap_tried:
            return None
        fast = self._vertices_closed_form(DEFAULT_TOL)
        if fast is None:
            self._learn(cheap_tried=True)  # declined once: do not pay again on every support()
            return None
        if self._facts.vertices is not None:  # learnt on the way (a box given by its rows)
            return self._facts.vertices
        self._learn(vertices=freeze(np.ascontiguousarray(fast)), empty=False, bounded=True)
        return self._facts.vertices

    def _vertices_closed_form(self, t: Tolerance) -> NDArray[np.float64] | None:
        """Vertices without any LP when that is cheap and provable, else ``None``.

        Boxes: the 2^n corners (n <= 12; degenerate sides merged), also for a box given
        by its rows once the faster kernels decline (a degenerate or 4-D+ box). Small sets
        (n <= 6, few row subsets): the compiled kernels, then
        :func:`selftrig.sets._hv.vertices_small`, which returns a list only when it has
        proven it is the whole set. Saves the emptiness, boundedness and Chebyshev LPs
        (about 1 ms each of fixed cost) of the general route.
        """
        n = self.dim
        f = self._facts
        if f.box is not None and n <= 12:
            return _box_corners(*f.box)
        if n < 2 or f.empty is True or f.bounded is False:
            return None
        A, b = self._A, self._b
        m = A.shape[0]
        if n == 2 and m > 2:
            # vertices_small's 2-D branch, called directly (one call less per set)
            poly = _hv.polygon_of_halfplanes(A, b)
            if poly is not None:
                return poly[0]
            # the sweep declines flat sets: a box given by its rows (a point), else a
            # segment or point on the line of two opposite rows (the zoo's 2-D flat
            # members took the LP route's 20 LPs, 2-4 ms, for this)
            V = self._row_box_corners(others=True)
            return V if V is not None else _hv.flat_polygon_vertices(A, b)
        # vertices_small's compiled routes, called directly: its dispatch and BLAS
        # wrapper (neither kernel calls BLAS) were a third of the 3-D lines route on an
        # 8-row subtrahend; what they decline takes the rest of vertices_small
        if n >= 4:  # the basic kernel's proof is refused on boxes (non-simplex facets)
            V = self._row_box_corners() if n <= 12 else None
            if V is not None:
                return V
        # the edge walk around the origin: simple sets proven by the walk, degenerate ones
        # (tube sets, a hull's facets) by the pulled certificate. First, unless
        # a kernel is cheaper: the lines kernel up to PIVOT_AFTER_LINES rows in 3-D, the
        # basic solutions when they are few (a small subtrahend: 70 subsystems)
        walk_first = m > PIVOT_AFTER_LINES if n == 3 else math.comb(m, n) > BASIC_BEFORE_WALK
        if walk_first:
            V = _pivot_vertices(A, b, t)
            if V is not None:
                return V
        fast, V = _kernel_vertices(A, b, t)
        if V is not None:
            return V
        if not walk_first:
            V = _pivot_vertices(A, b, t)
            if V is not None:
                return V
        if fast and n == 3:
            # copies of a row with other offsets (only the tightest binds) make the lines
            # kernel decline (its guard against three possibly co-active parallel rows):
            # once more on the rows with bit-identical normals merged, exactly the same
            # set (the zoo's 3-D box with 12 redundant rows, benchmarks/bench_zoo.py:
            # 414 -> 94 us). Not from 4-D: there the basic kernel declines by its
            # subsystem count, which the merge rarely brings down, and the merge's 15 us
            # showed in the 4-D peer rows
            Am, bm = _hv.merge_identical_rows(A, b)
            if Am.shape[0] < m:
                V = _kernel_vertices(Am, bm, t)[1]
                if V is not None:
                    return V
        # a box with other rows, each proven redundant (the zoo's 5-D box with 12
        # redundant rows: the basic kernel declines its 26,334 subsystems)
        V = self._row_box_corners(others=True) if n <= 12 else None
        if V is not None:
            return V
        # the kernels make no qhull call (and decline huge sets: their error bounds are
        # absolute); the rest of vertices_small may, so a set reaching beyond 2^64 is
        # enumerated on its scaled copy (see _enumerate)
        sc = _hv.qhull_scale(b)
        if sc != 1.0:
            V = self._scaled_down(sc)._vertices_closed_form(t)
            return None if V is None else V * sc
        return _hv.vertices_small(A, b, t, fast_tried=fast)

    def _row_box_corners(self, others: bool = False) -> NDArray[np.float64] | None:
        """The corners of a box given by its rows (its box fact learnt), else ``None``;
        with ``others``, also of a box with other rows proven redundant (``_axis_box``)."""
        box = _axis_box(self._A, self._b, others=others)
        if box is None:
            return None
        lo, hi = freeze(box[0]), freeze(box[1])
        V = freeze(_box_corners(lo, hi))
        self._learn(box=(lo, hi), empty=False, bounded=True, vertices=V)
        return V

    def generators(self, tol: Tolerance | None = None
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return ``(vertices, rays)`` with ``P = conv(vertices) + cone(rays)``.

        Parameters
        ----------
        tol : Tolerance, optional
            Tolerance policy; :data:`selftrig.tolerance.DEFAULT_TOL` when None.

        Returns
        -------
        vertices : ndarray, shape (k, n)
            The vertices (the points of a minimal V-representation).
        rays : ndarray, shape (r, n)
            Unit extreme rays; ``(0, n)`` for bounded sets.

        Raises
        ------
        SolverError
            For an unbounded set when cdd is missing or fails.

        Notes
        -----
        Bounded sets: ``(self.vertices(), empty)``. Unbounded sets need the optional cdd
        backend (double description in floating point, result verified against the
        H-representation; SolverError if cdd is missing or fails). Lines are returned as
        pairs of opposite unit rays. The empty set gives two empty arrays.
        """
        n = self.dim
        if self.is_empty():
            return freeze(np.zeros((0, n))), freeze(np.zeros((0, n)))
        if self.is_bounded():
            return self.vertices(tol=tol), freeze(np.zeros((0, n)))
        if not _hv.have_cdd():
            raise SolverError("generators() of an unbounded set needs pycddlib "
                              "(pip install selftrig[cdd])", backend="cdd")
        V, R = _hv.generators_cdd(self._A, self._b, resolve(tol))
        return freeze(np.ascontiguousarray(V)), freeze(np.ascontiguousarray(R))

    def volume(self) -> float:
        """Return the n-dimensional volume (0 for lower-dimensional sets).

        Returns
        -------
        float
            The volume of the convex hull of the proven-complete vertex list, in floating
            point (a measurement, not a bound: relative error about 1e-9 at most).

        Raises
        ------
        EmptySetError, UnboundedSetError
            For an empty or unbounded set.
        SolverError
            When qhull fails on the vertices even after merging near-duplicate vertices
            and joggling (``backend="qhull"``).

        Notes
        -----
        Vertex enumeration plus a qhull hull of the centred vertices: for low dimensions
        (n <= 6 or so). Lists with near-duplicate vertices (1e-9 apart, seen on exact 4-D
        tubes) can make qhull's exact hull fail (a "dupridge" topology error): the vertices
        are then merged on a 1e-9 (1 + max |v|) grid and, failing that, joggled (qhull
        ``QJ``); either changes the volume by a relative ~1e-9 at most.
        """
        self._require_compact("volume()")
        V = self.vertices()
        if self.dim == 1:
            return float(V.max() - V.min())
        _, radius = self.chebyshev_ball()
        if radius <= _hv.FLAT_WIDTH or V.shape[0] <= self.dim:
            return 0.0
        return _hull_volume(np.asarray(V) - np.asarray(V).mean(axis=0))

    # ------------------------------------------------------------------ set relations
    def is_subset(self, other: Polytope, tol: Tolerance | None = None, *,
                  return_witness: bool = False) -> Any:
        """Return whether self is a subset of ``other`` (optionally with a witness point).

        Parameters
        ----------
        other : Polytope
            The candidate superset, of the same dimension.
        tol : Tolerance, optional
            Its ``feas`` is the slack allowed on each row of ``other``;
            :data:`selftrig.tolerance.DEFAULT_TOL` when None.
        return_witness : bool, default False
            Also return a point of self outside ``other``.

        Returns
        -------
        bool or (bool, ndarray or None)
            The verdict, or ``(verdict, witness)`` with ``return_witness``.

        Notes
        -----
        ``h_self(a_i) <= b_i + feas (1 + |b_i|)`` for every row of ``other``: one support
        evaluation per row of ``other``. The witness is a point of self outside ``other``
        (or ``None``).
        """
        self._check_dim(other, "other")
        t = resolve(tol)
        if self.is_empty():
            return (True, None) if return_witness else True
        if other.n_constraints == 0:
            return (True, None) if return_witness else True
        h = self._support(other.A)
        bad = h > other.b + t.slack(other.b)
        ok = not bool(bad.any())
        if not return_witness:
            return ok
        if ok:
            return True, None
        i = int(np.argmax(h - other.b))
        _, X = lp_support(self._A, self._b, other.A[i:i + 1], want_x=True)
        w = X[0] if np.all(np.isfinite(X[0])) else None
        return False, w

    def is_equivalent(self, other: Polytope, tol: Tolerance | None = None) -> bool:
        """Return whether the two sets are equal (both inclusions, up to the tolerance).

        Parameters
        ----------
        other : Polytope
            The set to compare with, of the same dimension.
        tol : Tolerance, optional
            Passed to both :meth:`is_subset` tests; :data:`selftrig.tolerance.DEFAULT_TOL`
            when None.

        Returns
        -------
        bool
            True when each set is a subset of the other (two empty sets are equal).
        """
        if self.is_empty() or other.is_empty():
            return self.is_empty() and other.is_empty()
        return bool(self.is_subset(other, tol) and other.is_subset(self, tol))

    # ------------------------------------------------------------------ operations
    def _check_dim(self, other: Polytope, name: str) -> None:
        if not isinstance(other, Polytope):
            raise InvalidInputError(f"`{name}` must be a Polytope; got {type(other).__name__}")
        if other.dim != self.dim:
            raise DimensionMismatchError(
                f"`{name}` has dimension {other.dim}; expected {self.dim}")

    def intersection(self, other: Polytope) -> Polytope:
        """Return self ∩ other (stacked rows; no LP; not minimal). Eq. (2b)/(6c).

        Parameters
        ----------
        other : Polytope
            A set of the same dimension.

        Returns
        -------
        Polytope
            The intersection (rows of self, then rows of other).
        """
        self._check_dim(other, "other")
        if self._facts.empty is True or other._facts.empty is True:
            return Polytope.empty(self.dim)
        bounded = True if self._facts.bounded is True or other._facts.bounded is True else None
        return Polytope._raw(np.vstack([self._A, other._A]),
                             np.concatenate([self._b, other._b]), unit_rows=True,
                             bounded=bounded)

    def __and__(self, other: Polytope) -> Polytope:
        return self.intersection(other)

    def translate(self, t: ArrayLike) -> Polytope:
        """Return self + t = {x + t : x in P} (exact, no LP).

        Parameters
        ----------
        t : array_like, shape (n,)
            The translation vector.

        Returns
        -------
        Polytope
            The translated set (cached vertices, generators and box translated too).
        """
        tv = as_vector(t, "t", size=self.dim)
        f = self._facts
        if f.empty is True:
            return self
        box = None if f.box is None else (freeze(f.box[0] + tv), freeze(f.box[1] + tv))
        return self._image(self._A, self._b + self._A @ tv, f.mapped(lambda X: X + tv, box))

    def _image(self, A: NDArray[np.float64], b: NDArray[np.float64], facts: _Facts
               ) -> Polytope:
        """A polytope with unit rows ``A`` (shared, read-only) and the given facts record."""
        P = Polytope.__new__(Polytope)
        P._init(A, b, facts)
        return P

    def scale(self, alpha: float) -> Polytope:
        """Return alpha P = {alpha x : x in P} (exact; alpha = 0 gives {0} for non-empty P).

        Parameters
        ----------
        alpha : float
            The scale factor (finite; negative values reflect through the origin).

        Returns
        -------
        Polytope
            The scaled set.
        """
        a = float(alpha)
        if not np.isfinite(a):
            raise InvalidInputError(f"`alpha` must be finite; got {alpha!r}")
        if self.is_empty():
            return self
        if a == 0.0:
            return Polytope.point(np.zeros(self.dim))
        if a < 0:
            return (-self).scale(-a)
        f = self._facts
        box = None if f.box is None else (freeze(f.box[0] * a), freeze(f.box[1] * a))
        return self._image(self._A, self._b * a, f.mapped(lambda X: X * a, box))

    def __neg__(self) -> Polytope:
        f = self._facts
        if f.empty is True:
            return self
        box = None if f.box is None else (freeze(-f.box[1]), freeze(-f.box[0]))
        return self._image(-self._A, self._b, f.mapped(lambda X: -X, box))

    def pontryagin_difference(self, other: Polytope) -> Polytope:
        """Return self ⊖ other = {x : x + w in self for all w in other} (eq. (6a), erratum 2).

        Notes
        -----
        Exact for any H-representation of self: ``A x <= b - h_other(A')``, one support
        evaluation of ``other`` per row of self. ``P ⊖ P = {point}``; a result may be empty
        (e.g. a disturbance larger than the target). ``other`` unbounded in a row
        direction makes the result empty. The supports come from the cheapest exact route
        (:meth:`_many_supports`): closed form for boxes and known vertices, LP duality on
        enumerated bases for subtrahends with few rows (no LP, each value proven), one
        cached vertex enumeration when self has many rows, else warm-started LPs. No
        emptiness LP: the support evaluation decides it.

        Parameters
        ----------
        other : Polytope
            The subtrahend (e.g. W_k), of the same dimension.

        Returns
        -------
        Polytope
            self ⊖ other, not minimal; R^n when ``other`` is empty.
        """
        self._check_dim(other, "other")
        # the BLAS limit pays only where OpenBLAS would thread: the subtrahend's own
        # enumeration (its size) or the product of self's rows with its vertices (at most
        # 2^n of a box), against OpenBLAS's threshold m n k >= 2^18; a 60-row 5-D set
        # minus a 6-row one paid 20 us for the limit on a 1,800-term product
        n = self.dim
        if other._A.size > _hv.BLAS_SMALL \
                or self._A.shape[0] * n * max(other._A.shape[0], 2 ** min(n, 12)) >= 2 ** 18:
            return self._difference_limited(other)
        # small operands run without the BLAS limit (as _hv.blas1 decides) and without
        # its generic wrapper (2.5 us against 0.8 for this test, warm)
        return self._difference(other)

    def _difference(self, other: Polytope) -> Polytope:
        """:meth:`pontryagin_difference` after the argument check."""
        f = self._facts
        if other._facts.empty is True:
            return Polytope.universe(self.dim)
        if f.empty is True or self._A.shape[0] == 0:
            # ∅ ⊖ Q = ∅ for non-empty Q, R^n ⊖ Q = R^n for any Q (also when Q is empty)
            if f.empty is True and other.is_empty():
                return Polytope.universe(self.dim)
            return self
        h = other._many_supports(self._A)
        if h is None:  # other is empty: every x qualifies
            return Polytope.universe(self.dim)
        hl = h.tolist()  # a Python scan of m floats costs less than np.isinf + any
        if math.inf in hl or -math.inf in hl:
            return Polytope.empty(self.dim)
        P = Polytope.__new__(Polytope)
        P._init(self._A, self._b - h, _BOUNDED if f.bounded is True else _FRESH)
        return P

    _difference_limited = _hv.blas1(_difference)

    def _many_supports(self, D: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """``h(d)`` for the rows of ``D`` by the cheapest exact route; ``None`` if empty.

        Routes, in order: the facts (box, known vertices or generators: exact max); the
        proven LP-free vertex list of small sets (:meth:`_small_vertices`) in 2-D or with
        more than ``BASIS_FIRST`` n-row bases; for few rows (at most ``BASIS_MAX`` bases),
        :func:`selftrig.sets._lp.bases_support` (LP duality per direction, no solver; the
        bases are cached on the set through :meth:`_learn`; undecided directions get an
        LP); else the LP-free vertex list; when there are many
        directions (at least ``max(8, m / 4)`` for m rows, measured: one vertex
        enumeration costs about as much as ``m / 4`` warm-started support LPs), one
        verified vertex enumeration, cached on the set through :meth:`_learn` (compact
        sets of dimension <= ``DIFF_VERTEX_MAX_DIM`` with at most ``PREPARE_VERTEX_ROWS``
        rows per dimension, not prepared); otherwise one warm-started LP batch. Each
        route is exact (the LP route to HiGHS's 1e-7).
        """
        f = self._facts
        if f.empty is True:
            return None
        if f.box is not None or f.vertices is not None or f.generators is not None:
            return self._support(D)
        m, n = self._A.shape
        bases = f.bases
        V = None
        # with the compiled kernels (3-D lines, basic solutions + radial proof) the
        # vertex list is the cheaper route in every dimension
        if bases is None and (n == 2 or _lines3.HAVE_KERNEL or basis_count(m, n) > BASIS_FIRST):
            # the 2-D sweep and, beyond BASIS_FIRST bases, cdd with its completeness proof
            # cost less than the batched basis solves (measured, vertex list vs bases:
            # 0.11 vs 0.28 ms for 6 rows in 2-D; in 3-D 1.1 vs 1.0 ms at 8 rows = 56
            # bases, 1.3 vs 2.1 ms at 16 rows = 560 bases); _small_vertices inlined (no
            # vertex, box or emptiness decided here)
            V = None if m > SUPPORT_VERTEX_ROWS * n else self._cheap_vertices()
            if V is not None:
                # support_of_vertices' product without its argument conversions (the
                # reduce is ndarray.max's, called directly: 6 -> 4 us beside cdd)
                return np.maximum.reduce(D @ V.T, axis=1)
        count = basis_count(m, n)
        if bases is None and count <= BASIS_MAX:
            bases = feasible_bases(self._A, self._b)
            if bases is not None:  # a primal-feasible basic point: non-empty
                bases = (freeze(bases[0]), freeze(bases[1]), freeze(bases[2]),
                         freeze(bases[3]))
                self._learn(bases=bases, empty=False)
        got = None if bases is None else bases_support(bases, D)
        if got is not None:
            h, ok = got
            if not ok.all():
                todo = np.flatnonzero(~ok)
                h[todo], _ = lp_support(self._A, self._b, D[todo])
            return h
        if V is None and (n != 2 and count <= BASIS_FIRST):
            V = self._small_vertices()
        if V is None and not f.prepared and n <= DIFF_VERTEX_MAX_DIM \
                and m <= PREPARE_VERTEX_ROWS * n and D.shape[0] >= max(8, m // 4):
            try:
                if not self.is_empty() and self.is_bounded():
                    V = self.vertices()
            except SolverError as exc:  # a failed enumeration: the LPs below stay exact
                _LOG.debug("support route: vertex enumeration failed (%s); LPs", exc)
        if self._facts.empty is True:
            return None
        if V is not None and V.shape[0] > 0:
            return support_of_vertices(V, D)
        try:
            h, _ = lp_support(self._A, self._b, D)
        except EmptySetError:
            self._learn(empty=True)
            return None
        self._learn(empty=False)
        return h

    def __sub__(self, other: object) -> Polytope:
        if isinstance(other, Polytope):
            raise TypeError(
                "`P - Q` is ambiguous for sets; use P.pontryagin_difference(Q) for the "
                "Minkowski (Pontryagin) difference or P + (-Q) for the Minkowski sum with -Q")
        return self.translate(-as_vector(other, "t", size=self.dim))  # type: ignore[arg-type]

    def minkowski_sum(self, other: Polytope) -> Polytope:
        """Return self ⊕ other = {x + y}.

        Notes
        -----
        Bounded operands: sum of the vertex sets and one convex hull (exact; cost grows
        with the product of the vertex counts, so meant for low dimensions). Vertices
        already known, of a box, or of a small set enumerated without LP
        (:func:`selftrig.sets._hv.vertices_small`) skip the emptiness and boundedness LPs,
        so the sum costs about one hull of the pairwise sums; in 2-D no hull at all: the
        operands' rows with summed supports, proven by the angular sweep and a bisector
        check per vertex (:func:`selftrig.sets._hv.polygon_sum`; the hull route when it
        declines). Either way every row is a supporting half-space of the sum with its
        offset rounded outward (the result contains the sum), and the rows are the
        facets (minimal). A single-point summand is a translation (the other operand's
        rows). Unbounded operands: lift to {(x, y) : y in self, x - y in other} and eliminate y by
        Fourier-Motzkin (exact). For support values only, prefer summing supports:
        h_{P⊕Q} = h_P + h_Q costs no set construction.

        Parameters
        ----------
        other : Polytope
            The second summand, of the same dimension.

        Returns
        -------
        Polytope
            self ⊕ other (empty if either operand is empty).
        """
        if self._A.size > _hv.BLAS_SMALL or (isinstance(other, Polytope)
                                             and other._A.size > _hv.BLAS_SMALL):
            return self._sum_limited(other)
        # small operands run without the BLAS limit (as _hv.blas1 decides) and without
        # its generic wrapper
        return self._sum(other)

    def _sum(self, other: Polytope) -> Polytope:
        """:meth:`minkowski_sum` (its body; the BLAS limit is the caller's choice)."""
        self._check_dim(other, "other")
        if self._facts.empty is True or other._facts.empty is True:
            return Polytope.empty(self.dim)
        # known or LP-free vertices first: the emptiness/boundedness LPs below are the
        # fixed cost that made small sums 15x slower than a plain vertex route
        V1, V2 = self._cheap_vertices(), other._cheap_vertices()
        if V1 is None or V2 is None:
            if self.is_empty() or other.is_empty():
                return Polytope.empty(self.dim)
            if self.is_bounded() and other.is_bounded():
                V1, V2 = self.vertices(), other.vertices()
        if V1 is not None and V2 is not None:
            # a singleton summand is a translation (exact, keeps the other's rows)
            if V1.shape[0] == 1:
                return other.translate(V1[0])
            if V2.shape[0] == 1:
                return self.translate(V2[0])
            # 2-D: edge merging, the stacked rows with summed supports proven by the
            # angular sweep (0.5x the hull route at 12 x 6 points); 3-D: facets from the
            # operands' facets and edge pairs (compiled; 0.2 of one qhull call of the 72
            # sums); neither builds a hull of the k1 k2 sums
            got = _hv.polygon_sum(self._A, V1, other._A, V2) if self.dim == 2 else \
                _sum3.sum_3d_fast(self._A, V1, other._A, V2) if self.dim == 3 else None
            if got is not None:
                G, g, W = got
                return Polytope._raw(G, g, unit_rows=True, empty=False, bounded=True,
                                     minimal=True, vertices=freeze(W))
            # one hull of the pairwise sums
            return Polytope._hull((V1[:, None, :] + V2[None, :, :]).reshape(-1, self.dim))
        n = self.dim
        # variables (x, y): A_self y <= b_self, A_other (x - y) <= b_other
        A_lift = np.vstack([np.hstack([np.zeros((self.n_constraints, n)), self._A]),
                            np.hstack([other._A, -other._A])])
        b_lift = np.concatenate([self._b, other._b])
        return Polytope._raw(A_lift, b_lift).eliminate(range(n, 2 * n))

    _sum_limited = _hv.blas1(_sum)

    def __add__(self, other: object) -> Polytope:
        if isinstance(other, Polytope):
            return self.minkowski_sum(other)
        return self.translate(other)  # type: ignore[arg-type]

    def __radd__(self, other: object) -> Polytope:
        return self.__add__(other)

    def linear_image(self, M: ArrayLike) -> Polytope:
        """Return M P = {M x : x in P} for any matrix M of shape (p, n).

        Notes
        -----
        Invertible square M (condition number below 1e10): the exact H-form
        {y : A M^{-1} y <= b} (one solve, no LP: it is the image whether P is empty or
        not, and emptiness, boundedness, minimality and cached vertices carry over).
        Otherwise, bounded P: the hull of the mapped vertices (exact; handles the
        lower-dimensional images of singular M). Unbounded P: lift to
        {(y, x) : y = M x, A x <= b} and eliminate x by Fourier-Motzkin (exact).

        Parameters
        ----------
        M : array_like, shape (p, n)
            The linear map.

        Returns
        -------
        Polytope
            The image, a subset of R^p.
        """
        if self._A.size > _hv.BLAS_SMALL or (isinstance(M, np.ndarray)
                                             and M.size > _hv.BLAS_SMALL):
            return self._image_limited(M)
        # small operands run without the BLAS limit (as _hv.blas1 decides) and without
        # its generic wrapper
        return self._linear_image(M)

    def _linear_image(self, M: ArrayLike) -> Polytope:
        """:meth:`linear_image` (its body; the BLAS limit is the caller's choice)."""
        Mm = as_matrix(M, "M", cols=self.dim)
        p = Mm.shape[0]
        f = self._facts
        if f.empty is True:
            return Polytope.empty(p)
        if p == self.dim and _cond_below(Mm, 1e10):
            # {y : A M^{-1} y <= b} is the image of any H-set, empty or not: no LP, and
            # every fact (emptiness, boundedness, minimality, vertices) maps with it
            g = f.mapped(lambda X: X @ Mm.T, None)
            A_img = np.asarray(np.linalg.solve(Mm.T, self._A.T).T, dtype=np.float64)
            return Polytope._raw(A_img, self._b, empty=g.empty, bounded=g.bounded,
                                 minimal=g.minimal, vertices=g.vertices,
                                 generators=g.generators, prepared=g.prepared)
        V = self._cheap_vertices()
        if V is not None:  # no emptiness / boundedness LPs
            return Polytope._hull(V @ Mm.T)
        if self.is_empty():
            return Polytope.empty(p)
        if self.is_bounded():
            return Polytope._hull(self.vertices() @ Mm.T)
        n = self.dim
        A_lift = np.vstack([np.hstack([np.eye(p), -Mm]), np.hstack([-np.eye(p), Mm]),
                            np.hstack([np.zeros((self.n_constraints, p)), self._A])])
        b_lift = np.concatenate([np.zeros(2 * p), self._b])
        return Polytope._raw(A_lift, b_lift).eliminate(range(p, p + n))

    _image_limited = _hv.blas1(_linear_image)

    def __rmatmul__(self, M: ArrayLike) -> Polytope:
        return self.linear_image(M)

    def __matmul__(self, other: object) -> Polytope:
        raise TypeError("`P @ M` is not defined; use M @ P (image) or P.preimage(M)")

    def preimage(self, M: ArrayLike, t: ArrayLike | None = None) -> Polytope:
        """Return {x : M x + t in P} for any matrix M of shape (n, q) (eq. (6b): A_k^{-1}).

        Notes
        -----
        Constraint substitution ``A M x <= b - A t``: exact, no LP, no inversion, so it
        works for singular and non-square M. The result may be unbounded (e.g. when M has
        a non-trivial kernel) and is not minimal.

        Parameters
        ----------
        M : array_like, shape (n, q)
            The linear map (e.g. the system matrix A_k).
        t : array_like, shape (n,), optional
            An offset (e.g. B_k u for a fixed input); zero when None.

        Returns
        -------
        Polytope
            The pre-image, a subset of R^q.
        """
        Mm = as_matrix(M, "M", rows=self.dim)
        if self._facts.empty is True:
            return Polytope.empty(Mm.shape[1])
        b = self._b.copy()
        if t is not None:
            b = b - self._A @ as_vector(t, "t", size=self.dim)
        return Polytope._raw(self._A @ Mm, b)

    @_hv.blas1
    def eliminate(self, dims: Sequence[int] | range, tol: Tolerance | None = None,
                  method: ProjectionMethod = "auto", *,
                  row_limit: int = DEFAULT_ROW_LIMIT) -> Polytope:
        """Return the projection that removes the coordinates ``dims`` (exact).

        Parameters
        ----------
        dims : sequence of int
            Coordinates to eliminate.
        tol : Tolerance, optional
            Tolerance policy of the redundancy tests; :data:`selftrig.tolerance.DEFAULT_TOL`
            when None.
        method : {"auto", "adjacency", "fourier-motzkin", "vertices"}
            ``"fourier-motzkin"``: FM with redundancy removal after each eliminated variable
            (works for unbounded sets). ``"adjacency"``: FM restricted to pairs of adjacent
            facets, decided from one vertex enumeration of the set
            (:func:`selftrig.sets._projection.adjacency_eliminate`; compact full-dimensional
            sets; falls back to FM otherwise). ``"vertices"``: projection of the vertices
            and one convex hull (bounded sets only; for cross-checks). ``"auto"`` (default):
            adjacency for compact sets of dimension <= 10, else FM (rule and measurements
            in ``benchmarks/bench_projection.py``); a set whose vertices are already known
            (at most ``VERTEX_PROJECTION_MAX``) is projected through them (one hull, no
            LP: 10-100x cheaper on small sets, ``benchmarks/bench_peers.py``).
        row_limit : int
            Largest FM intermediate system; above it :class:`ProjectionTooLargeError`
            (raised instead of exhausting memory).

        Returns
        -------
        Polytope
            The projection onto the remaining coordinates, in increasing order.

        Raises
        ------
        InvalidInputError
            If ``dims`` is out of range, covers every coordinate, or ``method`` is unknown.
        ProjectionTooLargeError
            If a Fourier-Motzkin intermediate system exceeds ``row_limit`` rows.

        Notes
        -----
        Serves eq. (6b): the ``⊕ (-B_k U_k)`` step eliminates the input coordinates.
        Every method is exact; direction: only rows implied up to ``tol.abs (1 + |b_i|)``
        (1e-9 by default) are ever dropped, so the result can exceed the exact projection
        by at most that much along a normal, and never loses a facet because of a
        numerically borderline decision (those rows are kept or LP-tested). The result is
        not guaranteed minimal for "adjacency" (numerically tiny facets are kept); call
        :meth:`minimal`.
        """
        drop = sorted({int(d) for d in dims})
        if any(d < 0 or d >= self.dim for d in drop):
            raise InvalidInputError(f"`dims` must be in [0, {self.dim}); got {list(dims)}")
        keep = [j for j in range(self.dim) if j not in drop]
        if not keep:
            raise InvalidInputError("cannot eliminate every coordinate")
        if method not in ("auto", "adjacency", "fourier-motzkin", "vertices"):
            raise InvalidInputError(
                f"unknown projection method {method!r}; use auto, adjacency, "
                f"fourier-motzkin or vertices")
        if not drop:
            return self
        if self.is_empty():
            return Polytope.empty(len(keep))
        if method == "vertices":
            return Polytope.from_vertices(self.vertices()[:, keep])
        V = self._facts.vertices
        if method == "auto" and V is not None and 0 < V.shape[0] <= VERTEX_PROJECTION_MAX:
            # known vertices: one hull of the projected points (exact) instead of FM's LPs
            return Polytope.from_vertices(V[:, keep])
        t = resolve(tol)
        cur = self.minimal(t)
        if cur.is_empty():
            return Polytope.empty(len(keep))
        bounded = cur.is_bounded()
        red: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        minimal = True
        use_adjacency = method == "adjacency" or (
            method == "auto" and AUTO_FM_MAX_DIM < self.dim <= 10)
        if bounded and use_adjacency:
            red = adjacency_eliminate(np.array(cur.A), np.array(cur.b), drop, t)
            if red is not None and not _projection_probe_ok(cur, keep, *red):
                _LOG.warning("adjacency projection failed its support probe (a vertex "
                             "enumeration missed a facet); recomputing by Fourier-Motzkin")
                red = None
            minimal = False
        if red is None:
            minimal = True
            red = fm_eliminate(np.array(cur.A), np.array(cur.b), drop, t,
                               row_limit=row_limit, bounded=bounded)
            if red is None:
                return Polytope.empty(len(keep))
        return Polytope._raw(*red, minimal=minimal, empty=False,
                             bounded=True if bounded else None)

    def project(self, dims: Sequence[int], tol: Tolerance | None = None,
                method: ProjectionMethod = "auto") -> Polytope:
        """Return the projection onto the coordinates ``dims`` (in increasing order).

        Parameters
        ----------
        dims : sequence of int
            Coordinates to keep.
        tol : Tolerance, optional
            Passed to :meth:`eliminate`.
        method : {"auto", "adjacency", "fourier-motzkin", "vertices"}
            Projection method, see :meth:`eliminate`.

        Returns
        -------
        Polytope
            The projection (exact), a subset of R^len(dims).
        """
        keep = sorted({int(d) for d in dims})
        return self.eliminate([j for j in range(self.dim) if j not in keep], tol, method)

    def cartesian(self, other: Polytope) -> Polytope:
        """Return self × other = {(x, y) : x in self, y in other} (no LP).

        Parameters
        ----------
        other : Polytope
            The second factor (any dimension).

        Returns
        -------
        Polytope
            The product, of dimension ``self.dim + other.dim`` (block-diagonal rows).
        """
        if not isinstance(other, Polytope):
            raise InvalidInputError(f"`other` must be a Polytope; got {type(other).__name__}")
        f, g = self._facts, other._facts
        if f.empty is True or g.empty is True:
            return Polytope.empty(self.dim + other.dim)
        A = np.block([[self._A, np.zeros((self.n_constraints, other.dim))],
                      [np.zeros((other.n_constraints, self.dim)), other._A]])
        facts: dict[str, Any] = {}
        if f.empty is False and g.empty is False:
            facts["empty"] = False
        if f.bounded is True and g.bounded is True:
            facts["bounded"] = True
        if f.box is not None and g.box is not None:
            facts["box"] = (freeze(np.concatenate([f.box[0], g.box[0]])),
                            freeze(np.concatenate([f.box[1], g.box[1]])))
        return Polytope._raw(A, np.concatenate([self._b, other._b]), unit_rows=True, **facts)

    def __bool__(self) -> bool:
        raise TypeError("the truth value of a Polytope is ambiguous; use is_empty()")

    def __eq__(self, other: object) -> bool:
        return self is other

    def __hash__(self) -> int:
        return id(self)
