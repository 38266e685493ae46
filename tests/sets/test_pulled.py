"""The walk through degenerate vertices (``_pivot.vertices_walk``) and the radial proof on
a pulling triangulation (``_pulled.pulled_certificate``): kernels against their
references, both against cdd and qhull, and the proof refusing every broken list (#16)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from set_cases import Arr, same_points, sphere_hull_rows, unit

from selftrig.sets import Polytope, _lines3, _pivot, _pulled
from selftrig.tolerance import DEFAULT_TOL

needs_kernel = pytest.mark.skipif(not _lines3.HAVE_KERNEL, reason="compiled kernel not built")


def rotation(rng: np.random.Generator, n: int) -> Arr:
    """A random orthogonal matrix (QR of a Gaussian matrix)."""
    Q, R = np.linalg.qr(rng.normal(size=(n, n)))
    return np.asarray(Q * np.sign(np.diag(R)))


def cross_polytope(rng: np.random.Generator, n: int) -> tuple[Arr, Arr]:
    """The rotated, stretched cross-polytope: every vertex on 2^(n-1) facets."""
    A = unit(np.array(list(itertools.product([-1.0, 1.0], repeat=n))))
    b = np.full(A.shape[0], 1.0 / np.sqrt(n))
    M = rotation(rng, n) @ np.diag(rng.uniform(0.5, 2.0, size=n))
    # {M y : A y <= b} = {x : A M^-1 x <= b}
    P = Polytope(A @ np.linalg.inv(M), b)
    return np.array(P.A), np.array(P.b)


def pyramid(rng: np.random.Generator, n: int, k: int) -> tuple[Arr, Arr]:
    """A pyramid over the hull of k random points of R^(n-1): the apex on every side row,
    centred at the mean of its points (the origin inside)."""
    base = rng.normal(size=(k, n - 1))
    pts = np.vstack([np.hstack([base, -np.ones((k, 1))]), np.append(np.zeros(n - 1), 1.5)])
    pts -= pts.mean(axis=0)
    P = Polytope.from_vertices(pts @ rotation(rng, n).T)
    return np.array(P.A), np.array(P.b)


def degenerate_sets() -> list[tuple[str, Arr, Arr]]:
    """Sets whose vertices lie on more than n rows, the origin inside."""
    rng = np.random.default_rng(20261225)
    out = [(f"cross{n}", *cross_polytope(rng, n)) for n in (3, 4)]
    out += [(f"pyramid{n}_{k}", *pyramid(rng, n, k)) for n in (3, 4) for k in (5, 7)]
    out += [(f"hull3_{s}", *sphere_hull_rows(rng, 3, 9)) for s in range(3)]
    return out


DEGENERATE = degenerate_sets()


@pytest.mark.parametrize("name,A,b", DEGENERATE, ids=[d[0] for d in DEGENERATE])
def test_walk_and_proof_on_degenerate_sets(name: str, A: Arr, b: Arr) -> None:
    """The walk lists qhull's and cdd's vertices (not proven by itself: the vertices
    are degenerate), and the certificate proves the list, in numpy and compiled."""
    n = A.shape[1]
    walk = _pivot.vertices_walk(A, b, np.zeros(n))
    assert walk is not None
    V, proven = walk
    assert not proven
    ref = np.asarray(Polytope(A, b).vertices(backend="qhull"))
    assert same_points(V, ref, atol=1e-9)
    assert _pulled.pulled_certificate(V, A, b, DEFAULT_TOL)
    assert _pulled.pulled_check(V, A, b, DEFAULT_TOL)
    got = np.asarray(Polytope(A, b).vertices())
    assert same_points(got, ref, atol=1e-9)
    if _lines3.HAVE_KERNEL:
        fast = _pivot.vertices_walk_fast(A, b, np.zeros(n))
        assert fast is not None and not fast[1]
        assert fast[0].shape == V.shape
        np.testing.assert_allclose(fast[0], V, rtol=0, atol=1e-12)


def broken_lists(V: Arr, A: Arr, b: Arr, rng: np.random.Generator) -> list[tuple[str, Arr]]:
    """Vertex lists the proof must refuse: one vertex missing, a vertex twice (or
    1e-13 apart), an edge's midpoint added, a vertex moved out by 1e-8, a vertex moved
    inside along an edge, and a stray point inside."""
    k = V.shape[0]
    R = V @ A.T - b
    inc = -1e-9 * (1.0 + np.abs(b).max()) <= R
    # an edge: two vertices sharing n - 1 rows
    n = V.shape[1]
    pair = next((i, j) for i in range(k) for j in range(i + 1, k)
                if (inc[i] & inc[j]).sum() >= n - 1)
    mid = 0.5 * (V[pair[0]] + V[pair[1]])
    moved = V.copy()
    moved[0] = V[0] + 1e-8 * A[np.flatnonzero(inc[0])[0]]
    slid = V.copy()
    slid[pair[0]] = 0.99 * V[pair[0]] + 0.01 * V[pair[1]]
    out = [("missing", np.delete(V, int(rng.integers(k)), axis=0)),
           ("twice", np.vstack([V, V[:1]])),
           ("near twice", np.vstack([V, V[:1] + 1e-13])),
           ("edge midpoint", np.vstack([V, mid])),
           ("moved out", moved),
           ("slid along an edge", slid),
           ("stray inside", np.vstack([V, V.mean(axis=0)]))]
    return out


@pytest.mark.parametrize("name,A,b", DEGENERATE, ids=[d[0] for d in DEGENERATE])
def test_proof_refuses_broken_lists(name: str, A: Arr, b: Arr) -> None:
    """Every broken list is refused by the specification and by the kernel."""
    V = np.asarray(Polytope(A, b).vertices(backend="qhull"))
    rng = np.random.default_rng(7)
    for what, W in broken_lists(V, A, b, rng):
        assert not _pulled.pulled_certificate(W, A, b, DEFAULT_TOL), what
        assert not _pulled.pulled_check(W, A, b, DEFAULT_TOL), what
    perm = V[rng.permutation(V.shape[0])]
    assert _pulled.pulled_certificate(perm, A, b, DEFAULT_TOL)


def cube_with_cuts(rng: np.random.Generator, n: int, cuts: int) -> tuple[Arr, Arr]:
    """A box cut by rows through some of its corners or off them (ties and gaps)."""
    A = [np.eye(n), -np.eye(n)]
    b = [np.ones(n), np.ones(n)]
    for _ in range(cuts):
        a = unit(rng.normal(size=(1, n)))[0]
        corner = np.sign(a)
        through = rng.uniform() < 0.5
        A.append(a[None])
        b.append(np.array([float(a @ corner) * (1.0 if through else rng.uniform(0.6, 0.95))]))
    P = Polytope(np.vstack(A), np.concatenate(b))
    return np.array(P.A), np.array(P.b)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 4), kind=st.sampled_from(
    ["hull", "cuts", "cross"]))
def test_proof_is_never_wrong(seed: int, n: int, kind: str) -> None:
    """Whenever the walk's list is proven (by itself or by the certificate), it is the
    vertex set of cdd and qhull; the kernels agree with their references."""
    rng = np.random.default_rng(seed)
    if kind == "hull":
        A, b = sphere_hull_rows(rng, n, 2 * n + 3)
    elif kind == "cuts":
        A, b = cube_with_cuts(rng, n, 3)
    else:
        A, b = cross_polytope(rng, n)
    walk = _pivot.vertices_walk(A, b, np.zeros(n))
    if walk is None:
        return
    V, proven = walk
    ok = _pulled.pulled_certificate(V, A, b, DEFAULT_TOL)
    assert _pulled.pulled_check(V, A, b, DEFAULT_TOL) == ok
    if proven or ok:
        ref = np.asarray(Polytope(A, b).vertices(backend="qhull"))
        assert same_points(V, ref, atol=1e-8)
        assert same_points(V, np.asarray(Polytope(A, b).vertices(backend="cdd")), atol=1e-8)
    if _lines3.HAVE_KERNEL:
        fast = _pivot.vertices_walk_fast(A, b, np.zeros(n))
        assert fast is not None
        assert fast[1] == proven and fast[0].shape == V.shape
        np.testing.assert_allclose(fast[0], V, rtol=0, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 6), m=st.integers(3, 30))
def test_walk_on_simple_sets_is_the_simple_walk(seed: int, n: int, m: int) -> None:
    """On generic sets every basis is simple: the walk is proven and lists the simple
    walk's vertices (:func:`vertices_pivot`)."""
    rng = np.random.default_rng(seed)
    A = unit(np.vstack([rng.normal(size=(m, n)), np.eye(n), -np.eye(n)]))
    b = np.concatenate([rng.uniform(0.5, 1.5, size=m), 3.0 * np.ones(2 * n)])
    P = Polytope(A, b).minimal()
    A, b = np.array(P.A), np.array(P.b)
    ref = _pivot.vertices_pivot(A, b, np.zeros(n))
    walk = _pivot.vertices_walk(A, b, np.zeros(n))
    if ref is None:
        return
    assert walk is not None and walk[1]
    assert same_points(walk[0], ref, atol=1e-12)


def test_walk_declines() -> None:
    """x0 outside, a cone (a ray), too many rows, a vertex on too many rows, cap."""
    rng = np.random.default_rng(4)
    A, b = cross_polytope(rng, 4)
    assert _pivot.vertices_walk(A, b, np.full(4, 10.0)) is None
    cone = unit(np.array([[1.0, 0.2, 0.0], [1.0, -0.3, 0.1], [0.5, 1.0, -0.2],
                          [0.7, 0.1, 1.0]]))
    assert _pivot.vertices_walk(cone, np.ones(4), np.zeros(3)) is None
    big = unit(rng.normal(size=(_pivot.WALK_MAX_ROWS + 1, 3)))
    assert _pivot.vertices_walk(big, np.ones(big.shape[0]), np.zeros(3)) is None
    # the 6-D cross-polytope: 32 rows at each vertex, more than WALK_MAX_ACTIVE
    A5, b5 = cross_polytope(rng, 6)
    assert _pivot.vertices_walk(A5, b5, np.zeros(6)) is None
    V, _ = _pivot.vertices_walk(A, b, np.zeros(4)) or (np.zeros((0, 4)), False)
    assert V.shape[0] == 8
    assert _pivot.vertices_walk(A, b, np.zeros(4), cap=7) is None
    if _lines3.HAVE_KERNEL:
        assert _pivot.vertices_walk_fast(A, b, np.full(4, 10.0)) is None
        assert _pivot.vertices_walk_fast(cone, np.ones(4), np.zeros(3)) is None
        assert _pivot.vertices_walk_fast(A5, b5, np.zeros(6)) is None
        assert _pivot.vertices_walk_fast(A, b, np.zeros(4), cap=7) is None


@needs_kernel
def test_kernels_refuse_bad_input() -> None:
    """Wrong buffer sizes and dimensions: negative codes and False, never a crash."""
    from selftrig.sets import _vkernel

    A, b = cross_polytope(np.random.default_rng(0), 3)
    out = np.empty((64, 3))
    info = np.zeros(1, dtype=np.int64)
    c = _pivot.walk_direction(3)
    assert _vkernel.walk(A, b, np.zeros(3), c, out, info) == 6
    assert _vkernel.walk(A, b[:-1], np.zeros(3), c, out, info) < 0
    assert _vkernel.walk(A, b, np.zeros(3), c[:2], out, info) < 0
    assert _vkernel.walk(A, b, np.zeros(3), c, np.empty(7), info) < 0
    assert _vkernel.walk(A, b, np.zeros(3), c, out, np.zeros(0, dtype=np.int64)) < 0
    V = np.asarray(Polytope(A, b).vertices())
    assert _vkernel.pulled(V, A, b, 3, DEFAULT_TOL.abs)
    assert not _vkernel.pulled(V, A, b[:-1], 3, DEFAULT_TOL.abs)
    assert not _vkernel.pulled(V, A, b, 9, DEFAULT_TOL.abs)
    assert not _vkernel.pulled(np.ascontiguousarray(V[:, :2]), A, b, 3, DEFAULT_TOL.abs)


def test_cone_sections() -> None:
    """Vertices on more rows than ``WALK_MAX_SUBSETS`` subsets allow take the edges from
    the cone's section (an inner walk in n - 1 dimensions): the 5-D cross-polytope (16
    rows at each vertex) and 4-D hulls of points on a sphere (vertices on up to 20
    facets); the list is qhull's, the certificate proves it, the kernel agrees."""
    rng = np.random.default_rng(11)
    cases = [cross_polytope(rng, 5)] + [sphere_hull_rows(rng, 4, 12) for _ in range(3)]
    for A, b in cases:
        n = A.shape[1]
        R = np.asarray(Polytope(A, b).vertices(backend="qhull"))
        on = (R @ A.T - b >= -1e-9).sum(axis=1)
        walk = _pivot.vertices_walk(A, b, np.zeros(n))
        if math.comb(int(on.max()), n - 1) <= _pivot.WALK_MAX_SUBSETS:
            continue  # no section needed here
        assert walk is not None
        V, proven = walk
        assert not proven and same_points(V, R, atol=1e-9)
        assert _pulled.pulled_certificate(V, A, b, DEFAULT_TOL)
        if _lines3.HAVE_KERNEL:
            fast = _pivot.vertices_walk_fast(A, b, np.zeros(n))
            assert fast is not None and fast[0].shape == V.shape
            np.testing.assert_allclose(fast[0], V, rtol=0, atol=1e-12)
            assert _pulled.pulled_check(V, A, b, DEFAULT_TOL)


def test_householder_complement() -> None:
    """An orthonormal basis of the plane orthogonal to x, for x along any sign."""
    for x in (np.array([1.0, 2.0, -2.0]), np.array([-3.0, 0.0, 4.0, 1.0]),
              np.array([0.0, 1.0])):
        U = _pivot._householder_complement(x)
        np.testing.assert_allclose(U.T @ U, np.eye(x.size - 1), atol=1e-14)
        np.testing.assert_allclose(U.T @ x, 0.0, atol=1e-14)
