"""Comparison baselines: robust self-triggered tube MPC (a reconstruction) and periodic MPC."""

from selftrig.baselines.periodic import PeriodicRobustMPC
from selftrig.baselines.qp import ParametricQP, available_backends, default_backend
from selftrig.baselines.rstmpc import (
    DEFAULT_BETA,
    DEFAULT_HORIZON,
    RECONSTRUCTION_NOTE,
    RobustSelfTriggeredMPC,
    error_set_support,
)

__all__ = [
    "DEFAULT_BETA",
    "DEFAULT_HORIZON",
    "RECONSTRUCTION_NOTE",
    "ParametricQP",
    "PeriodicRobustMPC",
    "RobustSelfTriggeredMPC",
    "available_backends",
    "default_backend",
    "error_set_support",
]
