"""The cheap vertex routes of issue #16 agree with the exact H-routes they replace.

The LP-free vertex list (`_hv.vertices_small`), box corners, the vertex routes of the
Minkowski sum, linear image, projection and Pontryagin difference, and the BLAS thread
limit: each is cross-checked against the LP / Fourier-Motzkin / qhull route on seeded sets.
"""

from __future__ import annotations

import numpy as np
import pytest

from selftrig.sets import Polytope, _hv
from selftrig.sets._lp import lp_support
from selftrig.tolerance import DEFAULT_TOL
from strategies import same_points


def _sphere(rng: np.random.Generator, n: int, k: int, r: float = 1.0) -> np.ndarray:
    U = rng.normal(size=(k, n))
    return r * U / np.linalg.norm(U, axis=1, keepdims=True)


def _hset(V: np.ndarray) -> Polytope:
    P = Polytope.from_vertices(V)
    return Polytope(P.A, P.b)


def _dirs(rng: np.random.Generator, n: int, k: int = 40) -> np.ndarray:
    D = rng.normal(size=(k, n))
    return D / np.linalg.norm(D, axis=1, keepdims=True)


@pytest.mark.parametrize("n", [2, 3, 4, 5])
@pytest.mark.parametrize("cdd", [True, False])
def test_small_route_matches_qhull(n: int, cdd: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    """The LP-free vertex list (cdd or all row bases) equals the Chebyshev + qhull route."""
    if cdd and not _hv.have_cdd():
        pytest.skip("cdd backend not installed")
    if not cdd:
        monkeypatch.setattr(_hv, "have_cdd", lambda: False)
    rng = np.random.default_rng(10 + n)
    proved = 0
    for _ in range(5):
        P = _hset(_sphere(rng, n, 8) * rng.uniform(0.5, 2.0, size=n))
        A, b = np.asarray(P.A), np.asarray(P.b)
        V = _hv.vertices_small(A, b, DEFAULT_TOL)
        if V is None:  # declined (too many row subsets / rows): allowed, never wrong
            continue
        proved += 1
        assert same_points(V, _hv.vertices_qhull(A, b, DEFAULT_TOL), tol=1e-8)
    if cdd or n <= 3:
        assert proved >= 3


def test_small_route_declines_what_it_cannot_prove() -> None:
    """Empty, unbounded and thin sets get None (the LP route decides them)."""
    empty = (np.vstack([np.eye(2), -np.eye(2)]), np.array([1.0, 1.0, -2.0, 1.0]))
    halfplane = (np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]), np.ones(3))
    thin = (np.vstack([np.eye(3), -np.eye(3)]), np.array([1.0, 1.0, 1e-10, 1.0, 1.0, 1e-10]))
    for A, b in (empty, halfplane, thin):
        assert _hv.vertices_small(A, b, DEFAULT_TOL) is None


def test_flat_image_support_is_exact() -> None:
    """A 3-D set embedded in R^4 (slab rows): supports match h_P(M'd) (tilted-facet bug)."""
    rng = np.random.default_rng(1)
    for _ in range(60):
        P = Polytope.from_vertices(rng.normal(size=(10, 3)))
        M = rng.normal(size=(4, 3))
        Y = M @ P
        Yh = Polytope(Y.A, Y.b)
        D = _dirs(rng, 4, 16)
        np.testing.assert_allclose(Yh.support(D), P.support(D @ M), atol=1e-6, rtol=1e-6)


def test_shifted_facet_is_not_a_vertex() -> None:
    """A facet copy shifted out by 1e-9 does not leak a 1e-9 vertex into the fast route."""
    B = Polytope.box([0, 0, 0], [1, 1, 1])
    A = np.vstack([B.A, [[1.0, 0, 0]]])
    b = np.concatenate([B.b, [1.0 + 1e-9]])
    V = _hv.vertices_small(A, b, DEFAULT_TOL)  # None (declined) is allowed
    assert V is None or float(V[:, 0].max()) <= 1.0 + 1e-10
    assert float(Polytope(A, b).vertices()[:, 0].max()) <= 1.0 + 1e-10


def test_box_corners_closed_form() -> None:
    """Box vertices are the 2^n corners; a degenerate box merges its equal corners."""
    P = Polytope.box([-1.0, 0.0, 2.0], [1.0, 3.0, 5.0])
    V = P.vertices()
    assert V.shape == (8, 3)
    assert same_points(V, Polytope(P.A, P.b).vertices("qhull"), tol=1e-9)
    flat = Polytope.box([0.0, 1.0], [2.0, 1.0])
    assert same_points(flat.vertices(), np.array([[0.0, 1.0], [2.0, 1.0]]), tol=0.0)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_minkowski_vertex_route_equals_lift_and_eliminate(n: int) -> None:
    """P ⊕ Q by vertex sums equals the lifted Fourier-Motzkin H-route."""
    rng = np.random.default_rng(20 + n)
    P, Q = _hset(_sphere(rng, n, 9)), _hset(_sphere(rng, n, 5, 0.3))
    S = P + Q
    A_lift = np.vstack([np.hstack([np.zeros((P.n_constraints, n)), P.A]),
                        np.hstack([Q.A, -Q.A])])
    b_lift = np.concatenate([P.b, Q.b])
    ref = Polytope(A_lift, b_lift).eliminate(range(n, 2 * n), method="fourier-motzkin")
    assert S.is_equivalent(ref)
    D = _dirs(rng, n)
    h_true = lp_support(np.asarray(P.A), np.asarray(P.b), D)[0] + lp_support(
        np.asarray(Q.A), np.asarray(Q.b), D)[0]
    np.testing.assert_allclose(Polytope(S.A, S.b).support(D), h_true, atol=1e-8)


@pytest.mark.parametrize("n", [3, 4])
def test_linear_image_vertex_route_equals_elimination(n: int) -> None:
    """M P for a wide (n-1) x n M equals the lifted FM route {(y, x) : y = M x, x in P}."""
    rng = np.random.default_rng(30 + n)
    P = _hset(_sphere(rng, n, 10))
    M = rng.normal(size=(n - 1, n))
    Y = M @ P
    p = n - 1
    A_lift = np.vstack([np.hstack([np.eye(p), -M]), np.hstack([-np.eye(p), M]),
                        np.hstack([np.zeros((P.n_constraints, p)), P.A])])
    b_lift = np.concatenate([np.zeros(2 * p), P.b])
    ref = Polytope(A_lift, b_lift).eliminate(range(p, p + n), method="fourier-motzkin")
    assert Y.is_equivalent(ref)


@pytest.mark.parametrize("n", [3, 4])
def test_projection_of_known_vertices_equals_fm(n: int) -> None:
    """eliminate() of a set with known vertices (hull route) equals Fourier-Motzkin."""
    rng = np.random.default_rng(40 + n)
    V = _sphere(rng, n, 14)
    P = Polytope.from_vertices(V)
    assert P.has_vrep
    fast = P.eliminate([n - 1])
    ref = Polytope(P.A, P.b).eliminate([n - 1], method="fourier-motzkin")
    assert fast.is_equivalent(ref)


@pytest.mark.parametrize("n", [2, 3, 5])
def test_pontryagin_small_subtrahend_equals_lp(n: int) -> None:
    """P ⊖ W with an H-only small W (vertex supports) equals b - h_W(A) by LPs."""
    rng = np.random.default_rng(50 + n)
    P, W = _hset(_sphere(rng, n, 12)), _hset(_sphere(rng, n, 6, 0.2))
    R = P.pontryagin_difference(W)
    h = lp_support(np.asarray(W.A), np.asarray(W.b), np.asarray(P.A))[0]
    np.testing.assert_allclose(np.asarray(R.b), np.asarray(P.b) - h, atol=1e-8)


def test_single_blas_limits_and_restores() -> None:
    """Inside single_blas every BLAS library runs one thread; the old counts come back."""
    pytest.importorskip("threadpoolctl")
    libs = _hv._blas_libs()
    if not libs:
        pytest.skip("no BLAS library visible to threadpoolctl")
    before = [c.get_num_threads() for c in libs]
    with _hv.single_blas():
        assert all(c.get_num_threads() == 1 for c in libs)
        with _hv.single_blas():  # re-entrant
            assert all(c.get_num_threads() == 1 for c in libs)
    assert [c.get_num_threads() for c in libs] == before


@pytest.mark.parametrize("n", [2, 3, 4, 5])
def test_cdd_route_proves_twelve_vertex_sets(n: int) -> None:
    """cdd's float rounding (~4e-12 in 5-D) does not make the LP-free route decline."""
    if not _hv.have_cdd():
        pytest.skip("cdd backend not installed")
    rng = np.random.default_rng(7 + n)
    V0 = _sphere(rng, n, 12) * rng.uniform(0.5, 2.0, size=n)
    P = _hset(V0)
    V = _hv.vertices_small(np.asarray(P.A), np.asarray(P.b), DEFAULT_TOL)
    assert V is not None
    assert same_points(V, Polytope.from_vertices(V0).vertices(), tol=1e-8)


def test_blas1_limits_only_large_inputs() -> None:
    """blas1 leaves small kernels alone (no get/set cost) and limits large ones to 1 thread."""
    pytest.importorskip("threadpoolctl")
    libs = _hv._blas_libs()
    if not libs or all(c.get_num_threads() == 1 for c in libs):
        pytest.skip("no multi-threaded BLAS library visible to threadpoolctl")
    before = [c.get_num_threads() for c in libs]

    @_hv.blas1
    def probe(*args: object) -> list[int]:
        return [c.get_num_threads() for c in libs]

    small = np.zeros((_hv.BLAS_SMALL // 2, 2))
    assert probe(small) == before
    assert probe(Polytope.box(np.zeros(3), np.ones(3))) == before
    big = np.zeros((_hv.BLAS_SMALL, 2))
    assert probe(big) == [1] * len(libs)
    assert probe(Polytope(np.vstack([np.eye(2)] * _hv.BLAS_SMALL), np.ones(2 * _hv.BLAS_SMALL))
                 ) == [1] * len(libs)
    assert [c.get_num_threads() for c in libs] == before


@pytest.mark.parametrize("n", [2, 3, 4])
def test_invertible_image_of_small_set_is_lp_free_and_exact(n: int) -> None:
    """M P (invertible M, H-only small P) skips the emptiness LP and equals h_P(M'd)."""
    rng = np.random.default_rng(60 + n)
    P = _hset(_sphere(rng, n, 10))
    M = rng.normal(size=(n, n)) + 2.0 * np.eye(n)
    Y = M @ P
    D = _dirs(rng, n)
    h_lp = lp_support(np.asarray(P.A), np.asarray(P.b), D @ M)[0]
    np.testing.assert_allclose(Polytope(Y.A, Y.b).support(D), h_lp, atol=1e-7)
    np.testing.assert_allclose(Y.support(D), h_lp, atol=1e-7)  # mapped generators
