"""SelfTriggeredController: decisions, input rules, errors and closed loop (Algorithm 1)."""

import numpy as np
import pytest
from ctrl_instances import (
    Tube,
    brute_conditions,
    brute_hold,
    random_instance,
    random_point_in,
    tube_vertices_inside,
)

from selftrig.control import INPUT_RULES, SOLVERS, Decision, SelfTriggeredController
from selftrig.errors import InfeasibleProblemError, InvalidInputError
from selftrig.sets import Polytope
from selftrig.systems import Problem


def _feasible_states(tube, rng, per_step=2):
    """Random states of X*_k for which a hold of at least one step exists."""
    out = []
    for k in range(tube.problem.N):
        for _ in range(6):
            x = random_point_in(rng, tube.sets[k])
            if brute_hold(tube, k, x) >= 1:
                out.append((k, x))
                if sum(1 for kk, _ in out if kk == k) >= per_step:
                    break
    return out


@pytest.mark.parametrize(("seed", "nx", "nu", "dist"),
                         [(10, 2, 1, "box"), (11, 2, 2, "poly"),
                          pytest.param(12, 3, 1, "poly", marks=pytest.mark.slow)])
def test_decisions_satisfy_the_exact_conditions(seed, nx, nu, dist):
    """Every solver x rule returns a hold equal to brute force and an input that is safe."""
    rng = np.random.default_rng(seed)
    tube = random_instance(rng, nx=nx, nu=nu, N=4, disturbance=dist)
    ctrls = {(s, r): SelfTriggeredController(tube, solver=s, input_rule=r,
                                             reference_gain=np.zeros((nu, nx)))
             for s in SOLVERS for r in INPUT_RULES}
    for k, x in _feasible_states(tube, rng):
        M_ref = brute_hold(tube, k, x)
        rows = {M: brute_conditions(tube, k, x, M) for M in range(1, M_ref + 1)}
        for (s, r), c in ctrls.items():
            d = c.decide(k, x)
            assert isinstance(d, Decision)
            if s == "paper-milp":
                assert 1 <= d.hold <= M_ref
            else:
                assert d.hold == M_ref, (s, r, k)
            assert d.next_sample == k + d.hold
            assert d.inputs.shape == (d.hold, nu)
            assert np.all(d.inputs == d.u)
            A, b = rows[d.hold]
            assert np.all(A @ d.u <= b + 1e-9), (s, r)
            if r == "max-margin":  # the vertex check is costly: once per solver
                assert tube_vertices_inside(tube, k, x, d.u, d.hold) >= -1e-9
            cert = d.certificate
            assert cert is not None and cert.margin >= 0.0
            assert cert.binding_kind in ("state", "input")
            assert cert.limiting_step == (k + d.hold + 1 if k + d.hold < 4 else None)
            assert d.solve_time > 0


@pytest.mark.parametrize("rule", ["least-cost", "closest-to-feedback", "max-margin"])
def test_scalar_closed_form_equals_lp_path(rule):
    """For scalar input the closed form and the forced LP path give the same M and u."""
    rng = np.random.default_rng(21)
    tube = random_instance(rng, nx=2, nu=1, N=5, disturbance="box")
    K = np.array([[-0.4, -0.7]])
    fast = SelfTriggeredController(tube, input_rule=rule, reference_gain=K)
    slow = SelfTriggeredController(tube, input_rule=rule, reference_gain=K,
                                   scalar_closed_form=False)
    assert fast.scalar and not slow.scalar
    for k, x in _feasible_states(tube, rng, per_step=3):
        d1, d2 = fast.decide(k, x), slow.decide(k, x)
        assert d1.hold == d2.hold
        np.testing.assert_allclose(d1.u, d2.u, atol=1e-4)


def test_least_cost_minimises_the_predicted_cost():
    """The least-cost input is no worse than any other feasible input of the same hold."""
    rng = np.random.default_rng(5)
    tube = random_instance(rng, nx=2, nu=1, N=5, disturbance="box")
    c = SelfTriggeredController(tube, input_rule="least-cost")
    p = tube.problem

    def cost(k, x, u, M):
        total, z = 0.0, x.copy()
        for m in range(k, k + M):
            z = p.A[m] @ z + p.B[m] @ u
            total += z @ z + u @ u
        return total

    for k, x in _feasible_states(tube, rng):
        d = c.decide(k, x)
        A, b = brute_conditions(tube, k, x, d.hold)
        a, bb = A[:, 0], b
        lo = np.max(bb[a < 0] / a[a < 0])
        hi = np.min(bb[a > 0] / a[a > 0])
        for u in np.linspace(lo, hi, 21):
            assert cost(k, x, d.u, d.hold) <= cost(k, x, np.array([u]), d.hold) + 1e-7


def test_state_outside_the_tube_raises_with_margin():
    """x outside X*_k raises InfeasibleProblemError carrying the (negative) margin."""
    rng = np.random.default_rng(1)
    tube = random_instance(rng, nx=2, nu=1, N=3, disturbance="box")
    c = SelfTriggeredController(tube)
    far = np.array([50.0, -50.0])
    with pytest.raises(InfeasibleProblemError) as err:
        c.decide(0, far)
    assert err.value.margin is not None and err.value.margin < 0
    assert err.value.step == 0


def test_bad_arguments_raise_typed_errors():
    """k >= N, a wrong x, an unknown solver or rule raise InvalidInputError."""
    rng = np.random.default_rng(1)
    tube = random_instance(rng, nx=2, nu=1, N=3, disturbance="box")
    c = SelfTriggeredController(tube)
    with pytest.raises(InvalidInputError, match="k"):
        c.decide(3, np.zeros(2))
    with pytest.raises(InvalidInputError):
        c.decide(-1, np.zeros(2))
    with pytest.raises(ValueError):
        c.decide(0, np.array([np.nan, 0.0]))
    with pytest.raises(InvalidInputError, match="solver"):
        SelfTriggeredController(tube, solver="fast")
    with pytest.raises(InvalidInputError, match="input_rule"):
        SelfTriggeredController(tube, input_rule="best")
    with pytest.raises(InvalidInputError, match="tube_or_problem"):
        SelfTriggeredController(object())


def test_no_feasible_input_raises_instead_of_inventing_one():
    """A state of X*_0 with no safe input for one step is refused (random tube, M = 0)."""
    for seed in range(40):
        rng = np.random.default_rng(seed)
        tube = random_instance(rng, nx=2, nu=1, N=2, disturbance="box")
        x = random_point_in(rng, tube.sets[0])
        if brute_hold(tube, 0, x) == 0:
            break
    else:  # pragma: no cover - the seeds above contain such a state
        pytest.fail("no instance with an infeasible first step found")
    for s in SOLVERS:
        with pytest.raises(InfeasibleProblemError):
            SelfTriggeredController(tube, solver=s).decide(0, x)


def _example1(W, N=8):
    from selftrig.reachability import compute_tube

    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    B = np.array([[0.5], [1.0]])
    X = Polytope.box([-20, -8], [20, 8])
    U = Polytope.box([-4.5], [4.5])
    term = Polytope.box([-2.0, -2.0], [2.0, 2.0])
    pb = Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=term, horizon=N)
    return pb, compute_tube(pb)


def test_closed_loop_example1_stays_in_the_tube():
    """Algorithm 1 on Example 1 (terminal box): states stay in X*_k, solvers agree."""
    W = Polytope.box([-0.25, -0.25], [0.25, 0.25])
    pb, tube = _example1(W)
    ctrls = {s: SelfTriggeredController(tube, solver=s) for s in SOLVERS}
    rng = np.random.default_rng(3)
    x0 = np.array([10.0, 6.0])
    for _ in range(3):
        k, x = 0, x0.copy()
        while k < pb.N:
            holds = {s: c.decide(k, x).hold for s, c in ctrls.items()}
            assert holds["exact"] == holds["exact-milp"] >= holds["paper-milp"]
            d = ctrls["exact"].decide(k, x)
            for u in d.inputs:
                x = pb.A[k] @ x + pb.B[k] @ u + rng.uniform(-0.25, 0.25, 2)
                k += 1
                assert tube.sets[k].contains(x)


def test_problem_argument_computes_the_tube():
    """Passing a Problem builds the tube lazily and gives the same decisions."""
    pb, tube = _example1(Polytope.box([-0.25, -0.25], [0.25, 0.25]), N=5)
    x0 = np.array([10.0, 6.0])
    d1 = SelfTriggeredController(pb).decide(0, x0)
    d2 = SelfTriggeredController(tube).decide(0, x0)
    assert d1.hold == d2.hold
    np.testing.assert_allclose(d1.u, d2.u)


def test_degenerate_zero_disturbance_paper_variant():
    """W = {0}: Z is a point, LP (10) gives S v = 0 and paper-milp equals exact."""
    rng = np.random.default_rng(8)
    tube = random_instance(rng, nx=2, nu=1, N=4, disturbance="zero")
    ce = SelfTriggeredController(tube, solver="exact")
    cp = SelfTriggeredController(tube, solver="paper-milp")
    for t in cp.tables.tables:
        np.testing.assert_allclose(t.b_paper, t.b_exact, atol=1e-9)
    for k, x in _feasible_states(tube, rng):
        assert ce.decide(k, x).hold == cp.decide(k, x).hold


def test_accepts_any_tube_like_object():
    """A Tube stand-in (anything with .problem and .sets) is accepted."""
    rng = np.random.default_rng(2)
    tube = random_instance(rng, nx=2, nu=1, N=2, disturbance="box")
    assert isinstance(tube, Tube)
    c = SelfTriggeredController(tube)
    assert c.tube is tube and c.sets == tube.sets
