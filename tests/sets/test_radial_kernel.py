"""The compiled radial certificate against its numpy specification (#16)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from set_cases import Arr, brute_vertices, sphere_hull_rows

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
