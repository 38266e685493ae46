"""The hold-backend protocol: the largest hold of P^1 for one state."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from selftrig.control.plan import InstantPlan

__all__ = ["HoldBackend", "HoldOutcome"]


@dataclass(frozen=True, slots=True)
class HoldOutcome:
    """What a backend found for one state.

    Attributes
    ----------
    M : int
        The largest hold whose rows the backend calls feasible (0: not even one step).
        Feasibility is the backend's (HiGHS tolerance 1e-7, kernel 1e-11 of the row
        scale): the controller's acceptance test decides.
    u : ndarray or None
        The backend's own point for ``M`` (None for the closed form or ``M = 0``).
    certain : bool
        False when the backend could not decide (the small kernel's "unsure"): the
        controller then asks the LP backend.
    """

    M: int
    u: NDArray[np.float64] | None = None
    certain: bool = True


class HoldBackend(Protocol):
    """A way of finding the largest hold ``M`` with ``U_M(x) = {u : A_u u <= b}`` non-empty.

    ``b`` are the right-hand sides ``b(x)`` of the rows the backend works on (the exact
    rows of erratum 3, or the paper's for ``"paper-milp"``).
    """

    name: str

    def largest_hold(self, plan: InstantPlan, x: NDArray[np.float64],
                     b: NDArray[np.float64]) -> HoldOutcome:
        """The largest hold for the state ``x`` at the plan's instant.

        Parameters
        ----------
        plan : InstantPlan
            The precomputed data of the sampling instant (its :class:`StepTable`).
        x : ndarray, shape (nx,)
            The measured state.
        b : ndarray, shape (R,)
            The right-hand sides ``b(x)`` of the table's rows (exact or paper variant).

        Returns
        -------
        HoldOutcome
            The largest hold M the backend calls feasible, its point and whether it is sure.
        """
        ...
