"""Tests of run metrics, aggregation and common random numbers."""

from __future__ import annotations

import json

import numpy as np
import pytest
from sim_helpers import K_LQR, FeedbackController

from selftrig.errors import InvalidInputError
from selftrig.simulation import (
    Fixed,
    RunRecord,
    Uniform,
    Violation,
    WorstCase,
    aggregate,
    common_disturbances,
    run_metrics,
    simulate,
)


def _record(steps, instants, solve_times, cost, failed=False, violations=()):
    return RunRecord(
        seed=0, rng_state={}, controller="c", problem="p", disturbance={"name": "x"},
        stop_rule="horizon", stop_reason="horizon", states=np.zeros((steps + 1, 2)),
        inputs=np.zeros((steps, 1)), disturbances=np.zeros((steps, 2)),
        sampling_instants=list(instants), holds=[1] * len(instants),
        certificates=[None] * len(instants), solve_times=list(solve_times),
        decide_wall_times=list(solve_times), infos=[{}] * len(instants),
        violations=list(violations), failed=failed, cost=cost, Q=np.eye(2), R=np.eye(1),
    )


def test_run_metrics_arithmetic():
    """steps / samplings, cost and solve-time statistics of a hand-made record."""
    r = _record(10, [0, 4, 8], [0.1, 0.2, 0.6], 12.5)
    m = run_metrics(r)
    assert m["samplings"] == 3 and m["steps"] == 10
    assert m["mean_inter_sampling_time"] == pytest.approx(10 / 3)
    assert m["cost"] == 12.5 and m["violations"] == 0 and not m["failed"]
    assert m["solve_time_median_s"] == pytest.approx(0.2)
    assert m["solve_time_p95_s"] == pytest.approx(0.2 + 0.9 * 0.4)  # linear interpolation
    assert m["solve_time_max_s"] == pytest.approx(0.6)
    empty = run_metrics(_record(0, [], [], 0.0))
    assert empty["mean_inter_sampling_time"] is None and empty["solve_time_max_s"] is None


def test_aggregate_arithmetic():
    """Ratio of sums for inter-sampling time; failed runs counted but excluded by default."""
    a = _record(10, [0, 5], [1.0, 3.0], 10.0)
    b = _record(6, [0, 1, 2], [2.0, 2.0, 4.0], 20.0)
    f = _record(2, [0], [100.0], 1.0, failed=True, violations=[Violation(1, "state", 0.5, 0)])
    g = aggregate([a, b, f])
    assert g["runs"] == 3 and g["failures"] == 1 and g["violations"] == 1
    assert g["included_runs"] == 2
    assert g["mean_inter_sampling_time"] == pytest.approx(16 / 5)
    assert g["mean_samplings"] == pytest.approx(2.5) and g["mean_cost"] == pytest.approx(15.0)
    assert g["solve_time_median_s"] == pytest.approx(2.0)
    assert g["solve_time_max_s"] == pytest.approx(4.0)
    h = aggregate([a, b, f], include_failed=True)
    assert h["mean_inter_sampling_time"] == pytest.approx(18 / 6)
    assert h["solve_time_max_s"] == pytest.approx(100.0)
    assert aggregate([f])["mean_cost"] is None
    json.dumps(g, allow_nan=False)


def test_common_disturbances_paired_across_methods(problem):
    """Every method sees the same pre-drawn sequence; runs differ; draws are reproducible."""
    seqs = common_disturbances(problem, Uniform(), 3, seed=4)
    again = common_disturbances(problem, Uniform(), 3, seed=4)
    assert all(np.array_equal(s.sequence, t.sequence) for s, t in zip(seqs, again, strict=True))
    assert not np.array_equal(seqs[0].sequence, seqs[1].sequence)
    assert all(problem.W[0].contains(s.sequence).all() for s in seqs)
    r1 = simulate(FeedbackController(K_LQR, hold=1), problem, seqs[0], 0)
    r2 = simulate(FeedbackController(K_LQR, hold=4), problem, seqs[0], 99)
    assert np.array_equal(r1.disturbances, r2.disturbances)
    assert r1.disturbance["source"] == {"model": Uniform().to_dict(), "seed": 4, "run": 0}
    assert isinstance(seqs[0], Fixed) and len(seqs[0]) == problem.N


def test_common_disturbances_refuses_worst_case(problem):
    """A worst-case model cannot be pre-drawn (it depends on the closed loop)."""
    with pytest.raises(InvalidInputError, match="worst-case cannot be pre-drawn"):
        common_disturbances(problem, WorstCase(), 2, seed=0)
