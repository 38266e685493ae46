"""Backward reachable sets of the target tube (Section 3.1.1, Lemma 4.1, Remarks 3.1/3.2)."""

from selftrig.reachability._exact import CertificationError, ExactCertificate, same_step_data
from selftrig.reachability.horizon import (
    BackwardSetsConvergedError,
    minimal_horizon,
    minimal_horizon_tube,
)
from selftrig.reachability.inner import CellRule, InnerApproximation
from selftrig.reachability.tube import (
    DEFAULT_MARGIN,
    StepStats,
    TargetTube,
    check_initial_state,
    compute_tube,
)

__all__ = [
    "DEFAULT_MARGIN",
    "BackwardSetsConvergedError",
    "CellRule",
    "CertificationError",
    "ExactCertificate",
    "InnerApproximation",
    "StepStats",
    "TargetTube",
    "check_initial_state",
    "compute_tube",
    "minimal_horizon",
    "minimal_horizon_tube",
    "same_step_data",
]
