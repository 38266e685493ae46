"""Tests of the closed-loop simulator."""

from __future__ import annotations

import json

import numpy as np
import pytest
from sim_helpers import K_LQR, FeedbackController, example1

from selftrig.control.base import Certificate
from selftrig.errors import InvalidInputError
from selftrig.sets import Polytope
from selftrig.simulation import Fixed, RunRecord, Uniform, Vertices, WorstCase, simulate
from selftrig.systems import Problem


def test_same_seed_same_run(problem, controller):
    """A run is a function of its seed; another seed gives another run."""
    a = simulate(controller, problem, Uniform(), 42)
    b = simulate(FeedbackController(K_LQR), problem, Uniform(), 42)
    c = simulate(FeedbackController(K_LQR), problem, Uniform(), 43)
    assert np.array_equal(a.states, b.states) and np.array_equal(a.disturbances, b.disturbances)
    assert not np.array_equal(a.states, c.states)
    assert a.seed == 42


def test_replay_from_recorded_rng_state(problem, controller):
    """A run started from a Generator is replayed by restoring the recorded state."""
    a = simulate(controller, problem, Uniform(), np.random.default_rng(5))
    assert a.seed is None
    gen = np.random.default_rng()
    gen.bit_generator.state = a.rng_state
    b = simulate(FeedbackController(K_LQR), problem, Uniform(), gen)
    assert np.array_equal(a.states, b.states)


def test_none_seed_refused(problem, controller):
    """Unseeded runs are refused (reproducibility)."""
    with pytest.raises(InvalidInputError, match="`rng`"):
        simulate(controller, problem, Uniform(), None)  # type: ignore[arg-type]


def test_dynamics_holds_and_record_shapes(problem):
    """States follow x+ = A x + B u + w, inputs are held M steps, shapes are (K+1, nx)."""
    ctrl = FeedbackController(K_LQR, hold=3)
    r = simulate(ctrl, problem, Vertices(), 0)
    A, B = problem.A[0], problem.B[0]
    for k in range(r.steps):
        np.testing.assert_allclose(r.states[k + 1], A @ r.states[k] + B @ r.inputs[k]
                                   + r.disturbances[k], atol=1e-12, rtol=0)
    assert r.states.shape == (21, 2) and r.inputs.shape == (20, 1)
    assert r.sampling_instants == [0, 3, 6, 9, 12, 15, 18] == ctrl.calls
    assert r.holds == [3] * 7
    for i, k in enumerate(r.sampling_instants):
        assert np.all(r.inputs[k:k + 3] == r.inputs[k])
        assert r.solve_times[i] == pytest.approx(1e-3 * (k + 1))
    assert r.stop_reason == "horizon"
    # The per-step check agrees with an independent membership test (X_20 is the target).
    bad = [k for k, x in enumerate(r.states) if not problem.X[k].contains(x)]
    assert [v.step for v in r.violations if v.kind == "state"] == bad
    assert r.failed == bool(bad)
    Q, R = np.diag([1.0, 2.0]), np.array([[0.1]])
    r2 = simulate(FeedbackController(K_LQR, hold=3), problem, Vertices(), 0, Q=Q, R=R)
    J = sum(x @ Q @ x for x in r2.states[:-1]) + sum(u @ R @ u for u in r2.inputs)
    assert r2.cost == pytest.approx(J, rel=1e-12)


def test_input_violation_recorded_with_step(problem):
    """A controller sending |u| > 4.5 at k = 4 gives a failed run, input violation at 4."""
    ctrl = FeedbackController(K_LQR, hold=2,
                              override=lambda k, x: np.array([6.0]) if k == 4 else None)
    r = simulate(ctrl, problem, Uniform(), 1)
    inputs = [v for v in r.violations if v.kind == "input"]
    assert r.failed and [v.step for v in inputs] == [4, 5]  # held for two steps
    assert inputs[0].amount == pytest.approx(1.5, abs=1e-12)
    assert r.cause is not None and r.cause["type"] == "ConstraintViolation"
    assert r.cause["step"] == 4 and r.cause["kind"] == "input"
    assert r.inputs[4, 0] == 6.0  # applied as given, not clipped
    s = simulate(FeedbackController(K_LQR, hold=2, override=lambda k, x: np.array([6.0])
                                    if k == 4 else None), problem, Uniform(), 1,
                 stop_on_violation=True)
    assert s.stop_reason == "violation" and s.steps == 5


def test_state_violation_recorded(problem):
    """Pushing the state out of X is recorded as a state violation at the right step."""
    ctrl = FeedbackController(K_LQR, hold=1, umax=100.0,
                              override=lambda k, x: np.array([4.5]))
    r = simulate(ctrl, problem, Fixed(np.zeros((20, 2))), 0)
    states = [v for v in r.violations if v.kind == "state"]
    first = next(k for k, x in enumerate(r.states) if not problem.X[min(k, 19)].contains(x))
    assert r.failed and states[0].step == first


def test_exception_in_decide_is_recorded(problem):
    """InfeasibleProblemError ends the run as failed with its type, never re-raised."""
    ctrl = FeedbackController(K_LQR, hold=2, raise_at=4)
    r = simulate(ctrl, problem, Uniform(), 3)
    assert r.failed and r.stop_reason == "exception"
    assert r.cause is not None and r.cause["type"] == "InfeasibleProblemError"
    assert "k = 4" in r.cause["message"] and r.cause["step"] == 4
    assert r.cause["margin"] == -0.5
    assert r.steps == 4 and r.states.shape == (5, 2)  # no u = 0 continuation
    assert r.sampling_instants == [0, 2]


def test_malformed_decision_is_recorded(problem):
    """A decision whose next_sample != k + hold is a failed run, not silently used."""

    class Bad(FeedbackController):
        def decide(self, k, x):
            d = super().decide(k, x)
            return type(d)(u=d.u, inputs=d.inputs, hold=d.hold, next_sample=k + 7)

    r = simulate(Bad(K_LQR), problem, Uniform(), 0)
    assert r.failed and r.stop_reason == "invalid-decision"
    assert r.cause is not None and "next_sample" in r.cause["message"]


def _integrator(horizon=12):
    """x+ = x + u on R^1 with W = {0}: trajectories are exact."""
    return Problem.time_invariant(
        np.eye(1), np.eye(1), U=Polytope.box([-1.0], [1.0]), W=Polytope.point([0.0]),
        X=Polytope.box([-10.0], [10.0]), terminal=Polytope.box([-0.5], [0.5]),
        horizon=horizon, x0=[5.0],
    )


def test_terminal_stop_between_samples():
    """The terminal rule is checked every step: a 10-step hold stops at k = 5 (x = 0)."""
    p = _integrator()
    ctrl = FeedbackController(np.array([[-1.0]]), hold=10, umax=1.0)
    r = simulate(ctrl, p, Uniform(), 0, stop="terminal")
    assert r.stop_reason == "terminal" and r.steps == 5 and r.n_samplings == 1
    assert r.states[-1, 0] == pytest.approx(0.0)
    h = simulate(FeedbackController(np.array([[-1.0]]), hold=10, umax=1.0), p, Uniform(), 0)
    assert h.stop_reason == "horizon" and h.steps == 12 and h.holds == [10, 10]


def test_terminal_stop_at_initial_state_and_custom_set():
    """x_0 in the terminal set stops before any decide; a custom set is honoured."""
    p = _integrator()
    ctrl = FeedbackController(np.array([[-1.0]]), hold=1, umax=1.0)
    r = simulate(ctrl, p, Uniform(), 0, x0=[0.2], stop="terminal")
    assert r.steps == 0 and r.n_samplings == 0 and ctrl.calls == []
    s = simulate(FeedbackController(np.array([[-1.0]]), hold=1, umax=1.0), p, Uniform(), 0,
                 stop="terminal", terminal=Polytope.box([-3.5], [3.5]))
    assert s.steps == 2 and s.states[-1, 0] == pytest.approx(3.0)


def test_terminal_stop_example1_with_disturbance(problem, controller):
    """With W != {0} the run stops at the first state inside the terminal set."""
    r = simulate(controller, problem, Uniform(), 11, stop="terminal",
                 terminal=Polytope.box([-3.0, -3.0], [3.0, 3.0]))
    T = Polytope.box([-3.0, -3.0], [3.0, 3.0])
    inside = [bool(np.all(T.A @ x <= T.b)) for x in r.states]
    assert r.stop_reason == "terminal" and inside[-1] and not any(inside[:-1])


def test_max_steps_beyond_horizon_time_invariant_only(problem, controller):
    """Time-invariant problems run past N (state checked against X, not X_N)."""
    r = simulate(controller, problem, Uniform(), 0, max_steps=35)
    assert r.steps == 35 and r.stop_reason == "max_steps" and not r.failed
    short = simulate(FeedbackController(K_LQR), problem, Uniform(), 0, max_steps=7)
    assert short.steps == 7 and short.holds[-1] == 2  # last hold cut to one applied step
    tv = Problem(A=(*problem.A[:1], 2 * problem.A[0]), B=problem.B[:2], U=problem.U[:2],
                 W=problem.W[:2], X=problem.X[:3], x0=problem.x0)
    with pytest.raises(InvalidInputError, match="time-invariant"):
        simulate(FeedbackController(K_LQR), tv, Uniform(), 0, max_steps=5)


def test_disturbance_outside_W_raises(problem, controller):
    """A model returning w outside W_k is a configuration error (raised, named)."""
    with pytest.raises(InvalidInputError, match="outside"):
        simulate(controller, problem, Fixed(np.ones((20, 2))), 0)
    r = simulate(FeedbackController(K_LQR), problem, Fixed(np.ones((20, 2))), 0,
                 check_disturbance=False)
    assert r.steps == 20


def test_worst_case_uses_certificate_in_loop(problem):
    """The worst-case rule in the loop applies the maximiser of the certificate's facet."""
    # binding row 0 of the box X is +x1 <= 20 with j = k + 1 always: w = (0.25, +-0.25)
    # and the propagated direction is only used when j > k + 1.

    class Cert(FeedbackController):
        def decide(self, k, x):
            d = super().decide(k, x)
            return type(d)(u=d.u, inputs=d.inputs[:1], hold=1, next_sample=k + 1,
                           certificate=Certificate(k + 1, 0, "state", 1.0))

    r = simulate(Cert(K_LQR), problem, WorstCase(), 0)
    assert np.all(r.disturbances[:, 0] == 0.25)
    assert np.all(np.abs(r.disturbances[:, 1]) == 0.25)


def test_json_round_trip(problem):
    """to_dict is strict JSON and from_dict restores the record."""
    ctrl = FeedbackController(K_LQR, hold=2, raise_at=6,
                              certificate=Certificate(3, 1, "state", float("inf"), None))
    r = simulate(ctrl, problem, Uniform(), 9)
    line = json.dumps(r.to_dict(), allow_nan=False)
    back = RunRecord.from_dict(json.loads(line))
    assert np.array_equal(back.states, r.states) and np.array_equal(back.inputs, r.inputs)
    assert np.array_equal(back.disturbances, r.disturbances)
    assert back.certificates[0] == {"binding_step": 3, "binding_row": 1, "binding_kind": "state",
                                    "margin": "inf", "limiting_step": None}
    assert back.cause == r.cause and back.failed and back.seed == 9
    assert back.to_dict() == json.loads(line)


def test_example1_from_paper_x0_runs(controller):
    """Example 1 from the paper's x0 = (10, 6): the fake controller's outcome is recorded."""
    p = example1()
    assert p.is_time_invariant and p.N == 20
    r = simulate(controller, p, Uniform(), 0)
    # Whatever happens, failed <=> a violation or an exception was recorded.
    assert r.failed == (bool(r.violations) or r.error is not None)
