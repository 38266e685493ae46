"""LP-free completeness certificate of vertex lists (issue #16) and the backends' cross-checks."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from set_cases import brute_vertices, same_points, simple_rows, sphere_hull_rows

from selftrig.errors import SolverError
from selftrig.sets import Polytope, _hv, _lines3
from selftrig.sets._hv import (
    _complete_list,
    _simple_certificate,
    _simplicial_certificate,
    _verify_complete,
    certify_complete,
    have_cdd,
    vertices_cdd,
    vertices_qhull,
)
from selftrig.sets._lp import lp_support
from selftrig.tolerance import DEFAULT_TOL

needs_cdd = pytest.mark.skipif(not have_cdd(), reason="cdd backend (pycddlib) not installed")


def pyramid() -> tuple[np.ndarray, np.ndarray]:
    """A square pyramid: a degenerate apex (4 rows) and a non-simplicial base."""
    V = np.array([[1, 1, 0], [1, -1, 0], [-1, 1, 0], [-1, -1, 0], [0, 0, 1.5]], float)
    P = Polytope.from_vertices(V)
    return np.array(P.A), np.array(P.b)


def cross_polytope(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The cross-polytope (the cube's dual): 2^n simplex facets, 2n degenerate vertices."""
    S = np.array(list(itertools.product([-1.0, 1.0], repeat=n))) / np.sqrt(n)
    return S, np.ones(S.shape[0]) / np.sqrt(n)


def incidence(V: np.ndarray, A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The certificate's vertex-row incidence."""
    return (b - V @ A.T) <= _hv.INC_ACTIVE * (1.0 + np.abs(b))


@pytest.mark.parametrize("n", [2, 3, 4])
def test_simplicial_proof_accepts_hulls_of_points(n: int) -> None:
    """Hulls of random points (degenerate vertices, simplex facets) take the facet proof."""
    rng = np.random.default_rng(10 + n)
    A, b = sphere_hull_rows(rng, n, 10)
    V = brute_vertices(A, b)
    if n > 2:
        assert np.any(incidence(V, A, b).sum(axis=1) > n)  # degenerate: no simple proof
    idx = _simplicial_certificate(V, A, b, incidence(V, A, b), DEFAULT_TOL,
                                  radius=1.0 + float(np.abs(V).max()))
    assert idx is not None and idx.size == V.shape[0]
    assert same_points(certify_complete(V, A, b, DEFAULT_TOL), V)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_simple_proof_accepts_generic_h_polytopes(n: int) -> None:
    """Generic H-polytopes (simple vertices) take the edge proof; vertices re-solved exactly."""
    rng = np.random.default_rng(20 + n)
    A, b = simple_rows(rng, n, 4 * n)
    V = brute_vertices(A, b)
    X = _simple_certificate(V, A, b, incidence(V, A, b))
    assert X is not None
    assert same_points(X, V, atol=1e-9)
    assert np.all(b[:, None] + 1e-12 >= A @ X.T)


@pytest.mark.parametrize("maker", ["hull", "simple"])
@pytest.mark.parametrize("n", [2, 3, 4])
def test_planted_missing_vertex_is_rejected(maker: str, n: int) -> None:
    """Dropping any one vertex of a proven list makes the certificate decline."""
    rng = np.random.default_rng(30 + n)
    A, b = sphere_hull_rows(rng, n, 9) if maker == "hull" else simple_rows(rng, n, 3 * n)
    V = brute_vertices(A, b)
    assert certify_complete(V, A, b, DEFAULT_TOL) is not None
    for j in range(V.shape[0]):
        assert certify_complete(np.delete(V, j, axis=0), A, b, DEFAULT_TOL) is None


def test_planted_missing_vertex_fails_the_full_check() -> None:
    """_verify_complete (certificate, then hull and LPs) rejects a list short of one vertex."""
    A, b = sphere_hull_rows(np.random.default_rng(5), 3, 12)
    V = brute_vertices(A, b)
    _verify_complete(V, A, b, DEFAULT_TOL, "test")
    with pytest.raises(SolverError, match="missed vertices"):
        _verify_complete(V[1:], A, b, DEFAULT_TOL, "test")


def test_vertex_moved_inside_by_1e7_is_caught() -> None:
    """A vertex shifted 1e-7 inward (below the old 1e-6 LP threshold) is reported missing."""
    P = Polytope.box(-np.ones(3), np.ones(3))
    A, b = np.asarray(P.A), np.asarray(P.b)
    V = brute_vertices(A, b)
    V[0] *= 1.0 - 1e-7
    assert certify_complete(V, A, b, DEFAULT_TOL) is None
    with pytest.raises(SolverError, match="missed vertices"):
        _verify_complete(V, A, b, DEFAULT_TOL, "test")


def test_repair_adds_the_missing_vertex() -> None:
    """_complete_list returns the whole list when the check finds the missed vertex."""
    A, b = pyramid()
    V = brute_vertices(A, b)
    W = _complete_list(V[:-1].copy(), A, b, DEFAULT_TOL, "test")
    assert same_points(W, V)


def test_pyramid_apex_takes_the_fallback() -> None:
    """A degenerate apex plus a square base: neither proof applies, the backends still agree."""
    A, b = pyramid()
    V = brute_vertices(A, b)
    assert V.shape[0] == 5
    assert certify_complete(V, A, b, DEFAULT_TOL) is None
    assert same_points(vertices_qhull(A, b, DEFAULT_TOL), V)
    assert same_points(Polytope(A, b).vertices(), V)
    if have_cdd():
        assert same_points(vertices_cdd(A, b, DEFAULT_TOL), V)


@pytest.mark.parametrize("n", [3, 4])
def test_cross_polytope_and_cube(n: int) -> None:
    """Cross-polytope (degenerate vertices) and cube (square facets): one proof each."""
    A, b = cross_polytope(n)
    V = brute_vertices(A, b)
    assert V.shape[0] == 2 * n
    assert certify_complete(V, A, b, DEFAULT_TOL) is not None  # simplex facets
    assert _simple_certificate(V, A, b, incidence(V, A, b)) is None
    C = Polytope.box(-np.ones(n), np.ones(n))
    Ac, bc = np.asarray(C.A), np.asarray(C.b)
    Vc = brute_vertices(Ac, bc)
    assert _simplicial_certificate(Vc, Ac, bc, incidence(Vc, Ac, bc), DEFAULT_TOL,
                                   radius=2.0) is None
    assert certify_complete(Vc, Ac, bc, DEFAULT_TOL) is not None  # simple vertices


def test_repeated_points_decline() -> None:
    """A list with a repeated vertex is not certified (edges would count four times)."""
    A, b = simple_rows(np.random.default_rng(2), 3, 9)
    V = brute_vertices(A, b)
    assert certify_complete(np.vstack([V, V[:1]]), A, b, DEFAULT_TOL) is None


@needs_cdd
def test_cdd_runtime_error_is_typed(monkeypatch: pytest.MonkeyPatch) -> None:
    """A RuntimeError inside cdd reaches the caller as SolverError (backend "cdd")."""
    import cdd

    def boom(*args: object, **kwargs: object) -> None:
        raise RuntimeError("GMP exact arithmetic failed")

    monkeypatch.setattr(cdd, "polyhedron_from_matrix", boom)
    monkeypatch.setattr(_lines3, "HAVE_KERNEL", False)  # the 3-D route without cdd
    A, b = pyramid()
    with pytest.raises(SolverError, match="cdd double description failed") as info:
        vertices_cdd(A, b, DEFAULT_TOL)
    assert info.value.backend == "cdd"
    with pytest.raises(SolverError, match="cdd double description failed"):
        _hv.generators_cdd(A, b, DEFAULT_TOL)
    assert _hv.vertices_small(A, b, DEFAULT_TOL) is None  # declines, no leak


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 4),
       kind=st.sampled_from(["hull", "simple"]))
def test_backends_agree_with_brute_force(seed: int, n: int, kind: str) -> None:
    """qhull, cdd, the LP-free route and brute force give the same vertex set."""
    rng = np.random.default_rng(seed)
    A, b = sphere_hull_rows(rng, n, 8) if kind == "hull" else simple_rows(rng, n, 3 * n)
    ref = brute_vertices(A, b)
    assert same_points(vertices_qhull(A, b, DEFAULT_TOL), ref)
    assert same_points(np.asarray(Polytope(A, b).vertices()), ref)
    if have_cdd():
        assert same_points(vertices_cdd(A, b, DEFAULT_TOL), ref)
    X = certify_complete(ref, A, b, DEFAULT_TOL)
    if X is not None:
        assert same_points(X, ref)


def test_triangulated_facets_on_rows_need_no_lp(monkeypatch: pytest.MonkeyPatch) -> None:
    """Sliver hull triangles lying in a row's plane are proven without LPs; a gap is not."""
    d = np.load(Path(__file__).parent / "data" / "sliver_facets_3d.npz")  # X*_k of blowup
    V, A, b = d["V"], d["A"], d["b"]
    G, g, S = _hv._point_hull(V, DEFAULT_TOL)
    radius = 1.0 + float(np.abs(V).max())
    unmatched = ~_hv._facets_matched(G, g, A, b, DEFAULT_TOL, radius=radius)
    assert S is not None and unmatched.sum() >= 3  # tilted slivers: the normal test fails

    def no_lp(*args: object, **kwargs: object) -> None:
        raise AssertionError("an LP was run")

    with monkeypatch.context() as mp:
        mp.setattr(_hv.LPModel, "maximize_many", no_lp)
        _verify_complete(V, A, b, DEFAULT_TOL, "test")
    # planted: drop the extreme point along seeded directions (and its near-twins, which
    # the blowup lists carry 5e-11 apart), so the set reaches beyond the rest's hull
    for d_ in np.random.default_rng(3).normal(size=(3, 3)):
        j = int(np.argmax(V @ d_))
        W = V[np.linalg.norm(V - V[j], axis=1) > 1e-6]
        h, _ = lp_support(A, b, d_[None, :])
        assert h[0] - (W @ d_).max() > 1e-6  # the planted fault is real
        with pytest.raises(SolverError, match="missed vertices"):
            _verify_complete(W, A, b, DEFAULT_TOL, "test")
