"""Tests of selftrig.invariant.maximal (maximal RPI set, Kolmanovsky-Gilbert)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from selftrig.errors import EmptySetError, NotFinitelyDeterminedError, UnboundedSetError
from selftrig.invariant import MaximalRPIResult, admissible_set, maximal_rpi, minimal_rpi
from selftrig.sets import Polytope
from selftrig.systems.lqr import lqr

A1 = np.array([[1.0, 1.0], [0.0, 1.0]])
B1 = np.array([[0.5], [1.0]])
W1 = Polytope.box([-0.25, -0.25], [0.25, 0.25])
X1 = Polytope.box([-20.0, -8.0], [20.0, 8.0])
U1 = Polytope.box([-4.5], [4.5])


@pytest.fixture(scope="module")
def example1():
    """(A_K, K, Y, O_∞) of Example 1."""
    K = lqr(A1, B1, np.eye(2), 0.1).K
    AK = A1 + B1 @ K
    Y = admissible_set(X1, U1, K)
    return AK, K, Y, maximal_rpi(AK, W1, Y)


def _assert_rpi(A, W, omega, atol=1e-9):
    """A v + w ∈ Ω for every vertex v of Ω and w of W."""
    pts = ((omega.vertices() @ A.T)[:, None, :] + W.vertices()[None, :, :]).reshape(-1, A.shape[0])
    assert (pts @ omega.A.T - omega.b).max() <= atol


def _backward_recursion(A, W, Y, max_iter=100):
    """Independent reference: Ω_{k+1} = Y ∩ Pre(Ω_k) with Pre(Ω) = {x : A x ∈ Ω ⊖ W}."""
    omega = Y.minimal()
    for _ in range(max_iter):
        nxt = (Y & omega.pontryagin_difference(W).preimage(A)).minimal()
        if nxt.is_equivalent(omega):
            return nxt
        omega = nxt
    raise AssertionError("backward recursion did not converge")


def test_admissible_set():
    """Y = {x ∈ X : K x ∈ U} keeps exactly the states whose input is admissible."""
    K = np.array([[-0.6, -1.3]])
    Y = admissible_set(X1, U1, K)
    rng = np.random.default_rng(0)
    pts = rng.uniform([-25, -10], [25, 10], size=(500, 2))
    want = X1.contains(pts) & (np.abs(pts @ K.T).ravel() <= 4.5)
    assert np.array_equal(Y.contains(pts), want)


def test_example1_finitely_determined_after_one_step(example1):
    """Example 1: O_∞ is finitely determined with t* = 1."""
    _, _, _, res = example1
    assert isinstance(res, MaximalRPIResult)
    assert res.iterations == 1


def test_example1_rpi_and_admissible(example1):
    """O_∞ is RPI (vertices and LP support test) and contained in Y."""
    AK, _, Y, res = example1
    _assert_rpi(AK, W1, res.set)
    D = res.set.A
    assert np.all(res.set.support(D @ AK) + W1.support(D) <= res.set.b + 1e-8)
    assert res.set.is_subset(Y)


def test_example1_equals_backward_recursion(example1):
    """The forward row-adding result equals the backward Pre-operator recursion."""
    AK, _, Y, res = example1
    assert res.set.is_equivalent(_backward_recursion(AK, W1, Y))


def test_example1_contains_rpi_subsets(example1):
    """O_∞ contains the mRPI set and every admissible scaling λ·mRPI (λ >= 1), which is RPI."""
    AK, _, Y, res = example1
    mrpi = minimal_rpi(AK, W1, 1e-3).set
    assert mrpi.is_subset(res.set)
    lam_max = float(np.min(Y.b / mrpi.support(Y.A)))
    assert lam_max > 1.0
    for lam in np.linspace(1.0, lam_max, 5):
        scaled = mrpi.scale(lam)
        _assert_rpi(AK, W1, scaled, atol=1e-8)  # λ Ω is RPI because W ⊆ λ W
        assert scaled.is_subset(res.set)


def test_maximality_points_outside_can_be_driven_out(example1):
    """Just outside each facet of O_∞, some disturbance sequence drives the state out of Y."""
    AK, _, Y, res = example1
    VW = W1.vertices()
    C, y = Y.A, Y.b
    V = res.set.vertices()
    for a in res.set.A:
        x_out = V[np.argmax(V @ a)] + 1e-4 * a
        # Worst case of row j after t steps: C_j A^t x + Σ_{i<t} max_w C_j A^i w.
        escaped = False
        Apow = np.eye(2)
        worst_w = np.zeros_like(y)
        for _ in range(10):
            if np.any(C @ Apow @ x_out + worst_w > y):
                escaped = True
                break
            worst_w = worst_w + np.max((C @ Apow) @ VW.T, axis=1)
            Apow = AK @ Apow
        assert escaped, f"a point outside the facet with normal {a} never leaves Y"


def test_asymmetric_w_matches_backward_recursion():
    """With an asymmetric W the row-wise h_W shift matches the Pontryagin-difference recursion."""
    A = np.array([[0.8, 0.4], [-0.3, 0.6]])
    W = Polytope.box([-0.05, -0.15], [0.2, 0.05])
    Y = Polytope.box([-2.0, -1.5], [2.5, 1.0])
    res = maximal_rpi(A, W, Y)
    _assert_rpi(A, W, res.set)
    assert res.set.is_equivalent(_backward_recursion(A, W, Y))
    # The symmetric shortcut y + min_w C w equals using -W; here it gives a different set.
    assert not maximal_rpi(A, -W, Y).set.is_equivalent(res.set)


def test_too_large_disturbance_is_empty():
    """A disturbance whose mRPI set does not fit in Y gives EmptySetError."""
    K = lqr(A1, B1, np.eye(2), 0.1).K
    AK = A1 + B1 @ K
    Y = admissible_set(X1, U1, K)
    with pytest.raises(EmptySetError, match="empty") as info:
        maximal_rpi(AK, Polytope.box([-5.0, -5.0], [5.0, 5.0]), Y)
    assert info.value.step is not None


def test_unstable_is_empty():
    """An unstable open loop with a disturbance cannot stay in a box: EmptySetError."""
    with pytest.raises(EmptySetError, match="empty"):
        maximal_rpi(1.5 * np.eye(2), W1, Polytope.box([-1.0, -1.0], [1.0, 1.0]))


def test_rotation_is_not_finitely_determined():
    """A pure rotation (|λ| = 1) never becomes finitely determined: NotFinitelyDeterminedError."""
    th = 1.0
    A = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    W = Polytope.box([-1e-4, -1e-4], [1e-4, 1e-4])
    with pytest.raises(NotFinitelyDeterminedError, match="max_iter"):
        maximal_rpi(A, W, Polytope.box([-1.0, -1.0], [1.0, 1.0]), max_iter=8)


def test_unbounded_y_raises():
    """An unbounded admissible set is rejected."""
    Y = Polytope(np.array([[1.0, 0.0], [-1.0, 0.0]]), np.array([1.0, 1.0]))
    with pytest.raises(UnboundedSetError, match="`Y`"):
        maximal_rpi(0.5 * np.eye(2), W1, Y)


@given(seed=st.integers(0, 2**32 - 1), rho=st.floats(0.1, 0.9))
def test_random_systems_rpi_contains_mrpi_or_empty(seed, rho):
    """Random stable 2-D systems: O_∞ is RPI, in Y and contains the ε-mRPI set if it fits in Y;
    or O_∞ is empty and then the ε-mRPI set (an outer bound of F_∞) does not fit in Y."""
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(2, 2))
    A = rho * M / np.max(np.abs(np.linalg.eigvals(M)))
    W = Polytope.box(-rng.uniform(0.01, 0.3, 2), rng.uniform(0.01, 0.3, 2))
    Y = Polytope.box(-rng.uniform(0.5, 2.0, 2), rng.uniform(0.5, 2.0, 2))
    mrpi = minimal_rpi(A, W, 1e-3).set
    try:
        res = maximal_rpi(A, W, Y)
    except EmptySetError:
        assert not mrpi.is_subset(Y)
        return
    _assert_rpi(A, W, res.set, atol=1e-8)
    assert res.set.is_subset(Y)
    if mrpi.is_subset(Y):  # an RPI subset of Y lies in the maximal one
        assert mrpi.is_subset(res.set)
