"""Recursive feasibility in floating point (issue #14.1): worst-case closed loops never refuse.

With the tube margin ε (compute_tube's default) every accepted input has slack >= (ε/2)(1+|b|)
on the true rows, so the next state is strictly inside X*_{k+M} and the next decision exists.
The runs start on vertices and facets of X*_0 and just inside them, and every disturbance is
the vertex of W that is worst for the next decision.
"""

from __future__ import annotations

import numpy as np
import pytest
from closed_loop import LoopStats, boundary_states, random_system, run_worst_case

from selftrig.control import INPUT_RULES, SelfTriggeredController
from selftrig.reachability import compute_tube

_SLOW = pytest.mark.slow  # tubes with ~33 facets: 10-20 s of closed loops
_CASES = [(1, 0), (1, 2), pytest.param((2, 0), marks=_SLOW), (2, 1),
          pytest.param((3, 0), marks=_SLOW), (3, 2)]


@pytest.fixture(scope="module", params=_CASES, ids=["nu1-s0", "nu1-s2", "nu2-s0", "nu2-s1",
                                                      "nu3-s0", "nu3-s2"])
def tube(request):
    """A random system (nu = 1, 2, 3) with its default-margin tube, horizon 30."""
    nu, seed = request.param
    return compute_tube(random_system(seed, nu, 30))


def _loops(tube, solver, rules, every=1):
    """Worst-case loops from the boundary states of X*_0 for each rule."""
    assert float(tube.margin) > 0.0
    rng = np.random.default_rng(7)
    starts = boundary_states(tube.sets[0], rng, 4)[::every]
    stats = LoopStats()
    for rule in rules:
        ctrl = SelfTriggeredController(tube, solver=solver, input_rule=rule)
        for x0 in starts:
            run_worst_case(ctrl, tube.problem, tube.sets, x0, stats)
    assert not stats.refusals, stats.refusals[:3]
    assert not stats.violations, stats.violations[:3]
    assert stats.steps == tube.problem.N * len(rules) * len(starts)
    assert stats.min_true_slack > 0.0
    return stats


def test_exact_worst_case_loops_from_the_boundary_never_refuse(tube):
    """solver="exact", every rule, starts on/near vertices and facets: 0 refusals/violations."""
    _loops(tube, "exact", INPUT_RULES)


@pytest.mark.parametrize("solver", ["exact-milp", "paper-milp"])
@pytest.mark.parametrize("nu", [1, 2, 3])
def test_milp_worst_case_loops_from_the_boundary_never_refuse(solver, nu):
    """The MILP solvers, horizon 8, starts on the vertices of X*_0: 0 refusals/violations."""
    tube = compute_tube(random_system(2, nu, 8))
    _loops(tube, solver, ("least-cost", "solver"), every=3)


@pytest.mark.parametrize("nu", [pytest.param(1, marks=_SLOW), 2, 3])
def test_long_horizon_worst_case_loop(nu):
    """Horizon 150, a start on each vertex of X*_0, worst-case vertex disturbances."""
    tube = compute_tube(random_system(1, nu, 150))
    stats = LoopStats()
    ctrl = SelfTriggeredController(tube, input_rule="solver")
    for x0 in tube.sets[0].vertices():
        run_worst_case(ctrl, tube.problem, tube.sets, x0, stats)
    assert not stats.refusals, stats.refusals[:3]
    assert not stats.violations, stats.violations[:3]
    assert stats.steps == 150 * tube.sets[0].vertices().shape[0]
