"""The untriangulated polar route ``_vertex4.vertices_4d`` (issue #16): cross-checked against
brute force and proven cdd, planted faults rejected, degenerate inputs declined."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import linprog
from set_cases import brute_vertices, same_points, simple_rows, sphere_hull_rows

from selftrig.sets import Polytope, _hv, _vertex4
from selftrig.sets._hv import certify_complete, radial_certificate
from selftrig.sets._vertex4 import vertices_4d
from selftrig.tolerance import DEFAULT_TOL


def unit(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rows as the Polytope stores them (unit rows)."""
    P = Polytope(A, b)
    return np.array(P.A), np.array(P.b)


def cross_polytope(n: int) -> tuple[np.ndarray, np.ndarray]:
    """2^n simplex facets, 2n degenerate vertices."""
    S = np.array(list(itertools.product([-1.0, 1.0], repeat=n))) / np.sqrt(n)
    return S, np.ones(S.shape[0]) / np.sqrt(n)


def cube(n: int) -> tuple[np.ndarray, np.ndarray]:
    """[-1, 1]^n: simple vertices, square facets."""
    return np.vstack([np.eye(n), -np.eye(n)]), np.ones(2 * n)


@pytest.mark.parametrize("n", [3, 4])
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_sphere_hulls_match_brute_force(n: int, seed: int) -> None:
    """Hulls of 12 points (the benchmark's inputs): every vertex, as brute force lists them."""
    A, b = sphere_hull_rows(np.random.default_rng(1000 * n + seed), n, 12)
    V = vertices_4d(A, b, DEFAULT_TOL)
    assert V is not None
    assert same_points(V, brute_vertices(A, b))
    assert float((V @ A.T - b).max()) <= 1e-10


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sphere_hulls_5d_match_proven_cdd(seed: int) -> None:
    """At n = 5 (58-60 rows, too many subsets for brute force) the list is cdd's proven one."""
    if not _hv.have_cdd():
        pytest.skip("cdd not installed")
    A, b = sphere_hull_rows(np.random.default_rng(5000 + seed), 5, 12)
    V = vertices_4d(A, b, DEFAULT_TOL)
    assert V is not None  # seed 2 misses the origin: the least-squares centre is used
    assert same_points(V, _hv.vertices_cdd(A, b, DEFAULT_TOL))


def test_bench_inputs_give_one_merged_facet_per_vertex() -> None:
    """The speed premise: without ``Qt`` each degenerate vertex is one qhull facet (12, not
    the 178 simplices of the triangulated hull)."""
    A, b = sphere_hull_rows(np.random.default_rng(4000), 4, 12)
    eq = _vertex4._polar_facets(A / b[:, None])
    assert eq is not None
    assert eq.shape[0] == brute_vertices(A, b).shape[0]
    S, _ = _hv._hull_facets(A / b[:, None])
    assert S.shape[0] > 3 * eq.shape[0]


def test_origin_outside_takes_the_least_squares_centre() -> None:
    """A set that misses the origin is enumerated about the least-squares centre."""
    found = 0
    for seed in range(6):
        A, b = sphere_hull_rows(np.random.default_rng(seed), 4, 10, shift=1.5)
        assert float(b.min()) < 0.0  # the origin is outside
        V = vertices_4d(A, b, DEFAULT_TOL)
        if V is not None:
            found += 1
            assert same_points(V, brute_vertices(A, b))
    assert found >= 3


@pytest.mark.parametrize("n", [3, 4, 5])
def test_simple_polytopes_take_the_simple_vertex_proof(n: int) -> None:
    """Generic rows (simple vertices, non-simplex facets): the simple-vertex proof."""
    A, b = simple_rows(np.random.default_rng(n), n, 6)
    V = vertices_4d(A, b, DEFAULT_TOL)
    assert V is not None
    assert same_points(V, brute_vertices(A, b))


@pytest.mark.parametrize("n", [3, 4, 5])
def test_cube_and_cross_polytope(n: int) -> None:
    """Simple vertices (cube) and simplex facets with 2n degenerate vertices (cross-polytope)."""
    for A, b in (cube(n), unit(*cross_polytope(n))):
        V = vertices_4d(A, b, DEFAULT_TOL)
        assert V is not None
        assert same_points(V, brute_vertices(A, b))


def test_degenerate_apex_over_cube_facet_takes_the_hull_route() -> None:
    """A pyramid over a 3-cube (apex on 6 rows, a cube facet: neither combinatorial proof
    applies) is proven by the hull of the list, facets matched to rows."""
    C = np.array(list(itertools.product([-1.0, 1.0], repeat=3)))
    W = np.vstack([np.hstack([C, -0.5 * np.ones((8, 1))]), [[0.0, 0.0, 0.0, 1.5]]])
    A, b = unit(*_rows_of(W))
    assert radial_certificate(W, A, b, DEFAULT_TOL) is False
    assert certify_complete(W, A, b, DEFAULT_TOL) is None
    V = vertices_4d(A, b, DEFAULT_TOL)
    assert V is not None
    assert same_points(V, brute_vertices(A, b))


def _rows_of(W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    P = Polytope.from_vertices(W)
    return np.array(P.A), np.array(P.b)


def _truth(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    A, b = sphere_hull_rows(np.random.default_rng(300 + seed), 4, 12)
    return A, b, brute_vertices(A, b)


def _plant(monkeypatch: pytest.MonkeyPatch, edit) -> None:  # type: ignore[no-untyped-def]
    real = _vertex4._polar_facets

    def fake(P: np.ndarray) -> np.ndarray | None:
        eq = real(P)
        assert eq is not None
        return np.asarray(edit(eq.copy()))

    monkeypatch.setattr(_vertex4, "_polar_facets", fake)


@pytest.mark.parametrize("drop", [0, 5, 11])
def test_planted_missing_vertex_is_rejected(monkeypatch: pytest.MonkeyPatch, drop: int) -> None:
    """A qhull answer that lost one facet (one vertex) must not be returned."""
    A, b, _ = _truth(0)
    _plant(monkeypatch, lambda eq: np.delete(eq, drop, axis=0))
    assert vertices_4d(A, b, DEFAULT_TOL) is None


def test_planted_far_point_replacing_a_vertex_is_rejected(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A vertex replaced by a point far outside (not repairable on its rows) is rejected."""
    A, b, _ = _truth(1)

    def edit(eq: np.ndarray) -> np.ndarray:
        eq[3, -1] *= 0.9  # the polar facet moved: its vertex scaled out by 1/0.9
        return eq

    _plant(monkeypatch, edit)
    assert vertices_4d(A, b, DEFAULT_TOL) is None


def test_planted_slightly_outside_point_is_repaired_or_rejected(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A vertex off by 1e-8 is re-solved on its rows (then the true list) or rejected."""
    A, b, W = _truth(2)

    def edit(eq: np.ndarray) -> np.ndarray:
        eq[4, -1] *= 1.0 - 1e-8
        return eq

    _plant(monkeypatch, edit)
    V = vertices_4d(A, b, DEFAULT_TOL)
    assert V is None or same_points(V, W, atol=1e-12)
    if V is not None:
        assert float((V @ A.T - b).max()) <= 1e-10


def test_planted_interior_point_never_returned(monkeypatch: pytest.MonkeyPatch) -> None:
    """An extra point inside the set (not a vertex) is never part of the answer."""
    A, b, W = _truth(3)

    def edit(eq: np.ndarray) -> np.ndarray:
        extra = eq[:1].copy()
        extra[0, -1] *= 2.0  # v/2: strictly inside
        return np.vstack([eq, extra])

    _plant(monkeypatch, edit)
    V = vertices_4d(A, b, DEFAULT_TOL)
    assert V is None or same_points(V, W)


def test_planted_duplicate_vertex_is_merged_or_rejected(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Two copies of a vertex (an unmerged facet pair) give the true list or None."""
    A, b, W = _truth(4)
    _plant(monkeypatch, lambda eq: np.vstack([eq, eq[2:3] * (1.0 + 1e-13)]))
    V = vertices_4d(A, b, DEFAULT_TOL)
    assert V is None or same_points(V, W)


def test_unbounded_set_is_declined() -> None:
    """Origin inside but unbounded (every row with a_0 > 0 removed): None."""
    A, b = sphere_hull_rows(np.random.default_rng(7), 4, 14)
    keep = A[:, 0] <= 0.0
    A, b = A[keep], b[keep]
    res = linprog(-np.eye(4)[0], A_ub=A, b_ub=b, bounds=(None, None), method="highs")
    assert res.status == 3  # independently unbounded
    assert vertices_4d(A, b, DEFAULT_TOL) is None


def test_empty_set_is_declined() -> None:
    """x_0 >= 1 and x_0 <= -1 inside a box: empty, None."""
    A, b = cube(4)
    A = np.vstack([A, -np.eye(4)[:1], np.eye(4)[:1]])
    b = np.concatenate([b, [-1.0, -1.0]])
    assert vertices_4d(A, b, DEFAULT_TOL) is None


def test_flat_set_is_declined() -> None:
    """x_0 = 0 inside a box (no interior point): None."""
    A, b = cube(4)
    A = np.vstack([A, np.eye(4)[:1], -np.eye(4)[:1]])
    b = np.concatenate([b, [0.0, 0.0]])
    assert vertices_4d(A, b, DEFAULT_TOL) is None


@pytest.mark.parametrize("width", [1e-7, 1e-2])
def test_thin_set_is_declined_or_exact(width: float) -> None:
    """A slab of width 1e-7 across a box is declined (no clearly interior centre); one of
    width 1e-2 gives exactly the 2^4 corners."""
    A, b = cube(4)
    b = b.copy()
    b[0] = b[4] = 0.5 * width
    V = vertices_4d(A, b, DEFAULT_TOL)
    if width < 1e-3:
        assert V is None
    else:
        assert V is not None
        assert same_points(V, brute_vertices(A, b), atol=1e-12)


def test_repeated_row_gives_the_true_list_or_none() -> None:
    """A row given twice (two equal polar points) never changes the answer."""
    A, b = sphere_hull_rows(np.random.default_rng(11), 4, 12)
    A2, b2 = np.vstack([A, A[:1]]), np.concatenate([b, b[:1]])
    V = vertices_4d(A2, b2, DEFAULT_TOL)
    assert V is None or same_points(V, brute_vertices(A, b))


def test_dimension_and_row_guards() -> None:
    """n = 2, n = 7 and m <= n are outside the route."""
    A, b = cube(2)
    assert vertices_4d(A, b, DEFAULT_TOL) is None
    A, b = cube(7)
    assert vertices_4d(A, b, DEFAULT_TOL) is None
    assert vertices_4d(np.eye(4), np.ones(4), DEFAULT_TOL) is None


@given(seed=st.integers(0, 2**32 - 1), k=st.integers(6, 10))
def test_random_hulls_match_brute_force(seed: int, k: int) -> None:
    """Any hull of 6-10 random points in 4-D: the answer, when given, is brute force's."""
    A, b = sphere_hull_rows(np.random.default_rng(seed), 4, k)
    V = vertices_4d(A, b, DEFAULT_TOL)
    if V is not None:
        assert same_points(V, brute_vertices(A, b))
