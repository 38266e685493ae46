"""Tests of selftrig.reachability.inner (Remark 3.1: convex inner approximations)."""

from __future__ import annotations

import numpy as np
import pytest
from reach_helpers import box_vertices, robust_slack, sample_points

from selftrig.errors import DimensionMismatchError, EmptySetError, InvalidInputError
from selftrig.reachability import InnerApproximation, compute_tube
from selftrig.sets import Polytope
from selftrig.systems import Problem

# a single-integrator robot (Example 3 dynamics) in [0, 3]^2 around the obstacle [1, 2]^2
WORKSPACE = Polytope.box([0.0, 0.0], [3.0, 3.0])
OBSTACLE = Polytope.box([1.0, 1.0], [2.0, 2.0])
CELLS = (
    Polytope.box([0.0, 0.0], [1.0, 3.0]),  # left
    Polytope.box([2.0, 0.0], [3.0, 3.0]),  # right
    Polytope.box([0.0, 0.0], [3.0, 1.0]),  # bottom
    Polytope.box([0.0, 2.0], [3.0, 3.0]),  # top
)
TARGET = Polytope.box([2.1, 2.1], [2.2, 2.2])  # at the obstacle corner: right ∩ top
N = 12


def robot(horizon: int = N) -> Problem:
    """Example 3 dynamics, W = ±0.01, a target near the obstacle, workspace as X_k."""
    return Problem.time_invariant(np.eye(2), 0.1 * np.eye(2),
                                  U=Polytope.box([-0.6, -0.6], [0.6, 0.6]),
                                  W=Polytope.box([-0.01, -0.01], [0.01, 0.01]),
                                  X=WORKSPACE, terminal=TARGET, horizon=horizon)


@pytest.fixture(scope="module")
def inner_tube():
    """The inner-approximated tube with the default (largest Chebyshev radius) rule."""
    return compute_tube(robot(), inner=InnerApproximation([CELLS] * N))


def test_inner_sets_lie_in_one_safe_cell(inner_tube):
    """Every X*_k (k < N) is inside its chosen cell, hence off the obstacle's interior."""
    rng = np.random.default_rng(3)
    assert not inner_tube.is_exact
    for k in range(N):
        cell = inner_tube.stats[k].cell
        assert cell is not None
        assert inner_tube.sets[k].is_subset(CELLS[cell])
        assert inner_tube.sets[k].is_subset(WORKSPACE)
        pts = sample_points(inner_tube.sets[k], rng, 50)
        inside_obstacle = np.all((pts > 1.0 + 1e-9) & (pts < 2.0 - 1e-9), axis=1)
        assert not inside_obstacle.any()


def test_inner_sets_are_robustly_recursive(inner_tube):
    """States of X*_k (vertices and samples) have an input that keeps X*_{k+1} robustly."""
    p = inner_tube.problem
    rng = np.random.default_rng(4)
    VW = box_vertices(p.W[0])
    for k in range(N):
        for x in sample_points(inner_tube.sets[k], rng, 10):
            assert robust_slack(x, p.A[k], p.B[k], p.U[k], VW, inner_tube.sets[k + 1]) <= 1e-7


def test_inner_is_inside_the_convex_tube(inner_tube):
    """The inner approximation is a subset of the tube over the convex hull (the workspace)."""
    outer = compute_tube(robot())
    for S, T in zip(inner_tube.sets, outer.sets, strict=True):
        assert S.is_subset(T)
    # the convex tube cuts the obstacle's corner, so the inner one must be strictly smaller
    assert not outer.sets[0].is_subset(CELLS[inner_tube.stats[0].cell])
    assert inner_tube.sets[0].volume() < outer.sets[0].volume() - 1e-3


def test_default_rule_picks_the_largest_chebyshev_radius(inner_tube):
    """At each step no other cell gives a larger inscribed ball than the chosen one."""
    p = inner_tube.problem
    from selftrig.reachability import _step
    from selftrig.tolerance import DEFAULT_TOL
    for k in range(N):
        Q = inner_tube.robust_target(k)
        P = _step.predecessor(Q, p.A[k], p.B[k], p.U[k], within=WORKSPACE, tol=DEFAULT_TOL,
                              margin=inner_tube.margin)
        radii = [(P & C).chebyshev_ball()[1] if not (P & C).is_empty() else -1.0
                 for C in CELLS]
        chosen = inner_tube.stats[k].cell
        # ties (two cells of radius 0.15) may be split by the tube margin's 1e-8 (1 + |b|)
        assert radii[chosen] >= max(radii) - 1e-7


def test_single_convex_cell_equals_exact_tube():
    """With one cell equal to X_k (or None) the inner approximation is the exact tube."""
    exact = compute_tube(robot(4))
    a = compute_tube(robot(4), inner=InnerApproximation([[WORKSPACE]] * 4))
    b = compute_tube(robot(4), inner=InnerApproximation([None] * 4))
    for s, t, u in zip(exact.sets, a.sets, b.sets, strict=True):
        assert s.is_equivalent(t) and s.is_equivalent(u)
    assert [st.cell for st in b.stats] == [None] * 5


def test_path_rule_follows_the_path():
    """rule='path' keeps the prescribed cell; a None entry falls back to the default rule."""
    path = [3, None, 1, 1]
    tube = compute_tube(robot(4), inner=InnerApproximation([CELLS] * 4, rule="path", path=path))
    assert tube.stats[0].cell == 3 and tube.stats[2].cell == 1 and tube.stats[3].cell == 1
    assert tube.stats[1].cell is not None
    assert tube.sets[0].is_subset(CELLS[3])


def test_path_rule_with_unreachable_cell_names_it():
    """A prescribed cell that P_k does not meet raises EmptySetError naming the cell."""
    with pytest.raises(EmptySetError, match=r"prescribed cell 0 of step 3") as info:
        compute_tube(robot(4), inner=InnerApproximation([CELLS] * 4, rule="path",
                                                        path=[None, None, None, 0]))
    assert info.value.step == 3


def test_no_cell_reachable_names_the_step():
    """When P_k ∩ X_k meets no cell the error names the step and the number of cells."""
    far = (Polytope.box([0.0, 0.0], [0.2, 0.2]),)
    with pytest.raises(EmptySetError, match=r"meets none of the 1 cells") as info:
        compute_tube(robot(3), inner=InnerApproximation([CELLS, CELLS, far]))
    assert info.value.step == 2


def test_inner_approximation_validation():
    """Bad rules, paths, cells and lengths raise typed errors naming the argument."""
    with pytest.raises(InvalidInputError, match="`rule` must be one of"):
        InnerApproximation([CELLS], rule="best")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="`path` is required"):
        InnerApproximation([CELLS], rule="path")
    with pytest.raises(InvalidInputError, match=r"`path\[0\]` = 7 is not a cell index"):
        InnerApproximation([CELLS], rule="path", path=[7])
    with pytest.raises(DimensionMismatchError, match="`path` must have one entry per step"):
        InnerApproximation([CELLS], path=[0, 1])
    with pytest.raises(InvalidInputError, match=r"`cells\[0\]` is empty"):
        InnerApproximation([[]])
    with pytest.raises(InvalidInputError, match=r"`cells\[0\]\[1\]` must be a Polytope"):
        InnerApproximation([[WORKSPACE, "box"]])  # type: ignore[list-item]
    with pytest.raises(DimensionMismatchError, match="`cells` must have N = 2 entries"):
        compute_tube(robot(2), inner=InnerApproximation([CELLS]))
    with pytest.raises(DimensionMismatchError, match=r"`cells\[0\]\[0\]` has dimension 1"):
        compute_tube(robot(1), inner=InnerApproximation([[Polytope.box([0.0], [1.0])]]))
