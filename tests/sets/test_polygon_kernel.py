"""The compiled optimistic path of the 2-D half-plane sweep against the Python one (#16)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from set_cases import Arr

from selftrig.sets import _hv, _lines3

pytestmark = pytest.mark.skipif(not _lines3.HAVE_KERNEL, reason="compiled kernel not built")


def python_route(A: Arr, b: Arr) -> tuple[Arr, Arr] | None:
    """``polygon_of_halfplanes`` with the kernel switched off (the specification)."""
    kern = _lines3._vkernel
    _lines3._vkernel = None
    try:
        return _hv.polygon_of_halfplanes(A, b)
    finally:
        _lines3._vkernel = kern


def assert_same_as_python(A: Arr, b: Arr) -> None:
    """The routine with the kernel gives the specification's answer, bit for bit."""
    ref = python_route(A, b)
    got = _hv.polygon_of_halfplanes(A, b)
    assert (got is None) == (ref is None)
    if ref is not None and got is not None:
        assert np.array_equal(got[0], ref[0]) and np.array_equal(got[1], ref[1])


def rows_of_hull(rng: np.random.Generator, k: int, shift: float) -> tuple[Arr, Arr]:
    """Edge rows of the hull of k random points (unit normals), in random order."""
    from scipy.spatial import ConvexHull

    P = rng.normal(size=(k, 2)) * rng.uniform(0.2, 3.0, size=2) + shift
    h = ConvexHull(P)
    A, b = h.equations[:, :2], -h.equations[:, 2]
    p = rng.permutation(A.shape[0])
    return A[p] / np.linalg.norm(A[p], axis=1, keepdims=True), b[p]


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(3, 40), shift=st.floats(-5.0, 5.0),
       extra=st.integers(0, 3))
def test_same_bits_as_the_python_sweep(seed: int, k: int, shift: float, extra: int) -> None:
    """Hulls, with some redundant or parallel rows added: the same vertices and rows, bit
    for bit, or both None."""
    rng = np.random.default_rng(seed)
    A, b = rows_of_hull(rng, k, shift)
    if extra:
        A = np.vstack([A, A[:extra]])  # parallel copies, looser: redundant
        b = np.concatenate([b, b[:extra] + rng.uniform(0.0, 1.0, size=extra)])
    assert_same_as_python(A, b)


def test_declines_what_the_python_declines() -> None:
    """An unbounded strip, an empty set and a tangent row: the kernel's answer is the
    Python routine's (which then decides)."""
    cases = [
        (np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]]), np.array([1.0, 1.0, 1.0])),
        (np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]),
         np.array([-1.0, -1.0, 1.0, 1.0])),
        (np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0],
                   [np.sqrt(0.5), np.sqrt(0.5)]]), np.array([1.0, 1.0, 1.0, 1.0, np.sqrt(2.0)])),
    ]
    for A, b in cases:
        assert_same_as_python(A, b)


def test_kernel_refuses_bad_buffers() -> None:
    """Wrong sizes give -1, never a partial answer."""
    from selftrig.sets import _vkernel

    A = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]]) / np.array([[1.0], [1.0], [2**0.5]])
    b = np.ones(3)
    assert _vkernel.polygon(A, b, np.empty((3, 2)), np.empty(3, dtype=np.int64)) == 3
    assert _vkernel.polygon(A, b, np.empty((2, 2)), np.empty(3, dtype=np.int64)) == -1
    assert _vkernel.polygon(A[:2], b, np.empty((3, 2)), np.empty(3, dtype=np.int64)) == -1


def test_kernel_answers_on_hulls() -> None:
    """On the edge rows of point hulls the compiled path answers itself (not a no-op)."""
    from selftrig.sets import _vkernel

    rng = np.random.default_rng(7)
    answered = 0
    for _ in range(30):
        A, b = rows_of_hull(rng, int(rng.integers(3, 30)), 0.0)
        m = A.shape[0]
        V, rows = np.empty((m, 2)), np.empty(m, dtype=np.int64)
        answered += _vkernel.polygon(A, b, V, rows) == m
    assert answered == 30
