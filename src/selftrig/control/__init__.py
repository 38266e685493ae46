"""Self-triggered control (Algorithm 1, Theorem 4.1) and minimum-sampling control (Theorem 4.2)."""

from selftrig.control.base import Certificate, Controller, Decision
from selftrig.control.min_sampling import SamplingPlan, min_sampling_control, schedule_inputs
from selftrig.control.precompute import StepTable, TriggerTables
from selftrig.control.self_triggered import SOLVERS, SelfTriggeredController
from selftrig.control.solvers import INPUT_RULES

__all__ = [
    "INPUT_RULES",
    "SOLVERS",
    "Certificate",
    "Controller",
    "Decision",
    "SamplingPlan",
    "SelfTriggeredController",
    "StepTable",
    "TriggerTables",
    "min_sampling_control",
    "schedule_inputs",
]
