"""Review: Algorithm 1 loses feasibility on (and is driven onto) the boundary of the tube.

The controller accepts an input only if every exact row has slack >= 0 with no tolerance,
while the tube X*_k is exactly tight: at a boundary state of X*_k the feasible input set
is often a single point, which floating point cannot hit with slack >= 0. The
``"solver"`` input rule returns zero-margin inputs (a vertex of U_M(x)), so a vertex
disturbance (or w = 0) puts the state on that boundary -- even 1e-15 outside X*_j, since
the tables' G x + H u differs from the forward simulation by rounding -- and the next
``decide`` raises InfeasibleProblemError although x0 is deep inside X*_0.
"""

from __future__ import annotations

import numpy as np
import pytest

from selftrig.control import SelfTriggeredController
from selftrig.reachability import compute_tube
from selftrig.sets import Polytope
from selftrig.simulation import Vertices, simulate
from selftrig.systems import Problem

_A = np.array([[1.0, 1.0], [0.0, 1.0]])
_X = Polytope.box([-10.0, -3.0], [10.0, 3.0])
_T = Polytope.box([-1.0, -1.0], [1.0, 1.0])


def _double_integrator_2u() -> Problem:
    B = np.array([[0.5, 0.0], [1.0, 0.5]])
    return Problem.time_invariant(_A, B, U=Polytope.box(-np.ones(2), np.ones(2)),
                                  W=Polytope.point(np.zeros(2)), X=_X, terminal=_T, horizon=5)


def _double_integrator_1u() -> Problem:
    W = Polytope.box([-0.05, -0.05], [0.05, 0.05])
    return Problem.time_invariant(_A, np.array([[0.5], [1.0]]), U=Polytope.box([-1.0], [1.0]),
                                  W=W, X=_X, terminal=_T, horizon=5)


@pytest.mark.parametrize("small_kernel", [True, False])
def test_solver_rule_keeps_feasibility_from_interior_x0(small_kernel: bool) -> None:
    """From x0 deep inside X*_0 (margin ~1), W = {0}: the run must not fail."""
    p = _double_integrator_2u()
    tube = compute_tube(p)
    x0 = np.array([5.5, 1.0])
    assert float(tube.margin(0, x0)) > 0.5  # well inside X*_0
    ctrl = SelfTriggeredController(tube, solver="exact", input_rule="solver",
                                   small_kernel=small_kernel)
    rec = simulate(ctrl, p, Vertices(), 0, x0=x0)
    assert not rec.failed, rec.cause


def test_decide_accepts_every_edge_midpoint_of_X0() -> None:
    """Every edge midpoint of X*_0 that satisfies A x <= b exactly must get a decision."""
    tube = compute_tube(_double_integrator_1u())
    S = tube.sets[0]
    V = S.vertices()
    c, _ = S.chebyshev_ball()
    V = V[np.argsort(np.arctan2(V[:, 1] - c[1], V[:, 0] - c[0]))]
    ctrl = SelfTriggeredController(tube, input_rule="max-margin")
    refused = []
    for i in range(V.shape[0]):
        m = 0.5 * (V[i] + V[(i + 1) % V.shape[0]])
        if not np.all(S.A @ m <= S.b):
            continue  # rounding put the midpoint outside: not covered by the guarantee
        try:
            ctrl.decide(0, m)
        except Exception as exc:  # any refusal is the failure under test
            refused.append((m.tolist(), type(exc).__name__))
    assert not refused, refused
