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
from selftrig.simulation.metrics import (
    aggregate,
    common_disturbances,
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
    "common_disturbances",
    "disturbance_from_name",
    "run_metrics",
    "simulate",
    "solve_time_stats",
    "to_jsonable",
]
