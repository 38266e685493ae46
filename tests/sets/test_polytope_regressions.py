"""Regression cases from peers.md §3, hard near-degenerate inputs, API contracts, errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from selftrig.errors import (
    DimensionMismatchError,
    EmptySetError,
    InvalidInputError,
    UnboundedSetError,
)
from selftrig.sets import Polytope
from selftrig.sets._redundancy import dedupe_rows, remove_redundant
from selftrig.tolerance import DEFAULT_TOL
from strategies import hrep_only, point_cloud, polytopes, same_points, sphere_points


# ---------------------------------------------------------------- peers.md §3 regressions
@pytest.mark.parametrize("make", [
    lambda: Polytope.box([-1, -2], [1, 2]),
    lambda: hrep_only(Polytope.from_vertices(point_cloud(1, 3, 8))),
    lambda: Polytope.from_vertices(point_cloud(2, 2, 5)),
], ids=["box", "hrep3d", "vrep2d"])
def test_self_difference_is_origin(make) -> None:
    """P ⊖ P = {0}, not ∅ (MPT returns the empty set)."""
    P = make()
    R = P.pontryagin_difference(P)
    assert not R.is_empty()
    np.testing.assert_allclose(R.vertices(), np.zeros((1, P.dim)), atol=1e-7)
    assert R.is_equivalent(Polytope.point(np.zeros(P.dim)))


def test_interval_orientation() -> None:
    """1-D intervals keep their orientation under every operation (pytope#5)."""
    P = Polytope.from_vertices([[3.0], [2.0], [2.5]])
    assert P.support(np.array([1.0])) == pytest.approx(3.0)
    assert P.support(np.array([-1.0])) == pytest.approx(-2.0)
    assert same_points(P.vertices(), np.array([[2.0], [3.0]]))
    assert (-P).is_equivalent(Polytope.box([-3.0], [-2.0]))
    assert (np.array([[-2.0]]) @ P).is_equivalent(Polytope.box([-6.0], [-4.0]))
    assert P.preimage(np.array([[2.0]])).is_equivalent(Polytope.box([1.0], [1.5]))
    assert P.pontryagin_difference(Polytope.box([-0.1], [0.2])).is_equivalent(
        Polytope.box([2.1], [2.8]))
    assert (P + Polytope.box([0.0], [1.0])).is_equivalent(Polytope.box([2.0], [4.0]))
    assert P.minimal().n_constraints == 2
    assert P.volume() == pytest.approx(1.0)


@pytest.mark.parametrize("shift", [1e-9, -1e-9])
def test_box_with_facet_shifted(shift: float) -> None:
    """A box plus a copy of one facet shifted by ±1e-9 reduces to the box."""
    B = Polytope.box([0, 0, 0], [1, 1, 1])
    A = np.vstack([B.A, [[1.0, 0, 0]]])
    b = np.concatenate([B.b, [1.0 + shift]])
    P = Polytope(A, b)
    Pm = P.minimal()
    assert Pm.n_constraints == 6
    assert Pm.is_equivalent(B)
    assert same_points(P.vertices(), B.vertices(), tol=1e-8)
    assert P.support(np.array([1.0, 0, 0])) == pytest.approx(1.0 + min(shift, 0.0), abs=1e-12)


@pytest.mark.parametrize("method", ["auto", "lp"])
@pytest.mark.parametrize("scale", [1e-6, 1e-5])
def test_offsets_near_1e_6(scale: float, method: str) -> None:
    """A set of width ~1e-6 keeps all its facets under redundancy removal (LazySets#2732)."""
    P0 = Polytope.from_vertices(point_cloud(5, 2, 7))
    c = P0.chebyshev_ball()[0]
    P = hrep_only(P0.translate(-c).scale(scale))
    red = remove_redundant(np.array(P.A), np.array(P.b), DEFAULT_TOL, method=method)
    assert red is not None
    assert red[0].shape[0] == P.n_constraints
    assert not P.is_empty()
    assert P.volume() == pytest.approx(P0.volume() * scale**2, rel=1e-6)


@pytest.mark.parametrize("method", ["auto", "lp"])
def test_large_coordinates_unit_width(method: str) -> None:
    """Coordinates near 1e3 with unit-width sets lose no facet (polytope#74)."""
    P0 = Polytope.from_vertices(point_cloud(9, 3, 10, scale_lo=0.4, scale_hi=0.6))
    P = hrep_only(P0.translate(np.full(3, 1e3)))
    red = remove_redundant(np.array(P.A), np.array(P.b), DEFAULT_TOL, method=method)
    assert red is not None
    Pm = Polytope(*red)
    assert Pm.n_constraints == P0.minimal().n_constraints
    assert Pm.is_equivalent(P)
    V = P.vertices()
    assert same_points(V - 1e3, P0.vertices(), tol=1e-8)
    W = Polytope.box(np.full(3, -0.05), np.full(3, 0.05))
    D = P.pontryagin_difference(W)
    assert D.is_subset(P) and (D + W).is_subset(P)


def test_nearly_coplanar_points() -> None:
    """from_vertices of nearly coplanar 3-D points contains every point (no qhull crash)."""
    rng = np.random.default_rng(3)
    XY = rng.uniform(-1, 1, size=(30, 2))
    for eps in (1e-13, 1e-10, 1e-8, 1e-6):
        V = np.column_stack([XY, eps * rng.uniform(-1, 1, size=30)])
        P = Polytope.from_vertices(V)
        assert P.contains(V).all(), eps
        assert P.volume() <= 4.0 * 2 * eps + 1e-12
        Q = hrep_only(P)
        assert Q.contains(V).all()
        assert same_points(Q.vertices("auto")[:, :2], P.vertices()[:, :2], tol=1e-5) or \
            Polytope.from_vertices(Q.vertices()).is_equivalent(P)


def test_many_redundant_rows() -> None:
    """A square plus 500 redundant tangent rows of a larger circle reduces to the square."""
    rng = np.random.default_rng(4)
    U = sphere_points(rng, 500, 2)
    A = np.vstack([np.eye(2), -np.eye(2), U])
    b = np.concatenate([np.ones(4), np.full(500, np.sqrt(2.0) + 1e-7)])
    P = Polytope(A, b)
    for method in ("auto", "lp"):
        red = remove_redundant(A, b, DEFAULT_TOL, method=method)
        assert red is not None and red[0].shape[0] == 4
    assert same_points(P.vertices("qhull"), Polytope.box([-1, -1], [1, 1]).vertices())
    assert same_points(P.vertices("cdd"), Polytope.box([-1, -1], [1, 1]).vertices())


def test_many_nearly_parallel_facets() -> None:
    """A 400-gon (nearly parallel neighbouring facets) keeps all facets; backends agree."""
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    A = np.column_stack([np.cos(t), np.sin(t)])
    P = Polytope(A, np.ones(400))
    Pm = P.minimal()
    assert Pm.n_constraints == 400
    Vq, Vc = P.vertices("qhull"), P.vertices("cdd")
    assert Vq.shape == Vc.shape == (400, 2)
    assert Polytope.from_vertices(Vq).is_equivalent(Polytope.from_vertices(Vc))


def test_duplicate_rows() -> None:
    """Exact and 1e-14-perturbed duplicate rows are merged, keeping the tighter one."""
    B = Polytope.box([-1, -1], [1, 1])
    A = np.vstack([B.A, B.A, B.A + 1e-14, [[1.0, 0.0]]])
    b = np.concatenate([B.b, B.b + 0.5, B.b, [0.5]])
    Ad, bd = dedupe_rows(A / np.linalg.norm(A, axis=1, keepdims=True), b, DEFAULT_TOL)
    assert Ad.shape[0] == 4
    np.testing.assert_allclose(np.sort(bd), [0.5, 1, 1, 1], rtol=0, atol=1e-12)
    P = Polytope(A, b)
    assert P.minimal().is_equivalent(Polytope.box([-1, -1], [0.5, 1]))
    assert P.minimal().n_constraints == 4


def test_degenerate_vertex_pyramid() -> None:
    """A square pyramid (4 facets meet at the apex) in H-rep: 5 vertices, 5 facets."""
    V = np.array([[1, 1, 0], [1, -1, 0], [-1, 1, 0], [-1, -1, 0], [0, 0, 1.0]])
    P = hrep_only(Polytope.from_vertices(V))
    assert same_points(P.vertices("qhull"), V) and same_points(P.vertices("cdd"), V)
    assert P.minimal().n_constraints == 5


def test_lower_dimensional_in_3d() -> None:
    """A triangle and a segment embedded in R^3: vertices, volume 0, both backends."""
    T = np.array([[0, 0, 0], [1, 0, 1], [0, 1, 1.0]])
    P = hrep_only(Polytope.from_vertices(T))
    for backend in ("qhull", "cdd"):
        assert same_points(P.vertices(backend), T, tol=1e-7)
    assert P.volume() == 0.0
    S = hrep_only(Polytope.from_vertices(T[:2]))
    assert same_points(S.vertices("qhull"), T[:2], tol=1e-7)
    assert (S + Polytope.from_vertices(T[[0, 2]])).is_equivalent(
        Polytope.from_vertices(np.array([T[0], T[1], T[2], T[1] + T[2]])))


def test_segment_minkowski_sums() -> None:
    """Sums of segments give parallelograms/zonotopes (non-full-dimensional operands)."""
    S1 = Polytope.from_vertices([[0, 0], [1, 0]])
    S2 = Polytope.from_vertices([[0, 0], [0, 2]])
    assert (S1 + S2).is_equivalent(Polytope.box([0, 0], [1, 2]))
    assert (S1 + S1).is_equivalent(Polytope.from_vertices([[0, 0], [2, 0]]))
    assert (hrep_only(S1) + hrep_only(S2)).volume() == pytest.approx(2.0)


def test_thin_volume() -> None:
    """Volumes of thin boxes are proportional to their width down to 1e-7."""
    for w in (1e-3, 1e-5, 1e-7):
        P = hrep_only(Polytope.box([0, 0, 0], [1, 2, w]))
        assert P.volume() == pytest.approx(2 * w, rel=1e-6)


def test_unbounded_image_and_projection() -> None:
    """Images/projections of unbounded sets (lift-and-eliminate) are exact."""
    C = Polytope([[-1, 0], [0, -1]], [0, 0])  # the positive quadrant
    Y = np.array([[1.0, 1.0], [1.0, -1.0]]) @ C  # a cone {|y2| <= y1}
    assert Y.is_equivalent(Polytope([[-1, 1], [-1, -1]], [0, 0]))
    Z = np.array([[1.0, 1.0]]) @ C
    assert Z.is_equivalent(Polytope([[-1.0]], [0.0]))
    T = np.array([[1.0, 0.0], [0.0, 0.0], [1.0, 1.0]]) @ C
    assert T.dim == 3 and not T.is_bounded()
    assert T.contains([[1.0, 0.0, 3.0]]).all() and not T.contains([1.0, 0.5, 3.0])


@given(polytopes(dim=3, hrep=st.just(True)))
def test_fast_and_lp_redundancy_agree(P: Polytope) -> None:
    """The polar-hull fast path and the LP path give the same minimal H-rep size and set."""
    A, b = np.array(P.A), np.array(P.b)
    extra = np.vstack([A, A[:3] * 0.9 + 0.1])  # add rows, some redundant
    extra /= np.linalg.norm(extra, axis=1, keepdims=True)
    bb = np.concatenate([b, np.full(3, 10.0)])
    r1 = remove_redundant(extra, bb, DEFAULT_TOL)
    r2 = remove_redundant(extra, bb, DEFAULT_TOL, method="lp")
    assert r1 is not None and r2 is not None
    assert r1[0].shape[0] == r2[0].shape[0]
    assert Polytope(*r1).is_equivalent(Polytope(*r2))


def test_unbounded_generators() -> None:
    """generators() returns the vertices and rays of an unbounded polyhedron."""
    P = Polytope([[-1, 0], [0, -1], [-1, -1]], [0, 0, -1])  # quadrant minus a corner
    V, R = P.generators()
    assert same_points(V, np.array([[1.0, 0.0], [0.0, 1.0]]))
    Rn = R / np.linalg.norm(R, axis=1, keepdims=True)
    assert same_points(Rn, np.eye(2))
    Vb, Rb = Polytope.box([0, 0], [1, 1]).generators()
    assert Rb.shape == (0, 2) and Vb.shape == (4, 2)
    Vs, Rs = Polytope([[1, 0], [-1, 0]], [1, 1]).generators()  # a strip: a line
    Rs = Rs / np.linalg.norm(Rs, axis=1, keepdims=True)
    assert same_points(np.abs(Rs), np.array([[0.0, 1.0]]))
    assert Vs.shape[0] >= 1 and np.all(np.abs(Vs[:, 0]) <= 1 + 1e-9)


# ---------------------------------------------------------------- API contracts
def test_minus_polytope_raises_type_error() -> None:
    """`P - Q` raises TypeError pointing to pontryagin_difference."""
    P = Polytope.box([0, 0], [1, 1])
    with pytest.raises(TypeError, match="pontryagin_difference"):
        _ = P - P
    with pytest.raises(TypeError, match="truth value"):
        bool(P)
    with pytest.raises(TypeError):
        _ = P @ np.eye(2)


def test_ndarray_matmul_dispatches_to_polytope() -> None:
    """`M @ P` with an ndarray M is the linear image (__array_ufunc__ = None)."""
    P = Polytope.box([0, 0], [1, 1])
    M = np.array([[2.0, 0.0], [0.0, 3.0]])
    Y = M @ P
    assert isinstance(Y, Polytope)
    assert Y.is_equivalent(Polytope.box([0, 0], [2, 3]))
    assert isinstance(np.ones(2) + P, Polytope)
    assert (np.ones(2) + P).is_equivalent(Polytope.box([1, 1], [2, 2]))


def test_input_arrays_copied_and_frozen() -> None:
    """The constructor copies its inputs and exposes read-only arrays."""
    A = np.vstack([np.eye(2), -np.eye(2)])
    b = np.ones(4)
    P = Polytope(A, b)
    A[0, 0] = 100.0
    b[:] = -5.0
    assert P.is_equivalent(Polytope.box([-1, -1], [1, 1]))
    V = P.vertices()
    for arr in (P.A, P.b, V):
        assert not arr.flags.writeable
    assert hash(P) == hash(P) and P == P and Polytope(P.A, P.b) != P
    assert "Polytope(dim=2" in repr(P)


# ---------------------------------------------------------------- typed errors
@pytest.mark.parametrize("A,b,err,match", [
    ([[np.nan, 1.0]], [1.0], InvalidInputError, "`A` contains NaN"),
    ([[1.0, 1.0]], [np.inf], InvalidInputError, "`b` contains NaN or inf"),
    ([[1.0, 1.0]], [1.0, 2.0], DimensionMismatchError, "`b` must have length 1"),
    ([1.0, 2.0, 3.0], [1.0], DimensionMismatchError, "`A` must be a 2-D"),
])
def test_constructor_errors(A, b, err, match) -> None:
    """Bad H-data raise typed errors naming the argument."""
    with pytest.raises(err, match=match):
        Polytope(A, b)


def test_operation_errors() -> None:
    """Shape, compactness and emptiness violations raise typed errors with messages."""
    P = Polytope.box([0, 0], [1, 1])
    H = Polytope([[1.0, 0.0]], [1.0])
    E = Polytope.empty(2)
    with pytest.raises(DimensionMismatchError, match="`directions` must have shape"):
        P.support(np.ones(3))
    with pytest.raises(DimensionMismatchError, match="`points`"):
        P.contains(np.ones((4, 3)))
    with pytest.raises(DimensionMismatchError, match="`M` must have shape"):
        P.linear_image(np.ones((2, 3)))
    with pytest.raises(DimensionMismatchError, match="`M` must have shape"):
        P.preimage(np.ones((3, 2)))
    with pytest.raises(DimensionMismatchError, match="`other` has dimension 3"):
        _ = P & Polytope.box([0, 0, 0], [1, 1, 1])
    with pytest.raises(InvalidInputError, match="`other` must be a Polytope"):
        P.intersection(np.eye(2))  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="`t` contains NaN"):
        P.translate([np.nan, 0.0])
    with pytest.raises(InvalidInputError, match="`alpha` must be finite"):
        P.scale(np.inf)
    with pytest.raises(InvalidInputError, match="`dims` must be in"):
        P.eliminate([5])
    with pytest.raises(InvalidInputError, match="unknown vertex backend"):
        P.vertices("bogus")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="`lower` must be <= `upper`"):
        Polytope.box([1, 0], [0, 1])
    with pytest.raises(InvalidInputError, match="at least one point"):
        Polytope.from_vertices(np.zeros((0, 2)))
    with pytest.raises(InvalidInputError, match="`V` contains NaN"):
        Polytope.from_vertices([[0.0, np.nan]])
    with pytest.raises(UnboundedSetError, match="bounded"):
        H.vertices()
    with pytest.raises(UnboundedSetError, match="bounded"):
        H.volume()
    with pytest.raises(EmptySetError, match="empty"):
        E.support(np.array([1.0, 0.0]))
    with pytest.raises(EmptySetError, match="empty"):
        E.chebyshev_ball()
    with pytest.raises(EmptySetError, match="empty"):
        Polytope([[1, 0], [-1, 0]], [0.0, -1.0]).support(np.array([0.0, 1.0]))


@pytest.mark.parametrize("scale", [1e155, 1e200, 1e300])
def test_rows_of_huge_norm_keep_their_constraint(scale: float) -> None:
    """A row scaled beyond ~1e154 (its sum of squares overflows) still cuts the set."""
    A = np.array([[1.0, 1.0], [-1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])
    b = np.array([1.0, 0.0, 0.0, 2.0])
    ref = Polytope(A, b)
    As, bs = A.copy(), b.copy()
    As[0] *= scale
    bs[0] *= scale
    P = Polytope(As, bs)
    assert P.is_equivalent(ref)
    assert not P.contains([0.9, 0.9])
    assert P.support([1.0, 1.0]) == pytest.approx(1.0)
