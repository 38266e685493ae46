"""Periodic robust tube MPC: the no-triggering reference of the RSTMPC baseline."""

from __future__ import annotations

from numpy.typing import ArrayLike

from selftrig.baselines.qp import QPBackend
from selftrig.baselines.rstmpc import (
    DEFAULT_BACKOFF,
    DEFAULT_HORIZON,
    RobustSelfTriggeredMPC,
    SupportSet,
)
from selftrig.tolerance import Tolerance

__all__ = ["PeriodicRobustMPC"]


class PeriodicRobustMPC(RobustSelfTriggeredMPC):
    """Robust tube MPC sampled at every step (RSTMPC with M_max = 1).

    Solves P_1(x) of baselines.md §2.4 at every step: nominal prediction from the measured
    state, Chisci-Rossiter-Zappa tightening E_i^1 = ⊕_{j<i} A_K^j W, terminal tube in the
    RPI set Ω. The same tubes and QP as the self-triggered baseline, so the difference
    between the two measures the effect of triggering alone. Like the RSTMPC, it is part
    of the reconstruction (see :data:`~selftrig.baselines.rstmpc.RECONSTRUCTION_NOTE`).

    Parameters
    ----------
    A, B, X, U, W, terminal, Q, R, horizon, K, P, qp_solver, backoff, check_terminal, tol
        As for :class:`~selftrig.baselines.rstmpc.RobustSelfTriggeredMPC`.
    name : str, optional
        Controller name (default ``"periodic-rmpc"``).

    Notes
    -----
    Cost: one QP with N·nu variables per step. ``decide`` returns ``hold = 1``.
    """

    def __init__(
        self,
        A: ArrayLike,
        B: ArrayLike,
        *,
        X: SupportSet,
        U: SupportSet,
        W: SupportSet,
        terminal: SupportSet,
        Q: ArrayLike,
        R: ArrayLike,
        horizon: int = DEFAULT_HORIZON,
        K: ArrayLike | None = None,
        P: ArrayLike | None = None,
        qp_solver: QPBackend | None = None,
        backoff: float = DEFAULT_BACKOFF,
        check_terminal: bool = True,
        tol: Tolerance | None = None,
        name: str = "periodic-rmpc",
    ) -> None:
        super().__init__(
            A, B, X=X, U=U, W=W, terminal=terminal, Q=Q, R=R, horizon=horizon, M_max=1,
            input_mode="sequence", rule="B", beta=float("inf"), K=K, P=P,
            qp_solver=qp_solver, backoff=backoff, check_terminal=check_terminal, tol=tol,
            name=name,
        )
