"""Tests of the task compiler (selftrig.planning.tasks)."""

import numpy as np
import pytest

from selftrig.errors import EmptySetError, InfeasibleProblemError, InvalidInputError
from selftrig.planning import Reach, Stay, Workspace, compile_tasks
from selftrig.reachability import InnerApproximation, _step, compute_tube, minimal_horizon
from selftrig.sets import Polytope
from selftrig.systems import Problem
from selftrig.tolerance import DEFAULT_TOL

A, B = np.eye(2), 0.1 * np.eye(2)
U = Polytope.box([-1.0, -1.0], [1.0, 1.0])
W = Polytope.box([-0.01, -0.01], [0.01, 0.01])


def _box(lo, hi):
    return Polytope.box(lo, hi)


def _free():
    return Workspace([[0, 1.2], [0, 1.2]], [], 0.1)


def test_single_reach_is_minimal_horizon_without_obstacles():
    """Without obstacles the earliest arrival equals the library's minimal horizon."""
    ws = _free()
    T = _box([0.9, 0.9], [1.0, 1.0])
    x0 = [0.15, 0.3]
    ct = compile_tasks(ws, [Reach(T, 30)], x0, A=A, B=B, U=U, W=W)
    N = minimal_horizon(A, B, U=U, W=W, X=ws.safe_box, terminal=T, x0=x0)
    assert ct.arrival_times == (N,)
    assert ct.N == N and ct.tube.sets[0].contains(np.array(x0))


def _library_tube_contains_x0(ws, stages, x0, a1, a3, s):
    """Brute force with the library: tube of the 3-stage task for given arrivals."""
    R1, R2 = stages[0].region, stages[2].region
    N = a3
    X = [ws.safe_box] * (N + 1)
    for k in range(a1, a1 + s + 1):
        X[k] = R1
    X[N] = R2
    pb = Problem(A=(A,) * N, B=(B,) * N, U=(U,) * N, W=(W,) * N, X=tuple(X))
    try:
        tube = compute_tube(pb)
    except EmptySetError:
        return False
    return bool(tube.sets[0].contains(np.array(x0)))


def test_three_stage_arrivals_are_earliest_brute_force():
    """Earlier arrivals than the compiled ones are infeasible (library tubes, tiny case)."""
    ws = Workspace([[0, 1.0], [0, 1.0]], [], 0.1)
    R1, R2 = _box([0.75, 0.75], [0.85, 0.85]), _box([0.15, 0.15], [0.25, 0.25])
    s = 2
    stages = [Reach(R1, 12), Stay(R1, s), Reach(R2, 30)]
    x0 = [0.15, 0.2]
    Bb = B
    ct = compile_tasks(ws, stages, x0, A=A, B=Bb, U=U, W=W)
    a1, a3 = ct.arrival_times
    assert ct.windows == ((a1, a1), (a1, a1 + s), (a3, a3))
    assert _library_tube_contains_x0(ws, stages, x0, a1, a3, s)
    # stage 1 one step earlier is infeasible whatever the later arrival
    for b3 in sorted({a3 - 1, a3, a3 + 1, 30}):
        assert not _library_tube_contains_x0(ws, stages, x0, a1 - 1, b3, s)
    # with a1 fixed, stage 3 one step earlier is infeasible
    assert not _library_tube_contains_x0(ws, stages, x0, a1, a3 - 1, s)


def test_infeasible_deadlines_name_the_stage():
    """A deadline that cannot be met raises InfeasibleProblemError naming that stage."""
    ws = _free()
    R1, R2 = _box([0.9, 0.9], [1.0, 1.0]), _box([0.15, 0.15], [0.25, 0.25])
    x0 = [0.15, 0.3]
    with pytest.raises(InfeasibleProblemError, match=r"stage 1 \(reach T1 by k = 5\)") as e:
        compile_tasks(ws, [Reach(R1, 5, "T1")], x0, A=A, B=B, U=U, W=W)
    assert e.value.step == 5
    with pytest.raises(InfeasibleProblemError, match=r"stage 3 \(reach T2 by k = 16\)"):
        compile_tasks(ws, [Reach(R1, 12, "T1"), Stay(R1, 3, "T1"), Reach(R2, 16, "T2")],
                      x0, A=A, B=B, U=U, W=W)


def test_invalid_stages():
    """Malformed stages and regions raise InvalidInputError with the stage named."""
    ws = Workspace([[0, 2], [0, 2]], [[[0.8, 1.2], [0.8, 1.2]]], 0.1)
    x0 = [0.2, 0.2]
    R = _box([1.5, 1.5], [1.6, 1.6])
    with pytest.raises(InvalidInputError, match="stage 1 must be a Reach"):
        compile_tasks(ws, [Stay(R, 3)], x0, A=A, B=B, U=U, W=W)
    with pytest.raises(InvalidInputError, match=r"stage 2 .*deadline"):
        compile_tasks(ws, [Reach(R, 30), Reach(R, 20)], x0, A=A, B=B, U=U, W=W)
    with pytest.raises(InvalidInputError, match=r"stage 1 .*inside one free cell"):
        compile_tasks(ws, [Reach(_box([0.6, 0.6], [1.0, 1.0]), 30)], x0, A=A, B=B, U=U, W=W)
    with pytest.raises(InvalidInputError, match="x0"):
        compile_tasks(ws, [Reach(R, 30)], [1.0, 1.0], A=A, B=B, U=U, W=W)


def test_inner_approximation_is_sound_and_safe():
    """Every X*_k is in one cell (hence safe) and inside the exact Pre(X*_{k+1} ⊖ W) ∩ X_k."""
    ws = Workspace([[0, 1.6], [0, 1.6]], [[[0.5, 1.1], [0.0, 1.0]]], 0.1)
    x0 = [0.2, 0.2]
    R1 = _box([1.3, 0.2], [1.4, 0.3])
    ct = compile_tasks(ws, [Reach(R1, 60), Stay(R1, 2), Reach(_box([0.2, 0.5], [0.3, 0.6]), 120)],
                       x0, A=A, B=B, U=U, W=W)
    assert len(ct.paths[0]) >= 3  # the obstacle forces a detour over several cells
    cells = ws.free_cells()
    tube, pb = ct.tube, ct.problem
    for k in range(ct.N):
        S = tube.sets[k]
        if ct.cell_at[k] is not None:
            assert S.is_subset(cells[ct.cell_at[k]], DEFAULT_TOL)
            assert np.all(ws.is_safe(S.vertices()))
        Q = _step.robust_target(tube.sets[k + 1], pb.W[k], k=k, tol=DEFAULT_TOL)
        P = _step.predecessor(Q, pb.A[k], pb.B[k], pb.U[k], within=pb.X[k], tol=DEFAULT_TOL)
        assert S.is_subset(P, DEFAULT_TOL)
    assert tube.sets[0].contains(np.array(x0))


def test_compiled_tube_matches_library_path_rule():
    """compute_tube with the compiled cell path reproduces the compiled sets (up to delta)."""
    ws = Workspace([[0, 1.6], [0, 1.6]], [[[0.5, 1.1], [0.0, 1.0]]], 0.1)
    ct = compile_tasks(ws, [Reach(_box([1.3, 0.2], [1.4, 0.3]), 60)], [0.2, 0.2],
                       A=A, B=B, U=U, W=W)
    inner = InnerApproximation(cells=ct.tube.inner.cells, rule="path", path=ct.cell_at)
    lib = compute_tube(ct.problem, inner=inner)
    for k in range(ct.N + 1):
        assert ct.tube.sets[k].is_subset(lib.sets[k])
        assert lib.sets[k].is_subset(ct.tube.sets[k].pontryagin_difference(
            Polytope.box([-1e-6, -1e-6], [1e-6, 1e-6])) + Polytope.box([-2e-6] * 2, [2e-6] * 2))
