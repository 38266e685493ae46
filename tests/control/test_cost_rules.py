"""Input rule "cost-to-go" and hold rule "cost-bounded(beta)" (issue #12)."""

from __future__ import annotations

import numpy as np
import pytest
from closed_loop import LoopStats, boundary_states, random_system, run_worst_case
from ctrl_instances import random_instance, random_point_in
from scipy.optimize import minimize

from selftrig.control import HOLD_RULES, INPUT_RULES, SOLVERS, SelfTriggeredController
from selftrig.errors import InfeasibleProblemError, InvalidInputError
from selftrig.reachability import compute_tube


def _to_go(problem, k, x, u, M, Q, R, P):
    """Independent cost-to-go: stages k..k+M-1 plus x_{k+M}'P x_{k+M} (nominal, w = 0)."""
    z, total = np.array(x, float), 0.0
    for m in range(k, k + M):
        total += z @ Q @ z + u @ R @ u
        z = problem.A[m] @ z + problem.B[m] @ u
    return total + z @ P @ z


def _quadratic(problem, k, x, M, Q, R, P):
    """``(H, g, c)`` with cost-to-go ``u'Hu + g'u + c``, by polarisation of :func:`_to_go`."""
    nu = problem.nu

    def J(u):
        return _to_go(problem, k, x, np.asarray(u, float), M, Q, R, P)

    c, eye = J(np.zeros(nu)), np.eye(nu)
    H, g = np.empty((nu, nu)), np.empty(nu)
    for i in range(nu):
        jp, jm = J(eye[i]), J(-eye[i])
        H[i, i], g[i] = 0.5 * (jp + jm) - c, 0.5 * (jp - jm)
    for i in range(nu):
        for j in range(i):
            H[i, j] = H[j, i] = 0.5 * (J(eye[i] + eye[j]) - J(eye[i]) - J(eye[j]) + c)
    return H, g, c


def _qp_min(H, g, c, A, b):
    """scipy's SLSQP minimum of ``u'Hu + g'u + c`` over ``A u <= b``: ``(u, value)``."""
    scale = 1.0 + abs(c)
    res = minimize(lambda u: (u @ H @ u + g @ u) / scale, np.zeros(H.shape[0]),
                   jac=lambda u: (2.0 * H @ u + g) / scale, method="SLSQP",
                   constraints=[{"type": "ineq", "fun": lambda u: b - A @ u,
                                 "jac": lambda u: -A}],
                   options={"ftol": 1e-15, "maxiter": 1000})
    assert res.success, res.message
    return res.x, float(res.fun * scale + c)


def _interval(ctrl, k, x, M):
    """The feasible interval of a scalar input for hold M, from the controller's rows."""
    A, b = ctrl.hold_conditions(k, x, M)
    a = A[:, 0]
    assert np.all(b[a == 0] >= 0)
    return float(np.max(b[a < 0] / a[a < 0])), float(np.min(b[a > 0] / a[a > 0]))


def _spd(rng, n):
    """A random symmetric positive definite matrix."""
    G = rng.normal(size=(n, n))
    return G @ G.T + 0.5 * np.eye(n)


def _states(rng, sets, N, per_k):
    """Random interior points of X*_k, per_k at each k."""
    return [(k, random_point_in(rng, sets[k])) for k in range(N) for _ in range(per_k)]


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_scalar_cost_to_go_is_the_grid_minimum(seed):
    """nu = 1: the input is the brute-force grid minimum of the cost-to-go on U_M(x)."""
    rng = np.random.default_rng(seed)
    tube = random_instance(rng, nx=2, nu=1, N=5, disturbance="box")
    Q, R, P = _spd(rng, 2), np.array([[0.3]]), _spd(rng, 2)
    ctrl = SelfTriggeredController(tube, input_rule="cost-to-go", Q=Q, R=R, P=P)
    checked = 0
    for k, x in _states(rng, tube.sets, 5, 6):
        try:
            d = ctrl.decide(k, x)
        except InfeasibleProblemError:  # a refused state has no input to compare
            continue
        if "input_rule_used" in d.info or "boundary_slack" in d.info:
            continue
        lo, hi = _interval(ctrl, k, x, d.hold)
        grid = np.linspace(lo, hi, 4001)
        H, g, c = _quadratic(tube.problem, k, x, d.hold, Q, R, P)
        costs = H[0, 0] * grid**2 + g[0] * grid + c
        best = float(costs.min())
        mine = _to_go(tube.problem, k, x, d.u, d.hold, Q, R, P)
        assert mine <= best + 1e-7 * (1.0 + abs(best))  # the 1e-9 inward shrink of u
        assert abs(d.u[0] - grid[int(np.argmin(costs))]) <= 2 * (hi - lo) / 4000 + 1e-8
        checked += 1
    assert checked >= 10


@pytest.mark.parametrize(("seed", "small"), [(6, True), (7, True), (6, False)])
def test_two_input_cost_to_go_equals_an_independent_qp(seed, small):
    """nu = 2: the input equals scipy's SLSQP minimum of the cost-to-go over U_M(x)."""
    rng = np.random.default_rng(seed)
    tube = random_instance(rng, nx=2, nu=2, N=4, disturbance="box")
    Q, R, P = _spd(rng, 2), 0.2 * np.eye(2), _spd(rng, 2)
    ctrl = SelfTriggeredController(tube, input_rule="cost-to-go", Q=Q, R=R, P=P,
                                   small_kernel=small)
    checked = 0
    for k, x in _states(rng, tube.sets, 4, 5):
        try:
            d = ctrl.decide(k, x)
        except InfeasibleProblemError:  # a refused state has no input to compare
            continue
        if "input_rule_used" in d.info or "boundary_slack" in d.info:
            continue
        A, b = ctrl.hold_conditions(k, x, d.hold)
        u_ref, J_ref = _qp_min(*_quadratic(tube.problem, k, x, d.hold, Q, R, P), A, b)
        np.testing.assert_allclose(d.u, u_ref, atol=1e-4)
        mine = _to_go(tube.problem, k, x, d.u, d.hold, Q, R, P)
        assert mine <= J_ref + 1e-5 * (1.0 + abs(J_ref))
        checked += 1
    assert checked >= 5


def test_default_terminal_weight_is_the_dare_solution():
    """Without `P=` the terminal weight is the LQR's DARE solution of (A_0, B_0, Q, R)."""
    from selftrig.systems.lqr import lqr

    tube = compute_tube(random_system(1, 1, 10))
    p = tube.problem
    ctrl = SelfTriggeredController(tube, input_rule="cost-to-go")
    np.testing.assert_array_equal(ctrl.P, lqr(p.A[0], p.B[0], np.eye(2), np.eye(1)).P)
    assert SelfTriggeredController(tube).P is None  # not needed by least-cost


def _J(ctrl, problem, k, x, M, Q, R, P):
    """Independent J_M(x): a grid minimum (scalar u) or scipy's SLSQP over U_M(x)."""
    H, g, c = _quadratic(problem, k, x, M, Q, R, P)
    if problem.nu == 1:
        lo, hi = _interval(ctrl, k, x, M)
        if lo > hi:
            return np.inf
        grid = np.linspace(lo, hi, 20001)
        return float(np.min(H[0, 0] * grid**2 + g[0] * grid + c))
    A, b = ctrl.hold_conditions(k, x, M)
    return _qp_min(H, g, c, A, b)[1]


@pytest.fixture(scope="module", params=[1, 2], ids=["nu1", "nu2"])
def tube(request):
    """A random system with long holds (horizon 25, default margin)."""
    return compute_tube(random_system(2, request.param, 25))


def _sample(tube, rng, count):
    """Random instants and random convex combinations of the vertices of X*_k."""
    out = []
    for k in rng.choice(tube.N, count).tolist():
        V = tube.sets[k].vertices()
        out.append((k, rng.dirichlet(np.full(V.shape[0], 0.5)) @ V))
    return out


def test_beta_inf_is_the_maximal_hold(tube):
    """beta = inf: the same decisions as hold_rule="max" (hold, input, certificate)."""
    full = SelfTriggeredController(tube, input_rule="cost-to-go")
    inf = SelfTriggeredController(tube, input_rule="cost-to-go", hold_rule="cost-bounded",
                                  beta=np.inf)
    rng = np.random.default_rng(1)
    for k, x in _sample(tube, rng, 20):
        d, e = full.decide(k, x), inf.decide(k, x)
        assert (d.hold, d.u.tobytes(), d.certificate) == (e.hold, e.u.tobytes(), e.certificate)


def test_beta_one_gives_holds_with_cost_below_the_one_step_cost(tube):
    """beta = 1: J_M <= J_1 at the chosen M, J_M' > J_1 for every feasible longer M'."""
    p = tube.problem
    Q, R = np.eye(p.nx), np.eye(p.nu)
    ctrl = SelfTriggeredController(tube, hold_rule="cost-bounded", beta=1.0)
    full = SelfTriggeredController(tube)
    rng = np.random.default_rng(2)
    shorter = 0
    for k, x in _sample(tube, rng, 12 if p.nu == 1 else 8):
        d, m = ctrl.decide(k, x), full.decide(k, x)
        J1 = _J(ctrl, p, k, x, 1, Q, R, ctrl.P)
        tol = 1e-6 * (1.0 + J1)  # the grid's / SLSQP's accuracy
        assert _J(ctrl, p, k, x, d.hold, Q, R, ctrl.P) <= J1 + tol
        for M in range(d.hold + 1, m.hold + 1):
            assert _J(ctrl, p, k, x, M, Q, R, ctrl.P) > J1 - tol
        shorter += d.hold < m.hold
        if d.hold < m.hold:
            assert d.info["hold_max"] == m.hold
    assert shorter >= 3  # the rule binds on these states: the test can see it


def test_holds_are_monotone_in_beta(tube):
    """Larger beta, longer (or equal) holds, up to the maximal hold."""
    betas = [1.0, 1.05, 1.3, 2.0, 10.0, np.inf]
    ctrls = [SelfTriggeredController(tube, hold_rule="cost-bounded", beta=b) for b in betas]
    full = SelfTriggeredController(tube)
    rng = np.random.default_rng(3)
    for k, x in _sample(tube, rng, 10):
        holds = [c.decide(k, x).hold for c in ctrls]
        assert holds == sorted(holds), holds
        assert holds[-1] == full.decide(k, x).hold


@pytest.mark.parametrize("rule", ["cost-to-go", "least-cost", "closest-to-feedback"])
def test_cost_bounded_worst_case_loops_never_fail(tube, rule):
    """Worst-case vertex disturbances from the boundary of X*_0: 0 refusals, 0 violations."""
    ctrl = SelfTriggeredController(tube, input_rule=rule, hold_rule="cost-bounded", beta=1.2)
    stats = LoopStats()
    for x0 in boundary_states(tube.sets[0], np.random.default_rng(4), 3)[::2]:
        run_worst_case(ctrl, tube.problem, tube.sets, x0, stats)
    assert not stats.refusals, stats.refusals[:3]
    assert not stats.violations, stats.violations[:3]
    assert stats.min_true_slack > 0.0


def test_cost_bounded_with_the_milp_solver():
    """The hold rule applies to every backend: exact-milp gives the exact solver's holds."""
    tube = compute_tube(random_system(2, 1, 8))
    a = SelfTriggeredController(tube, hold_rule="cost-bounded", beta=1.1)
    b = SelfTriggeredController(tube, solver="exact-milp", hold_rule="cost-bounded", beta=1.1)
    for x in tube.sets[0].vertices() * 0.9:
        assert a.decide(0, x).hold == b.decide(0, x).hold


def test_vocabulary_is_validated():
    """Unknown names and bad beta raise InvalidInputError naming the argument."""
    assert "cost-to-go" in INPUT_RULES and HOLD_RULES == ("max", "cost-bounded")
    assert SOLVERS == ("exact", "exact-milp", "paper-milp")
    tube = compute_tube(random_system(1, 1, 5))
    with pytest.raises(InvalidInputError, match="hold_rule"):
        SelfTriggeredController(tube, hold_rule="longest")
    for bad in (None, 0.5, float("nan"), "2"):
        with pytest.raises(InvalidInputError, match="beta"):
            SelfTriggeredController(tube, hold_rule="cost-bounded", beta=bad)
    with pytest.raises(InvalidInputError, match="beta"):
        SelfTriggeredController(tube, beta=2.0)
    with pytest.raises(InvalidInputError, match="`P`"):
        SelfTriggeredController(tube, input_rule="cost-to-go", P=[[1.0, 2.0], [0.0, 1.0]])
    with pytest.raises(InvalidInputError, match="`P`"):
        SelfTriggeredController(tube, input_rule="cost-to-go", P=-np.eye(2))
