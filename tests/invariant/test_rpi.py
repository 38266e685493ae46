"""Tests of selftrig.invariant.rpi (ε-outer approximation of the minimal RPI set)."""

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from selftrig.errors import DimensionMismatchError, InvalidInputError, NotFinitelyDeterminedError
from selftrig.invariant import MinimalRPIResult, minimal_rpi, minimal_rpi_support
from selftrig.sets import Polytope
from selftrig.systems.lqr import lqr

A1 = np.array([[1.0, 1.0], [0.0, 1.0]])
B1 = np.array([[0.5], [1.0]])
W1 = Polytope.box([-0.25, -0.25], [0.25, 0.25])


@pytest.fixture(scope="module")
def AK():
    """Closed loop of Example 1 with the LQR gain (Q = I, R = 0.1)."""
    return lqr(A1, B1, np.eye(2), 0.1).closed_loop


@pytest.fixture(scope="module")
def mrpi3(AK):
    """ε-mRPI of Example 1 with ε = 1e-3."""
    return minimal_rpi(AK, W1, 1e-3)


def _brute_force_fs(A, VW, s):
    """Vertices of F_s = ⊕_{i<s} A^i W by enumerating all sums of vertices (small s only)."""
    pieces = [VW @ np.linalg.matrix_power(A, i).T for i in range(s)]
    V = np.zeros((1, A.shape[0]))
    for piece in pieces:
        V = (V[:, None, :] + piece[None, :, :]).reshape(-1, A.shape[0])
        if A.shape[0] > 1 and V.shape[0] > A.shape[0] + 1:
            V = V[ConvexHull(V).vertices]
    return V


def _assert_rpi(A, W, omega, atol=1e-9):
    """A v + w ∈ Ω for every vertex v of Ω and w of W (equivalent to A Ω ⊕ W ⊆ Ω)."""
    V, VW = omega.vertices(), W.vertices()
    pts = (V @ A.T)[:, None, :] + VW[None, :, :]
    pts = pts.reshape(-1, A.shape[0])
    slack = pts @ omega.A.T - omega.b
    assert slack.max() <= atol, f"RPI violated by {slack.max():.3g}"


def _assert_rpi_support(A, W, omega):
    """h_Ω(A'd) + h_W(d) <= h_Ω(d) for every facet normal d of Ω (LP support functions)."""
    D = omega.A
    lhs = omega.support(D @ A) + W.support(D)
    assert np.all(lhs <= omega.b + 1e-8), f"max excess {(lhs - omega.b).max():.3g}"


def test_example1_eps_1e3_reference_numbers(mrpi3):
    """ε = 1e-3 reproduces s = 7, α ≈ 1.11e-3, M(s) ≈ 0.6625, box ±0.663 × ±0.625, 28 vertices."""
    r = mrpi3
    assert isinstance(r, MinimalRPIResult)
    assert r.s == 7
    assert r.alpha == pytest.approx(1.11e-3, rel=5e-3)
    assert r.M_s == pytest.approx(0.6625, abs=5e-4)
    box = r.set.support(np.vstack([np.eye(2), -np.eye(2)]))
    np.testing.assert_allclose(box, [0.663, 0.625, 0.663, 0.625], rtol=0, atol=1e-3)
    assert r.set.vertices().shape == (28, 2)
    assert r.alpha <= r.epsilon / (r.epsilon + r.M_s)


def test_example1_eps_1e5_reference_numbers(AK):
    """ε = 1e-5 reproduces s = 11, α ≈ 7.9e-6, box ±0.6629 × ±0.6250, 44 vertices."""
    r = minimal_rpi(AK, W1, 1e-5)
    assert r.s == 11
    assert r.alpha == pytest.approx(7.9e-6, rel=1e-2)
    box = r.set.support(np.vstack([np.eye(2), -np.eye(2)]))
    np.testing.assert_allclose(box, [0.6629, 0.6250, 0.6629, 0.6250], rtol=0, atol=1e-4)
    assert r.set.vertices().shape == (44, 2)


def test_s_is_the_smallest_passing_index(AK, mrpi3):
    """The stopping test fails at s - 1 (the algorithm stops at the first passing s)."""
    s = mrpi3.s
    VW = W1.vertices()
    As1 = np.linalg.matrix_power(AK, s - 1)
    alpha_prev = np.max(np.max((W1.A @ As1) @ VW.T, axis=1) / W1.b)
    Fs_prev = _brute_force_fs(AK, VW, s - 1)
    M_prev = np.abs(Fs_prev).max()
    assert alpha_prev > mrpi3.epsilon / (mrpi3.epsilon + M_prev)


def test_example1_rpi_property(AK, mrpi3):
    """(A Ω) ⊕ W ⊆ Ω, checked with LP support functions on every facet normal and via vertices."""
    _assert_rpi_support(AK, W1, mrpi3.set)
    _assert_rpi(AK, W1, mrpi3.set)


def test_example1_sandwich(AK, mrpi3):
    """F_s ⊆ F(α, s) ⊆ F_s ⊕ B_∞(ε), with F_s built independently by brute force."""
    r = mrpi3
    Fs = _brute_force_fs(AK, W1.vertices(), r.s)
    assert np.all(r.set.contains(Fs))
    corners = np.array(list(itertools.product([-r.epsilon, r.epsilon], repeat=2)))
    outer = Polytope.from_vertices((Fs[:, None, :] + corners[None]).reshape(-1, 2))
    assert r.set.is_subset(outer)
    # M(s) is the ∞-norm radius of F_s.
    assert r.M_s == pytest.approx(np.abs(Fs).max(), rel=1e-12)
    # α is the smallest scaling with A^s W ⊆ α W.
    AsW = Polytope.from_vertices(W1.vertices() @ np.linalg.matrix_power(AK, r.s).T)
    assert AsW.is_subset(W1.scale(r.alpha))
    assert not AsW.is_subset(W1.scale(0.99 * r.alpha))


def test_support_without_building_matches_the_set(AK, mrpi3):
    """The lazy support function equals the LP support of the built set."""
    rng = np.random.default_rng(0)
    D = rng.normal(size=(25, 2))
    np.testing.assert_allclose(mrpi3.support(D), mrpi3.set.support(D), rtol=1e-9, atol=1e-9)
    d = np.array([1.0, -2.0])
    assert mrpi3.support(d) == pytest.approx(float(mrpi3.set.support(d)), abs=1e-9)
    lazy = minimal_rpi_support(AK, W1, D, s=mrpi3.s, alpha=mrpi3.alpha)
    np.testing.assert_allclose(lazy, mrpi3.support(D), rtol=1e-12, atol=0)
    assert minimal_rpi_support(AK, W1, d, s=0) == 0.0


def test_nilpotent_closed_loop_gives_exact_mrpi():
    """For a nilpotent A (A² = 0), α°(2) = 0 and the result is exactly W ⊕ A W."""
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    r = minimal_rpi(A, W1, 1e-6)
    assert r.s == 2
    assert r.alpha == 0.0
    assert r.set.is_equivalent(W1 + (A @ W1))


def test_asymmetric_disturbance():
    """An asymmetric W (0 interior, off-centre) still gives an RPI set containing F_s."""
    A = np.array([[0.6, 0.3], [-0.2, 0.5]])
    W = Polytope.box([-0.1, -0.3], [0.4, 0.05])
    r = minimal_rpi(A, W, 1e-3)
    _assert_rpi(A, W, r.set)
    Fs = _brute_force_fs(A, W.vertices(), r.s)
    assert np.all(r.set.contains(Fs))
    assert r.M_s == pytest.approx(np.abs(Fs).max(), rel=1e-12)


def test_four_dimensional_path():
    """n = 4 uses the Polytope Minkowski sum; for A = 0.25 I the answer is a known box."""
    A = 0.25 * np.eye(4)
    half = np.array([0.1, 0.2, 0.3, 0.4])
    r = minimal_rpi(A, Polytope.box(-half, half), 1e-2)
    radius = half * (1 - 0.25**r.s) / (1 - 0.25) / (1 - r.alpha)
    assert r.alpha == pytest.approx(0.25**r.s, rel=1e-12)
    assert r.set.is_equivalent(Polytope.box(-radius, radius))


def test_one_dimensional():
    """n = 1: F(α, s) is the interval (1-α)^{-1} Σ a^i W."""
    r = minimal_rpi([[0.5]], Polytope.box([-1.0], [2.0]), 1e-4)
    hi = 2.0 * (1 - 0.5**r.s) / 0.5 / (1 - r.alpha)
    lo = -1.0 * (1 - 0.5**r.s) / 0.5 / (1 - r.alpha)
    assert r.set.is_equivalent(Polytope.box([lo], [hi]))


def test_errors():
    """Non-Schur A, 0 on the boundary of W, bad ε and a too small max_s raise typed errors."""
    with pytest.raises(InvalidInputError, match="`A` must be Schur"):
        minimal_rpi(A1, W1)
    with pytest.raises(InvalidInputError, match="origin in its interior"):
        minimal_rpi(0.5 * np.eye(2), Polytope.box([0.0, -1.0], [1.0, 1.0]))
    with pytest.raises(InvalidInputError, match="`epsilon`"):
        minimal_rpi(0.5 * np.eye(2), W1, 0.0)
    with pytest.raises(NotFinitelyDeterminedError, match="max_s"):
        minimal_rpi(0.9 * np.eye(2), W1, 1e-6, max_s=5)
    with pytest.raises(DimensionMismatchError, match="`W`"):
        minimal_rpi(0.5 * np.eye(3), W1)
    with pytest.raises(DimensionMismatchError, match="`A` must be square"):
        minimal_rpi(np.ones((2, 3)), W1)
    with pytest.raises(InvalidInputError, match="`alpha`"):
        minimal_rpi_support(0.5 * np.eye(2), W1, [1.0, 0.0], s=2, alpha=1.0)


@st.composite
def stable_systems(draw):
    """A random Schur matrix (n = 2 or 3, spectral radius <= 0.75 / 0.5) and a box W ∋ 0."""
    n = draw(st.sampled_from([2, 3]))
    seed = draw(st.integers(0, 2**32 - 1))
    # 3-D F_s has O(s²) vertices; a smaller radius keeps s (and the test) small.
    rho = draw(st.floats(0.1, 0.75 if n == 2 else 0.5))
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, n))
    A = rho * M / np.max(np.abs(np.linalg.eigvals(M)))
    lo = -rng.uniform(0.05, 1.0, size=n)
    hi = rng.uniform(0.05, 1.0, size=n)
    return A, Polytope.box(lo, hi)


@given(stable_systems())
def test_random_systems_rpi_and_epsilon_bound(system):
    """Random stable A and box W: RPI, F_s ⊆ result, and result ⊆ F_s ⊕ B_∞(ε) by support."""
    A, W = system
    n = A.shape[0]
    eps = 1e-2
    r = minimal_rpi(A, W, eps)
    _assert_rpi(A, W, r.set, atol=1e-8)
    rng = np.random.default_rng(1)
    D = np.vstack([np.eye(n), -np.eye(n), rng.normal(size=(20, n))])
    h = r.set.support(D)
    h_fs = minimal_rpi_support(A, W, D, s=r.s)
    assert np.all(h >= h_fs - 1e-9)
    assert np.all(h <= h_fs + eps * np.abs(D).sum(axis=1) + 1e-9)
