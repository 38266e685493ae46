"""The names the controller accepts: solvers, input rules and hold rules (declared once).

The problem-file schema and the command line validate against these constants; the
controller raises :class:`~selftrig.errors.InvalidInputError` naming the argument for any
other value.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Literal

from selftrig.errors import InvalidInputError

__all__ = [
    "HOLD_RULES",
    "INPUT_RULES",
    "SOLVERS",
    "HoldRuleName",
    "InputRuleName",
    "SolverName",
    "check_choice",
]


class SolverName(StrEnum):
    """How the largest hold of P^1 (Proposition 3.2) is found."""

    EXACT = "exact"            # closed form / small kernel / LP bisection, exact rows
    EXACT_MILP = "exact-milp"  # MILP (11) with the exact rows (erratum 3)
    PAPER_MILP = "paper-milp"  # MILP (11) with the paper's rows f - S v of LP (10)


class InputRuleName(StrEnum):
    """How u is chosen among the inputs achieving the hold."""

    LEAST_COST = "least-cost"                    # nominal stage cost over the hold
    COST_TO_GO = "cost-to-go"                    # ... plus x'Px at the next sampling instant
    CLOSEST_TO_FEEDBACK = "closest-to-feedback"  # projection of K x
    MAX_MARGIN = "max-margin"                    # Chebyshev centre / midpoint
    SOLVER = "solver"                            # the hold solver's own point


class HoldRuleName(StrEnum):
    """Which feasible hold is taken."""

    MAX = "max"                    # the largest feasible hold (Algorithm 1)
    COST_BOUNDED = "cost-bounded"  # the largest M with J_M(x) <= beta J_1(x)


Solver = Literal["exact", "exact-milp", "paper-milp"]
InputRule = Literal["least-cost", "cost-to-go", "closest-to-feedback", "max-margin", "solver"]
HoldRule = Literal["max", "cost-bounded"]

#: the accepted values, in documentation order
SOLVERS: tuple[str, ...] = tuple(s.value for s in SolverName)
INPUT_RULES: tuple[str, ...] = tuple(r.value for r in InputRuleName)
HOLD_RULES: tuple[str, ...] = tuple(h.value for h in HoldRuleName)


def check_choice(name: str, value: object, allowed: tuple[str, ...]) -> str:
    """Return ``value`` as a plain str if it is one of ``allowed``, else raise.

    Raises
    ------
    InvalidInputError
        Naming the argument ``name``, the allowed values and the value given.
    """
    if not isinstance(value, str) or value not in allowed:
        raise InvalidInputError(f"`{name}` must be one of {allowed}; got {value!r}")
    return str(value)
