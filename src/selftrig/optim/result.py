"""Typed results of the optimisation layer."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from selftrig.errors import InfeasibleProblemError, SolverError

__all__ = ["OptResult", "Status"]


class Status(enum.Enum):
    """Outcome of an LP, MILP or QP, translated once per backend."""

    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    UNBOUNDED = "unbounded"
    LIMIT = "limit"
    NUMERICAL_ERROR = "numerical error"


@dataclass(frozen=True, slots=True)
class OptResult:
    """Result of one solve.

    Attributes
    ----------
    status : Status
        What the backend concluded. Only ``OPTIMAL`` carries a usable ``x``.
    x : ndarray or None
        The primal solution when ``status is Status.OPTIMAL``.
    fun : float
        The objective value (``nan`` unless optimal).
    backend : str
        Which backend produced the result.
    message : str
        The backend's own status text.
    """

    status: Status
    x: NDArray[np.float64] | None
    fun: float
    backend: str
    message: str = ""

    @property
    def is_optimal(self) -> bool:
        """Return whether the solve ended with a usable optimum."""
        return self.status is Status.OPTIMAL

    def require_optimal(self, what: str) -> NDArray[np.float64]:
        """Return ``x`` or raise a typed error that names ``what`` was being solved.

        Parameters
        ----------
        what : str
            What was being solved (e.g. ``"support of X_3 in direction 2"``); it opens the
            error message.

        Returns
        -------
        ndarray
            The primal solution ``x``.

        Raises
        ------
        InfeasibleProblemError
            The backend proved the problem infeasible.
        SolverError
            Any other non-optimal status (unbounded, limit, numerical error).
        """
        if self.status is Status.OPTIMAL and self.x is not None:
            return self.x
        msg = f"{what}: {self.backend} returned {self.status.value} ({self.message})"
        if self.status is Status.INFEASIBLE:
            raise InfeasibleProblemError(msg, status=self.status, backend=self.backend)
        raise SolverError(msg, status=self.status, backend=self.backend)
