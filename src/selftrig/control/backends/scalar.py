"""Scalar closed-form backend (``nu = 1``): the hold is a running interval intersection.

Every row ``a u <= b(x)`` is an interval for ``u``; the feasible sets ``U_M(x)`` are nested
in M (Proposition 3.2), so the largest hold is the number of leading steps whose running
intersection is non-empty. ``O(R)`` numpy work, no LP.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from selftrig.control.backends.base import HoldOutcome
from selftrig.control.precompute import StepTable

if TYPE_CHECKING:
    from selftrig.control.plan import InstantPlan

__all__ = ["ScalarHold", "interval_at", "scalar_hold", "scalar_hold_x"]


def scalar_hold(tab: StepTable, b: NDArray[np.float64]) -> tuple[int, float, float]:
    """Largest hold and its feasible interval ``[lo, hi]`` for scalar input (closed form).

    Parameters
    ----------
    tab : StepTable
        Offline rows of the sampling instant.
    b : ndarray
        Right-hand sides ``b(x)`` (exact or paper rows).

    Returns
    -------
    (M, lo, hi)
        ``M = 0`` if even the first step is infeasible (then ``lo > hi``).

    Notes
    -----
    Cost: five vectorised passes over the R rows. Exact in floating point up to the
    rounding of ``b / a``; the caller shrinks ``[lo, hi]`` inward before choosing u.
    """
    r = b * tab.inv_a
    ub = np.where(tab.pos, r, np.inf)
    lb = np.where(tab.neg, r, -np.inf)
    bad = tab.zero & (b < 0.0)
    if bad.any():
        ub[bad] = -np.inf
    cu = np.minimum.accumulate(ub)[tab.ends - 1]
    cl = np.maximum.accumulate(lb)[tab.ends - 1]
    M = int(np.count_nonzero(cl <= cu))
    if M == 0:
        return 0, float(cl[0]), float(cu[0])
    return M, float(cl[M - 1]), float(cu[M - 1])


def scalar_hold_x(tab: StepTable, x: NDArray[np.float64]) -> tuple[int, float, float]:
    """:func:`scalar_hold` for the exact rows from the state directly.

    Uses the pre-divided rows of :class:`~selftrig.control.precompute.ScalarRows`: the
    upper and negated lower bounds of all rows are ``c - D x``; per-step minima by
    ``reduceat``, then running minima over the steps. Same result as :func:`scalar_hold`
    up to the rounding of the division (done offline here); the caller's exact check
    decides.
    """
    sr = tab.scalar
    assert sr is not None
    seg = np.minimum.reduceat(sr.c - sr.D @ x, sr.starts).reshape(2, sr.T)
    run = np.minimum.accumulate(seg, axis=1)  # row 0: min upper bound; row 1: -max lower
    M = int(np.count_nonzero(run[0] + run[1] >= 0.0))
    if sr.t_zero.size:
        bad = sr.b_zero - sr.G_zero @ x < 0.0
        if bad.any():
            M = min(M, int(sr.t_zero[bad].min()))
    t = max(M, 1) - 1
    return M, -float(run[1, t]), float(run[0, t])


def interval_at(tab: StepTable, b: NDArray[np.float64], M: int) -> tuple[float, float]:
    """The interval ``[lo, hi]`` of ``U_M(x)`` for scalar input (``lo > hi``: empty).

    A violated u-independent row gives the empty interval ``(inf, -inf)``.
    """
    e = int(tab.ends[M - 1])
    bb = b[:e]
    if np.any(tab.zero[:e] & (bb < 0.0)):
        return np.inf, -np.inf
    r = bb * tab.inv_a[:e]
    pos, neg = tab.pos[:e], tab.neg[:e]
    hi = float(r[pos].min()) if pos.any() else np.inf
    lo = float(r[neg].max()) if neg.any() else -np.inf
    return lo, hi


class ScalarHold:
    """:func:`scalar_hold` as a :class:`~selftrig.control.backends.HoldBackend`."""

    name = "scalar"

    def largest_hold(self, plan: InstantPlan, x: NDArray[np.float64],
                     b: NDArray[np.float64]) -> HoldOutcome:
        """The largest hold by the closed form on the rows ``b`` (no point: u is the rule's)."""
        M, _, _ = scalar_hold(plan.table, b)
        return HoldOutcome(M)
