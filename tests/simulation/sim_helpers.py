"""Helpers of the simulation tests: Example 1 data and a fake controller."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from selftrig.control.base import Certificate, Decision
from selftrig.sets import Polytope
from selftrig.systems import Problem

K_LQR = np.array([[-0.6167, -1.2703]])  # Example 1 (errata: B = [0.5; 1])


class FeedbackController:
    """Holds u = sat(K x) for ``hold`` steps; optional hooks to misbehave at a given k."""

    def __init__(self, K: np.ndarray, hold: int = 2, umax: float = 4.5,
                 override: Callable[[int, np.ndarray], np.ndarray | None] | None = None,
                 raise_at: int | None = None, certificate: Certificate | None = None) -> None:
        self.K = K
        self.hold = hold
        self.umax = umax
        self.override = override
        self.raise_at = raise_at
        self.certificate = certificate
        self.name = "fake-feedback"
        self.calls: list[int] = []

    def decide(self, k: int, x: np.ndarray) -> Decision:
        self.calls.append(k)
        if self.raise_at is not None and k >= self.raise_at:
            from selftrig.errors import InfeasibleProblemError

            raise InfeasibleProblemError(f"no admissible input at k = {k}", step=k, margin=-0.5)
        u = np.clip(self.K @ x, -self.umax, self.umax)
        if self.override is not None:
            forced = self.override(k, x)
            if forced is not None:
                u = forced
        inputs = np.tile(u, (self.hold, 1))
        return Decision(u=u, inputs=inputs, hold=self.hold, next_sample=k + self.hold,
                        certificate=self.certificate, solve_time=1e-3 * (k + 1))


def example1(horizon: int = 20, W: Polytope | None = None,
             x0: tuple[float, float] = (10.0, 6.0)) -> Problem:
    """Example 1 data as a time-invariant problem (terminal set: a box around 0)."""
    return Problem.time_invariant(
        np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.5], [1.0]]),
        U=Polytope.box([-4.5], [4.5]),
        W=Polytope.box([-0.25, -0.25], [0.25, 0.25]) if W is None else W,
        X=Polytope.box([-20.0, -8.0], [20.0, 8.0]),
        terminal=Polytope.box([-2.0, -2.0], [2.0, 2.0]),
        horizon=horizon, x0=list(x0), name="example1",
    )
