"""Self-triggered control (Algorithm 1, Theorem 4.1) and minimum-sampling control (Theorem 4.2).

Modules of the online path: :mod:`.plan` (the per-instant offline data), :mod:`.backends`
(the hold backends), :mod:`.input_rules`, :mod:`.certify` (acceptance test, certificate),
:mod:`.fused` (the scalar kernel), :mod:`.vocabulary` (the accepted names) and
:mod:`.numerics` (the tolerances).
"""

from selftrig.control.backends import HoldBackend, HoldOutcome
from selftrig.control.base import Certificate, Controller, Decision
from selftrig.control.min_sampling import SamplingPlan, min_sampling_control, schedule_inputs
from selftrig.control.plan import InstantPlan
from selftrig.control.precompute import StepTable, TriggerTables
from selftrig.control.self_triggered import SelfTriggeredController
from selftrig.control.tail import TAIL_KINDS, NotInvariantError, Tail, resolve_tail
from selftrig.control.vocabulary import (
    HOLD_RULES,
    INPUT_RULES,
    SOLVERS,
    HoldRule,
    HoldRuleName,
    InputRule,
    InputRuleName,
    Solver,
    SolverName,
)

__all__ = [
    "HOLD_RULES",
    "INPUT_RULES",
    "SOLVERS",
    "TAIL_KINDS",
    "Certificate",
    "Controller",
    "Decision",
    "HoldBackend",
    "HoldOutcome",
    "HoldRule",
    "HoldRuleName",
    "InputRule",
    "InputRuleName",
    "InstantPlan",
    "NotInvariantError",
    "SamplingPlan",
    "SelfTriggeredController",
    "Solver",
    "SolverName",
    "StepTable",
    "Tail",
    "TriggerTables",
    "min_sampling_control",
    "resolve_tail",
    "schedule_inputs",
]
