"""MILP backend: P^3 of Theorem 4.1, (11a)-(11e), with the big-M Γ of (12)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from selftrig.control.backends.base import HoldOutcome
from selftrig.control.precompute import StepTable, TriggerTables
from selftrig.errors import SolverError
from selftrig.optim import Status, solve_milp

if TYPE_CHECKING:
    from selftrig.control.plan import InstantPlan

__all__ = ["MILPHold", "milp_hold"]


def _milp_matrix(tab: StepTable, gamma: float) -> NDArray[np.float64]:
    cache = tab.milp  # x-independent: built once per (table, Γ)
    if gamma in cache:
        return cache[gamma]
    T, R, nu = tab.horizon, tab.A_u.shape[0], tab.A_u.shape[1]
    onehot = np.zeros((R, T))
    onehot[np.arange(R), tab.step - tab.k - 1] = 1.0
    mono = np.zeros((max(T - 1, 0), nu + T))
    for t in range(T - 1):  # (11d): delta_j <= delta_{j+1}
        mono[t, nu + t], mono[t, nu + t + 1] = 1.0, -1.0
    A = np.vstack([np.hstack([tab.A_u, -gamma * onehot]), mono])
    cache[gamma] = A
    return A


def milp_hold(tab: StepTable, b: NDArray[np.float64], gamma: float,
              *, time_limit: float | None = None) -> tuple[int, NDArray[np.float64] | None]:
    """Largest hold from the MILP P^3 of Theorem 4.1, (11a)-(11e).

    Variables ``(u, delta_{k+1..N})``; ``min sum delta`` (= max (11a)); every row of step j
    is relaxed by ``Γ delta_j`` ((11b), and (11c) with the index of (3d): the rows of
    ``U_{j-1}`` belong to step j); ``delta_j <= delta_{j+1}`` (11d); u bounded by the box of
    ``U_k`` (which makes Γ of :meth:`TriggerTables.gamma` valid).

    Returns
    -------
    (M, u)
        ``M = #{j : delta_j = 0}`` and the MILP's u (``None`` if M = 0).

    Raises
    ------
    SolverError
        If HiGHS reports anything but an optimum (a time limit included).

    Notes
    -----
    Cost: a HiGHS branch and bound; by (11d) only N - k + 1 integer points are feasible,
    but the solver does not know that (Remark 4.3).
    """
    T, nu = tab.horizon, tab.A_u.shape[1]
    A = _milp_matrix(tab, gamma)
    rhs = np.concatenate([b, np.zeros(max(T - 1, 0))])
    c = np.concatenate([np.zeros(nu), np.ones(T)])
    lo, hi = tab.u_box
    bounds = (np.concatenate([lo, np.zeros(T)]), np.concatenate([hi, np.ones(T)]))
    integ = np.concatenate([np.zeros(nu, bool), np.ones(T, bool)])
    res = solve_milp(c, A, rhs, bounds=bounds, integrality=integ, time_limit=time_limit)
    if res.status is not Status.OPTIMAL or res.x is None:
        # (a table may serve several instants: tab.k is the first of them)
        raise SolverError(f"MILP P^3 at k = {tab.k} failed: {res.status.value} ({res.message})",
                          status=res.status, backend=res.backend)
    delta = res.x[nu:]
    M = int(np.count_nonzero(delta < 0.5))
    return M, (res.x[:nu].copy() if M > 0 else None)


class MILPHold:
    """:func:`milp_hold` as a :class:`~selftrig.control.backends.HoldBackend`.

    Parameters
    ----------
    tables : TriggerTables
        For the big-M Γ of (12) (computed offline, cached on each table).
    variant : {"exact", "paper"}
        The rows: exact (``"exact-milp"``) or the paper's ``f - S v`` (``"paper-milp"``).
    gamma_factor : float
        Safety factor of Γ.
    time_limit : float, optional
        Seconds per MILP (a limit raises SolverError instead of a made-up hold).
    """

    def __init__(self, tables: TriggerTables, variant: str, *, gamma_factor: float,
                 time_limit: float | None) -> None:
        self.name = f"milp-{variant}"
        self.tables, self.variant = tables, variant
        self.gamma_factor, self.time_limit = gamma_factor, time_limit

    def largest_hold(self, plan: InstantPlan, x: NDArray[np.float64],
                     b: NDArray[np.float64]) -> HoldOutcome:
        """The largest hold from the MILP on the rows ``b``."""
        tab = plan.table
        gamma = self.tables.gamma(tab.k, self.variant, factor=self.gamma_factor)
        M, u = milp_hold(tab, b, gamma, time_limit=self.time_limit)
        return HoldOutcome(M, u)
