"""Issue #16: the LP-free 2-D half-plane intersection agrees with the exact LP/qhull routes.

`_hv.polygon_of_halfplanes` (angular sweep) serves vertex enumeration and `minimal()` of
compact 2-D sets; every answer is cross-checked against an independent truth (the hull of
the generating points, the brute-force vertex oracle, the LP redundancy route).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from selftrig.sets import Polytope, _hv
from selftrig.sets._redundancy import remove_redundant
from selftrig.tolerance import DEFAULT_TOL
from strategies import brute_vertices, same_points


def _random_rows(seed: int, k: int, extra: int, thin: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Facets of a random polygon, plus redundant, tangent and duplicate rows (shuffled)."""
    rng = np.random.default_rng(seed)
    V0 = rng.normal(size=(k, 2)) * np.array([1.0, thin]) @ np.array([[0.8, 0.6], [-0.6, 0.8]])
    V0 += rng.normal(size=2)
    P = Polytope.from_vertices(V0)
    A, b = np.asarray(P.A), np.asarray(P.b)
    E = rng.normal(size=(extra, 2))
    E /= np.linalg.norm(E, axis=1, keepdims=True)
    h = (E @ P.vertices().T).max(axis=1)
    slack = rng.uniform(0.0, 1.0, size=extra) * (rng.random(extra) < 0.6)  # some tangent
    A2 = np.vstack([A, E, A[:2]])
    b2 = np.concatenate([b, h + slack, b[:2] + 0.5])  # looser parallel duplicates
    perm = rng.permutation(A2.shape[0])
    return A2[perm], b2[perm], np.array(P.vertices())


@given(seed=st.integers(0, 2**32 - 1), k=st.integers(3, 30), extra=st.integers(0, 15),
       thin=st.sampled_from([1.0, 0.1, 1e-4]))
def test_sweep_matches_hull_of_generators(seed: int, k: int, extra: int, thin: float) -> None:
    """The sweep's vertices are the extreme points of the generating cloud (or it declines)."""
    A, b, V_true = _random_rows(seed, k, extra, thin)
    res = _hv.polygon_of_halfplanes(A, b)
    if thin >= 0.1:  # well-conditioned polygons must be proven, not declined
        assert res is not None
    if res is None:
        return
    V, rows = res
    scale = 1.0 + float(np.abs(V_true).max())
    assert same_points(V, V_true, tol=1e-8 * scale)
    # kept rows: irredundant (each carries an edge), and the vertices satisfy every row
    assert np.all(b + 1e-10 * (1 + np.abs(b)) >= V @ A.T)
    assert len(set(rows.tolist())) == rows.size == V.shape[0]


@given(seed=st.integers(0, 2**32 - 1), k=st.integers(3, 12), extra=st.integers(0, 6))
def test_sweep_matches_brute_force_and_qhull(seed: int, k: int, extra: int) -> None:
    """Vertices equal the all-bases oracle and the Chebyshev + qhull route."""
    A, b, _ = _random_rows(seed, k, extra, 0.5)
    res = _hv.polygon_of_halfplanes(A, b)
    assert res is not None
    assert same_points(res[0], brute_vertices(A, b), tol=1e-7)
    assert same_points(res[0], _hv.vertices_qhull(A, b, DEFAULT_TOL), tol=1e-7)


@given(seed=st.integers(0, 2**32 - 1), k=st.integers(3, 20), extra=st.integers(0, 10))
def test_minimal_2d_matches_lp_redundancy(seed: int, k: int, extra: int) -> None:
    """minimal() in 2-D (sweep) keeps the same rows as the LP redundancy route."""
    A, b, _ = _random_rows(seed, k, extra, 0.7)
    fast = Polytope(A, b).minimal()
    red = remove_redundant(Polytope(A, b).A, Polytope(A, b).b, DEFAULT_TOL)
    assert red is not None
    ref = Polytope(*red)
    assert fast.n_constraints == ref.n_constraints
    assert fast.is_equivalent(ref)
    assert fast.has_vrep  # the sweep caches the vertices it proved


@pytest.mark.parametrize(("A", "b"), [
    ([[1, 0], [-1, 0], [0, 1]], [1, 1, 1]),              # unbounded (a gap of pi)
    ([[1, 0], [-1, 0], [0, 1], [0, -1]], [1, 1, -2, 1]),  # empty
    ([[1, 0], [-1, 0], [0, 1], [0, -1]], [1, 1, 0, 0]),   # a segment
    ([[1, 0], [-1, 0], [0, 1], [0, -1]], [0, 0, 0, 0]),   # a point
    ([[1, 1], [-1, -1], [1, 0]], [1, 1, 5]),              # a strip cut once: unbounded
    ([[1, 0], [0, 1]], [1, 1]),                           # too few rows
])
def test_sweep_declines_what_it_cannot_prove(A: list[list[float]], b: list[float]) -> None:
    """Empty, unbounded and flat sets get None; Polytope then answers through LPs."""
    An = np.asarray(A, dtype=float)
    An /= np.linalg.norm(An, axis=1, keepdims=True)
    bn = np.asarray(b, dtype=float) / np.linalg.norm(np.asarray(A, dtype=float), axis=1)
    assert _hv.polygon_of_halfplanes(An, bn) is None
    P = Polytope(A, b)
    if P.is_empty():
        assert P.minimal().is_empty()
    elif P.is_bounded():  # the flat cases: LP route, vertices still right
        assert same_points(P.vertices(), brute_vertices(An, bn), tol=1e-7)


def test_thin_polygon_is_exact() -> None:
    """A 1e-6-thin rotated slab (refused by the general small route) is proven exactly."""
    R = np.array([[np.cos(0.4), -np.sin(0.4)], [np.sin(0.4), np.cos(0.4)]])
    A = np.vstack([R.T, -R.T])
    b = np.array([1.0, 1e-6, 1.0, 1e-6])
    res = _hv.polygon_of_halfplanes(A, b)
    assert res is not None
    corners = np.array([[1, 1e-6], [-1, 1e-6], [-1, -1e-6], [1, -1e-6]]) @ R.T
    assert same_points(res[0], corners, tol=1e-12)


def _cloud(seed: int, k: int, r: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return r * rng.normal(size=(k, 2)) + rng.normal(size=2)


@given(seed=st.integers(0, 2**32 - 1), k1=st.integers(1, 15), k2=st.integers(1, 8),
       h_only=st.booleans())
def test_polygon_sum_matches_hull_route(seed: int, k1: int, k2: int, h_only: bool) -> None:
    """P ⊕ Q in 2-D (known, swept or singleton operands) equals the pairwise-sum hull."""
    V1, V2 = _cloud(seed, k1, 1.0), _cloud(seed + 1, k2, 0.3)
    P, Q = Polytope.from_vertices(V1), Polytope.from_vertices(V2)
    if h_only and k1 >= 3 and k2 >= 3:
        P, Q = Polytope(P.A, P.b), Polytope(Q.A, Q.b)
    S = P + Q
    ref = Polytope.from_vertices((V1[:, None, :] + V2[None, :, :]).reshape(-1, 2))
    assert S.is_equivalent(ref)
    D = np.random.default_rng(seed).normal(size=(24, 2))
    h_true = ref.support(D)
    np.testing.assert_allclose(Polytope(S.A, S.b).support(D), h_true, atol=1e-8, rtol=1e-8)
    if S.has_vrep:
        assert same_points(S.vertices(), ref.vertices(), tol=1e-8)


def test_polygon_sum_declines_flat_sums() -> None:
    """Two parallel segments sum to a segment: the sweep declines, the hull route answers."""
    P = Polytope.from_vertices([[0.0, 0.0], [1.0, 1.0]])
    Q = Polytope.from_vertices([[0.0, 0.0], [0.5, 0.5]])
    assert _hv.polygon_sum(np.asarray(P.A), P.vertices(), np.asarray(Q.A), Q.vertices()) is None
    S = P + Q
    assert same_points(S.vertices(), np.array([[0.0, 0.0], [1.5, 1.5]]), tol=1e-12)
