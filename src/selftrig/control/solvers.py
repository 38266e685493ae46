"""The online pieces of P^1 under their former module (kept for callers of that module).

The hold backends live in :mod:`selftrig.control.backends` (one module each), the input
rules in :mod:`selftrig.control.input_rules`, the acceptance test and the max-slack point
in :mod:`selftrig.control.certify`, the constants in :mod:`selftrig.control.numerics`.
"""

from __future__ import annotations

from selftrig.control.backends import lp_hold, milp_hold, scalar_hold, scalar_hold_x, small_hold
from selftrig.control.certify import exact_slack, max_slack_point
from selftrig.control.input_rules import CostData, choose_input, choose_input_small
from selftrig.control.numerics import SHRINK, SLACK_CAP, SMALL_NU, TIGHTEN
from selftrig.control.vocabulary import INPUT_RULES

__all__ = [
    "INPUT_RULES",
    "SMALL_NU",
    "CostData",
    "choose_input",
    "choose_input_small",
    "exact_slack",
    "lp_hold",
    "max_slack_point",
    "milp_hold",
    "scalar_hold",
    "scalar_hold_x",
    "small_hold",
]

# The constants under their former names, read by selftrig.export (which should move to
# selftrig.control.numerics); not used inside control.
_SHRINK = SHRINK
_TIGHTEN = TIGHTEN
_SLACK_CAP = SLACK_CAP
