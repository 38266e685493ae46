"""Closed-loop soundness of Algorithm 1 on random systems (hypothesis + fixed cases).

The guarantee under test: from any x0 in X*_0, Algorithm 1 keeps x_k in X_k and u_k in U_k
for every admissible disturbance sequence, and never loses feasibility. Vertex and
worst-case disturbances push the state to the boundary of the tube, where a wrong set or a
wrong rounding direction would show.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from selftrig.control import SelfTriggeredController
from selftrig.errors import EmptySetError
from selftrig.reachability import compute_tube
from selftrig.sets import Polytope
from selftrig.simulation import Vertices, WorstCase, simulate
from selftrig.systems import Problem


def _random_problem(seed: int, nu: int, N: int) -> Problem:
    rng = np.random.default_rng(seed)
    theta = rng.uniform(-0.6, 0.6)
    rot = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    A = rng.uniform(0.8, 1.2) * rot
    B = rng.normal(size=(2, nu))
    B /= np.linalg.norm(B, axis=0, keepdims=True)
    X = Polytope.box(-rng.uniform(3, 6, 2), rng.uniform(3, 6, 2))
    U = Polytope.box(-rng.uniform(0.5, 1.5, nu), rng.uniform(0.5, 1.5, nu))
    w = rng.uniform(0.01, 0.08, 2)
    W = Polytope.box(-w, w)
    terminal = Polytope.box(-rng.uniform(0.5, 1.5, 2), rng.uniform(0.5, 1.5, 2))
    return Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=terminal, horizon=N)


def _start_states(S0: Polytope, rng: np.random.Generator, n: int) -> list[np.ndarray]:
    """Vertices of X*_0 pulled slightly inside, plus random convex combinations."""
    V = S0.vertices()
    c, _ = S0.chebyshev_ball()
    out = [c + 0.999 * (v - c) for v in V[:n]]
    for _ in range(n):
        lam = rng.dirichlet(np.ones(V.shape[0]))
        out.append(lam @ V)
    return out


def _check_runs(problem: Problem, solver: str, seed: int) -> int:
    try:
        tube = compute_tube(problem)
    except EmptySetError:
        return 0  # a hopeless random system: nothing to simulate (counted by the caller)
    ctrl = SelfTriggeredController(tube, solver=solver)
    rng = np.random.default_rng(seed)
    runs = 0
    for i, x0 in enumerate(_start_states(tube.sets[0], rng, 3)):
        for model in (Vertices(), WorstCase()):
            rec = simulate(ctrl, problem, model, seed * 100 + i, x0=x0, stop="horizon")
            assert not rec.violations, (solver, seed, i, model.name, rec.violations)
            assert not rec.failed, (solver, seed, i, model.name, rec.cause)
            assert rec.steps == problem.N
            runs += 1
    return runs


@settings(deadline=None)
@given(seed=st.integers(0, 10_000), nu=st.integers(1, 2), N=st.integers(3, 6))
def test_algorithm1_exact_never_violates_on_random_systems(seed: int, nu: int, N: int) -> None:
    """Exact solver: zero violations and zero lost feasibility under vertex/worst-case w."""
    _check_runs(_random_problem(seed, nu, N), "exact", seed)


@pytest.mark.parametrize("solver", ["exact-milp", "paper-milp"])
def test_milp_solvers_never_violate(solver: str) -> None:
    """The MILP solvers give the same guarantee on a few fixed random systems."""
    simulated = sum(_check_runs(_random_problem(seed, 1, 4), solver, seed) for seed in (1, 2, 3))
    assert simulated > 0, "every fixed random system had an empty tube: the test tests nothing"


def test_random_systems_are_mostly_feasible() -> None:
    """Guard: the generator yields non-empty tubes, so the property test is not vacuous."""
    feasible = 0
    for seed in range(10):
        try:
            compute_tube(_random_problem(seed, 1, 5))
            feasible += 1
        except EmptySetError:
            pass
    assert feasible >= 7
