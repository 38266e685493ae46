"""Tests of selftrig.reachability.tube (Lemma 4.1 with erratum 2)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from reach_helpers import (
    EX1_A,
    EX1_B,
    EX1_U,
    EX1_W,
    EX1_X,
    EX2_X0,
    box_vertices,
    ex1_rpi_terminal,
    example1,
    example2,
    facet_points,
    robust_slack,
    sample_points,
)

from selftrig.errors import EmptySetError, InfeasibleProblemError, InvalidInputError
from selftrig.reachability import StepStats, TargetTube, check_initial_state, compute_tube
from selftrig.sets import Polytope
from selftrig.systems import Problem


@pytest.fixture(scope="module")
def tube2():
    """The runnable Example 2 tube (terminal box 0.1)."""
    return compute_tube(example2(0.1))


@pytest.fixture(scope="module")
def tube1():
    """Example 1 with the compact test target box ±2, N = 10."""
    return compute_tube(example1(10))


def _check_sound_and_exact(tube: TargetTube, rng: np.random.Generator, n_samples: int = 10):
    """Every sampled state of X*_k is robustly steerable; points 1e-3 outside are not."""
    p = tube.problem
    for k in range(p.N):
        S, target = tube.sets[k], tube.sets[k + 1]
        VW = box_vertices(p.W[k])
        assert S.is_subset(p.X[k])
        for x in sample_points(S, rng, n_samples):
            assert robust_slack(x, p.A[k], p.B[k], p.U[k], VW, target) <= 1e-7
        for x, a in facet_points(S):
            y = x + 1e-3 * a
            outside_x = float(p.X[k].violation(y))
            slack = robust_slack(y, p.A[k], p.B[k], p.U[k], VW, target)
            assert max(outside_x, slack) > 1e-8, (k, y)


def test_example2_printed_is_reported_empty_at_step_9():
    """The printed Example 2 (terminal 0.01, W 0.03) fails at X*_10 ⊖ W_9 with a clear reason."""
    with pytest.raises(EmptySetError, match=r"^X\*_10 ⊖ W_9 is empty: the disturbance W_9 is "
                       r"larger than the target set X\*_10") as info:
        compute_tube(example2(0.01))
    assert info.value.step == 9
    assert "\n" not in str(info.value)


def test_example2_runnable_structure(tube2):
    """Runnable Example 2: N + 1 minimal non-empty sets inside X_k, stats per step, Q kept."""
    p = tube2.problem
    assert tube2.N == 10 and len(tube2.sets) == 11 and len(tube2.Q) == 10
    assert tube2.is_exact
    assert tube2.sets[10].is_equivalent(p.X[10])
    for k, (S, st_) in enumerate(zip(tube2.sets, tube2.stats, strict=True)):
        assert isinstance(st_, StepStats) and st_.k == k
        assert st_.facets == S.n_constraints and st_.seconds >= 0.0
        assert not S.is_empty() and S.is_bounded() and S.is_subset(p.X[k])
        assert S.minimal() is S
    for k in range(10):
        Q = tube2.robust_target(k)
        assert Q.is_equivalent(tube2.sets[k + 1].pontryagin_difference(p.W[k]))


def test_example2_runnable_x0_is_feasible(tube2):
    """x0 = [10, -2] lies in X*_0 of the runnable Example 2 (on the corner of X_0)."""
    margin = check_initial_state(tube2)
    assert margin >= -1e-9
    assert tube2.contains(0, EX2_X0)


def test_example2_sound_and_exact(tube2):
    """Sampled states of every X*_k are robustly steerable; states just outside are not."""
    _check_sound_and_exact(tube2, np.random.default_rng(2))


def test_example2_singular_steps_are_strips(tube2):
    """For A_k = [[1,0],[1,0]] (k >= 6) the next state ignores z_2: X*_k is a strip in z_1."""
    for k in range(6, 10):
        S = tube2.sets[k]
        lo, hi = S.support(np.array([-1.0, 0.0])), S.support(np.array([1.0, 0.0]))
        strip = Polytope.box([-lo, -2.0], [hi, 2.0])
        assert S.is_equivalent(strip)


def test_example1_matches_vertex_minkowski_formula(tube1):
    """With invertible A, X*_k equals A^{-1}(Q ⊕ (-B U)) ∩ X computed from vertices."""
    Ainv = np.linalg.inv(EX1_A)
    for k in range(tube1.N):
        Q = tube1.sets[k + 1].pontryagin_difference(EX1_W)
        VQ = Q.vertices()
        VBU = EX1_U.vertices() @ EX1_B.T
        S = (VQ[:, None, :] - VBU[None, :, :]).reshape(-1, 2) @ Ainv.T
        ref = Polytope.from_vertices(S) & EX1_X
        assert tube1.sets[k].is_equivalent(ref)


def test_example1_sound_and_exact(tube1):
    """Example 1: sampled states robustly steerable, pushed-out facet points are not."""
    _check_sound_and_exact(tube1, np.random.default_rng(1))


def test_example1_rpi_terminal_gives_nested_tube():
    """An RPI (hence robust control invariant) terminal set gives Ω ⊆ X*_{k+1} ⊆ X*_k."""
    omega = ex1_rpi_terminal()
    tube = compute_tube(example1(6, terminal=omega))
    for k in range(6):
        assert omega.is_subset(tube.sets[k])
        assert tube.sets[k + 1].is_subset(tube.sets[k])


def test_contains_and_margin(tube1):
    """margin is positive inside, ~0 on a vertex, negative outside; contains agrees."""
    S = tube1.sets[0]
    c, r = S.chebyshev_ball()
    assert tube1.margin(0, c) == pytest.approx(r, abs=1e-9)
    v = S.vertices()[0]
    assert abs(tube1.margin(0, v)) <= 1e-9 and tube1.contains(0, v)
    far = np.array([30.0, 0.0])
    assert tube1.margin(0, far) < 0 and not tube1.contains(0, far)
    m = tube1.margin(0, np.vstack([c, far]))
    assert m.shape == (2,) and m[0] > 0 > m[1]
    with pytest.raises(InvalidInputError, match="`k` must be an integer in"):
        tube1.contains(11, c)
    with pytest.raises(InvalidInputError, match="`k` must be an integer in"):
        tube1.robust_target(10)


def test_check_initial_state_reports_violation(tube2):
    """An x0 outside X*_0 raises InfeasibleProblemError with the largest violation as margin."""
    x0 = np.array([10.0, 2.0])
    violation = float(tube2.sets[0].violation(x0))
    assert violation > 1e-3  # the opposite corner of X_0 is not in X*_0
    with pytest.raises(InfeasibleProblemError, match=r"x0 = \[10, 2\] is not in X\*_0") as info:
        check_initial_state(tube2, x0)
    assert info.value.margin == pytest.approx(-violation)  # signed: negative outside
    assert info.value.step == 0
    assert f"{violation:.6g}" in str(info.value)


def test_check_initial_state_needs_x0():
    """Without x0 in the call or in the problem, check_initial_state names the argument."""
    p = Problem.time_invariant(EX1_A, EX1_B, U=EX1_U, W=EX1_W, X=EX1_X,
                               terminal=Polytope.box([-2, -2], [2, 2]), horizon=1)
    with pytest.raises(InvalidInputError, match="`x0` is required"):
        check_initial_state(compute_tube(p))
    with pytest.raises(InvalidInputError, match="`tube` must be a TargetTube"):
        check_initial_state(p, [0.0, 0.0])  # type: ignore[arg-type]


def test_empty_predecessor_is_named():
    """When A z + B u can never enter Q (rank-deficient [A B]), the message names P_k."""
    p = Problem(A=(np.array([[1.0, 0.0], [0.0, 0.0]]),), B=(np.array([[1.0], [0.0]]),),
                U=(Polytope.box([-1.0], [1.0]),), W=(Polytope.point([0.0, 0.0]),),
                X=(Polytope.box([-5, -5], [5, 5]), Polytope.box([-1.0, 1.0], [1.0, 2.0])))
    with pytest.raises(EmptySetError, match=r"^the predecessor set P_0 is empty: no input") as e:
        compute_tube(p)
    assert e.value.step == 0


def test_empty_intersection_is_named():
    """When P_k exists but misses X_k, the message names the intersection with X_k."""
    A, B = np.eye(2), 0.1 * np.eye(2)
    U, W = Polytope.box([-1, -1], [1, 1]), Polytope.box([-0.01, -0.01], [0.01, 0.01])
    X = [Polytope.box([-1, -1], [1, 1]), Polytope.box([-10, -10], [10, 10]),
         Polytope.box([4, 4], [6, 6])]
    p = Problem(A=(A, A), B=(B, B), U=(U, U), W=(W, W), X=tuple(X))
    with pytest.raises(EmptySetError, match=r"^X\*_0 = P_0 ∩ X_0 is empty") as e:
        compute_tube(p)
    assert e.value.step == 0


def test_compute_tube_rejects_bad_arguments():
    """Typed errors name the argument."""
    with pytest.raises(InvalidInputError, match="`problem` must be a Problem"):
        compute_tube("not a problem")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="`inner` must be an InnerApproximation"):
        compute_tube(example1(1), inner=[[EX1_X]])  # type: ignore[arg-type]


def test_progress_bar_runs(capsys):
    """progress=True draws a bar on stderr and returns the same sets."""
    a = compute_tube(example1(2), progress=True)
    b = compute_tube(example1(2))
    assert "tube" in capsys.readouterr().err
    assert all(s.is_equivalent(t) for s, t in zip(a.sets, b.sets, strict=True))


@st.composite
def small_problems(draw):
    """Random 2-D systems, n_u in {1, 2}, N in 1..3, with occasionally singular A."""
    seed = draw(st.integers(0, 2**32 - 1))
    nu = draw(st.integers(1, 2))
    N = draw(st.integers(1, 3))
    singular = draw(st.booleans())
    rng = np.random.default_rng(seed)
    A = rng.uniform(-1.2, 1.2, (2, 2))
    if singular:
        A[:, 1] = rng.uniform(-1, 1) * A[:, 0]
    B = rng.uniform(-1.0, 1.0, (2, nu))
    U = Polytope.box(-rng.uniform(0.5, 2.0, nu), rng.uniform(0.5, 2.0, nu))
    W = Polytope.box(-rng.uniform(0.0, 0.15, 2), rng.uniform(0.0, 0.15, 2))
    X = Polytope.box(-rng.uniform(3.0, 6.0, 2), rng.uniform(3.0, 6.0, 2))
    centre = rng.uniform(-1.0, 1.0, 2)
    half = rng.uniform(0.5, 1.5, 2)
    T = Polytope.box(centre - half, centre + half)
    return Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=T, horizon=N), seed


def _random_sound_and_exact(data):
    problem, seed = data
    try:
        tube = compute_tube(problem)
    except EmptySetError as exc:
        assert exc.step is not None and 0 <= exc.step < problem.N
        assume(False)
        return
    for S in tube.sets:
        assume(S.chebyshev_ball()[1] > 1e-3)  # flat sets have no facet to push out of
    _check_sound_and_exact(tube, np.random.default_rng(seed), n_samples=5)


@settings(max_examples=12)
@given(small_problems())
def test_random_tubes_are_sound_and_exact(data):
    """Random small systems: X*_k states have a robust input, states 1e-3 outside do not."""
    _random_sound_and_exact(data)


@pytest.mark.slow
@given(small_problems())
def test_random_tubes_are_sound_and_exact_full_profile(data):
    """Same property with the profile's number of examples (slow)."""
    _random_sound_and_exact(data)
