"""Issue #16, fixed costs: the faster small-set paths give the same bits and keep every check.

The constructor's 2-D row normalisation in Python floats, the 2-D angular sweep (one pass,
sorted by angle alone on its optimistic path), the leaner record updates, the direct
condition-number test of ``linear_image`` and the BLAS-limit bypass for small operands
are compared with the slower formulations they replace: ``normalise_rows``, a reference
copy of the earlier sweep (kept below as the specification), ``np.linalg.cond`` and
``_hv.blas1``'s own size rule.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from selftrig.errors import DimensionMismatchError, InvalidInputError
from selftrig.sets import Polytope, _hv
from selftrig.sets import polytope as polytope_module
from selftrig.sets._redundancy import normalise_rows
from selftrig.sets.polytope import _cond_below, _unit_rows_2d
from selftrig.tolerance import DEFAULT_TOL


# ---------------------------------------------------------------- reference sweep
def _ref_certify(A: np.ndarray, b: np.ndarray, rows: list[int]) -> np.ndarray | None:
    """The earlier _polygon_certify (two passes, numpy check), as the specification."""
    ax = [float(A[i, 0]) for i in rows]
    ay = [float(A[i, 1]) for i in rows]
    bb = [float(b[i]) for i in rows]
    verts = []
    for j in range(len(rows)):
        x1, y1, c1 = ax[j], ay[j], bb[j]
        x2, y2, c2 = ax[(j + 1) % len(rows)], ay[(j + 1) % len(rows)], bb[(j + 1) % len(rows)]
        sn = x1 * y2 - y1 * x2
        if sn < _hv.POLYGON_SIN_MIN:
            return None
        verts.append(((c1 * y2 - c2 * y1) / sn, (x1 * c2 - x2 * c1) / sn))
    min_len = 1e-12 * (1.0 + max(abs(c) for c in bb))
    for j in range(len(rows)):
        (x0, y0), (x1, y1) = verts[j - 1], verts[j]
        if not (y1 - y0) * ax[j] - (x1 - x0) * ay[j] > min_len:
            return None
    V = np.array(verts)
    if not float((V @ A.T - b).max()) <= 1e-10 * (1.0 + float(np.abs(b).min())):
        return None
    return V


def _ref_sweep(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The earlier polygon_of_halfplanes (tuple sort, merge, gap test, deque), verbatim logic."""
    m = A.shape[0]
    if m < 3:
        return None
    ang = [math.atan2(float(A[i, 1]), float(A[i, 0])) for i in range(m)]
    order: list[int] = []
    last = -10.0
    for t, _, i in sorted(zip(ang, b.tolist(), range(m), strict=True)):
        if t - last > 1e-12:
            order.append(i)
            last = t
    if len(order) < 3:
        return None
    srt = [ang[i] for i in order]
    gap = max(srt[j + 1] - srt[j] for j in range(len(srt) - 1))
    if max(gap, srt[0] + 2.0 * math.pi - srt[-1]) >= math.pi - 1e-9:
        return None
    if len(order) <= 64:
        V0 = _ref_certify(A, b, order)
        if V0 is not None:
            return V0, np.asarray(order, dtype=np.int64)
    ax, ay, bb = A[order, 0].tolist(), A[order, 1].tolist(), b[order].tolist()
    eps_in = 1e-13 * (1.0 + float(np.abs(b).max()))

    def meet(i: int, j: int) -> tuple[float, float] | None:
        det = ax[i] * ay[j] - ay[i] * ax[j]
        if abs(det) < 1e-14:
            return None
        return ((bb[i] * ay[j] - bb[j] * ay[i]) / det, (ax[i] * bb[j] - ax[j] * bb[i]) / det)

    def out(k: int, p: tuple[float, float]) -> bool:
        return ax[k] * p[0] + ay[k] * p[1] >= bb[k] - eps_in

    dq: list[int] = []
    for k in range(len(order)):
        for end in (-1, 0):
            while len(dq) >= 2:
                p = meet(dq[-2], dq[-1]) if end == -1 else meet(dq[0], dq[1])
                if p is None:
                    return None
                if not out(k, p):
                    break
                dq.pop(end)
        dq.append(k)
    for end in (-1, 0):
        while len(dq) >= 3:
            p = meet(dq[-2], dq[-1]) if end == -1 else meet(dq[0], dq[1])
            if p is None:
                return None
            if not out(dq[0] if end == -1 else dq[-1], p):
                break
            dq.pop(end)
    if len(dq) < 3:
        return None
    rows = [order[i] for i in dq]
    V = _ref_certify(A, b, rows)
    return None if V is None else (V, np.asarray(rows, dtype=np.int64))


def _rows_case(seed: int, kind: int) -> tuple[np.ndarray, np.ndarray]:
    """Seeded 2-D row sets: hull facets, duplicates, near-parallel, redundant, open, thin."""
    rng = np.random.default_rng(seed)
    if kind == 0:  # random normals and offsets: empty, unbounded, redundant mixed
        m = int(rng.integers(3, 40))
        A = rng.normal(size=(m, 2))
        A /= np.linalg.norm(A, axis=1, keepdims=True)
        return A, rng.normal(size=m) + rng.uniform(0.0, 2.0)
    P = Polytope.from_vertices(rng.normal(size=(int(rng.integers(3, 30)), 2)))
    A, b = np.array(P.A), np.array(P.b)
    if kind == 1:  # facets of a hull, shuffled
        perm = rng.permutation(A.shape[0])
        return A[perm], b[perm]
    if kind == 2:  # exact duplicates, some looser, some 1e-13 tighter
        idx = rng.integers(0, A.shape[0], size=int(rng.integers(1, 8)))
        shift = rng.choice([0.0, 0.1, 1e-13, -1e-13], size=idx.size)
        A, b = np.vstack([A, A[idx]]), np.concatenate([b, b[idx] + shift])
    elif kind == 3:  # near-parallel copies (angles 1e-13 .. 1e-6 apart)
        idx = rng.integers(0, A.shape[0], size=3)
        E = A[idx] + rng.normal(size=(3, 2)) * rng.choice([1e-13, 1e-9, 1e-6])
        E /= np.linalg.norm(E, axis=1, keepdims=True)
        A, b = np.vstack([A, E]), np.concatenate([b, b[idx]])
    elif kind == 4:  # many rows on a circle (beyond the optimistic 64), some loose
        t = np.sort(rng.uniform(-np.pi, np.pi, size=int(rng.integers(60, 90))))
        A = np.c_[np.cos(t), np.sin(t)]
        b = 1.0 + rng.uniform(0.0, 1e-3, size=t.size) * (rng.random(t.size) < 0.5)
    elif kind == 5:  # normals within a half-turn: unbounded
        t = rng.uniform(0.0, 0.99 * np.pi, size=int(rng.integers(3, 12)))
        A, b = np.c_[np.cos(t), np.sin(t)], np.ones(t.size)
    perm = rng.permutation(A.shape[0])
    return np.ascontiguousarray(A[perm]), np.ascontiguousarray(b[perm])


@given(seed=st.integers(0, 2**32 - 1), kind=st.integers(0, 5))
def test_sweep_is_bit_identical_to_the_reference(seed: int, kind: int) -> None:
    """The one-pass sweep returns the reference sweep's vertices and rows, bit for bit."""
    A, b = _rows_case(seed, kind)
    got, ref = _hv.polygon_of_halfplanes(A, b), _ref_sweep(A, b)
    if ref is None:
        assert got is None
        return
    assert got is not None
    assert np.array_equal(got[0], ref[0]) and got[0].shape == ref[0].shape
    assert np.array_equal(got[1], ref[1]) and got[1].dtype == np.int64


def test_sweep_reference_cases_cover_both_outcomes() -> None:
    """The seeded cases above include proven polygons, merged duplicates and declines."""
    outcomes = {(kind, _ref_sweep(*_rows_case(s, kind)) is None)
                for kind in range(6) for s in range(30)}
    assert {(1, False), (2, False), (3, False), (4, False), (5, True), (0, True)} <= outcomes


def test_sweep_declines_a_missing_edge_and_an_infeasible_vertex() -> None:
    """A dropped facet, a tangent row or a cut vertex makes the proof refuse (no LP)."""
    P = Polytope.from_vertices(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]))
    A, b = np.array(P.A), np.array(P.b)
    assert _hv.polygon_of_halfplanes(A, b) is not None
    assert _hv.polygon_of_halfplanes(A[1:], b[1:]) is None  # unbounded
    # a cut through a corner: the sweep keeps it as a fifth edge, proven
    cut = np.array([[1.0, 1.0]]) / math.sqrt(2.0)
    res = _hv.polygon_of_halfplanes(np.vstack([A, cut]), np.concatenate([b, [2.5 / math.sqrt(2)]]))
    assert res is not None and res[0].shape == (5, 2)
    # a tangent row through a vertex only: refused as an edge, dropped as redundant
    res = _hv.polygon_of_halfplanes(np.vstack([A, cut]), np.concatenate([b, [3.0 / math.sqrt(2)]]))
    assert res is not None and res[0].shape == (4, 2) and 4 not in res[1].tolist()


# ---------------------------------------------------------------- constructor
def _extreme_rows(seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    m = int(rng.integers(1, 25))
    A = rng.normal(size=(m, 2)) * 10.0 ** rng.integers(-160, 150, size=(m, 1))
    if seed % 3 == 0:
        A[:, int(rng.integers(0, 2))] = rng.choice([0.0, 5e-324, 1e-310, -0.0], size=m)
    return A, rng.normal(size=m) * 10.0 ** rng.integers(-300, 300, size=m)


@pytest.mark.parametrize("seed", range(300))
def test_unit_rows_2d_is_normalise_rows_bit_for_bit(seed: int) -> None:
    """Python-float normalisation equals normalise_rows' common case on extreme values."""
    A, b = _extreme_rows(seed)
    got = _unit_rows_2d(A, b, DEFAULT_TOL.zero)
    An, bn, empty = normalise_rows(A, b, DEFAULT_TOL)
    norms = np.sqrt(np.einsum("ij,ij->i", A, A))
    common = bool(np.all(norms > DEFAULT_TOL.zero) and np.all(np.isfinite(norms))
                  and np.all(np.isfinite(norms + b)))
    assert (got is not None) == common
    if got is not None:
        assert np.array_equal(got[0], An) and np.array_equal(got[1], bn) and not empty
    P = Polytope(A, b)  # whichever route the constructor takes, normalise_rows' bits
    if not empty:
        assert np.array_equal(P.A, An) and np.array_equal(P.b, bn)


def test_unit_rows_2d_on_many_random_rows() -> None:
    """48 000 random rows (both signs; bit patterns of all exponents): normalise_rows' bits."""
    rng = np.random.default_rng(11)
    # rows of one magnitude (a fused or reordered sum of squares differs on ~1 in 6 of
    # them) and, a quarter of them, random bit patterns (every exponent, subnormals)
    X = rng.normal(size=(2000, 24, 2)) * 10.0 ** rng.integers(-8, 9, size=(2000, 24, 1))
    bits = rng.integers(0, 2**63 - 2**52, size=(500, 24, 2), dtype=np.int64)
    X[:500] = np.clip(bits.view(np.float64) * rng.choice([-1.0, 1.0], size=(500, 24, 2)),
                      -1e150, 1e150)  # finite squares: the common case of both routes
    for A in X:
        b = rng.normal(size=24)
        got = _unit_rows_2d(A, b, DEFAULT_TOL.zero)
        An, bn, _ = normalise_rows(A, b, DEFAULT_TOL)
        if got is None:  # only rows of norm <= zero decline here
            assert np.sqrt(np.einsum("ij,ij->i", A, A)).min() <= DEFAULT_TOL.zero
            continue
        assert np.array_equal(got[0], An) and np.array_equal(got[1], bn)


@pytest.mark.parametrize("n,m", [(2, 12), (2, 40), (3, 12), (1, 3), (5, 30)])
def test_constructor_rows_are_normalise_rows(n: int, m: int) -> None:
    """Both constructor routes (Python 2-D, numpy) store normalise_rows' rows, read-only."""
    rng = np.random.default_rng(n * 100 + m)
    A, b = rng.normal(size=(m, n)) * 3.0, rng.uniform(0.5, 2.0, size=m)
    P = Polytope(A.tolist(), b.tolist())
    An, bn, _ = normalise_rows(A, b, DEFAULT_TOL)
    assert np.array_equal(P.A, An) and np.array_equal(P.b, bn)
    assert P.A.flags.c_contiguous and not P.A.flags.writeable and not P.b.flags.writeable
    assert P.A.base is None and P.b.base is None  # no writeable base behind the freeze
    assert P._facts is polytope_module._FRESH


@pytest.mark.parametrize("m", [3, 30])  # the Python 2-D route and the numpy route
@pytest.mark.parametrize("where,value,error", [
    ("A", np.nan, InvalidInputError), ("A", np.inf, InvalidInputError),
    ("b", np.nan, InvalidInputError), ("b", -np.inf, InvalidInputError),
])
def test_constructor_still_rejects_non_finite_input(m: int, where: str, value: float,
                                                      error: type[Exception]) -> None:
    """NaN or inf anywhere in A or b raises the typed error naming the argument."""
    rng = np.random.default_rng(m)
    A, b = rng.normal(size=(m, 2)), np.ones(m)
    if where == "A":
        A[m // 2, 1] = value
    else:
        b[m - 1] = value
    with pytest.raises(error, match=f"`{where}`"):
        Polytope(A, b)


def test_constructor_shape_errors_and_zero_rows_unchanged() -> None:
    """Shapes, types, zero rows and overflowing norms take the exact checks as before."""
    with pytest.raises(DimensionMismatchError, match="`b`"):
        Polytope(np.ones((3, 2)), np.ones(2))
    with pytest.raises(InvalidInputError, match="`A`"):
        Polytope("abc", [1.0])
    with pytest.raises(InvalidInputError, match="`b`"):
        Polytope(np.ones((3, 2)), ["x", "y", "z"])
    with pytest.raises(DimensionMismatchError, match="`A`"):
        Polytope(np.ones(3), np.ones(3))
    # a zero row 0 x <= -1: the canonical empty set; 0 x <= 1: dropped
    assert Polytope([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [-1.0, 1.0, 1.0])._facts.empty is True
    P = Polytope([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [1.0, 1.0, 1.0])
    assert P.n_constraints == 2
    # norms beyond ~1e154 overflow the Python square too: normalise_rows' rescue
    big = Polytope([[1e200, 0.0], [0.0, 1.0], [-1.0, -1.0]], [1e200, 1.0, 1.0])
    assert np.allclose(big.A[0], [1.0, 0.0]) and big.b[0] == 1.0


# ---------------------------------------------------------------- records and routes
def test_learn_on_a_fresh_record_and_on_a_decided_one() -> None:
    """The shared fresh records are never mutated; decided facts keep their first value."""
    A = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]])
    P, Q = Polytope(A, np.ones(3)), Polytope(A, np.ones(3))
    assert P._facts is Q._facts is polytope_module._FRESH
    V = P.vertices()
    assert P._facts.vertices is V and P._facts.empty is False and P._facts.bounded is True
    assert Q._facts is polytope_module._FRESH and polytope_module._FRESH.vertices is None
    assert P.vertices() is V and not V.flags.writeable and V.base is None
    rec = P._facts
    P._learn(empty=True, bounded=None, minimal=True)  # empty is decided: ignored
    assert P._facts.empty is False and P._facts.minimal is True and P._facts.vertices is V
    assert rec.minimal is False  # replaced, not mutated
    # a difference of a set known bounded shares the bounded record, else the fresh one
    D = Polytope(A, np.ones(3)).pontryagin_difference(Polytope.box([-0.1, -0.1], [0.1, 0.1]))
    E = Polytope.box([-2.0, -2.0], [2.0, 2.0]).pontryagin_difference(Q)
    assert E._facts is polytope_module._BOUNDED and D._facts is polytope_module._FRESH
    E.is_empty()
    assert E._facts is not polytope_module._BOUNDED and polytope_module._BOUNDED.empty is None


def test_vertices_with_tol_or_backend_still_enumerate() -> None:
    """A given tol or backend skips the LP-free route and returns the same vertex set."""
    P = Polytope.from_vertices(np.random.default_rng(3).normal(size=(9, 2)))
    H = Polytope(np.asarray(P.A), np.asarray(P.b))
    for V in (H.vertices(tol=DEFAULT_TOL), H.vertices(backend="qhull"), H.vertices()):
        assert np.allclose(np.unique(np.round(V, 9), axis=0),
                           np.unique(np.round(P.vertices(), 9), axis=0))


@pytest.mark.parametrize("seed", range(40))
def test_cond_below_is_np_linalg_cond(seed: int) -> None:
    """The direct singular-value test gives np.linalg.cond's verdict, at the limit too."""
    rng = np.random.default_rng(seed)
    n = 2 + seed % 3
    M = rng.normal(size=(n, n))
    if seed % 4 == 1:
        M[0] = M[1]  # singular
    elif seed % 4 == 2:  # a condition number within ulps of the limit
        U, _, Vt = np.linalg.svd(M)
        s = np.ones(n)
        s[-1] = 1e-10 * (1.0 + (seed % 5 - 2) * 2.0**-52)
        M = U @ np.diag(s) @ Vt
    elif seed % 4 == 3:
        M = np.zeros((n, n))
    for limit in (1e10, float(np.linalg.cond(M)) if np.isfinite(np.linalg.cond(M)) else 1.0):
        assert _cond_below(M, limit) == bool(np.linalg.cond(M) < limit)


@contextlib.contextmanager
def _count_limits(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[int]]:
    calls: list[int] = []
    real = _hv.single_blas

    @contextlib.contextmanager
    def counting() -> Iterator[None]:
        calls.append(1)
        with real():
            yield

    monkeypatch.setattr(_hv, "single_blas", counting)
    yield calls


@pytest.mark.parametrize("rows", [6, 200])
def test_blas_limit_follows_blas1_rule(monkeypatch: pytest.MonkeyPatch, rows: int) -> None:
    """Difference, sum and image take the BLAS limit exactly when _hv.blas1 would."""
    rng = np.random.default_rng(rows)
    t = np.linspace(0.0, 2.0 * np.pi, rows, endpoint=False)
    P = Polytope(np.c_[np.cos(t), np.sin(t)], np.ones(rows))
    W = Polytope.box([-0.1, -0.1], [0.1, 0.1])
    M = rng.normal(size=(2, 2)) + 3.0 * np.eye(2)
    large = P.A.size > _hv.BLAS_SMALL
    with _count_limits(monkeypatch) as calls:
        for op in (lambda: P + W, lambda: P.linear_image(M)):
            before = len(calls)
            op()
            assert (len(calls) > before) == large
        before = len(calls)
        P.pontryagin_difference(W)  # a 1,600-term product at most: never limited
        assert len(calls) == before


def test_difference_limit_follows_the_product_size(monkeypatch: pytest.MonkeyPatch) -> None:
    """The difference takes the BLAS limit where OpenBLAS would thread the product of its
    rows with the subtrahend's vertices (300 rows x 10 x 2^10 box corners), not before."""
    rng = np.random.default_rng(0)
    n = 10
    A = rng.normal(size=(300, n))
    P = Polytope(np.vstack([A, np.eye(n), -np.eye(n)]), np.ones(320) * 5.0)
    W = Polytope.box(-0.01 * np.ones(n), 0.01 * np.ones(n))
    small = Polytope(np.vstack([A[:30], np.eye(n), -np.eye(n)]), np.ones(50) * 5.0)
    with _count_limits(monkeypatch) as calls:
        P.pontryagin_difference(W)
        assert len(calls) == 1
        Polytope.box(-np.ones(3), np.ones(3)).pontryagin_difference(
            Polytope.box(-0.1 * np.ones(3), 0.1 * np.ones(3)))
        assert len(calls) == 1
        small.pontryagin_difference(Polytope.box(-0.1 * np.ones(n), 0.1 * np.ones(n)))
        assert len(calls) == 2  # 50 x 10 x 1,024 = 512,000 >= 2^18
