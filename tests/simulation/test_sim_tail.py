"""The simulator past N with a controller tail (issue #12): model switch and checked sets."""

from __future__ import annotations

import numpy as np
import pytest

from selftrig.control import SelfTriggeredController, Tail
from selftrig.errors import InvalidInputError
from selftrig.reachability import compute_tube
from selftrig.sets import Polytope
from selftrig.simulation import Fixed, simulate
from selftrig.systems import Problem
from selftrig.systems.lqr import lqr

A = np.array([[1.0, 0.5], [0.0, 1.0]])
B = np.array([[0.125], [0.5]])
U = Polytope.box([-1.0], [1.0])
W = Polytope.box([-0.02, -0.02], [0.02, 0.02])
X = Polytope.box([-5.0, -2.0], [5.0, 2.0])


def _controller() -> tuple[Problem, SelfTriggeredController]:
    K = lqr(A, B, np.eye(2), np.eye(1)).K
    prov = Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=X, horizon=3)
    tail = Tail.maximal_rpi(prov, K)
    p = Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=tail.T, horizon=3, x0=[2.0, 0.0])
    return p, SelfTriggeredController(compute_tube(p), tail=tail, max_hold=4)


def test_runs_past_N_on_the_tail_model() -> None:
    """Past N the states follow the tail's A, B and the checks use the tail's sets."""
    p, ctrl = _controller()
    w = np.full((40, 2), 0.01)
    rec = simulate(ctrl, p, Fixed(w), 0, stop="never", max_steps=40)
    assert rec.steps == 40 and not rec.failed and rec.stop_reason == "max_steps"
    for k in range(40):  # the recorded trajectory is the tail model's (same A, B here)
        np.testing.assert_allclose(rec.states[k + 1],
                                   A @ rec.states[k] + B @ rec.inputs[k] + w[k], rtol=0,
                                   atol=1e-15)
    assert rec.sampling_instants[-1] > p.N


def test_stop_rule_never_is_validated() -> None:
    """An unknown stop rule names the three accepted ones."""
    p, ctrl = _controller()
    with pytest.raises(InvalidInputError, match="'never'"):
        simulate(ctrl, p, Fixed(np.zeros((5, 2))), 0, stop="forever",  # type: ignore[arg-type]
                 max_steps=5)


def test_without_tail_time_varying_past_N_still_refused() -> None:
    """A time-varying problem without a tail still refuses max_steps > N."""
    p, _ = _controller()
    tv = Problem(A=(A, 1.01 * A, A), B=p.B, U=p.U, W=p.W, X=p.X, x0=p.x0)
    plain = SelfTriggeredController(compute_tube(tv))
    with pytest.raises(InvalidInputError, match="time-invariant"):
        simulate(plain, tv, Fixed(np.zeros((10, 2))), 0, max_steps=10)
