"""Closed-loop simulation: disturbance models, the simulator and run metrics."""

from selftrig.simulation.closed_loop import RunRecord, Violation, simulate, to_jsonable
from selftrig.simulation.disturbances import (
    Callable,
    CallableModel,
    DisturbanceContext,
    DisturbanceModel,
    Fixed,
    TruncatedGaussian,
    Uniform,
    Vertices,
    WorstCase,
    disturbance_from_name,
)
from selftrig.simulation.forever import run_forever
from selftrig.simulation.metrics import (
    aggregate,
    aggregate_phases,
    common_disturbances,
    phase_metrics,
    run_metrics,
    solve_time_stats,
)

__all__ = [
    "Callable",
    "CallableModel",
    "DisturbanceContext",
    "DisturbanceModel",
    "Fixed",
    "RunRecord",
    "TruncatedGaussian",
    "Uniform",
    "Vertices",
    "Violation",
    "WorstCase",
    "aggregate",
    "aggregate_phases",
    "common_disturbances",
    "disturbance_from_name",
    "phase_metrics",
    "run_forever",
    "run_metrics",
    "simulate",
    "solve_time_stats",
    "to_jsonable",
]
