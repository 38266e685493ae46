"""The 3-D Minkowski sum from facets and edge pairs: reference, compiled kernel, hull (#16)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from set_cases import Arr, same_points

from selftrig.sets import Polytope, _lines3, _sum3
from selftrig.sets._sum3 import sum_3d, sum_3d_fast


def operand(rng: np.random.Generator, k: int, scale: float = 1.0) -> Polytope:
    """The hull of k random points on a stretched, rotated sphere."""
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    U = rng.normal(size=(k, 3))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    return Polytope.from_vertices(scale * (U * rng.uniform(0.5, 2.0, size=3)) @ Q.T)


def hull_sum(P: Polytope, Q: Polytope) -> Polytope:
    """The plain route: one hull of the pairwise vertex sums."""
    V1, V2 = np.array(P.vertices()), np.array(Q.vertices())
    return Polytope.from_vertices((V1[:, None, :] + V2[None, :, :]).reshape(-1, 3))


def parts(P: Polytope) -> tuple[Arr, Arr]:
    """Rows and vertices as plain arrays."""
    return np.array(P.A), np.array(P.vertices())


def check_sum(P: Polytope, Q: Polytope) -> tuple[Arr, Arr, Arr] | None:
    """The reference against the hull route (same set, same vertices, one row per facet)
    and the kernel against the reference (same rows, offsets and vertices)."""
    A1, V1 = parts(P)
    A2, V2 = parts(Q)
    got = sum_3d(A1, V1, A2, V2)
    if got is not None:
        G, g, W = got
        ref = hull_sum(P, Q)
        S = Polytope(G, g)
        assert S.is_equivalent(ref)
        assert same_points(W, np.array(ref.vertices()), atol=1e-9)
        assert G.shape[0] == ref.minimal().n_constraints
        assert np.all(g + 1e-12 >= W @ G.T)
    if _lines3.HAVE_KERNEL:
        fast = sum_3d_fast(A1, V1, A2, V2)
        assert (fast is None) == (got is None)
        if got is not None:
            assert fast is not None
            for x, y in zip(got, fast, strict=True):
                assert x.shape == y.shape and np.abs(x - y).max() <= 1e-13
    return got


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k1=st.integers(4, 14), k2=st.integers(4, 9))
def test_random_sums_match_the_hull(seed: int, k1: int, k2: int) -> None:
    """Random point hulls: the facet/edge-pair route gives the hull route's set."""
    rng = np.random.default_rng(seed)
    assert check_sum(operand(rng, k1), operand(rng, k2, 0.3)) is not None


def test_boxes_have_parallel_edges() -> None:
    """Box + box: every edge pair is parallel (no edge-pair facet); 6 facets, 8 corners."""
    P = Polytope.box([-1.0, -2.0, 0.0], [1.0, 2.0, 3.0])
    Q = Polytope.box([0.0, 0.0, 0.0], [0.5, 0.5, 0.5])
    got = check_sum(P, Q)
    assert got is not None and got[0].shape[0] == 6 and got[2].shape[0] == 8


def test_box_plus_rotated_box() -> None:
    """A box plus a rotated box: facets from all three kinds of candidates."""
    c, s = np.cos(0.3), np.sin(0.3)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    P = Polytope.box([-1.0] * 3, [1.0] * 3)
    Q = R @ Polytope.box([-0.2] * 3, [0.2] * 3)
    assert check_sum(P, Q) is not None


def test_flat_operand() -> None:
    """A square in the plane z = 0 plus a tetrahedron: still the hull route's set."""
    P = Polytope(np.array([[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1],
                           [0, 0, -1]]), np.array([1.0, 1, 1, 1, 0, 0]))
    Q = Polytope.from_vertices(np.array([[0.0, 0, 0], [0.3, 0, 0], [0, 0.3, 0], [0, 0, 0.3]]))
    got = check_sum(P, Q)
    if got is not None:  # or declined: the hull route answers
        assert Polytope(got[0], got[1]).is_equivalent(hull_sum(P, Q))


def test_missing_edge_pairs_are_caught(monkeypatch: pytest.MonkeyPatch) -> None:
    """Planted fault: with no edges the result lacks facets and the hull check fails."""
    rng = np.random.default_rng(3)
    P, Q = operand(rng, 12), operand(rng, 6, 0.3)
    real = _sum3._faces

    def no_edges(A: Arr, V: Arr) -> object:
        got = real(A, V)
        assert got is not None
        return got[0], got[1][:0], got[2][:0]

    monkeypatch.setattr(_sum3, "_faces", no_edges)
    A1, V1 = parts(P)
    A2, V2 = parts(Q)
    got = sum_3d(A1, V1, A2, V2)
    assert got is None or not Polytope(got[0], got[1]).is_equivalent(hull_sum(P, Q))


def test_polytope_sum_takes_the_route() -> None:
    """``P + Q`` in 3-D equals the hull route, minimal, with its vertices known."""
    rng = np.random.default_rng(11)
    P, Q = operand(rng, 12), operand(rng, 6, 0.3)
    S = P + Q
    ref = hull_sum(P, Q)
    assert S.is_equivalent(ref)
    assert S.n_constraints == ref.minimal().n_constraints
    assert same_points(np.array(S.vertices()), np.array(ref.vertices()), atol=1e-9)
    for d in np.random.default_rng(0).normal(size=(10, 3)):
        assert S.support(d) >= P.support(d) + Q.support(d) - 1e-12  # outward rounding
