"""The decision type and the controller protocol shared by every controller."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

__all__ = ["Certificate", "Controller", "Decision"]


@dataclass(frozen=True, slots=True)
class Certificate:
    """Why a decision is safe, and how tight it is.

    Attributes
    ----------
    binding_step : int
        The time step j at which the tightest constraint of the chosen input lies.
    binding_row : int
        Row index of that constraint (of X*_j's H-representation, or of U for inputs).
    binding_kind : str
        ``"state"`` (a facet of X*_j) or ``"input"`` (a facet of U_j).
    margin : float
        Smallest slack ``b - a'x`` over all guaranteed constraints, in the units of the
        normalised rows. For Algorithm 1 the rows are those tightened by the tube margin
        ε (``b_raw - ε (1 + |b_raw|)``): the value is ``>= -(ε/2)(1 + |b_raw|)`` and the
        slack on the true rows is larger by ``ε (1 + |b_raw|)`` (reported as
        ``Decision.info["true_slack"]`` on the general path); with ε = 0 it is ``>= 0``
        (up to ``-1e-9 (1 + |b|)`` at a boundary state, ``info["boundary_slack"]``).
    limiting_step : int or None
        The first step at which holding the input longer would fail (``None`` if the hold
        reaches the horizon or the controller's cap ``max_hold``).
    """

    binding_step: int
    binding_row: int
    binding_kind: str
    margin: float
    limiting_step: int | None = None


@dataclass(frozen=True, slots=True)
class Decision:
    """What a controller sends at a sampling instant.

    Attributes
    ----------
    u : ndarray, shape (nu,)
        The first input (the held input for zero-order-hold controllers).
    inputs : ndarray, shape (hold, nu)
        The inputs to apply at k, ..., k + hold - 1 (all equal to ``u`` for a held input).
    hold : int
        The inter-sampling time M_i >= 1.
    next_sample : int
        The next sampling instant k_{i+1} = k_i + M_i.
    certificate : Certificate or None
        The safety certificate, when the controller provides one.
    solve_time : float
        Wall-clock seconds of the online computation of this decision.
    info : dict
        Controller-specific extras (e.g. the costs V_M of the RSTMPC baseline).
    """

    u: NDArray[np.float64]
    inputs: NDArray[np.float64]
    hold: int
    next_sample: int
    certificate: Certificate | None = None
    solve_time: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)


@runtime_checkable
class Controller(Protocol):
    """A sampled controller: at sampling instant k with state x, return a Decision."""

    name: str

    def decide(self, k: int, x: NDArray[np.float64]) -> Decision:
        """Return the decision at sampling instant ``k`` for measured state ``x``.

        Parameters
        ----------
        k : int
            The sampling instant (time step).
        x : ndarray, shape (nx,)
            The measured state x_k.

        Returns
        -------
        Decision
            The input(s), the hold and the next sampling instant.
        """
        ...
