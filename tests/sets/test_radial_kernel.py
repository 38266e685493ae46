"""The compiled radial certificate against its numpy specification (#16)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from set_cases import Arr, brute_vertices, same_points, sphere_hull_rows

from selftrig.sets import _hv, _lines3
from selftrig.tolerance import DEFAULT_TOL

pytestmark = pytest.mark.skipif(not _lines3.HAVE_KERNEL, reason="compiled kernel not built")


def both(V: Arr, A: Arr, b: Arr) -> bool:
    """The two answers, which must agree; returns the numpy one."""
    ref = _hv.radial_certificate(V, A, b, DEFAULT_TOL)
    assert _hv.radial_check(V, A, b, DEFAULT_TOL) == ref
    return ref


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 4), k=st.integers(0, 4))
def test_kernel_agrees_on_hulls_and_planted_faults(seed: int, n: int, k: int) -> None:
    """True lists (proven), a deleted vertex, a vertex moved inside, a duplicate: the
    kernel and numpy give the same answer, and no faulty list is proven."""
    rng = np.random.default_rng(seed)
    A, b = sphere_hull_rows(rng, n, n + 3 + k, shift=float(rng.normal()))
    V = brute_vertices(A, b)
    assert both(V, A, b) in (True, False)
    i = int(rng.integers(V.shape[0]))
    assert not both(np.delete(V, i, axis=0), A, b)
    moved = V.copy()
    moved[i] = 0.9 * V[i] + 0.1 * V.mean(axis=0)
    assert not both(moved, A, b)
    assert not both(np.vstack([V, V[:1]]), A, b)


def test_kernel_proves_the_bench_hulls() -> None:
    """The simplicial hulls of 12 points (the peer bench's input): both prove the same
    ones, and most of them (8 of these 9; the other declines in both)."""
    proven = 0
    for n in (3, 4, 5):
        for seed in range(3):
            A, b = sphere_hull_rows(np.random.default_rng(seed + 10 * n), n, 12)
            V = brute_vertices(A, b) if n < 5 else _hv.vertices_cdd(A, b, DEFAULT_TOL)
            proven += both(V, A, b)
    assert proven >= 8


def test_infeasible_point_is_refused() -> None:
    """A listed point 1e-8 outside a row: refused (listed points feasible to 1e-10)."""
    A, b = sphere_hull_rows(np.random.default_rng(5), 3, 10)
    V = brute_vertices(A, b)
    V[0] = V[0] + 1e-8 * A[np.argmax(V[0] @ A.T - b)]
    assert not both(V, A, b)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(4, 5), k=st.integers(0, 3))
def test_basic_solutions_are_complete_or_declined(seed: int, n: int, k: int) -> None:
    """Small hulls in 4-D and 5-D: the proven basic-solution list is every vertex."""
    rng = np.random.default_rng(seed)
    A, b = sphere_hull_rows(rng, n, n + 2 + k, shift=0.3 * float(rng.normal()))
    V = _hv.vertices_basic(A, b, DEFAULT_TOL)
    if V is not None:
        assert same_points(V, brute_vertices(A, b), atol=1e-9)


def test_basic_solutions_answer_small_simplicial_sets() -> None:
    """The route answers on 6-point hulls in 4-D (the peer bench's subtrahend) and
    declines a box (its facets are not simplices: the radial proof does not apply)."""
    for seed in range(5):
        A, b = sphere_hull_rows(np.random.default_rng(seed), 4, 6)
        V = _hv.vertices_basic(A, b, DEFAULT_TOL)
        assert V is not None and same_points(V, brute_vertices(A, b), atol=1e-9)
    A = np.vstack([np.eye(4), -np.eye(4)])
    assert _hv.vertices_basic(A, np.ones(8), DEFAULT_TOL) is None


def test_basic_solutions_with_a_missing_vertex_are_refused(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Planted fault: the kernel's list minus one vertex is refused by the proof."""
    A, b = sphere_hull_rows(np.random.default_rng(2), 4, 7)
    kern = _lines3._vkernel
    assert kern is not None

    class Dropping:
        @staticmethod
        def basic(A: Arr, b: Arr, n: int, out: Arr) -> int:
            k = kern.basic(A, b, n, out)
            return k - 1  # the last candidate lost

        radial = staticmethod(kern.radial)

    monkeypatch.setattr(_lines3, "_vkernel", Dropping)
    assert _hv.vertices_basic(A, b, DEFAULT_TOL) is None
