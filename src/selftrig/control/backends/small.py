"""Small active-set backend (``2 <= nu <= 3``): one pass of a dense dual active-set kernel.

Infeasibility of step ``M + 1`` is a verified Farkas certificate; an "unsure" verdict
(rare) sends the controller to the LP backend (:mod:`selftrig.control._smalllp`).

Two kernels, the same verdicts: :func:`~selftrig.control._smalllp.hold_search_fast`
(default; the fused pass, answers checked before they are returned) and
:func:`~selftrig.control._smalllp.hold_search` (bit-identical to the plain specification
``hold_search_reference``). The fast kernel's "unsure" falls back to the other one before
the controller falls back to HiGHS.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from selftrig.control._smalllp import HOLD_UNSURE, HoldInput, hold_search, hold_search_fast
from selftrig.control.backends.base import HoldOutcome
from selftrig.control.precompute import SmallRows, StepTable

if TYPE_CHECKING:
    from selftrig.control.plan import InstantPlan

__all__ = ["SmallHold", "small_hold"]


def small_hold(tab: StepTable, sr: SmallRows, b: NDArray[np.float64], *,
               u_ref: NDArray[np.float64] | None = None, fast: bool = True,
               A_T: NDArray[np.float64] | None = None,
               ) -> tuple[int, NDArray[np.float64] | None, str]:
    """Largest hold by the small dense kernel (``2 <= nu <= 3``), no LP.

    Parameters
    ----------
    tab, sr : StepTable, SmallRows
        Offline rows of the sampling instant and the kernel's scales.
    b : ndarray
        Right-hand sides ``b(x)``.
    u_ref : ndarray, optional
        Reference of the kernel's QP (default the centre of the box of ``U_k``); the point
        returned is the projection of ``u_ref`` onto ``U_M(x)`` (up to 1e-11 of the row
        scales).
    fast : bool
        Run :func:`~selftrig.control._smalllp.hold_search_fast` first (default); its
        "unsure" (or ``fast=False``) runs :func:`~selftrig.control._smalllp.hold_search`.
    A_T : ndarray, optional
        ``tab.A_u.T`` C-contiguous (``InstantPlan.small_AT``), for the fast kernel.

    Returns
    -------
    (M, u, status)
        ``status`` is ``"feasible"`` (M = N - k), ``"infeasible"`` (step M + 1 certified
        empty: a Farkas certificate on <= nu + 1 rows whose verified margin exceeds the
        rounding of the exact check, so no input passes that check for a longer hold) or
        ``"unsure"`` (iteration cap, dependent active rows, weak certificate): then M and u
        are not to be used and the caller runs the LP backend.

    Notes
    -----
    Same M as the LP backend whenever HiGHS's verdicts are exact; it can be smaller by one
    where HiGHS's tolerance (1e-7) admits a step that is infeasible by less than that --
    a hold that no input passing the exact check can realise, so the controller's final
    hold is the same. The two kernels follow the same active-set path; the fast one
    forms its sums in another order, so its point can differ from the other's by
    rounding (the tests bound it by 1e-9) and its verdicts are the same except within
    rounding of the 1e-11 threshold. Cost: ``O(R nu)`` per active-set change (see
    :func:`selftrig.control._smalllp.hold_search`), about 1.5x less with the fast one.
    """
    ref = sr.u_center if u_ref is None else u_ref
    if fast:
        res = hold_search_fast(HoldInput(tab.A_u, b, tab.ends, sr.step0, ref, sr.u_bound,
                                         sr.row_scale, A_T=A_T))
        if res.status != HOLD_UNSURE:
            return res.M, res.u, res.status
    res = hold_search(tab.A_u, b, tab.ends, sr.step0, ref, u_bound=sr.u_bound,
                      row_scale=sr.row_scale)
    return res.M, res.u, res.status


class SmallHold:
    """:func:`small_hold` as a :class:`~selftrig.control.backends.HoldBackend`.

    Parameters
    ----------
    reference_gain : ndarray, optional
        ``K``: the kernel's QP reference is ``K x`` (the closest-to-feedback point, which
        the input rule then need not recompute); default the centre of the box of ``U_k``.
    fast : bool
        Use the fused kernel first (default); ``False``: the kernel bit-identical to
        ``hold_search_reference`` only (tests, benchmarks).
    """

    name = "small"

    def __init__(self, reference_gain: NDArray[np.float64] | None = None, *,
                 fast: bool = True) -> None:
        self.K = reference_gain
        self.fast = bool(fast)

    def largest_hold(self, plan: InstantPlan, x: NDArray[np.float64],
                     b: NDArray[np.float64]) -> HoldOutcome:
        """The largest hold by the kernel; ``certain=False`` when it is unsure.

        Parameters
        ----------
        plan : InstantPlan
            The precomputed data of the sampling instant (``plan.small`` must be set).
        x : ndarray, shape (nx,)
            The measured state.
        b : ndarray, shape (R,)
            The right-hand sides ``b(x)`` of the table's rows.

        Returns
        -------
        HoldOutcome
            The hold, the kernel's point and whether the kernel was sure.
        """
        assert plan.small is not None
        u_ref = None if self.K is None else self.K @ x
        M, u, status = small_hold(plan.table, plan.small, b, u_ref=u_ref, fast=self.fast,
                                  A_T=plan.small_AT)
        return HoldOutcome(M, u, certain=status != HOLD_UNSURE)
