"""Minimum number of samplings (Theorem 4.2) against exhaustive schedule enumeration."""

import itertools

import numpy as np
import pytest
from ctrl_instances import Tube
from scipy.optimize import linprog

from selftrig.control import SelfTriggeredController, min_sampling_control
from selftrig.errors import InfeasibleProblemError, InvalidInputError
from selftrig.reachability import compute_tube
from selftrig.sets import Polytope
from selftrig.systems import Problem


def _problem(seed, N):
    rng = np.random.default_rng(seed)
    nx, nu = 2, 1
    A = rng.normal(size=(nx, nx))
    A *= rng.uniform(0.9, 1.3) / np.abs(np.linalg.eigvals(A)).max()
    B = rng.normal(size=(nx, nu))
    U = Polytope.box([-1.0], [1.0])
    X = Polytope.box([-3.0, -3.0], [3.0, 3.0])
    c = rng.uniform(-1.0, 1.0, nx)
    term = Polytope.box(c - 0.4, c + 0.4)
    W = Polytope.point(np.zeros(nx))
    return Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=term, horizon=N)


def _schedule_feasible(pb, sets, x0, instants):
    """Independent LP (scipy): inputs constant between instants keep x_j in sets[j]."""
    N, nu = pb.N, pb.nu
    S = len(instants)
    seg = [max(i for i, s in enumerate(instants) if s <= j) for j in range(N)]
    rows, rhs = [], []
    Tm = np.zeros((pb.nx, S * nu))
    g = x0.copy()
    for j in range(N):
        sel = np.zeros((nu, S * nu))
        sel[:, seg[j] * nu:(seg[j] + 1) * nu] = np.eye(nu)
        rows.append(pb.U[j].A @ sel)
        rhs.append(pb.U[j].b)
        Tm = pb.A[j] @ Tm + pb.B[j] @ sel
        g = pb.A[j] @ g
        rows.append(sets[j + 1].A @ Tm)
        rhs.append(sets[j + 1].b - sets[j + 1].A @ g)
    res = linprog(np.zeros(S * nu), A_ub=np.vstack(rows), b_ub=np.concatenate(rhs),
                  bounds=[(None, None)] * (S * nu), method="highs")
    return res.status == 0


def _enumerate_minimum(pb, sets, x0):
    N = pb.N
    for extra in range(N):
        for sw in itertools.combinations(range(1, N), extra):
            if _schedule_feasible(pb, sets, x0, (0, *sw)):
                return extra + 1
    return None


def _x0_in(tube, rng):
    V = tube.sets[0].vertices()
    return 0.9 * (rng.dirichlet(np.ones(V.shape[0])) @ V) + 0.1 * V.mean(axis=0)


@pytest.mark.parametrize(("seed", "N"), [(0, 4), (1, 5), (2, 6), (3, 5), (4, 6)])
def test_min_sampling_matches_enumeration(seed, N):
    """MILP optimum == exhaustive enumeration; X*_j and X_j give the same optimum."""
    pb = _problem(seed, N)
    tube = compute_tube(pb)
    rng = np.random.default_rng(seed + 100)
    for _ in range(2):
        x0 = _x0_in(tube, rng)
        plan = min_sampling_control(tube, x0)
        plan_x = min_sampling_control(pb, x0, use_tube_sets=False)
        ref = _enumerate_minimum(pb, tube.sets, x0)
        assert plan.samplings == ref == plan_x.samplings
        assert _enumerate_minimum(pb, pb.X, x0) == ref
        assert plan.sampling_instants[0] == 0 and len(plan.sampling_instants) == plan.samplings
        # the plan itself: piecewise constant between instants, states in the tube, u in U
        changes = [j for j in range(1, N) if not np.array_equal(plan.inputs[j], plan.inputs[j - 1])]
        assert set(changes) <= set(plan.sampling_instants)
        assert plan.margin >= 0
        np.testing.assert_allclose(plan.states[0], x0)
        for j in range(N):
            assert np.all(pb.U[j].A @ plan.inputs[j] <= pb.U[j].b)
            assert np.all(tube.sets[j + 1].A @ plan.states[j + 1] <= tube.sets[j + 1].b + 1e-9)


@pytest.mark.parametrize("seed", [0, 2, 4])
def test_algorithm1_never_beats_the_minimum(seed):
    """Algorithm 1 with w = 0 uses at least T* + 1 samplings."""
    pb = _problem(seed, 6)
    tube = compute_tube(pb)
    ctrl = SelfTriggeredController(tube)
    rng = np.random.default_rng(seed)
    for _ in range(3):
        x0 = _x0_in(tube, rng)
        plan = min_sampling_control(tube, x0)
        k, x, n = 0, x0.copy(), 0
        while k < pb.N:
            d = ctrl.decide(k, x)
            n += 1
            for u in d.inputs:
                x = pb.A[k] @ x + pb.B[k] @ u
                k += 1
        assert n >= plan.samplings


def test_min_sampling_errors():
    """A non-deterministic problem or an x0 outside X*_0 raises a typed error."""
    pb = _problem(0, 4)
    tube = compute_tube(pb)
    with pytest.raises(InfeasibleProblemError) as err:
        min_sampling_control(tube, np.array([30.0, 30.0]))
    assert err.value.margin is not None and err.value.margin < 0
    Wb = Polytope.box([-0.01, -0.01], [0.01, 0.01])
    pbw = Problem(A=pb.A, B=pb.B, U=pb.U, W=(Wb,) * pb.N, X=pb.X)
    with pytest.raises(InvalidInputError, match="deterministic"):
        min_sampling_control(Tube(problem=pbw, sets=tube.sets), np.zeros(2))
