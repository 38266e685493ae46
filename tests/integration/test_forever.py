"""Run for ever (issue #12): long closed loops with a tail, 0 violations, 0 lost feasibility."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from selftrig.control import SelfTriggeredController, Tail
from selftrig.errors import EmptySetError, InvalidInputError, NotFinitelyDeterminedError
from selftrig.reachability import compute_tube
from selftrig.sets import Polytope
from selftrig.simulation import (
    Uniform,
    Vertices,
    WorstCase,
    aggregate_phases,
    phase_metrics,
    run_forever,
    simulate,
)
from selftrig.systems import Problem
from selftrig.systems.lqr import lqr

ROOT = Path(__file__).resolve().parents[2]


def _system(seed: int, N: int = 5) -> tuple[Problem, Tail] | None:
    """A random stabilisable time-invariant 2-state system whose terminal set is its tail set."""
    rng = np.random.default_rng(seed)
    A = np.eye(2) + 0.3 * rng.normal(size=(2, 2))
    A *= rng.uniform(0.9, 1.15) / max(np.abs(np.linalg.eigvals(A)))
    B = rng.normal(size=(2, 1))
    B *= 0.8 / np.linalg.norm(B)
    U = Polytope.box([-1.0], [1.0])
    e = rng.normal(size=(2, 2))
    e /= np.linalg.norm(e, axis=1)[:, None]
    W = Polytope(np.vstack([np.eye(2), -np.eye(2), e]),
                 np.concatenate([rng.uniform(0.01, 0.03, 4), rng.uniform(0.01, 0.03, 2)]))
    X = Polytope.box(-rng.uniform(2, 4, 2), rng.uniform(2, 4, 2))
    try:
        K = lqr(A, B, np.eye(2), np.eye(1)).K
        prov = Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=X, horizon=N)
        tail = Tail.maximal_rpi(prov, K)
        if tail.T.is_empty():
            return None
        p = Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=tail.T.minimal(), horizon=N)
    except (EmptySetError, NotFinitelyDeterminedError, InvalidInputError, np.linalg.LinAlgError):
        return None
    return p, tail


def _x0(tube: object, rng: np.random.Generator) -> np.ndarray:
    V = np.asarray(tube.sets[0].vertices())  # type: ignore[attr-defined]
    return np.asarray(rng.dirichlet(0.5 * np.ones(len(V))) @ V, dtype=np.float64)


def _long_loop(seed: int, got: tuple[Problem, Tail], steps: int) -> None:
    p, tail = got
    tube = compute_tube(p)
    ctrl = SelfTriggeredController(tube, tail=tail, max_hold=8)
    rng = np.random.default_rng(seed)
    for model in (Vertices(), WorstCase()):
        rec = simulate(ctrl, p, model, seed, x0=_x0(tube, rng), stop="never", max_steps=steps)
        assert not rec.failed, rec.cause
        assert rec.violations == [] and rec.steps == steps
        assert len(ctrl.tables.tables) == p.N + 1  # memory independent of the run length


def test_long_loop_fast() -> None:
    """A 3,000-step loop with vertex and worst-case disturbances: no violation, no refusal."""
    for seed in range(40):
        got = _system(seed)
        if got is not None:
            _long_loop(seed, got, 3000)
            return
    pytest.fail("no random system with a tail among 40 seeds")


@pytest.mark.slow
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.filter_too_much])
@given(st.integers(0, 10_000))
def test_long_loops_random_systems(seed: int) -> None:
    """Random time-invariant systems with a tail: 10,000 steps, 0 violations, 0 lost feasibility."""
    got = _system(seed)
    assume(got is not None)
    assert got is not None
    _long_loop(seed, got, 10_000)


def test_stop_never_needs_max_steps() -> None:
    """stop='never' without max_steps is refused."""
    got = next(g for g in (_system(s) for s in range(40)) if g is not None)
    p, tail = got
    ctrl = SelfTriggeredController(compute_tube(p), tail=tail, max_hold=4)
    with pytest.raises(InvalidInputError, match="max_steps"):
        simulate(ctrl, p, Uniform(), 0, x0=np.zeros(2), stop="never")


def test_time_varying_problem_runs_past_N_with_tail() -> None:
    """A time-varying problem with a tail runs past N on the tail's model."""
    got = next(g for g in (_system(s) for s in range(40)) if g is not None)
    p0, tail = got
    A = tuple(p0.A[0] * (1.0 + 0.01 * k) for k in range(p0.N))
    p = Problem(A=A, B=p0.B, U=p0.U, W=p0.W, X=p0.X)
    tube = compute_tube(p)
    ctrl = SelfTriggeredController(tube, tail=tail, max_hold=6)
    rec = simulate(ctrl, p, Vertices(), 1, x0=_x0(tube, np.random.default_rng(1)),
                   stop="never", max_steps=500)
    assert not rec.failed and rec.steps == 500 and rec.violations == []
    assert all(k + h == k2 for k, h, k2 in zip(rec.sampling_instants, rec.holds,
                                                  rec.sampling_instants[1:], strict=False))
    m = phase_metrics(rec, ctrl.tail.T)  # type: ignore[union-attr]
    assert m["entry_step"] is not None
    assert m["transient"]["steps"] + m["steady"]["steps"] == 500


def test_phase_metrics_split() -> None:
    """phase_metrics splits steps, samplings and cost at the first state in T."""
    got = next(g for g in (_system(s) for s in range(40)) if g is not None)
    p, tail = got
    tube = compute_tube(p)
    ctrl = SelfTriggeredController(tube, tail=tail, max_hold=5)
    rec = simulate(ctrl, p, Uniform(), 2, x0=_x0(tube, np.random.default_rng(2)),
                   stop="never", max_steps=300)
    m = phase_metrics(rec, ctrl.tail.T)  # type: ignore[union-attr]
    e = m["entry_step"]
    inside = [bool(np.all(ctrl.tail.T.A @ x <= ctrl.tail.T.b)) for x in rec.states]  # type: ignore[union-attr]
    assert e == inside.index(True)
    assert m["transient"]["samplings"] == sum(1 for k in rec.sampling_instants if k < e)
    total = m["transient"]["cost"] + m["steady"]["cost"]
    assert total == pytest.approx(rec.cost, rel=1e-12)
    agg = aggregate_phases([rec, rec], ctrl.tail.T)  # type: ignore[union-attr]
    assert agg["steady"]["steps"] == 2 * m["steady"]["steps"]


def test_forever3_problem_file() -> None:
    """examples/forever3.toml loads with its tail and runs past N with steady holds > 1."""
    from selftrig import scenarios

    sc = scenarios.load(str(ROOT / "examples" / "forever3.toml"))
    assert sc.simulation["stop"] == "never"
    ctrl = SelfTriggeredController(sc)
    assert ctrl.tail is not None and ctrl.max_hold == 20
    per = SelfTriggeredController(sc, max_hold=1)
    out = run_forever(ctrl, sc.problem, WorstCase(), runs=2, steps=1000, periodic=per,
                      periodic_runs=1)
    assert out["failures"] == 0 and out["violations"] == 0
    assert out["steady"]["mean_inter_sampling_time"] > 2.0
    assert out["periodic"]["steady"]["mean_inter_sampling_time"] == 1.0


@pytest.mark.slow
def test_forever3_long_runs() -> None:
    """forever3: 10 runs of 10,000 steps, uniform and worst-case: 0 violations, 0 failures."""
    from selftrig import scenarios

    sc = scenarios.load(str(ROOT / "examples" / "forever3.toml"))
    ctrl = SelfTriggeredController(sc)
    for model in (Uniform(), WorstCase()):
        out = run_forever(ctrl, sc.problem, model, runs=10, steps=10_000)
        assert out["failures"] == 0 and out["violations"] == 0
