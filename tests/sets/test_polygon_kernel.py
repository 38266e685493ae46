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


def messy_rows(rng: np.random.Generator, k: int, kind: int) -> tuple[Arr, Arr]:
    """Rows that exercise every branch of the sweep: hull rows plus redundant, parallel,
    nearly parallel, tangent and cutting rows; some sets empty, unbounded or flat."""
    A, b = rows_of_hull(rng, max(3, k), float(rng.uniform(-3.0, 3.0)))
    extra = int(rng.integers(0, 3 * k + 1))
    th = rng.uniform(-np.pi, np.pi, size=extra)
    E = np.column_stack([np.cos(th), np.sin(th)])
    V = np.asarray(_hv.polygon_of_halfplanes(A, b)[0])  # type: ignore[index]
    h = (E @ V.T).max(axis=1)
    e = h + rng.choice([-0.3, -1e-11, 0.0, 1e-12, 1e-9, 0.5], size=extra)  # cut or above
    A, b = np.vstack([A, E]), np.concatenate([b, e])
    if kind == 1:  # nearly parallel copies (within and beyond the 1e-12 merge window)
        j = rng.integers(A.shape[0], size=3)
        t = np.arctan2(A[j, 1], A[j, 0]) + rng.choice([1e-13, 5e-13, 2e-12, 1e-9], size=3)
        A = np.vstack([A, np.column_stack([np.cos(t), np.sin(t)])])
        b = np.concatenate([b, b[j] + rng.choice([-1e-3, 0.0, 1e-3], size=3)])
    elif kind == 2:  # drop the rows of one side: unbounded
        keep = A[:, 0] < -0.1  # no normal within 95 degrees of +x
        A, b = A[keep], b[keep]
    elif kind == 3:  # a row beyond the set's far side: empty
        i = int(rng.integers(A.shape[0]))
        A, b = np.vstack([A, -A[i]]), np.concatenate([b, [-b[i] - 0.1]])
    elif kind == 4:  # an exactly opposite row at the same offset: flat (a segment)
        i = int(rng.integers(A.shape[0]))
        A, b = np.vstack([A, -A[i]]), np.concatenate([b, [-b[i]]])
    p = rng.permutation(A.shape[0])
    return np.ascontiguousarray(A[p]), np.ascontiguousarray(b[p])


@settings(max_examples=300, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(3, 90), kind=st.integers(0, 4))
def test_whole_sweep_same_as_python(seed: int, k: int, kind: int) -> None:
    """The whole routine (merge, gap test, deque sweep, both proofs) compiled: the same
    vertices and rows, bit for bit, or both None, on messy row sets up to ~360 rows (the
    kernel takes 256; above, both are the Python)."""
    rng = np.random.default_rng(seed)
    A, b = messy_rows(rng, k, kind)
    assert_same_as_python(A, b)


def test_kernel_decides_the_sweep_itself() -> None:
    """The compiled routine answers (a polygon or None, never 'not taken') on finite rows
    up to 256, including the cases the optimistic path declines, and leaves non-finite
    input to the Python."""
    from selftrig.sets import _vkernel

    rng = np.random.default_rng(11)
    codes = []
    for kind in range(5):
        for _ in range(20):
            A, b = messy_rows(rng, int(rng.integers(3, 60)), kind)
            m = A.shape[0]
            if m > _hv.POLYGON_KERNEL_ROWS:
                continue
            code = _vkernel.polygon(A, b, np.empty((m, 2)), np.empty(m, dtype=np.int64))
            ref = python_route(A, b)
            assert code == (0 if ref is None else ref[1].size)
            codes.append(code)
    assert 0 in codes and any(c > 0 for c in codes)
    A = np.array([[1.0, 0.0], [0.0, 1.0], [-0.6, -0.8]])
    for bad in (np.array([1.0, np.inf, 1.0]), np.array([1.0, np.nan, 1.0])):
        assert _vkernel.polygon(A, bad, np.empty((3, 2)), np.empty(3, dtype=np.int64)) == -1
    big = np.tile(A, (100, 1))
    assert _vkernel.polygon(big, np.ones(300), np.empty((300, 2)),
                            np.empty(300, dtype=np.int64)) == -1
