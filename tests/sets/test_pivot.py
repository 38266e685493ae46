"""The proven edge walk (``sets._pivot``, the walk's proven results): the kernel against
its reference, both against cdd and qhull, and every decline (#16)."""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from set_cases import Arr, same_points, unit

from selftrig.sets import Polytope, _hv, _lines3, _pivot

needs_kernel = pytest.mark.skipif(not _lines3.HAVE_KERNEL, reason="compiled kernel not built")


def random_set(rng: np.random.Generator, n: int, m: int) -> tuple[Arr, Arr]:
    """m random unit rows around the origin (offsets 0.5-1.5) plus a box at 3: bounded,
    simple with probability one, the origin inside."""
    A = unit(rng.normal(size=(m, n)))
    A = np.vstack([A, np.eye(n), -np.eye(n)])
    b = np.concatenate([rng.uniform(0.5, 1.5, size=m), 3.0 * np.ones(2 * n)])
    P = Polytope(A, b)
    return np.array(P.A), np.array(P.b)


def brute_vertices(A: Arr, b: Arr) -> Arr:
    """Every feasible basic solution (all n-subsets), merged: the ground truth."""
    m, n = A.shape
    pts = []
    for S in combinations(range(m), n):
        M = A[list(S)]
        if abs(np.linalg.det(M)) < 1e-12:
            continue
        x = np.linalg.solve(M, b[list(S)])
        if np.all(A @ x <= b + 1e-9):
            pts.append(x)
    out: list[Arr] = []
    for p in pts:
        if not any(np.abs(p - q).max() < 1e-9 for q in out):
            out.append(p)
    return np.array(out)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 5), m=st.integers(3, 20))
def test_reference_against_brute_force(seed: int, n: int, m: int) -> None:
    """The plain reference lists exactly the feasible basic solutions (or declines, which
    a generic set almost never makes it do)."""
    rng = np.random.default_rng(seed)
    A, b = random_set(rng, n, m)
    V = _pivot.vertices_pivot(A, b, np.zeros(n))
    if A.shape[0] > 26 and n >= 4:  # brute force too slow: compare with cdd
        return
    truth = brute_vertices(A, b)
    assert V is not None
    assert same_points(V, truth, atol=1e-9)


@needs_kernel
@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 8), m=st.integers(3, 40))
def test_kernel_same_as_reference(seed: int, n: int, m: int) -> None:
    """The kernel finds the reference's vertices in the reference's order (the same
    search; the solves may differ in the last bits), or both decline."""
    rng = np.random.default_rng(seed)
    A, b = random_set(rng, n, m)
    if _pivot.max_vertices(A.shape[0], n) > 20000:
        return
    ref = _pivot.vertices_pivot(A, b, np.zeros(n))
    got = _pivot.vertices_pivot_fast(A, b, np.zeros(n))
    assert (ref is None) == (got is None)
    if ref is not None and got is not None:
        assert ref.shape == got.shape
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)


@needs_kernel
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 6), m=st.integers(8, 60))
def test_kernel_against_cdd_and_qhull(seed: int, n: int, m: int) -> None:
    """Independent enumerations (cdd's double description, qhull's halfspace
    intersection) give the same vertex set, and Polytope.vertices() takes the walk
    (from 4-D, and in 3-D above 16 rows; below, the lines kernel answers first)."""
    rng = np.random.default_rng(seed)
    A, b = random_set(rng, n, m)
    V = _pivot.vertices_pivot_fast(A, b, np.zeros(n))
    assert V is not None
    ref = np.asarray(Polytope(A, b).vertices(backend="qhull"))
    assert same_points(V, ref, atol=1e-8)
    if _hv.have_cdd():
        assert same_points(V, np.asarray(Polytope(A, b).vertices(backend="cdd")), atol=1e-8)
    got = np.asarray(Polytope(A, b).vertices())
    assert same_points(got, V, atol=1e-12 if n >= 4 or A.shape[0] > 16 else 1e-9)


def both(A: Arr, b: Arr, x0: Arr, cap: int = _pivot.PIVOT_CAP) -> list[Arr | None]:
    """The reference's and (if built) the kernel's answer."""
    out = [_pivot.vertices_pivot(A, b, x0, cap)]
    if _lines3.HAVE_KERNEL:
        out.append(_pivot.vertices_pivot_fast(A, b, x0, cap))
    return out


def test_declines_degenerate_sets() -> None:
    """A pyramid's apex (four rows active in 3-D), a row through a vertex, a row 1e-11
    beyond a vertex (a near tie): declined, never a wrong list; 1e-6 beyond: answered."""
    # the apex of a square pyramid has 4 active rows in 3-D
    A = unit(np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 1.0], [-1.0, 0.0, 1.0],
                       [0.0, 1.0, 1.0], [0.0, -1.0, 1.0]]))
    b = np.array([1.0, 1.0, 1.0, 1.0, 1.0]) * np.array([1.0] + [2 ** -0.5] * 4)
    for r in both(A, b, np.zeros(3)):
        assert r is None
    # a simplex with an extra row through one vertex, then 1e-11 beyond it
    S = unit(np.array([[1.0, 1.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0],
                       [0.0, 0.0, -1.0]]))
    s = np.array([1.0 / np.sqrt(3.0), 0.5, 0.5, 0.5])
    V = brute_vertices(S, s)
    g = unit(np.array([[0.3, 0.2, 0.9]]))[0]
    h = float((V @ g).max())
    for gap in (0.0, 1e-11):
        A2, b2 = np.vstack([S, g]), np.append(s, h + gap)
        for r in both(A2, b2, np.zeros(3)):
            assert r is None
    # well clear of the vertex (1e-6): the walk answers and lists the simplex
    A3, b3 = np.vstack([S, g]), np.append(s, h + 1e-6)
    for r in both(A3, b3, np.zeros(3)):
        assert r is not None and same_points(r, V, atol=1e-9)


def test_declines_unbounded_outside_and_cap() -> None:
    """A cone (a ray from the walk), x0 outside or on a row, more vertices than cap."""
    A = unit(np.array([[1.0, 0.2], [1.0, -0.3], [0.5, 1.0]]))  # no row against +-x... open
    for r in both(A, np.ones(3), np.zeros(2)):
        assert r is None
    rng = np.random.default_rng(3)
    A, b = random_set(rng, 3, 12)
    for r in both(A, b, np.full(3, 10.0)):
        assert r is None
    for r in both(A, b, A[0] * b[0]):
        assert r is None  # x0 on row 0 (a unit row)
    k = _pivot.vertices_pivot(A, b, np.zeros(3))
    assert k is not None
    for r in both(A, b, np.zeros(3), cap=k.shape[0] - 1):
        assert r is None
    for r in both(A, b, np.zeros(3), cap=k.shape[0]):
        assert r is not None and r.shape == k.shape


def test_max_vertices_closed_forms() -> None:
    """The upper bound theorem in its known closed forms: m in 2-D, 2m - 4 in 3-D,
    m(m - 3)/2 in 4-D, and the simplex (m = n + 1) has n + 1 vertices."""
    for m in range(3, 30):
        assert _pivot.max_vertices(m, 2) == m
        assert _pivot.max_vertices(m, 3) == 2 * m - 4 or m < 4
        assert _pivot.max_vertices(m, 4) == m * (m - 3) // 2 or m < 5
    for n in range(2, 9):
        assert _pivot.max_vertices(n + 1, n) == n + 1
    assert _pivot.max_vertices(2 * 5, 5) >= 2 ** 5 and math.comb(10, 5) > 0


@needs_kernel
def test_kernel_refuses_bad_input() -> None:
    """Wrong buffer sizes, a dimension above 8, more than 128 rows: negative codes."""
    from selftrig.sets import _vkernel

    A, b = random_set(np.random.default_rng(0), 3, 6)
    out = np.empty((64, 3))
    info = np.zeros(1, dtype=np.int64)
    c = _pivot.walk_direction(3)
    assert _vkernel.walk(A, b, np.zeros(3), c, out, info) > 3 and info[0] == 1
    assert _vkernel.walk(A, b[:-1], np.zeros(3), c, out, info) < 0
    assert _vkernel.walk(A, b, np.zeros(3), c[:2], out, info) < 0
    assert _vkernel.walk(A, b, np.zeros(3), c, np.empty(7), info) < 0
    A9 = unit(np.random.default_rng(1).normal(size=(30, 9)))
    assert _vkernel.walk(A9, np.ones(30), np.zeros(9), _pivot.walk_direction(9),
                         np.empty((10, 9)), info) < 0
    big = unit(np.random.default_rng(2).normal(size=(129, 3)))
    assert _vkernel.walk(big, np.ones(129), np.zeros(3), c, out, info) < 0
