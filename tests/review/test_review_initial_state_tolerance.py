"""Review: x0 certified by the lenient membership test, then refused by Algorithm 1.

``minimal_horizon`` and ``check_initial_state`` accept x0 when ``A x0 <= b + feas (1+|b|)``
(1e-6 slack), i.e. they *decide* "the tube is robustly reachable from x0" with the slack in
the unsafe direction. The controller then checks the exact rows with no slack and raises
InfeasibleProblemError at k = 0 for the very x0 (and N) those functions returned.
"""

from __future__ import annotations

import numpy as np

from selftrig.control import SelfTriggeredController
from selftrig.reachability import check_initial_state, compute_tube, minimal_horizon
from selftrig.sets import Polytope
from selftrig.systems import Problem

_A = np.array([[1.0, 1.0], [0.0, 1.0]])
_B = np.array([[0.5], [1.0]])
_U = Polytope.box([-1.0], [1.0])
_W = Polytope.box([-0.05, -0.05], [0.05, 0.05])
_X = Polytope.box([-10.0, -3.0], [10.0, 3.0])
_T = Polytope.box([-1.0, -1.0], [1.0, 1.0])


def test_certified_initial_state_gets_a_decision() -> None:
    """If minimal_horizon returns N and check_initial_state passes, decide(0, x0) succeeds."""
    # a point of the facet (6.95, -1.85) of X*_0 (N = 3) pushed 5e-7 outward along its normal
    x0 = np.array([6.950000447213595, -1.849999776393202])
    N = minimal_horizon(_A, _B, U=_U, W=_W, X=_X, terminal=_T, x0=x0, max_horizon=10)
    tube = compute_tube(Problem.time_invariant(_A, _B, U=_U, W=_W, X=_X, terminal=_T,
                                               horizon=N))
    check_initial_state(tube, x0)  # passes: the library certifies x0
    SelfTriggeredController(tube).decide(0, x0)
