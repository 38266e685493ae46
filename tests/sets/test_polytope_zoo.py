"""Every Polytope operation over the canonical zoo (tests/sets/conftest.py)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ZooCase
from selftrig.errors import EmptySetError, UnboundedSetError
from selftrig.sets import Polytope
from strategies import brute_vertices, same_points, sphere_points

RNG_SEED = 20240601


def _dirs(n: int, k: int = 24) -> np.ndarray:
    rng = np.random.default_rng(RNG_SEED + n)
    return np.vstack([np.eye(n), -np.eye(n), sphere_points(rng, k, n)])


def _samples(z: ZooCase, k: int = 400) -> np.ndarray:
    """Random points around the case (some in, most near, some far)."""
    rng = np.random.default_rng(RNG_SEED)
    if z.compact:
        V = z.vertices
        lo, hi = V.min(axis=0) - 0.3, V.max(axis=0) + 0.3
        inside = rng.dirichlet(np.ones(V.shape[0]), size=k // 4) @ V
        return np.vstack([rng.uniform(lo, hi, size=(k, z.dim)), inside])
    return rng.uniform(-3, 3, size=(k, z.dim))


def _expected_support(z: ZooCase, D: np.ndarray) -> np.ndarray:
    if z.compact:
        return (D @ z.vertices.T).max(axis=1)
    if z.name == "half_plane":  # {x1 + x2 <= 1}: finite only along +(1, 1)
        a = np.array([1.0, 1.0]) / np.sqrt(2)
        par = np.abs(D @ np.array([1.0, -1.0])) < 1e-12
        return np.where(par & (D @ a > 0), (D @ a) / np.sqrt(2), np.inf)
    if z.name == "strip":  # {|x1| <= 1}
        return np.where(np.abs(D[:, 1]) < 1e-12, np.abs(D[:, 0]), np.inf)
    raise AssertionError(z.name)


def test_support(zoo: ZooCase) -> None:
    """Support values match the hand-derived vertices / closed forms; empty raises."""
    P = zoo.make()
    D = _dirs(zoo.dim)
    if zoo.empty:
        with pytest.raises(EmptySetError, match="empty"):
            P.support(D)
        return
    h = P.support(D)
    assert h.shape == (D.shape[0],)
    np.testing.assert_allclose(h, _expected_support(zoo, D), rtol=1e-7, atol=1e-7)
    assert isinstance(P.support(D[0]), float)


def test_contains(zoo: ZooCase) -> None:
    """Vertices and convex combinations are in; far points are out; empty has nothing."""
    P = zoo.make()
    X = _samples(zoo)
    got = P.contains(X)
    assert got.dtype == bool and got.shape == (X.shape[0],)
    if zoo.empty:
        assert not got.any()
        return
    if zoo.compact:
        assert P.contains(zoo.vertices).all()
        far = zoo.vertices.mean(axis=0) + 10.0
        assert not P.contains(far)
    else:
        assert P.contains(np.array([-0.5, -100.0] if zoo.name == "half_plane" else [0.0, 1e3]))
        assert not P.contains(np.array([1.0, 1.0] if zoo.name == "half_plane" else [2.0, 0.0]))
    x = np.full(zoo.dim, 0.5)
    assert (x in P) == bool(P.contains(x))


def test_minimal(zoo: ZooCase) -> None:
    """minimal() is the same set with no more rows than a minimal H-rep; idempotent."""
    P = zoo.make()
    Pm = P.minimal()
    if zoo.empty:
        assert Pm.is_empty()
        return
    assert Pm.is_equivalent(P)
    lo, hi = zoo.min_rows
    assert lo <= Pm.n_constraints <= hi
    assert Pm.minimal() is Pm


@pytest.mark.parametrize("backend", ["auto", "qhull", "cdd"])
def test_vertices(zoo: ZooCase, backend: str) -> None:
    """Both backends return the hand-derived vertex set; unbounded raises."""
    P = zoo.make()
    if not zoo.bounded:
        with pytest.raises(UnboundedSetError, match="bounded"):
            P.vertices(backend)
        return
    V = P.vertices(backend)
    assert V.shape[1] == zoo.dim
    assert not V.flags.writeable
    assert same_points(V, zoo.vertices, tol=1e-7)


def test_predicates(zoo: ZooCase) -> None:
    """is_empty and is_bounded agree with the hand-derived facts."""
    P = zoo.make()
    assert P.is_empty() is zoo.empty
    assert P.is_bounded() is zoo.bounded


def test_chebyshev_ball(zoo: ZooCase) -> None:
    """The Chebyshev ball has the known radius and lies inside the set."""
    P = zoo.make()
    if zoo.empty:
        with pytest.raises(EmptySetError):
            P.chebyshev_ball()
        return
    c, r = P.chebyshev_ball()
    assert P.contains(c)
    if np.isinf(zoo.cheb_radius):
        assert np.isinf(r)
        return
    np.testing.assert_allclose(r, zoo.cheb_radius, rtol=1e-6, atol=1e-9)
    assert r >= 0.0
    assert np.all(P.A @ c + r <= P.b + 1e-7)


def test_volume(zoo: ZooCase) -> None:
    """volume() matches the hand-derived value; unbounded/empty raise typed errors."""
    P = zoo.make()
    if not zoo.bounded:
        with pytest.raises(UnboundedSetError, match="bounded"):
            P.volume()
        return
    if zoo.empty:
        with pytest.raises(EmptySetError, match="empty"):
            P.volume()
        return
    np.testing.assert_allclose(P.volume(), zoo.volume, rtol=1e-6, atol=1e-12)


def test_intersection(zoo: ZooCase) -> None:
    """P ∩ box matches the brute-force vertex oracle and is a subset of both operands."""
    P = zoo.make()
    B = Polytope.box(np.full(zoo.dim, -0.5), np.full(zoo.dim, 0.75))
    Q = P & B
    X = _samples(zoo)
    np.testing.assert_array_equal(Q.contains(X), P.contains(X) & B.contains(X))
    if zoo.empty:
        assert Q.is_empty()
        return
    oracle = brute_vertices(Q.A, Q.b)
    if oracle.shape[0] == 0:
        assert Q.is_empty()
        return
    assert Q.is_bounded()
    assert same_points(Q.vertices(), oracle, tol=1e-6)
    assert Q.is_subset(P) and Q.is_subset(B)


def test_minkowski_sum(zoo: ZooCase) -> None:
    """h_{P⊕Q} = h_P + h_Q; unbounded cases against their closed forms."""
    P = zoo.make()
    Q = Polytope.box(np.full(zoo.dim, -0.1), np.full(zoo.dim, 0.1))
    S = P + Q
    if zoo.empty:
        assert S.is_empty()
        return
    D = _dirs(zoo.dim)
    np.testing.assert_allclose(S.support(D), P.support(D) + Q.support(D), rtol=1e-7, atol=1e-7)
    if zoo.name == "half_plane":
        assert S.is_equivalent(Polytope([[1, 1]], [1.2]))
    if zoo.name == "strip":
        assert S.is_equivalent(Polytope([[1, 0], [-1, 0]], [1.1, 1.1]))


def test_pontryagin_difference(zoo: ZooCase) -> None:
    """x ∈ P ⊖ Q iff x + q ∈ P for every vertex q of Q (sampled)."""
    P = zoo.make()
    Q = Polytope.box(np.full(zoo.dim, -0.05), np.full(zoo.dim, 0.05))
    R = P.pontryagin_difference(Q)
    X = _samples(zoo)
    VQ = Q.vertices()
    want = np.all([P.contains(X + q) for q in VQ], axis=0)
    np.testing.assert_array_equal(R.contains(X), want)
    thin = zoo.cheb_radius is not None and bool(zoo.cheb_radius < 0.05)
    assert R.is_empty() is (zoo.empty or thin)
    if not R.is_empty():
        assert (R + Q).is_subset(P)


def _maps(n: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(RNG_SEED + 7 * n)
    M = rng.normal(size=(n, n)) + 2 * np.eye(n)
    S = rng.normal(size=(n, 1)) @ rng.normal(size=(1, n))
    return {"square": M, "singular": S, "tall": rng.normal(size=(n + 1, n)),
            "wide": rng.normal(size=(1, n))}


@pytest.mark.parametrize("kind", ["square", "singular", "tall", "wide"])
def test_linear_image(zoo: ZooCase, kind: str) -> None:
    """h_{MP}(d) = h_P(M'd) and images of points of P lie in M P."""
    P = zoo.make()
    M = _maps(zoo.dim)[kind]
    Y = M @ P
    assert Y.dim == M.shape[0]
    if zoo.empty:
        assert Y.is_empty()
        return
    D = _dirs(M.shape[0])
    h_want = P.support(D @ M)
    np.testing.assert_allclose(Y.support(D), h_want, rtol=1e-6, atol=1e-6)
    X = _samples(zoo)
    Xin = X[P.contains(X)]
    assert Y.contains(Xin @ M.T).all()


@pytest.mark.parametrize("kind", ["square", "singular", "tall"])
def test_preimage(zoo: ZooCase, kind: str) -> None:
    """x ∈ pre_M(P) iff M x + t ∈ P; a rank-deficient M gives an unbounded set."""
    P = zoo.make()
    n = zoo.dim
    M = _maps(n)[kind]
    if kind == "tall":
        M = M[:n, :n - 1] if n > 1 else M[:n]  # (n, q) with q < n
    t = np.linspace(-0.1, 0.1, n)
    R = P.preimage(M, t)
    assert R.dim == M.shape[1]
    rng = np.random.default_rng(RNG_SEED)
    X = rng.uniform(-3, 3, size=(500, M.shape[1]))
    np.testing.assert_array_equal(R.contains(X), P.contains(X @ M.T + t))
    if kind == "singular" and not R.is_empty():
        assert not R.is_bounded()


@pytest.mark.parametrize("method", ["fourier-motzkin", "vertices"])
def test_eliminate_project(zoo: ZooCase, method: str) -> None:
    """Eliminating the last coordinate matches the projected vertex oracle."""
    P = zoo.make()
    n = zoo.dim
    keep = list(range(n - 1))
    if method == "vertices" and not zoo.bounded:
        with pytest.raises(UnboundedSetError):
            P.eliminate([n - 1], method=method)
        return
    E = P.eliminate([n - 1], method=method)
    assert E.dim == n - 1
    assert E.is_equivalent(P.project(keep, method=method))
    if zoo.empty:
        assert E.is_empty()
        return
    if zoo.compact:
        D = _dirs(n - 1)
        want = (D @ zoo.vertices[:, keep].T).max(axis=1)
        np.testing.assert_allclose(E.support(D), want, rtol=1e-7, atol=1e-7)
    elif zoo.name == "half_plane":
        assert E.n_constraints == 0 or not E.is_bounded()
        assert E.is_equivalent(Polytope.universe(1))
    else:
        assert E.is_equivalent(Polytope.box([-1.0], [1.0]))
        assert P.eliminate([0]).is_equivalent(Polytope.universe(1))


def test_translate_scale_neg(zoo: ZooCase) -> None:
    """Support identities of P + t, P - t, alpha P and -P."""
    P = zoo.make()
    t = np.linspace(0.3, -0.2, zoo.dim)
    if zoo.empty:
        for R in (P + t, P - t, P.scale(2.0), -P):
            assert R.is_empty()
        return
    D = _dirs(zoo.dim)
    h = P.support(D)
    with np.errstate(invalid="ignore"):
        np.testing.assert_allclose((P + t).support(D), h + D @ t, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose((t + P).support(D), h + D @ t, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose((P - t).support(D), h - D @ t, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(P.scale(2.5).support(D), 2.5 * h, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose((-P).support(D), P.support(-D), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(P.scale(-0.5).support(D), 0.5 * P.support(-D),
                                   rtol=1e-9, atol=1e-9)
    assert P.scale(0.0).is_equivalent(Polytope.point(np.zeros(zoo.dim)))


def test_cartesian(zoo: ZooCase) -> None:
    """h_{P×Q}(d1, d2) = h_P(d1) + h_Q(d2)."""
    P = zoo.make()
    Q = Polytope.box([-1.0], [2.0])
    C = P.cartesian(Q)
    assert C.dim == zoo.dim + 1
    if zoo.empty:
        assert C.is_empty()
        return
    D = _dirs(zoo.dim + 1)
    want = P.support(D[:, :-1]) + Q.support(D[:, -1:])
    np.testing.assert_allclose(C.support(D), want, rtol=1e-7, atol=1e-7)
    assert C.is_bounded() is zoo.bounded


def test_operands_unchanged(zoo: ZooCase) -> None:
    """No operation modifies its operands' arrays; every array is read-only."""
    P = zoo.make()
    A0, b0 = P.A.copy(), P.b.copy()
    assert not P.A.flags.writeable and not P.b.flags.writeable
    Q = Polytope.box(np.full(zoo.dim, -0.1), np.full(zoo.dim, 0.1))
    M = np.eye(zoo.dim) * 2.0
    M0 = M.copy()
    _ = (P & Q, P + Q, P.pontryagin_difference(Q), M @ P, P.preimage(M), -P, P.scale(3.0),
         P + np.ones(zoo.dim), P.minimal(), P.cartesian(Q))
    np.testing.assert_array_equal(P.A, A0)
    np.testing.assert_array_equal(P.b, b0)
    np.testing.assert_array_equal(M, M0)
    with pytest.raises(ValueError, match="read-only"):
        P.A[0, 0] = 5.0
