"""LP bisection backend: binary search over M, one HiGHS feasibility LP per probe (any nu)."""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from selftrig.control.backends.base import HoldOutcome
from selftrig.control.precompute import StepTable
from selftrig.optim import Status, solve_lp

if TYPE_CHECKING:
    from selftrig.control.plan import InstantPlan

__all__ = ["LPHold", "lp_hold"]

_LOG = logging.getLogger(__name__)


def _probe(A: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """A point of ``{u : A u <= b}``, or None if empty or undecided (rounding to safety).

    HiGHS first; a numerical failure (a nearly empty set: a long hold at a state on the
    boundary of X*_k) is re-solved by scipy's HiGHS interface, and a set that neither
    decides counts as empty -- a shorter hold, never an unverified longer one.
    """
    if A.shape[0] == 0:
        return np.zeros(A.shape[1])
    res = solve_lp(np.zeros(A.shape[1]), A, b)
    if res.status not in (Status.OPTIMAL, Status.INFEASIBLE):
        res = solve_lp(np.zeros(A.shape[1]), A, b, backend="scipy")
        if res.status not in (Status.OPTIMAL, Status.INFEASIBLE):
            _LOG.warning("feasibility LP of the hold undecided (%s: %s): counted as empty",
                         res.status.value, res.message)
    return res.x if res.status is Status.OPTIMAL and res.x is not None else None


def lp_hold(tab: StepTable, b: NDArray[np.float64]) -> tuple[int, NDArray[np.float64] | None]:
    """Largest hold by binary search with one feasibility LP per probe (any nu).

    Returns
    -------
    (M, u)
        ``u`` is the LP's point for the final M (``None`` if M = 0).

    Notes
    -----
    Valid because ``U_M(x)`` is nested in M (the conditions of a longer hold contain those
    of a shorter one). Cost: at most ``ceil(log2(N - k)) + 1`` LPs in ``nu`` variables.
    Feasibility is HiGHS's (tolerance 1e-7); the caller verifies the exact rows. A probe
    that HiGHS cannot decide is re-solved once by scipy, else counted as infeasible
    (toward safety: a shorter hold).
    """
    lo, hi = 0, tab.horizon
    u_best: NDArray[np.float64] | None = None
    while lo < hi:
        mid = (lo + hi + 1) // 2
        e = int(tab.ends[mid - 1])
        u = _probe(tab.A_u[:e], b[:e])
        if u is None:
            hi = mid - 1
        else:
            lo, u_best = mid, u
    return lo, u_best


class LPHold:
    """:func:`lp_hold` as a :class:`~selftrig.control.backends.HoldBackend`."""

    name = "lp"

    def largest_hold(self, plan: InstantPlan, x: NDArray[np.float64],
                     b: NDArray[np.float64]) -> HoldOutcome:
        """The largest hold by LP bisection on the rows ``b``."""
        M, u = lp_hold(plan.table, b)
        return HoldOutcome(M, u)
