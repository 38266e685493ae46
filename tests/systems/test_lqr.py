"""Tests of selftrig.systems.lqr (discrete LQR via the DARE)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from selftrig.errors import DimensionMismatchError, InvalidInputError
from selftrig.systems.lqr import LQRResult, lqr

A1 = np.array([[1.0, 1.0], [0.0, 1.0]])
B1 = np.array([[0.5], [1.0]])


def test_example1_reference_numbers():
    """Example 1 (with the erratum B = [0.5; 1]) reproduces the paper's K and P."""
    res = lqr(A1, B1, np.eye(2), 0.1)
    assert isinstance(res, LQRResult)
    np.testing.assert_allclose(res.K, [[-0.6167, -1.2703]], rtol=0, atol=1e-4)
    np.testing.assert_allclose(res.P, [[2.0599, 0.5916], [0.5916, 1.4228]], rtol=0, atol=1e-4)
    np.testing.assert_allclose(res.closed_loop, A1 + B1 @ res.K, rtol=0, atol=1e-14)
    eig = np.sort(np.abs(np.linalg.eigvals(res.closed_loop)))
    np.testing.assert_allclose(eig, [0.131, 0.290], rtol=0, atol=1e-3)
    assert res.spectral_radius == pytest.approx(eig[-1], abs=1e-12)
    assert res.residual < 1e-12


def test_result_is_read_only():
    """The arrays of the result cannot be modified in place."""
    res = lqr(A1, B1, np.eye(2), 0.1)
    with pytest.raises(ValueError):
        res.K[0, 0] = 0.0


def test_printed_b_is_not_stabilisable():
    """The misprinted B = [0.5; 0] of Example 1 is rejected by the PBH test."""
    with pytest.raises(InvalidInputError, match=r"\(A, B\) is not stabilisable"):
        lqr(A1, [[0.5], [0.0]], np.eye(2), 0.1)


def test_unobservable_unit_circle_mode_raises():
    """A marginal mode invisible to Q admits no stabilising DARE solution."""
    A = np.array([[1.0, 0.0], [0.0, 0.5]])
    B = np.array([[1.0], [0.0]])
    Q = np.diag([0.0, 1.0])
    with pytest.raises(InvalidInputError, match="stabilising"):
        lqr(A, B, Q, 1.0)


def test_stable_uncontrollable_mode_is_accepted():
    """An uncontrollable but stable mode does not prevent stabilisation."""
    A = np.array([[1.2, 0.0], [0.0, 0.5]])
    B = np.array([[1.0], [0.0]])
    res = lqr(A, B, np.eye(2), 1.0)
    assert res.spectral_radius < 1.0
    assert np.min(np.abs(np.linalg.eigvals(res.closed_loop) - 0.5)) < 1e-9


@pytest.mark.parametrize(
    ("Q", "R", "match"),
    [
        (np.array([[1.0, 0.5], [0.0, 1.0]]), 0.1, "`Q` must be symmetric"),
        (np.diag([1.0, -1.0]), 0.1, "`Q` must be positive semidefinite"),
        (np.eye(2), 0.0, "`R` must be positive definite"),
        (np.eye(2), -1.0, "`R` must be positive definite"),
    ],
)
def test_weights_are_validated(Q, R, match):
    """Non-symmetric or indefinite weights raise InvalidInputError naming the argument."""
    with pytest.raises(InvalidInputError, match=match):
        lqr(A1, B1, Q, R)


def test_shapes_are_validated():
    """Inconsistent shapes raise DimensionMismatchError naming the argument."""
    with pytest.raises(DimensionMismatchError, match="`A` must be square"):
        lqr(np.ones((2, 3)), B1, np.eye(2), 0.1)
    with pytest.raises(DimensionMismatchError, match="`B`"):
        lqr(A1, np.ones((3, 1)), np.eye(2), 0.1)
    with pytest.raises(DimensionMismatchError, match="`Q`"):
        lqr(A1, B1, np.eye(3), 0.1)
    with pytest.raises(DimensionMismatchError, match="`R`"):
        lqr(A1, B1, np.eye(2), np.eye(2))
    with pytest.raises(InvalidInputError, match="NaN"):
        lqr(A1, B1, np.eye(2), np.nan)


@given(seed=st.integers(0, 2**32 - 1), nx=st.integers(1, 4), nu=st.integers(1, 2))
def test_random_systems_satisfy_dare_and_optimality(seed, nx, nu):
    """For random controllable systems the DARE holds and K is the minimiser of the Bellman step."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(nx, nx))
    B = rng.normal(size=(nx, nu))
    Q = np.eye(nx)
    R = np.eye(nu)
    res = lqr(A, B, Q, R)
    assert res.spectral_radius < 1.0
    P, K = res.P, res.K
    # Bellman identity at the optimum: P = Q + K'RK + (A+BK)'P(A+BK).
    lhs = Q + K.T @ R @ K + res.closed_loop.T @ P @ res.closed_loop
    np.testing.assert_allclose(lhs, P, rtol=1e-7, atol=1e-7 * max(1.0, np.abs(P).max()))
    assert np.min(np.linalg.eigvalsh(P)) > 0.0
