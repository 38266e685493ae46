"""Hold backends of P^1 (Proposition 3.2): one module per way of finding the largest hold.

* :mod:`.scalar` -- closed form for ``nu = 1`` (running interval intersections);
* :mod:`.small` -- the dense dual active-set kernel for ``2 <= nu <= 3``
  (:mod:`selftrig.control._smalllp`), DAQP for the input rules;
* :mod:`.lp` -- binary search over M with one HiGHS feasibility LP per probe (any nu);
* :mod:`.milp` -- the MILP P^3 of Theorem 4.1 with the exact or the paper's rows.

Every backend implements :class:`HoldBackend`; the controller never looks inside one.
"""

from selftrig.control.backends.base import HoldBackend, HoldOutcome
from selftrig.control.backends.lp import LPHold, lp_hold
from selftrig.control.backends.milp import MILPHold, milp_hold
from selftrig.control.backends.scalar import ScalarHold, interval_at, scalar_hold, scalar_hold_x
from selftrig.control.backends.small import SmallHold, small_hold

__all__ = [
    "HoldBackend",
    "HoldOutcome",
    "LPHold",
    "MILPHold",
    "ScalarHold",
    "SmallHold",
    "interval_at",
    "lp_hold",
    "milp_hold",
    "scalar_hold",
    "scalar_hold_x",
    "small_hold",
]
