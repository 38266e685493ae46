"""The 3-D line-clipping vertex enumeration: reference, compiled kernel, brute force (#16)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from set_cases import Arr, brute_vertices, same_points, simple_rows, sphere_hull_rows

from selftrig.sets import Polytope, _hv, _lines3
from selftrig.sets._lines3 import vertices_3d, vertices_3d_fast
from selftrig.tolerance import DEFAULT_TOL

kernel = pytest.mark.skipif(not _lines3.HAVE_KERNEL, reason="compiled kernel not built")


def unit(A: Arr, b: Arr) -> tuple[Arr, Arr]:
    """Rows scaled to unit norm (the routes' input contract)."""
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float)
    nr = np.linalg.norm(A, axis=1)
    return A / nr[:, None], b / nr


def box(lo: float = -1.0, hi: float = 1.0) -> tuple[Arr, Arr]:
    """The cube [lo, hi]^3."""
    return np.vstack([np.eye(3), -np.eye(3)]), np.array([hi] * 3 + [-lo] * 3)


def check_route(A: Arr, b: Arr) -> Arr | None:
    """The reference's answer, checked: None, or every vertex (brute force) and nothing
    else, each feasible to 1e-10 (1 + |b|); the kernel gives the same answer."""
    V = vertices_3d(A, b, DEFAULT_TOL)
    if V is not None:
        assert same_points(V, brute_vertices(A, b), atol=1e-9)
        assert np.all(V @ A.T - b <= 1e-10 * (1.0 + np.abs(b)))
    if _lines3.HAVE_KERNEL:
        F = vertices_3d_fast(A, b, DEFAULT_TOL)
        assert (F is None) == (V is None)
        if V is not None:
            assert F is not None and F.shape == V.shape
            assert np.abs(F - V).max() <= 1e-12 * (1.0 + np.abs(b).max())
    return V


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(5, 16),
       shift=st.floats(-3.0, 3.0))
def test_hulls_of_points_match_brute_force(seed: int, k: int, shift: float) -> None:
    """Facets of random point hulls (degenerate vertices, origin maybe outside)."""
    A, b = sphere_hull_rows(np.random.default_rng(seed), 3, k, shift=shift)
    check_route(A, b)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(4, 14))
def test_simple_sets_match_brute_force(seed: int, m: int) -> None:
    """Tangent planes of a ball cut by a box (simple vertices)."""
    A, b = simple_rows(np.random.default_rng(seed), 3, m)
    check_route(A, b)


def test_seeded_hulls_are_answered() -> None:
    """The route answers (not None) on most well-shaped hulls: it is not a no-op."""
    answered = 0
    for seed in range(40):
        A, b = sphere_hull_rows(np.random.default_rng(seed), 3, 12)
        answered += check_route(A, b) is not None
    assert answered >= 30


def test_box_scaled_and_shifted() -> None:
    """A cube of side 2000 away from the origin: 8 corners, relative rounding only."""
    A, b = box(1000.0, 3000.0)
    V = check_route(A, b)
    assert V is not None and V.shape == (8, 3)
    assert set(map(tuple, np.round(V))) == {(x, y, z) for x in (1000.0, 3000.0)
                                            for y in (1000.0, 3000.0) for z in (1000.0, 3000.0)}


def test_nearly_parallel_pair_is_complete() -> None:
    """x + 1e-4 y <= 1 splits the face x = 1 (a skipped pair sharing the edge y = 0):
    still every vertex, the two on that edge included."""
    A, b = box()
    A, b = unit(np.vstack([A, [1.0, 1e-4, 0.0]]), np.append(b, 1.0))
    V = check_route(A, b)
    assert V is not None and V.shape[0] == 10
    assert np.sum(np.all(np.abs(V - [1.0, 0.0, 0.0]) <= [1e-12, 1e-12, 1.0], axis=1)) == 2


def test_three_pairwise_parallel_rows_decline() -> None:
    """Three rows within 1e-5 of one direction (all skipped pairs): decline."""
    A, b = box()
    A, b = unit(np.vstack([A, [1.0, 1e-5, 0.0], [1.0, -1e-5, 1e-5]]), np.append(b, [1.0, 1.0]))
    assert vertices_3d(A, b, DEFAULT_TOL) is None
    if _lines3.HAVE_KERNEL:
        assert vertices_3d_fast(A, b, DEFAULT_TOL) is None


def test_opposite_rows_far_apart_do_not_decline() -> None:
    """A doubled face plus its opposite face: the opposite pair cannot share a point, so
    no parallel triangle; the listed corners are the cube's."""
    A, b = box()
    A = np.vstack([A, [1.0, 0.0, 0.0]])
    b = np.append(b, 1.5)
    V = check_route(A, b)
    assert V is not None and V.shape == (8, 3)


def test_row_touching_an_edge_declines() -> None:
    """x + y <= 2 touches the cube along an edge: a flat row on that line, decline."""
    A, b = box()
    A, b = unit(np.vstack([A, [1.0, 1.0, 0.0]]), np.append(b, 2.0))
    assert vertices_3d(A, b, DEFAULT_TOL) is None
    if _lines3.HAVE_KERNEL:
        assert vertices_3d_fast(A, b, DEFAULT_TOL) is None


def test_unbounded_and_empty_sets_decline() -> None:
    """A prism open upwards and a set with contradictory rows both give None."""
    A, b = unit([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [1, 1, -1]],
                [1, 1, 1, 1, 1])
    assert check_route(A, b) is None
    A, b = box()
    b = b.copy()
    b[0] = -2.0  # x <= -2 and -x <= 1
    assert check_route(A, b) is None


def test_flat_polygon_is_listed_or_declined() -> None:
    """A square in the plane z = 0 (two opposite rows): its four corners or None."""
    A = np.array([[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]])
    b = np.array([1.0, 1, 1, 1, 0, 0])
    V = check_route(A, b)
    assert V is None or V.shape == (4, 3)


def test_needle_vertex_is_never_lost() -> None:
    """A very sharp apex (normals 1e-7 from a plane): listed with the others, or None."""
    e = 1e-7
    A, b = unit([[1, 0, e], [-1, 0, e], [0, 1, e], [0, -1, e], [0, 0, -1]],
                [0, 0, 0, 0, 1])
    V = check_route(A, b)
    assert V is None or V.shape[0] == 5


def test_polytope_vertices_take_the_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    """``Polytope.vertices()`` in 3-D answers from the line route when it can."""
    calls: list[int] = []
    real = _lines3.vertices_3d_fast

    def spy(*args: object) -> object:
        calls.append(1)
        return real(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(_lines3, "vertices_3d_fast", spy)
    A, b = sphere_hull_rows(np.random.default_rng(7), 3, 12)
    V = Polytope(A, b).vertices()
    assert same_points(np.array(V), brute_vertices(A, b))
    assert calls == ([1] if _lines3.HAVE_KERNEL else [])


@kernel
def test_kernel_refuses_bad_buffers() -> None:
    """Wrong sizes give a negative code, never a crash or a partial list."""
    from selftrig.sets import _vkernel

    A, b = box()
    out = np.empty((8, 3))
    assert _vkernel.lines3(A[:5], b, 1e-9, out) < 0  # 5 rows against 6 offsets
    assert _vkernel.lines3(A, b, 1e-9, np.empty(7)) < 0  # not whole rows
    assert _vkernel.lines3(A, b, 1e-9, np.empty((2, 3))) < 0  # room for 2 of 8 corners
    big = np.tile(A, (8, 1))
    assert _vkernel.lines3(big, np.tile(b, 8), 1e-9, np.empty((100, 3))) < 0  # 48 rows


@kernel
def test_kernel_matches_reference_on_a_seeded_corpus() -> None:
    """300 seeded sets of three kinds: same decisions, points within 1e-12."""
    rng = np.random.default_rng(20261225)
    for case in range(300):
        kind = case % 3
        if kind == 0:
            A, b = sphere_hull_rows(rng, 3, int(rng.integers(5, 15)),
                                    shift=float(rng.normal()))
        elif kind == 1:
            A, b = simple_rows(rng, 3, int(rng.integers(4, 12)))
        else:  # a box with random extra cuts, some nearly parallel to its faces
            A, b = box()
            extra = rng.normal(size=(int(rng.integers(1, 6)), 3))
            extra[:, 1:] *= rng.choice([1.0, 1e-4], size=(extra.shape[0], 1))
            A, b = unit(np.vstack([A, extra]), np.append(b, rng.uniform(0.5, 1.5, extra.shape[0])
                                                         * np.linalg.norm(extra, axis=1)))
        check_route(A, b)


def test_hooked_route_agrees_with_cdd() -> None:
    """The small-set entry point in 3-D returns cdd's vertex set on point hulls."""
    pytest.importorskip("cdd")
    for seed in range(10):
        A, b = sphere_hull_rows(np.random.default_rng(100 + seed), 3, 12)
        V = _hv.vertices_small(A, b, DEFAULT_TOL)
        assert V is not None
        assert same_points(V, _hv.vertices_cdd(A, b, DEFAULT_TOL))
