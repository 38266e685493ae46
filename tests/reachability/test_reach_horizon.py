"""Tests of selftrig.reachability.horizon (Remark 3.2, minimal horizon)."""

from __future__ import annotations

import numpy as np
import pytest
from reach_helpers import EX1_A, EX1_B, EX1_TERMINAL, EX1_U, EX1_W, EX1_X, EX1_X0, example1

from selftrig.errors import EmptySetError, InfeasibleProblemError, InvalidInputError
from selftrig.reachability import (
    BackwardSetsConvergedError,
    compute_tube,
    minimal_horizon,
    minimal_horizon_tube,
)
from selftrig.sets import Polytope

EX1 = {"U": EX1_U, "W": EX1_W, "X": EX1_X, "terminal": EX1_TERMINAL}


def test_minimal_horizon_matches_brute_force():
    """The returned N is the first horizon whose X*_0 (full recomputation) contains x0."""
    n = minimal_horizon(EX1_A, EX1_B, x0=EX1_X0, **EX1)
    assert n >= 2
    for N in range(1, n + 1):
        tube = compute_tube(example1(N))
        assert tube.contains(0, EX1_X0) == (n == N)


def test_minimal_horizon_tube_reuses_the_search_sets():
    """minimal_horizon_tube returns the tube of compute_tube for the minimal horizon."""
    tube = minimal_horizon_tube(EX1_A, EX1_B, x0=EX1_X0, **EX1)
    ref = compute_tube(example1(tube.N))
    assert tube.problem.N == tube.N
    assert [s.k for s in tube.stats] == list(range(tube.N + 1))
    for a, b in zip(tube.sets, ref.sets, strict=True):
        assert a.is_equivalent(b)
    for k in range(tube.N):
        assert tube.robust_target(k).is_equivalent(ref.robust_target(k))


def test_x0_in_one_step_set_gives_one():
    """A state that reaches the target in one step has minimal horizon 1."""
    assert minimal_horizon(EX1_A, EX1_B, x0=[0.0, 0.0], **EX1) == 1


def test_max_horizon_exceeded_reports_best_margin():
    """Past max_horizon an InfeasibleProblemError reports the smallest violation reached."""
    with pytest.raises(InfeasibleProblemError, match=r"within `max_horizon` = 2 steps") as info:
        minimal_horizon(EX1_A, EX1_B, x0=EX1_X0, max_horizon=2, **EX1)
    tube = compute_tube(example1(2))
    best = min(float(compute_tube(example1(N)).sets[0].violation(EX1_X0)) for N in (1, 2))
    assert info.value.margin == pytest.approx(-best)  # signed: negative outside
    assert info.value.margin < 0
    assert not tube.contains(0, EX1_X0)


def test_converged_backward_sets_raise_typed_error():
    """When S_j stops growing without x0 inside, no horizon works: a typed error says so."""
    # x_2 is neither controlled nor disturbed, so x0 with x_2 = 3 never enters |x_2| <= 1
    kw = {"U": Polytope.box([-1.0], [1.0]), "W": Polytope.point([0.0, 0.0]),
          "X": Polytope.box([-5.0, -5.0], [5.0, 5.0]),
          "terminal": Polytope.box([-1.0, -1.0], [1.0, 1.0])}
    with pytest.raises(BackwardSetsConvergedError, match="converged after 5 steps") as info:
        minimal_horizon(np.eye(2), np.array([[1.0], [0.0]]), x0=[0.0, 3.0], **kw)
    assert isinstance(info.value, InfeasibleProblemError)
    assert info.value.step == 5 and info.value.margin == pytest.approx(-2.0)


def test_empty_backward_set_stops_the_search():
    """A disturbance larger than the target makes every horizon infeasible (chained error)."""
    kw = dict(EX1, terminal=Polytope.box([-0.1, -0.1], [0.1, 0.1]))
    with pytest.raises(InfeasibleProblemError, match="no horizon works") as info:
        minimal_horizon(EX1_A, EX1_B, x0=EX1_X0, **kw)
    assert isinstance(info.value.__cause__, EmptySetError)
    assert info.value.step == 1


def test_minimal_horizon_validates_arguments():
    """Bad max_horizon and a wrong x0 size raise typed errors naming the argument."""
    with pytest.raises(InvalidInputError, match="`max_horizon` must be an integer >= 1"):
        minimal_horizon(EX1_A, EX1_B, x0=EX1_X0, max_horizon=0, **EX1)
    with pytest.raises(ValueError, match="`x0`"):
        minimal_horizon(EX1_A, EX1_B, x0=[1.0, 2.0, 3.0], **EX1)
