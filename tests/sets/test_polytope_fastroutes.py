"""The fast routes of the set operations (#16) give the same set as the exact H-routes.

Each test draws seeded random polytopes in n = 2..5 -- full-dimensional, flat (equality
pairs), single points, boxes given as raw rows, sets with repeated and redundant rows,
unbounded and empty sets -- builds them fresh from arrays (no cached facts), and compares
the fast route with an exact route: LP supports for the Pontryagin difference and the
linear image (one warm-started HiGHS model per set, plus a few cold scipy LPs as a second
solver path), LP supports and (n = 2) the Fourier-Motzkin lift for the Minkowski sum.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.typing import NDArray
from set_cases import scipy_support

from selftrig.errors import InvalidInputError
from selftrig.sets import Polytope, _lines3
from selftrig.sets._lp import basis_support, lp_support

Arr = NDArray[np.float64]
KINDS = ("full", "flat", "point", "box", "repeated", "unbounded", "empty")


def lp_truth(A: Arr, b: Arr, D: Arr) -> Arr:
    """max d'x over {A x <= b} by the exact LP route (one warm-started HiGHS model per
    set; inf when unbounded); raises EmptySetError if empty. Rows need not be unit."""
    norms = np.linalg.norm(A, axis=1)
    h, _ = lp_support(A / norms[:, None], b / norms, np.asarray(D, dtype=np.float64))
    return h


def rows_of(rng: np.random.Generator, n: int, kind: str, k: int = 8) -> tuple[Arr, Arr]:
    """Raw rows (not normalised, no facts) of a random set of the given kind."""
    V = rng.normal(size=(k, n)) * rng.uniform(0.3, 2.0, size=n) + rng.normal(size=n)
    if kind in ("flat", "unbounded"):
        V[:, -1] = 0.7  # a hyperplane: the hull gets an equality pair of rows
    if kind == "point":
        V = np.repeat(rng.normal(size=(1, n)), 2, axis=0)
    P = Polytope.from_vertices(V)
    A, b = np.array(P.A), np.array(P.b)
    if kind == "box":
        lo = rng.normal(size=n)
        A = np.vstack([np.eye(n), -np.eye(n)])
        b = np.concatenate([lo + rng.uniform(0.1, 2.0, size=n), -lo])
    elif kind == "repeated":
        # the same set with a duplicated row, a scaled copy and an implied row
        A = np.vstack([A, A[:1], 3.0 * A[1:2], A[2:3]])
        b = np.concatenate([b, b[:1], 3.0 * b[1:2], b[2:3] + 1.0])
    elif kind == "unbounded":
        keep = A[:, -1] < 0.5  # drop the upper side of the equality pair: a half-slab
        A, b = A[keep], b[keep]
    elif kind == "empty":
        a = rng.normal(size=n)
        A = np.vstack([A, a, -a])
        b = np.concatenate([b, [-1.0, -1.0]])  # a'x <= -1 and a'x >= 1
    scale = rng.uniform(0.5, 3.0, size=A.shape[0])
    return A * scale[:, None], b * scale


def unit_dirs(rng: np.random.Generator, n: int, k: int = 16) -> Arr:
    """Seeded unit directions, the axes included."""
    D = np.vstack([np.eye(n), -np.eye(n), rng.normal(size=(k, n))])
    return np.asarray(D / np.linalg.norm(D, axis=1, keepdims=True), dtype=np.float64)


def close(a: Arr, b: Arr, tol: float = 1e-6) -> bool:
    """Equal where finite (relative to 1 + |b|) and infinite at the same places."""
    fa, fb = np.isfinite(a), np.isfinite(b)
    if not np.array_equal(fa, fb):
        return False
    return bool(np.all(np.abs(a[fa] - b[fb]) <= tol * (1.0 + np.abs(b[fb]))))


seeds = st.integers(0, 2**32 - 1)
dims = st.integers(2, 5)


@given(seeds, dims, st.sampled_from(KINDS))
def test_difference_equals_lp_route(seed: int, n: int, kind: str) -> None:
    """P ⊖ Q has the rows of P and offsets b - h_Q(A_P) with h_Q from independent LPs."""
    rng = np.random.default_rng(seed)
    P = Polytope(*rows_of(rng, n, "full", k=12))
    AQ, bQ = rows_of(rng, n, kind, k=rng.integers(n + 1, 9))
    R = P.pontryagin_difference(Polytope(AQ, bQ))
    if kind == "empty":
        assert R.n_constraints == 0 and not R.is_empty()  # P ⊖ ∅ = R^n
        return
    h = lp_truth(AQ, bQ, np.array(P.A))
    np.testing.assert_allclose(scipy_support(AQ, bQ, np.array(P.A)[:3]), h[:3], rtol=1e-7,
                               atol=1e-7)
    if np.any(np.isinf(h)):
        assert kind == "unbounded" and R.is_empty()
        return
    np.testing.assert_array_equal(R.A, P.A)
    assert close(np.array(R.b), np.array(P.b) - h)
    # the fast route must never be on the unsafe side (a larger set) beyond rounding
    assert np.all(np.array(R.b) <= np.array(P.b) - h + 1e-9 * (1.0 + np.abs(h)))


@given(seeds, dims, st.sampled_from(KINDS))
def test_basis_supports_are_proven_or_undecided(seed: int, n: int, kind: str) -> None:
    """basis_support's decided values equal the LP supports; unbounded ones stay undecided."""
    rng = np.random.default_rng(seed)
    A, b = rows_of(rng, n, kind, k=rng.integers(n + 1, 9))
    A, b = A / np.linalg.norm(A, axis=1, keepdims=True), b / np.linalg.norm(A, axis=1)
    D = unit_dirs(rng, n)
    got = basis_support(A, b, D)
    if kind == "empty":
        assert got is None  # no feasible basic point
        return
    if got is None:  # declined (not applicable): nothing to compare
        return
    h, ok = got
    truth = lp_truth(A, b, D)
    assert np.all(np.isfinite(truth[ok]))  # a decided value is never an unbounded one
    assert close(h[ok], truth[ok], 1e-7)
    if kind != "unbounded":
        assert ok.mean() > 0.9  # the optimal basis is found for nearly every direction


@given(seeds, dims, st.sampled_from(("full", "flat", "point", "box", "repeated")),
       st.sampled_from(("full", "flat", "point", "box", "repeated")))
def test_sum_equals_exact_route(seed: int, n: int, k1: str, k2: str) -> None:
    """P ⊕ Q from vertices equals the LP supports and (n = 2) the Fourier-Motzkin lift."""
    rng = np.random.default_rng(seed)
    (A1, b1), (A2, b2) = rows_of(rng, n, k1, k=6), rows_of(rng, n, k2, k=5)
    S = Polytope(A1, b1) + Polytope(A2, b2)
    D = unit_dirs(rng, n)
    truth = lp_truth(A1, b1, D) + lp_truth(A2, b2, D)
    assert close(S.support(D), truth)
    # every facet of the fast result is valid for the true sum (nothing cut off)
    G, g = np.array(S.A), np.array(S.b)
    hG = lp_truth(A1, b1, G) + lp_truth(A2, b2, G)
    assert np.all(hG <= g + 1e-7 * (1.0 + np.abs(g)))
    if n == 2:
        P1, P2 = Polytope(A1, b1), Polytope(A2, b2)
        lift = Polytope(np.vstack([np.hstack([np.zeros_like(P1.A), P1.A]),
                                   np.hstack([P2.A, -P2.A])]),
                        np.concatenate([P1.b, P2.b]))
        exact = lift.eliminate(range(n, 2 * n), method="fourier-motzkin")
        assert exact.is_equivalent(S)


@given(seeds, dims, st.sampled_from(("full", "flat", "point", "repeated", "unbounded",
                                     "empty")))
def test_invertible_image_equals_lp_route(seed: int, n: int, kind: str) -> None:
    """M P by the H-form A M^-1 (no LP) has h_{MP}(d) = h_P(M'd); emptiness carries over."""
    rng = np.random.default_rng(seed)
    A, b = rows_of(rng, n, kind)
    M = rng.normal(size=(n, n)) + 2.0 * np.eye(n)
    Y = M @ Polytope(A, b)
    if kind == "empty":
        assert Y.is_empty()
        return
    D = unit_dirs(rng, n)
    assert close(Y.support(D), lp_truth(A, b, D @ M))
    assert Y.is_bounded() is (kind != "unbounded")


def test_image_carries_the_facts() -> None:
    """An invertible image keeps emptiness, minimality and the vertices (mapped), no LP."""
    P = Polytope.from_vertices([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    M = np.array([[2.0, 1.0], [0.0, 1.0]])
    Y = M @ P
    f = Y._facts
    assert f.empty is False and f.bounded is True and f.minimal is True
    assert f.vertices is not None
    np.testing.assert_allclose(np.sort(f.vertices, axis=0),
                               np.sort(P.vertices() @ M.T, axis=0))


def test_singleton_summand_is_a_translation() -> None:
    """P ⊕ {t} is P + t with P's rows (no hull)."""
    P = Polytope.from_vertices([[0.0, 0.0], [2.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    t = np.array([0.5, -1.0])
    S = P + Polytope.point(t)
    np.testing.assert_array_equal(S.A, P.A)
    np.testing.assert_allclose(S.b, P.b + P.A @ t)


def test_bases_are_cached_and_reused(monkeypatch: pytest.MonkeyPatch) -> None:
    """The feasible bases of a subtrahend are learned once and give the same answer again
    (the basis route: without the compiled 3-D vertex kernel, which would answer first)."""
    monkeypatch.setattr(_lines3, "HAVE_KERNEL", False)
    rng = np.random.default_rng(4)
    A, b = rows_of(rng, 3, "full", k=6)
    Q = Polytope(A, b)
    P = Polytope(*rows_of(rng, 3, "full", k=12))
    R1 = P.pontryagin_difference(Q)
    bases = Q._facts.bases
    assert bases is not None and all(not x.flags.writeable for x in bases)
    R2 = P.pontryagin_difference(Q)
    assert Q._facts.bases is bases
    np.testing.assert_array_equal(R1.b, R2.b)
    h, _ = lp_support(np.array(Q.A), np.array(Q.b), np.array(P.A))
    np.testing.assert_allclose(np.array(P.b) - np.array(R1.b), h, atol=1e-7)


@pytest.mark.skipif(not _lines3.HAVE_KERNEL, reason="compiled kernel not built")
def test_3d_subtrahend_takes_the_vertex_kernel() -> None:
    """In 3-D the subtrahend's vertices come from the line kernel (cached), and the
    difference matches the LP supports."""
    rng = np.random.default_rng(4)
    A, b = rows_of(rng, 3, "full", k=6)
    Q = Polytope(A, b)
    P = Polytope(*rows_of(rng, 3, "full", k=12))
    R = P.pontryagin_difference(Q)
    assert Q._facts.vertices is not None and Q._facts.bases is None
    h, _ = lp_support(np.array(Q.A), np.array(Q.b), np.array(P.A))
    np.testing.assert_allclose(np.array(P.b) - np.array(R.b), h, atol=1e-9)


def test_difference_of_empty_sets() -> None:
    """∅ ⊖ Q = ∅ for non-empty Q, ∅ ⊖ ∅ = R^n, and R^n ⊖ Q = R^n."""
    E = Polytope([[1.0, 0.0], [-1.0, 0.0]], [-1.0, -1.0])
    Q = Polytope.box([-1.0, -1.0], [1.0, 1.0])
    assert E.pontryagin_difference(Q).is_empty()
    assert E.pontryagin_difference(Polytope([[0.0, 1.0], [0.0, -1.0]], [-1.0, -1.0])
                                   ).n_constraints == 0
    assert Polytope.universe(2).pontryagin_difference(Q).n_constraints == 0


@pytest.mark.parametrize("A, match", [
    ([[1.0, np.nan]], "NaN or inf"),
    ([[1.0, 2.0], [3.0]], "numeric"),
    ("ab", "numeric"),
])
def test_constructor_rejects_bad_rows(A: Any, match: str) -> None:
    """The constructor's single validation pass still names the argument and the fault."""
    with pytest.raises(InvalidInputError, match=match):
        Polytope(A, [1.0] * (len(A) if isinstance(A, list) else 1))
