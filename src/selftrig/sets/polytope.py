"""The immutable polyhedron type {x : A x <= b} (H-representation first, V lazily)."""

from __future__ import annotations

import logging
from collections.abc import Sequence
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
from selftrig.sets import _hv
from selftrig.sets._lp import lp_chebyshev, lp_feasible_point, lp_has_positive_dual, lp_support
from selftrig.sets._projection import DEFAULT_ROW_LIMIT, adjacency_eliminate, fm_eliminate
from selftrig.sets._redundancy import normalise_rows, remove_redundant
from selftrig.tolerance import Tolerance, resolve

__all__ = ["AUTO_FM_MAX_DIM", "Polytope", "support_of_vertices"]

_LOG = logging.getLogger(__name__)

VertexBackend = Literal["auto", "qhull", "cdd"]
ProjectionMethod = Literal["auto", "adjacency", "fourier-motzkin", "vertices"]


def support_of_vertices(V: ArrayLike, directions: ArrayLike) -> NDArray[np.float64]:
    """Return ``max_i d'v_i`` for each direction (support function of conv(V)).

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


class Polytope:
    """A convex polyhedron {x in R^n : A x <= b}, immutable.

    Parameters
    ----------
    A : array_like, shape (m, n)
        Constraint normals; rows are normalised to unit 2-norm on construction.
    b : array_like, shape (m,)
        Right-hand sides.

    Notes
    -----
    The H-representation is primary and every operation the paper needs (Lemma 4.1:
    Pontryagin difference, pre-image, projection of the input coordinates, intersection)
    works on it directly. Vertices are computed on first use and cached. The set may be
    empty, unbounded (pre-images under singular maps) or lower-dimensional (points,
    segments): every operation handles those cases or raises a typed error.
    Properties are cheap; anything that solves an LP is a method.
    """

    __slots__ = ("_A", "_b", "_bounded", "_box", "_cheap_tried", "_empty", "_generators",
                 "_minimal", "_vertices")
    __array_ufunc__ = None  # so that ``M @ P`` with an ndarray M calls __rmatmul__

    def __init__(self, A: ArrayLike, b: ArrayLike, *, tol: Tolerance | None = None) -> None:
        t = resolve(tol)
        Am = np.array(A, dtype=np.float64)
        if Am.ndim != 2 or Am.shape[1] < 1:
            raise DimensionMismatchError(
                f"`A` must be a 2-D array of shape (m, n) with n >= 1; got shape {Am.shape}")
        Am = as_matrix(Am, "A")
        bv = as_vector(b, "b", size=Am.shape[0]) if Am.shape[0] else np.zeros(0)
        An, bn, trivially_empty = normalise_rows(Am, bv, t)
        self._A = freeze(An)
        self._b = freeze(bn)
        self._empty: bool | None = True if trivially_empty else (False if An.shape[0] == 0
                                                                  else None)
        self._bounded: bool | None = None
        self._minimal = False
        self._vertices: NDArray[np.float64] | None = None
        self._generators: NDArray[np.float64] | None = None
        self._box: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        if trivially_empty:
            self._set_canonical_empty(Am.shape[1])

    # ------------------------------------------------------------------ constructors
    def _set_canonical_empty(self, n: int) -> None:
        A = np.zeros((2, n))
        A[0, 0], A[1, 0] = 1.0, -1.0
        self._A = freeze(A)
        self._b = freeze(np.array([-1.0, -1.0]))
        self._empty = True
        self._bounded = True
        self._minimal = True
        self._vertices = freeze(np.zeros((0, n)))

    @classmethod
    def _raw(cls, A: NDArray[np.float64], b: NDArray[np.float64], *,
             unit_rows: bool = False) -> Polytope:
        """Build from already validated arrays (internal; normalises rows unless unit_rows)."""
        P = cls.__new__(cls)
        if unit_rows:  # rows known to be unit and non-zero (hull facets)
            An, bn, trivially_empty = A, b, False
        else:
            An, bn, trivially_empty = normalise_rows(A, b, resolve(None))
        P._A = freeze(np.ascontiguousarray(An))
        P._b = freeze(np.ascontiguousarray(bn))
        P._empty = True if trivially_empty else (False if An.shape[0] == 0 else None)
        P._bounded = None
        P._minimal = False
        P._vertices = None
        P._generators = None
        P._box = None
        if trivially_empty:
            P._set_canonical_empty(A.shape[1])
        return P

    @classmethod
    @_hv.blas1
    def from_vertices(cls, V: ArrayLike, *, tol: Tolerance | None = None) -> Polytope:
        """Return conv(V) for points V of shape (k, n).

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
        A, b, ext = _hv.hrep_of_points(Vm, resolve(tol))
        P = cls._raw(A, b, unit_rows=True)
        P._empty = False
        P._bounded = True
        P._minimal = True
        P._vertices = freeze(ext.copy())
        P._generators = freeze(ext.copy())
        return P

    @classmethod
    def box(cls, lower: ArrayLike, upper: ArrayLike) -> Polytope:
        """Return the box {x : lower <= x <= upper} (degenerate when lower_i = upper_i)."""
        lo = as_vector(lower, "lower")
        hi = as_vector(upper, "upper", size=lo.size)
        if np.any(lo > hi):
            i = int(np.argmax(lo > hi))
            raise InvalidInputError(
                f"`lower` must be <= `upper`; got lower[{i}] = {lo[i]} > upper[{i}] = {hi[i]}")
        n = lo.size
        P = cls._raw(np.vstack([np.eye(n), -np.eye(n)]), np.concatenate([hi, -lo]))
        P._empty = False
        P._bounded = True
        P._minimal = bool(np.all(hi > lo))
        P._box = (freeze(lo.copy()), freeze(hi.copy()))
        return P

    @classmethod
    def point(cls, x: ArrayLike) -> Polytope:
        """Return the singleton {x} (a degenerate, zero-volume polytope)."""
        xv = as_vector(x, "x")
        P = cls.box(xv, xv)
        P._vertices = freeze(xv[None, :].copy())
        P._generators = P._vertices
        return P

    @classmethod
    def empty(cls, dim: int) -> Polytope:
        """Return the empty set of dimension ``dim``."""
        if int(dim) != dim or dim < 1:
            raise InvalidInputError(f"`dim` must be an integer >= 1; got {dim!r}")
        P = cls.__new__(cls)
        P._generators = None
        P._box = None
        P._set_canonical_empty(int(dim))
        return P

    @classmethod
    def universe(cls, dim: int) -> Polytope:
        """Return R^dim (no constraints; unbounded)."""
        if int(dim) != dim or dim < 1:
            raise InvalidInputError(f"`dim` must be an integer >= 1; got {dim!r}")
        P = cls._raw(np.zeros((0, int(dim))), np.zeros(0))
        P._bounded = dim == 0
        P._minimal = True
        return P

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
        return self._vertices is not None

    @property
    def is_box(self) -> bool:
        """Whether the set was built as an axis-aligned box (closed-form support)."""
        return self._box is not None

    def __repr__(self) -> str:
        v = "<not computed>" if self._vertices is None else f"{self._vertices.shape[0]} vertices"
        return f"Polytope(dim={self.dim}, hrep={self.n_constraints} rows, vrep={v})"

    # ------------------------------------------------------------------ LP-based queries
    def is_empty(self) -> bool:
        """Return whether the set is empty (one feasibility LP, cached).

        Notes
        -----
        A set is non-empty when HiGHS finds a point within its primal feasibility
        tolerance (1e-7); sets thinner than that may be reported non-empty.
        """
        if self._empty is None:
            self._empty = lp_feasible_point(self._A, self._b) is None
        return self._empty

    def is_bounded(self) -> bool:
        """Return whether the set is bounded (the empty set is bounded).

        Notes
        -----
        Bounded iff the recession cone {d : A d <= 0} is {0}, i.e. rank A = n and some
        y > 0 has A'y = 0. Cost: one SVD and one LP.
        """
        if self._bounded is None:
            if self.is_empty():
                self._bounded = True
            elif self.n_constraints < self.dim + 1 or np.linalg.matrix_rank(self._A) < self.dim:
                self._bounded = False
            else:
                self._bounded = lp_has_positive_dual(self._A)
        return self._bounded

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

        Returns
        -------
        float or ndarray of shape (k,)
            ``+inf`` where the set is unbounded in that direction.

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
        if self._empty is True:
            raise EmptySetError("support function of an empty polytope is undefined")
        if self._box is not None:
            lo, hi = self._box
            return np.asarray(np.where(D > 0, D * hi, D * lo).sum(axis=1), dtype=np.float64)
        gens = self._generators if self._generators is not None else self._vertices
        if gens is None:
            # small sets: an LP-free vertex list (proven complete) costs less than one LP
            gens = self._small_vertices()
        if gens is not None and gens.shape[0] > 0:
            return support_of_vertices(gens, D)
        h, _ = lp_support(self._A, self._b, D)
        self._empty = False
        return h

    def contains(self, points: ArrayLike, tol: Tolerance | None = None) -> Any:
        """Return whether each point lies in the set (``A x <= b + feas (1 + |b|)``).

        Parameters
        ----------
        points : array_like, shape (n,) or (k, n)

        Returns
        -------
        bool or ndarray of bool, shape (k,)

        Notes
        -----
        Vectorised, no LP: O(k m n).
        """
        X, single = as_points(points, "points", self.dim)
        t = resolve(tol)
        if self._empty is True:
            out = np.zeros(X.shape[0], dtype=bool)
        else:
            out = np.all(self._b + t.slack(self._b) >= X @ self._A.T, axis=1)
        return bool(out[0]) if single else out

    def __contains__(self, x: object) -> bool:
        return bool(self.contains(np.asarray(x, dtype=np.float64)))

    def violation(self, points: ArrayLike) -> Any:
        """Return the largest constraint violation ``max_i (a_i'x - b_i)`` of each point.

        Negative values are margins (distance to the nearest facet for unit rows).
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
        if self._empty is True:
            raise EmptySetError("the Chebyshev ball of an empty polytope is undefined")
        c, r = lp_chebyshev(self._A, self._b)
        self._empty = False
        return c, r

    @_hv.blas1
    def minimal(self, tol: Tolerance | None = None) -> Polytope:
        """Return the same set with every redundant row removed.

        Notes
        -----
        Cost: 2n LPs (bounding box prefilter) plus one LP per remaining row. An empty set
        returns :meth:`empty`. Direction: a removed row can enlarge the set by at most
        ``tol.abs (1 + |b_i|)`` (1e-9 by default) along its normal.
        """
        if self._minimal:
            return self
        red = remove_redundant(self._A, self._b, resolve(tol))
        if red is None:
            return Polytope.empty(self.dim)
        P = Polytope._raw(*red)
        P._empty = False
        P._minimal = True
        P._bounded = self._bounded
        P._vertices = self._vertices
        P._generators = self._generators
        P._box = self._box
        return P

    @_hv.blas1
    def vertices(self, backend: VertexBackend = "auto",
                 tol: Tolerance | None = None) -> NDArray[np.float64]:
        """Return the vertices, shape (k, n) (computed once and cached).

        Parameters
        ----------
        backend : {"auto", "qhull", "cdd"}
            ``"auto"`` uses qhull and falls back to cdd (if installed) on failure.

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
        elif self._vertices is not None and backend == "auto":
            return self._vertices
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
            self._vertices = V
        return V

    def _small_vertices(self) -> NDArray[np.float64] | None:
        """:meth:`_cheap_vertices`, tried only on small sets (``SUPPORT_VERTEX_ROWS`` per dim)."""
        if self._vertices is not None or self._box is not None:
            return self._cheap_vertices()
        if self._empty is True or self.n_constraints > SUPPORT_VERTEX_ROWS * self.dim:
            return None
        return self._cheap_vertices()

    def _cheap_vertices(self) -> NDArray[np.float64] | None:
        """The vertices if cached or obtainable without LP (cached then), else ``None``."""
        if self._vertices is not None:
            return self._vertices
        if self._empty is True or getattr(self, "_cheap_tried", False):
            return None
        fast = self._vertices_closed_form(resolve(None))
        if fast is None:
            self._cheap_tried = True  # declined once: do not pay again on every support()
            return None
        self._vertices = freeze(np.ascontiguousarray(fast))
        self._empty, self._bounded = False, True
        return self._vertices

    def _vertices_closed_form(self, t: Tolerance) -> NDArray[np.float64] | None:
        """Vertices without any LP when that is cheap and provable, else ``None``.

        Boxes: the 2^n corners (n <= 12; degenerate sides merged). Small sets (n <= 6, few
        row subsets): :func:`selftrig.sets._hv.vertices_small`, which returns a list only
        when it has proven it is the whole set. Saves the emptiness, boundedness and
        Chebyshev LPs (about 1 ms each of fixed cost) of the general route.
        """
        n = self.dim
        if self._box is not None and n <= 12:
            lo, hi = self._box
            bits = ((np.arange(2 ** n)[:, None] >> np.arange(n)[None, :]) & 1).astype(bool)
            C = np.where(bits, hi, lo)
            return C if np.all(hi > lo) else np.unique(C, axis=0)
        if n >= 2 and self._empty is not True and self._bounded is not False:
            return _hv.vertices_small(self._A, self._b, t)
        return None

    def generators(self, tol: Tolerance | None = None
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return ``(vertices, rays)`` with ``P = conv(vertices) + cone(rays)``.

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

        Notes
        -----
        Vertex enumeration plus a qhull hull: for low dimensions (n <= 6 or so).
        """
        self._require_compact("volume()")
        V = self.vertices()
        if self.dim == 1:
            return float(V.max() - V.min())
        _, radius = self.chebyshev_ball()
        if radius <= _hv.FLAT_WIDTH or V.shape[0] <= self.dim:
            return 0.0
        from scipy.spatial import ConvexHull
        return float(ConvexHull(V).volume)

    # ------------------------------------------------------------------ set relations
    def is_subset(self, other: Polytope, tol: Tolerance | None = None, *,
                  return_witness: bool = False) -> Any:
        """Return whether self is a subset of ``other`` (optionally with a witness point).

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
        """Return whether the two sets are equal (both inclusions, up to the tolerance)."""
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
        """Return self ∩ other (stacked rows; no LP; not minimal). Eq. (2b)/(6c)."""
        self._check_dim(other, "other")
        if self._empty is True or other._empty is True:
            return Polytope.empty(self.dim)
        P = Polytope._raw(np.vstack([self._A, other._A]), np.concatenate([self._b, other._b]))
        if self._bounded is True or other._bounded is True:
            P._bounded = True
        return P

    def __and__(self, other: Polytope) -> Polytope:
        return self.intersection(other)

    def translate(self, t: ArrayLike) -> Polytope:
        """Return self + t = {x + t : x in P} (exact, no LP)."""
        tv = as_vector(t, "t", size=self.dim)
        if self._empty is True:
            return self
        P = Polytope._raw(self._A.copy(), self._b + self._A @ tv)
        P._empty, P._bounded, P._minimal = self._empty, self._bounded, self._minimal
        if self._vertices is not None:
            P._vertices = freeze(self._vertices + tv)
        if self._generators is not None:
            P._generators = freeze(self._generators + tv)
        if self._box is not None:
            P._box = (freeze(self._box[0] + tv), freeze(self._box[1] + tv))
        return P

    def scale(self, alpha: float) -> Polytope:
        """Return alpha P = {alpha x : x in P} (exact; alpha = 0 gives {0} for non-empty P)."""
        a = float(alpha)
        if not np.isfinite(a):
            raise InvalidInputError(f"`alpha` must be finite; got {alpha!r}")
        if self.is_empty():
            return self
        if a == 0.0:
            return Polytope.point(np.zeros(self.dim))
        if a < 0:
            return (-self).scale(-a)
        P = Polytope._raw(self._A.copy(), self._b * a)
        P._empty, P._bounded, P._minimal = self._empty, self._bounded, self._minimal
        if self._vertices is not None:
            P._vertices = freeze(self._vertices * a)
        if self._generators is not None:
            P._generators = freeze(self._generators * a)
        if self._box is not None:
            P._box = (freeze(self._box[0] * a), freeze(self._box[1] * a))
        return P

    def __neg__(self) -> Polytope:
        if self._empty is True:
            return self
        P = Polytope._raw(-self._A, self._b.copy())
        P._empty, P._bounded, P._minimal = self._empty, self._bounded, self._minimal
        if self._vertices is not None:
            P._vertices = freeze(-self._vertices)
        if self._generators is not None:
            P._generators = freeze(-self._generators)
        if self._box is not None:
            P._box = (freeze(-self._box[1]), freeze(-self._box[0]))
        return P

    @_hv.blas1
    def pontryagin_difference(self, other: Polytope) -> Polytope:
        """Return self ⊖ other = {x : x + w in self for all w in other} (eq. (6a), erratum 2).

        Notes
        -----
        Exact for any H-representation of self: ``A x <= b - h_other(A')``, one support
        evaluation of ``other`` per row of self (closed form for boxes and vertex sets).
        ``P ⊖ P = {point}``; a result may be empty (e.g. a disturbance larger than the
        target). ``other`` unbounded in a row direction makes the result empty.
        """
        self._check_dim(other, "other")
        # a small subtrahend's LP-free vertices prove it non-empty and give h at once
        if other._small_vertices() is None and other.is_empty():
            return Polytope.universe(self.dim)
        if self._empty is True:
            return self
        if self.n_constraints == 0:
            return self
        h = other._support(self._A)
        if np.any(np.isinf(h)):
            return Polytope.empty(self.dim)
        P = Polytope._raw(self._A.copy(), self._b - h)
        if self._bounded is True:
            P._bounded = True
        P._minimal = False
        return P

    def __sub__(self, other: object) -> Polytope:
        if isinstance(other, Polytope):
            raise TypeError(
                "`P - Q` is ambiguous for sets; use P.pontryagin_difference(Q) for the "
                "Minkowski (Pontryagin) difference or P + (-Q) for the Minkowski sum with -Q")
        return self.translate(-as_vector(other, "t", size=self.dim))  # type: ignore[arg-type]

    @_hv.blas1
    def minkowski_sum(self, other: Polytope) -> Polytope:
        """Return self ⊕ other = {x + y}.

        Notes
        -----
        Bounded operands: sum of the vertex sets and one convex hull (exact; cost grows
        with the product of the vertex counts, so meant for low dimensions). Vertices
        already known, of a box, or of a small set enumerated without LP
        (:func:`selftrig.sets._hv.vertices_small`) skip the emptiness and boundedness LPs,
        so the sum costs about one hull of the pairwise sums. Unbounded
        operands: lift to {(x, y) : y in self, x - y in other} and eliminate y by
        Fourier-Motzkin (exact). For support values only, prefer summing supports:
        h_{P⊕Q} = h_P + h_Q costs no set construction.
        """
        self._check_dim(other, "other")
        if self._empty is True or other._empty is True:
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
            S = (V1[:, None, :] + V2[None, :, :]).reshape(-1, self.dim)
            return Polytope.from_vertices(S)
        n = self.dim
        # variables (x, y): A_self y <= b_self, A_other (x - y) <= b_other
        A_lift = np.vstack([np.hstack([np.zeros((self.n_constraints, n)), self._A]),
                            np.hstack([other._A, -other._A])])
        b_lift = np.concatenate([self._b, other._b])
        return Polytope._raw(A_lift, b_lift).eliminate(range(n, 2 * n))

    def __add__(self, other: object) -> Polytope:
        if isinstance(other, Polytope):
            return self.minkowski_sum(other)
        return self.translate(other)  # type: ignore[arg-type]

    def __radd__(self, other: object) -> Polytope:
        return self.__add__(other)

    @_hv.blas1
    def linear_image(self, M: ArrayLike) -> Polytope:
        """Return M P = {M x : x in P} for any matrix M of shape (p, n).

        Notes
        -----
        Invertible square M: the exact H-form {y : A M^{-1} y <= b} (one solve).
        Otherwise, bounded P: the hull of the mapped vertices (exact; handles the
        lower-dimensional images of singular M). Unbounded P: lift to
        {(y, x) : y = M x, A x <= b} and eliminate x by Fourier-Motzkin (exact).
        """
        Mm = as_matrix(M, "M", cols=self.dim)
        p = Mm.shape[0]
        if p != self.dim:
            V = self._cheap_vertices()
            if V is not None:  # no emptiness / boundedness LPs
                return Polytope.from_vertices(V @ Mm.T)
        if self.is_empty():
            return Polytope.empty(p)
        if p == self.dim and np.linalg.cond(Mm) < 1e10:
            P = Polytope._raw(np.linalg.solve(Mm.T, self._A.T).T, self._b.copy())
            P._empty, P._bounded = False, self._bounded
            if self._generators is not None:
                P._generators = freeze(self._generators @ Mm.T)
            return P
        if self.is_bounded():
            return Polytope.from_vertices(self.vertices() @ Mm.T)
        n = self.dim
        A_lift = np.vstack([np.hstack([np.eye(p), -Mm]), np.hstack([-np.eye(p), Mm]),
                            np.hstack([np.zeros((self.n_constraints, p)), self._A])])
        b_lift = np.concatenate([np.zeros(2 * p), self._b])
        return Polytope._raw(A_lift, b_lift).eliminate(range(p, p + n))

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
        """
        Mm = as_matrix(M, "M", rows=self.dim)
        if self._empty is True:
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
        if (method == "auto" and self._vertices is not None
                and 0 < self._vertices.shape[0] <= VERTEX_PROJECTION_MAX):
            # known vertices: one hull of the projected points (exact) instead of FM's LPs
            return Polytope.from_vertices(self._vertices[:, keep])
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
        P = Polytope._raw(*red)
        P._minimal = minimal
        P._empty = False
        if bounded:
            P._bounded = True
        return P

    def project(self, dims: Sequence[int], tol: Tolerance | None = None,
                method: ProjectionMethod = "auto") -> Polytope:
        """Return the projection onto the coordinates ``dims`` (in increasing order)."""
        keep = sorted({int(d) for d in dims})
        return self.eliminate([j for j in range(self.dim) if j not in keep], tol, method)

    def cartesian(self, other: Polytope) -> Polytope:
        """Return self × other = {(x, y) : x in self, y in other} (no LP)."""
        if not isinstance(other, Polytope):
            raise InvalidInputError(f"`other` must be a Polytope; got {type(other).__name__}")
        if self._empty is True or other._empty is True:
            return Polytope.empty(self.dim + other.dim)
        A = np.block([[self._A, np.zeros((self.n_constraints, other.dim))],
                      [np.zeros((other.n_constraints, self.dim)), other._A]])
        P = Polytope._raw(A, np.concatenate([self._b, other._b]))
        if self._box is not None and other._box is not None:
            P._box = (freeze(np.concatenate([self._box[0], other._box[0]])),
                      freeze(np.concatenate([self._box[1], other._box[1]])))
            P._empty, P._bounded = False, True
        return P

    def __bool__(self) -> bool:
        raise TypeError("the truth value of a Polytope is ambiguous; use is_empty()")

    def __eq__(self, other: object) -> bool:
        return self is other

    def __hash__(self) -> int:
        return id(self)
