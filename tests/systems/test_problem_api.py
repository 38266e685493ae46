"""Problem construction: from_statespace (continuous and discrete), positional args, 1-D B, repr."""

from __future__ import annotations

import numpy as np
import pytest

from selftrig import Polytope, Problem
from selftrig.errors import InvalidInputError
from selftrig.systems.problem import zero_order_hold

AC = np.array([[0.0, 1.0], [-2.0, -0.3]])
BC = np.array([[0.0], [1.0]])
U = Polytope.box([-1.0], [1.0])
W = Polytope.box([-0.01, -0.01], [0.01, 0.01])
X = Polytope.box([-5.0, -2.0], [5.0, 2.0])
T = Polytope.box([-1.0, -1.0], [1.0, 1.0])


def test_zero_order_hold_matches_scipy_cont2discrete() -> None:
    """The ZOH of a continuous model equals scipy.signal.cont2discrete(method='zoh')."""
    from scipy.signal import cont2discrete

    Ad, Bd, *_ = cont2discrete((AC, BC, np.eye(2), np.zeros((2, 1))), 0.3, method="zoh")
    A, B = zero_order_hold(AC, BC, 0.3)
    np.testing.assert_allclose(A, Ad, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(B, Bd, rtol=1e-12, atol=1e-14)


def test_zero_order_hold_of_a_singular_a() -> None:
    """A double integrator (singular A): Ad = [[1, T], [0, 1]], Bd = [T^2/2, T]."""
    A, B = zero_order_hold([[0.0, 1.0], [0.0, 0.0]], [0.0, 1.0], 0.5)
    np.testing.assert_allclose(A, [[1.0, 0.5], [0.0, 1.0]], atol=1e-15)
    np.testing.assert_allclose(B, [[0.125], [0.5]], atol=1e-15)


def test_from_statespace_continuous_control_and_scipy() -> None:
    """Continuous control.StateSpace and scipy StateSpace with dt give the ZOH problem."""
    control = pytest.importorskip("control")
    from scipy.signal import StateSpace

    ref = control.c2d(control.ss(AC, BC, np.eye(2), 0), 0.3, method="zoh")
    for sys in (control.ss(AC, BC, np.eye(2), 0),
                StateSpace(AC, BC, np.eye(2), np.zeros((2, 1)))):
        pb = Problem.from_statespace(sys, U, W, X, T, 4, [1.0, 0.0], dt=0.3, name="c")
        np.testing.assert_allclose(pb.A[0], ref.A, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(pb.B[0], ref.B, rtol=1e-12, atol=1e-14)
        assert pb.N == 4 and np.array_equal(pb.x0, [1.0, 0.0])


def test_from_statespace_discrete() -> None:
    """A discrete model is used as is; a matching dt is accepted, a different one is not."""
    control = pytest.importorskip("control")
    sysd = control.c2d(control.ss(AC, BC, np.eye(2), 0), 0.3)
    pb = Problem.from_statespace(sysd, U=U, W=W, X=X, terminal=T, horizon=3)
    np.testing.assert_allclose(pb.A[0], sysd.A)
    Problem.from_statespace(sysd, U, W, X, T, 3, dt=0.3)
    with pytest.raises(InvalidInputError, match=r"already discrete-time with dt = 0\.3"):
        Problem.from_statespace(sysd, U, W, X, T, 3, dt=0.1)


def test_from_statespace_continuous_without_dt_says_how() -> None:
    """A continuous model without dt: the error names dt= and the discretisation routes."""
    control = pytest.importorskip("control")
    with pytest.raises(InvalidInputError, match=r"dt=T.*control\.c2d"):
        Problem.from_statespace(control.ss(AC, BC, np.eye(2), 0), U, W, X, T, 3)
    with pytest.raises(InvalidInputError, match="time_invariant"):
        Problem.from_statespace((AC, BC), U, W, X, T, 3)
    with pytest.raises(InvalidInputError, match="`dt`"):
        zero_order_hold(AC, BC, -1.0)


def test_positional_arguments_and_one_dimensional_b() -> None:
    """time_invariant(A, B, U, W, X, terminal, N, x0) with a 1-D B for one input."""
    pb = Problem.time_invariant([[1.0, 0.5], [0.0, 1.0]], [0.125, 0.5], U, W, X, T, 3,
                                [1.0, 0.0])
    assert pb.B[0].shape == (2, 1) and pb.nu == 1
    kw = Problem.time_invariant([[1.0, 0.5], [0.0, 1.0]], [[0.125], [0.5]], U=U, W=W, X=X,
                                terminal=T, horizon=3, x0=[1.0, 0.0])
    np.testing.assert_array_equal(pb.B[0], kw.B[0])
    direct = Problem(A=(pb.A[0],) * 2, B=(np.array([0.125, 0.5]),) * 2, U=(U,) * 2,
                     W=(W,) * 2, X=(X, X, T))
    assert direct.B[1].shape == (2, 1)


def test_repr_is_one_readable_line() -> None:
    """repr(Problem) and repr(TargetTube) are one line with the sizes, not array dumps."""
    from selftrig import compute_tube

    pb = Problem.time_invariant([[1.0, 0.5], [0.0, 1.0]], [0.125, 0.5], U, W, X, T, 3,
                                [1.0, 0.0], name="di")
    assert repr(pb) == "Problem('di', N=3, nx=2, nu=1, time-invariant, x0=[1, 0])"
    text = repr(compute_tube(pb))
    assert "\n" not in text and text.startswith("TargetTube(Problem('di'") and "facets" in text
