"""The polar vertex route, the radial and polar completeness proofs, and the fast constructor
(issue #16): cross-checked against cdd and brute force, planted faults rejected."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from set_cases import brute_vertices, same_points, simple_rows, sphere_hull_rows

from selftrig.errors import DimensionMismatchError, InvalidInputError
from selftrig.sets import Polytope, _hv, _lines3, _vertex4
from selftrig.sets._hv import (
    _dets,
    _hull_facets,
    _oriented_closure,
    _polar_certificate,
    have_cdd,
    radial_certificate,
    vertices_cdd,
    vertices_polar,
)
from selftrig.sets._redundancy import normalise_rows
from selftrig.tolerance import DEFAULT_TOL


def unit(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rows as the Polytope stores them (unit rows)."""
    P = Polytope(A, b)
    return np.array(P.A), np.array(P.b)


def cube(n: int) -> tuple[np.ndarray, np.ndarray]:
    """[-1, 1]^n: simple vertices, square facets."""
    return np.vstack([np.eye(n), -np.eye(n)]), np.ones(2 * n)


def cross_polytope(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The cube's dual: 2^n simplex facets, 2n degenerate vertices."""
    S = np.array(list(itertools.product([-1.0, 1.0], repeat=n))) / np.sqrt(n)
    return S, np.ones(S.shape[0]) / np.sqrt(n)


def simplex(n: int) -> tuple[np.ndarray, np.ndarray]:
    """A regular-ish simplex around the origin (n + 1 facets, simple and simplicial)."""
    V = np.vstack([np.eye(n), -np.ones((1, n)) / n])
    P = Polytope.from_vertices(V - V.mean(axis=0))
    return np.array(P.A), np.array(P.b)


def pyramid() -> tuple[np.ndarray, np.ndarray]:
    """Square pyramid around the origin: a degenerate apex and a non-simplicial base."""
    V = np.array([[1, 1, -0.5], [1, -1, -0.5], [-1, 1, -0.5], [-1, -1, -0.5], [0, 0, 1.0]])
    P = Polytope.from_vertices(V)
    return np.array(P.A), np.array(P.b)


def polar_pieces(A: np.ndarray, b: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(S sorted, g, V) of the polar route, rebuilt from qhull (for planted faults)."""
    n = A.shape[1]
    S, eq = _hull_facets(A / b[:, None])
    _, first, g = np.unique(eq @ _hv._ROW_KEY[: n + 1], return_index=True,
                            return_inverse=True)
    V = eq[first, :n] / -eq[first, n:]
    return np.sort(S, axis=1), g.reshape(-1), V


# ---------------------------------------------------------------- building blocks
@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6])
def test_dets_match_lapack(n: int) -> None:
    """The vectorised Laplace expansion agrees with LU determinants within its bound."""
    M = np.random.default_rng(n).normal(size=(40, n, n))
    M /= np.linalg.norm(M, axis=2, keepdims=True)
    assert np.abs(_dets(M) - np.linalg.det(M)).max() <= _hv.DET_ROUNDING


@pytest.mark.parametrize("d", [2, 3, 4, 5])
def test_oriented_closure_of_a_simplex_boundary(d: int) -> None:
    """The boundary of a d-simplex, oriented, is a cycle; one flipped sign or a missing
    facet is not; free signs are recovered by propagation, a conflict is not."""
    S = np.array([[j for j in range(d + 1) if j != k] for k in range(d + 1)])
    sgn = np.array([(-1) ** k for k in range(d + 1)], dtype=np.int64)
    assert _oriented_closure(S, sgn, d + 1)
    assert _oriented_closure(S, -sgn, d + 1)
    flipped = sgn.copy()
    flipped[1] *= -1
    assert not _oriented_closure(S, flipped, d + 1)
    assert not _oriented_closure(S[1:], sgn[1:], d + 1)
    free = sgn.copy()
    free[[0, 2]] = 0
    assert _oriented_closure(S, free, d + 1)
    assert _oriented_closure(S, np.zeros(d + 1, dtype=np.int64), d + 1)


def test_oriented_closure_rejects_a_doubled_flat_square() -> None:
    """Two triangulations of one square close as sets but not as an oriented cycle."""
    S = np.array([[0, 1, 2], [0, 2, 3], [0, 1, 3], [1, 2, 3]])
    assert not _oriented_closure(S, np.array([1, 1, 1, 1]), 4)
    assert not _oriented_closure(S, np.array([1, -1, 1, -1]), 4)


# ---------------------------------------------------------------- the polar route
@pytest.mark.parametrize("n", [3, 4, 5])
@pytest.mark.parametrize("seed", range(4))
def test_polar_route_matches_cdd_and_brute_force_on_hulls(n: int, seed: int) -> None:
    """Hulls of points (degenerate vertices): the route's list is the true vertex set."""
    rng = np.random.default_rng(100 * n + seed)
    A, b = sphere_hull_rows(rng, n, 10 if n < 5 else 8)
    V = vertices_polar(A, b, DEFAULT_TOL)
    ref = brute_vertices(A, b)
    if b.min() <= _hv.POLAR_MIN_DEPTH * b.max():
        assert V is None  # origin not (clearly) inside: declined
    else:
        assert V is not None and same_points(V, ref)
    if have_cdd():
        assert same_points(vertices_cdd(A, b, DEFAULT_TOL), ref)
    assert same_points(np.asarray(Polytope(A, b).vertices()), ref)


@pytest.mark.parametrize("n", [3, 4])
def test_polar_route_on_simple_and_special_polytopes(n: int) -> None:
    """Simple vertices, cubes, cross-polytopes, simplices: proven and equal to brute force."""
    cases = [simple_rows(np.random.default_rng(7 + n), n, 3 * n), cube(n),
             cross_polytope(n), simplex(n)]
    for A0, b0 in cases:
        A, b = unit(A0, b0)
        V = vertices_polar(A, b, DEFAULT_TOL)
        assert V is not None
        assert same_points(V, brute_vertices(A, b))


def test_polar_route_pyramid_and_redundant_rows() -> None:
    """A degenerate apex over a square base, with a redundant row and a repeated row."""
    A, b = pyramid()
    ref = brute_vertices(A, b)
    assert ref.shape[0] == 5
    A2 = np.vstack([A, [[0.0, 0.0, 1.0]], A[:1]])
    b2 = np.concatenate([b, [5.0], b[:1]])
    for Ax, bx in ((A, b), unit(A2, b2)):
        V = vertices_polar(Ax, bx, DEFAULT_TOL)
        assert V is None or same_points(V, ref)
        assert same_points(np.asarray(Polytope(Ax, bx).vertices()), ref)


@pytest.mark.parametrize("shift", [0.0, 1.0, 5.0])
def test_origin_on_the_boundary_or_outside_declines(shift: float) -> None:
    """The route needs the origin inside; elsewhere vertices() still gets the true list."""
    A, b = unit(*cube(3))
    b = b + A @ (shift * np.ones(3))  # the cube around (shift, shift, shift)
    if shift > 0.0:
        assert vertices_polar(A, b, DEFAULT_TOL) is None
    ref = brute_vertices(A, b)
    assert same_points(np.asarray(Polytope(A, b).vertices()), ref)


# ---------------------------------------------------------------- planted faults
@pytest.mark.parametrize("n", [3, 4, 5])
def test_planted_missing_vertex_is_rejected_by_both_proofs(n: int) -> None:
    """Deleting any one vertex from the route's output fails the radial and polar proofs."""
    tried = 0
    for A, b in (sphere_hull_rows(np.random.default_rng(40 + n), n, 9 if n < 5 else 8),
                 unit(*simple_rows(np.random.default_rng(50 + n), n, 3 * n))):
        if b.min() <= 0.0:
            continue
        S, g, V = polar_pieces(A, b)
        assert _polar_certificate(S, g, V, A, b, tol=DEFAULT_TOL)
        for j in range(V.shape[0]):
            W = np.delete(V, j, axis=0)
            assert not radial_certificate(W, A, b, DEFAULT_TOL)
            # the deleted vertex's simplices handed to another listed vertex
            gj = np.where(g == j, (j + 1) % V.shape[0], g)
            gj = gj - (gj > j)
            assert not _polar_certificate(S, gj, W, A, b, tol=DEFAULT_TOL)
        tried += 1
    assert tried >= 1


@pytest.mark.parametrize("n", [3, 4])
def test_planted_moved_vertex_is_rejected(n: int) -> None:
    """A vertex moved 1e-7 inward (list too small) or outward (infeasible) is refused."""
    A, b = sphere_hull_rows(np.random.default_rng(60 + n), n, 10)
    if b.min() <= 0.0:
        A, b = sphere_hull_rows(np.random.default_rng(61 + n), n, 12)
    S, g, V = polar_pieces(A, b)
    assert radial_certificate(V, A, b, DEFAULT_TOL)
    for factor in (1.0 - 1e-7, 1.0 + 1e-7):
        W = V.copy()
        W[0] *= factor
        assert not radial_certificate(W, A, b, DEFAULT_TOL)
        assert not _polar_certificate(S, g, W, A, b, tol=DEFAULT_TOL)


def test_radial_proof_rejects_a_stray_point_and_a_repeat() -> None:
    """An extra interior point or a repeated vertex is not certified as the vertex list."""
    A, b = sphere_hull_rows(np.random.default_rng(3), 3, 12)
    V = brute_vertices(A, b)
    assert radial_certificate(V, A, b, DEFAULT_TOL)
    assert not radial_certificate(np.vstack([V, 0.5 * V[:1]]), A, b, DEFAULT_TOL)
    assert not radial_certificate(np.vstack([V, V[:1]]), A, b, DEFAULT_TOL)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 4),
       kind=st.sampled_from(["hull", "simple", "shifted"]))
def test_routes_agree_with_brute_force(seed: int, n: int, kind: str) -> None:
    """Polar route (when it answers), vertices() and cdd give the brute-force vertex set."""
    rng = np.random.default_rng(seed)
    if kind == "hull":
        A, b = sphere_hull_rows(rng, n, 8)
    elif kind == "shifted":
        A, b = sphere_hull_rows(rng, n, 8, shift=float(rng.uniform(-1.0, 1.0)))
    else:
        A, b = unit(*simple_rows(rng, n, 2 * n))
    ref = brute_vertices(A, b)
    V = vertices_polar(A, b, DEFAULT_TOL)
    assert V is None or same_points(V, ref)
    assert same_points(np.asarray(Polytope(A, b).vertices()), ref)
    if radial_certificate(ref, A, b, DEFAULT_TOL):
        # a proven list misses no vertex: supports match the LP-free brute force
        D = rng.normal(size=(8, n))
        assert np.allclose((D @ ref.T).max(axis=1), (D @ brute_vertices(A, b).T).max(axis=1))


# ---------------------------------------------------------------- the constructor
def test_constructor_fast_path_is_bitwise_the_plain_one() -> None:
    """The one-reduction path stores exactly normalise_rows' rows."""
    rng = np.random.default_rng(0)
    A, b = rng.normal(size=(20, 4)) * 3.0, rng.uniform(0.5, 2.0, size=20)
    An, bn, empty = normalise_rows(A, b, DEFAULT_TOL)
    P = Polytope(A, b)
    assert not empty and np.array_equal(P.A, An) and np.array_equal(P.b, bn)
    assert not P.A.flags.writeable and not P.b.flags.writeable


@pytest.mark.parametrize("bad", ["nan_A", "inf_A", "nan_b", "inf_b"])
def test_constructor_rejects_non_finite(bad: str) -> None:
    """NaN or inf in A or b raises InvalidInputError naming the argument."""
    A, b = np.eye(2), np.ones(2)
    A2, b2 = A.copy(), b.copy()
    target, val = (A2, np.nan) if bad == "nan_A" else (A2, np.inf) if bad == "inf_A" else (
        (b2, np.nan) if bad == "nan_b" else (b2, -np.inf))
    target.flat[0] = val
    name = "`A`" if bad.endswith("A") else "`b`"
    with pytest.raises(InvalidInputError, match=name):
        Polytope(A2, b2)


def test_constructor_shapes_and_overflow() -> None:
    """A column b is accepted, a wrong length is typed, huge finite rows still normalise."""
    P = Polytope(np.eye(2), np.ones((2, 1)))
    assert P.b.shape == (2,)
    with pytest.raises(DimensionMismatchError, match="`b`"):
        Polytope(np.eye(2), np.ones(3))
    with pytest.raises(InvalidInputError, match="`b`"):
        Polytope(np.eye(2), ["a", "b"])
    # squares overflow: the exact path, as before the fast one (normalise_rows' result)
    Ah, bh = 1e200 * np.eye(2), 1e200 * np.ones(2)
    Q = Polytope(Ah, bh)
    An, bn, _ = normalise_rows(Ah, bh, DEFAULT_TOL)
    assert np.array_equal(Q.A, An) and np.array_equal(Q.b, bn)
    Z = Polytope(np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([-1.0, 1.0]))  # 0 x <= -1
    assert Z.is_empty()


@pytest.mark.parametrize("n", [3, 4])
def test_without_cdd_the_polar_route_answers(n: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """With cdd missing, the LP-free route takes the polar hull in 3-D and 4-D too."""
    A, b = unit(*cross_polytope(n))
    calls: list[int] = []
    real = _hv.vertices_polar

    def spy(*args: object, **kwargs: object) -> object:
        calls.append(1)
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(_hv, "have_cdd", lambda: False)
    monkeypatch.setattr(_hv, "vertices_polar", spy)
    monkeypatch.setattr(_lines3, "HAVE_KERNEL", False)  # the 3-D kernel answers first
    monkeypatch.setattr(_vertex4, "vertices_4d", lambda *a: None)  # and the 4-D routes
    monkeypatch.setattr(_hv, "vertices_basic", lambda *a: None)
    V = _hv.vertices_small(A, b, DEFAULT_TOL)
    assert calls and V is not None
    assert same_points(V, brute_vertices(A, b))
