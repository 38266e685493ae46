"""The compiled row normalisation of the constructor against its numpy specification (#16).

``_vkernel.unit_rows`` and the specification ``polytope._unit_rows_numpy`` both sum the
squares of a row in column order (``_redundancy.row_norms``), so they must make the same
decision on every input (finite, NaN, inf, zero rows, overflowing rows) and give the
same bits when they apply; so must the constructor with and without the kernel.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from set_cases import Arr

from selftrig.errors import InvalidInputError
from selftrig.sets import Polytope, _lines3
from selftrig.sets._redundancy import normalise_rows
from selftrig.sets.polytope import _unit_rows_numpy
from selftrig.tolerance import DEFAULT_TOL

needs_kernel = pytest.mark.skipif(not _lines3.HAVE_KERNEL, reason="compiled kernel not built")

ZERO = DEFAULT_TOL.zero
SPECIAL = [0.0, -0.0, 1e-300, 1e-160, 1e154, 1e200, 1.7e308, np.inf, -np.inf, np.nan]


def both(A: Arr, b: Arr) -> tuple[bool, Arr, Arr, bool, Arr, Arr]:
    """(decision, A, b) of the kernel and of the specification, each on its own copies."""
    Ak, bk = np.array(A, order="C"), np.array(b)
    As, bs = np.array(A, order="C"), np.array(b)
    ok_k = _lines3._vkernel.unit_rows(Ak, bk, A.shape[1], ZERO)
    ok_s = _unit_rows_numpy(As, bs, ZERO)
    return ok_k, Ak, bk, ok_s, As, bs


@needs_kernel
@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, 60), n=st.integers(1, 12),
       scale=st.sampled_from([1e-150, 1e-8, 1.0, 1e8, 1e150]))
def test_same_bits(seed: int, m: int, n: int, scale: float) -> None:
    """Random finite rows at scales from 1e-150 (norms below ``zero``: both decline) to
    1e150: the same decision, and when both apply the same bits and unit rows."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(m, n)) * scale
    b = rng.normal(size=m) * scale
    ok_k, Ak, bk, ok_s, As, bs = both(A, b)
    assert ok_k == ok_s == (scale > 1e-100)
    assert np.array_equal(Ak, As) and np.array_equal(bk, bs)
    if ok_k:
        np.testing.assert_allclose(np.linalg.norm(Ak, axis=1), 1.0, rtol=1e-15)


@needs_kernel
def test_mixed_scales_bit_for_bit() -> None:
    """Rows of very different scales (1e-5 to 1e100) in one set: the same bits."""
    rng = np.random.default_rng(3)
    A = rng.normal(size=(500, 4)) * 10.0 ** rng.integers(-5, 100, size=(500, 1))
    b = rng.normal(size=500)
    ok_k, Ak, bk, ok_s, As, bs = both(A, b)
    assert ok_k and ok_s
    assert np.array_equal(Ak, As) and np.array_equal(bk, bs)


@needs_kernel
@pytest.mark.parametrize("value", SPECIAL)
@pytest.mark.parametrize("where", ["A", "b"])
def test_same_decision_on_special_values(value: float, where: str) -> None:
    """One special entry (zero, tiny, huge, inf, NaN) in A or b: the same decision, and
    nothing written when declined (the exact tests then see the caller's values)."""
    rng = np.random.default_rng(11)
    A = rng.normal(size=(6, 3))
    b = rng.uniform(0.5, 1.5, size=6)
    if where == "A":
        A[2] = value  # a whole row: zero, tiny (norm below zero), overflowing, non-finite
    else:
        b[4] = value
    ok_k, Ak, bk, ok_s, _, _ = both(A, b)
    assert ok_k == ok_s
    if not ok_k:
        assert np.array_equal(Ak, A, equal_nan=True) and np.array_equal(bk, b, equal_nan=True)


def test_constructor_same_set_with_and_without_the_kernel(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """``Polytope(A, b)`` with the kernel and with the numpy path: the same rows bit for
    bit (and normalise_rows' rows), and the same typed errors for NaN / inf; a zero row
    with b >= 0 is dropped by both."""
    rng = np.random.default_rng(7)
    A = rng.normal(size=(9, 4))
    b = rng.uniform(0.2, 1.0, size=9)
    P = Polytope(A, b)
    An, bn, _ = normalise_rows(A, b, DEFAULT_TOL)
    np.testing.assert_array_max_ulp(P.A, An, maxulp=2)
    np.testing.assert_array_max_ulp(P.b, bn, maxulp=2)
    Az = np.vstack([A, np.zeros((1, 4))])
    bz = np.concatenate([b, [1.0]])
    with_kernel = Polytope(Az, bz)
    monkeypatch.setattr(_lines3, "_vkernel", None)
    without = Polytope(Az, bz)
    assert with_kernel.A.shape == without.A.shape == (9, 4)
    assert np.array_equal(with_kernel.A, without.A)
    assert np.array_equal(with_kernel.b, without.b)
    for bad in (np.nan, np.inf):
        Ab = A.copy()
        Ab[0, 1] = bad
        with pytest.raises(InvalidInputError, match="`A` contains NaN or inf"):
            Polytope(Ab, b)
    monkeypatch.undo()
    for bad in (np.nan, np.inf):
        Ab = A.copy()
        Ab[0, 1] = bad
        with pytest.raises(InvalidInputError, match="`A` contains NaN or inf"):
            Polytope(Ab, b)


def test_fortran_order_and_views() -> None:
    """A Fortran-ordered A and a strided b are copied to C order first: same set."""
    rng = np.random.default_rng(9)
    A = rng.normal(size=(7, 3))
    b = rng.uniform(0.5, 1.5, size=14)[::2]
    P = Polytope(np.asfortranarray(A), b)
    Q = Polytope(A, np.ascontiguousarray(b))
    assert np.array_equal(P.A, Q.A) and np.array_equal(P.b, Q.b)


@needs_kernel
def test_bad_buffers() -> None:
    """Shapes that do not match (A of another size than m n, read-only buffers) are
    refused: False or a TypeError, never a write out of bounds."""
    kern = _lines3._vkernel
    A = np.ones((4, 3))
    assert kern.unit_rows(A, np.ones(5), 3, ZERO) is False
    assert kern.unit_rows(A, np.ones(4), 0, ZERO) is False
    ro = np.ones((4, 3))
    ro.setflags(write=False)
    with pytest.raises((TypeError, BufferError)):
        kern.unit_rows(ro, np.ones(4), 3, ZERO)


@needs_kernel
@pytest.mark.parametrize("n", [3, 4])
def test_direct_kernel_route_declined_once(monkeypatch: pytest.MonkeyPatch, n: int) -> None:
    """``_vertices_closed_form`` calls the small-set kernel of its dimension directly (3-D
    lines, basic solutions from 4-D); when it declines, ``vertices_small`` takes the rest of
    its chain without running that kernel again, and the vertices are still complete."""
    from scipy.spatial import ConvexHull

    from selftrig.sets import _hv, polytope

    rng = np.random.default_rng(40 + n)
    h = ConvexHull(rng.normal(size=(10, n)))
    A, b = h.equations[:, :-1], -h.equations[:, -1]
    calls = []
    name, owner = ("vertices_3d_fast", _lines3) if n == 3 else ("vertices_basic", _hv)

    def declined(*args: object) -> None:
        calls.append(1)
        return None

    monkeypatch.setattr(owner, name, declined)
    # the edge walk (through degenerate vertices too) would answer a hull's facets first
    monkeypatch.setattr(polytope, "_pivot_vertices", lambda *args: None)
    V = Polytope(A, b).vertices()
    assert len(calls) == 1
    got = {tuple(np.round(v, 9)) for v in V}
    want = {tuple(np.round(v, 9)) for v in h.points[h.vertices]}
    assert got == want


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 25))
def test_row_norms_sum_left_to_right(seed: int, n: int) -> None:
    """``row_norms`` is the square root of the squares summed left to right, each term
    rounded (the order the kernel and ``normalise_rows`` share), bit for bit against a
    Python loop; overflowing rows give inf (the callers rescale those)."""
    import math

    from selftrig.sets._redundancy import row_norms

    rng = np.random.default_rng(seed)
    A = rng.normal(size=(20, n)) * 10.0 ** rng.integers(-3, 4, size=(20, 1))
    A[0] = 1e200
    want = []
    for row in A.tolist():
        acc = 0.0
        for a in row:
            acc += a * a
        want.append(math.sqrt(acc))
    got = row_norms(A)
    assert got[0] == np.inf and want[0] == math.inf
    assert got.tolist() == want
