"""Tests of the RSTMPC baseline (reconstruction of Brunner et al.) and periodic robust MPC."""

from __future__ import annotations

import itertools
import pickle

import numpy as np
import pytest
from baselines_example1 import W_VERTICES, X0, A, B, Q, R, U, W, X, lqr_gain, mrpi_outer

from selftrig.baselines import (
    RECONSTRUCTION_NOTE,
    PeriodicRobustMPC,
    RobustSelfTriggeredMPC,
    error_set_support,
)
from selftrig.baselines.qp import available_backends
from selftrig.control.base import Controller, Decision
from selftrig.errors import InfeasibleProblemError, InvalidInputError
from selftrig.optim import Status
from selftrig.sets import Polytope

K, P = lqr_gain()
AK = A + B @ K
# 1.5 x the outer ε-mRPI set (s = 7, α ≈ 1e-3): RPI (the constructor re-checks it), inside
# X, K Ω inside U, and large enough for M = 4 to be feasible along the trajectory.
OMEGA = mrpi_outer(AK, s=7, scale=1.5)
OMEGA_MRPI = mrpi_outer(AK, s=7, scale=1.0)
AXES = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])


def make(**kw) -> RobustSelfTriggeredMPC:  # type: ignore[no-untyped-def]
    """Example 1 controller with the test terminal set; keywords override."""
    args = dict(X=X, U=U, W=W, terminal=OMEGA, Q=Q, R=R, K=K, P=P)
    args.update(kw)
    return RobustSelfTriggeredMPC(A, B, **args)  # type: ignore[arg-type]


def run_closed_loop(ctrl, x0, rng, terminal=OMEGA, max_steps=100):  # type: ignore[no-untyped-def]
    """Apply each decision open loop for `hold` steps under random vertex disturbances.

    Checks every state against X and every input against U, and that P_1 is feasible at
    every sampling instant (1 in F(x), baselines.md §2.7). Returns (decisions, states).
    """
    x, k = np.array(x0, dtype=float), 0
    decisions, states = [], [x.copy()]
    while not terminal.contains(x):
        assert k < max_steps, "did not enter Omega"
        status, _ = ctrl.candidate_costs(x)[1]
        assert status is Status.OPTIMAL, f"1 not in F(x) at k={k}, x={x}"
        d = ctrl.decide(k, x)
        assert d.inputs.shape == (d.hold, 1)
        assert d.next_sample == k + d.hold
        decisions.append(d)
        for u in d.inputs:
            assert U.contains(u), f"input {u} outside U at k={k}"
            x = A @ x + B @ u + W_VERTICES[rng.integers(len(W_VERTICES))]
            assert X.contains(x), f"state {x} outside X"
            states.append(x.copy())
        k = d.next_sample
    return decisions, np.array(states)


def brute_force_error_support(c, M, i):  # type: ignore[no-untyped-def]
    """max c'e_i over all vertex disturbance sequences (e+ = A e + w for t < M, else A_K e + w)."""
    best = -np.inf
    for seq in itertools.product(range(4), repeat=i):
        e = np.zeros(2)
        for t, w in enumerate(seq):
            e = (A if t < M else AK) @ e + W_VERTICES[w]
        best = max(best, float(c @ e))
    return best if i > 0 else 0.0


def boundary_states(ctrl, n_dirs=8):  # type: ignore[no-untyped-def]
    """States just inside the boundary of the feasible set of P_1, by bisection on rays."""
    out = []
    for ang in np.linspace(0.0, 2 * np.pi, n_dirs, endpoint=False):
        d = np.array([20.0 * np.cos(ang), 8.0 * np.sin(ang)])
        lo, hi = 0.0, 1.0
        if ctrl.candidate_costs(d)[1][0] is Status.OPTIMAL:
            out.append(d)
            continue
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if ctrl.candidate_costs(mid * d)[1][0] is Status.OPTIMAL:
                lo = mid
            else:
                hi = mid
        out.append(lo * d)
    return out


def exhaustive_hold_check(ctrl, k, x):  # type: ignore[no-untyped-def]
    """Check one decision against every vertex disturbance sequence over its hold.

    The states reached by vertex sequences include the vertices of the reachable sets, X
    and the feasible set of P_1 are convex, so this is a complete check (not a sample) of
    constraint satisfaction during the hold and of 1 in F(x) at the next sample.
    """
    d = ctrl.decide(k, x)
    for u in d.inputs:
        assert U.contains(u)
    finals = set()
    for seq in itertools.product(range(4), repeat=d.hold):
        xi = np.array(x, dtype=float)
        for u, w in zip(d.inputs, seq, strict=True):
            xi = A @ xi + B @ u + W_VERTICES[w]
            assert np.all(X.A @ xi <= X.b + 1e-9), f"x={xi} leaves X (seq {seq})"
        finals.add(tuple(np.round(xi, 12)))
    for xf in finals:
        assert ctrl.candidate_costs(np.array(xf))[1][0] is Status.OPTIMAL, (
            f"P_1 infeasible at {xf} after hold {d.hold} from {x}")
    return d


@pytest.mark.parametrize("mode", ["zoh", "sequence"])
@pytest.mark.parametrize("rule", ["A", "B"])
def test_worst_case_at_feasible_set_boundary(mode: str, rule: str) -> None:
    """From states at the edge of F(x), every vertex disturbance keeps x in X and 1 in F."""
    ctrl = make(input_mode=mode, rule=rule)
    holds = [exhaustive_hold_check(ctrl, 0, x).hold for x in boundary_states(ctrl)]
    assert len(holds) == 8


@pytest.mark.parametrize(
    ("M", "x1", "x2"), [(1, 0.25, 0.25), (2, 0.75, 0.50), (3, 1.50, 0.75), (4, 2.50, 1.00)]
)
def test_open_loop_tightening_example1(M: int, x1: float, x2: float) -> None:
    """Support of E_M^M along ±x1, ±x2 matches baselines.md §2.8."""
    expected = [x1, x1, x2, x2]
    got = error_set_support(A, B, K, W, AXES, M=M, i=M)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    # The controller's offline table holds the same values for the rows of X (±e1, ±e2).
    table = make().tightening(M)["state"][M]
    dirs = X.A
    np.testing.assert_allclose(table, [expected[int(np.argmax(AXES @ d))] for d in dirs],
                               rtol=0, atol=1e-12)


@pytest.mark.parametrize(("M", "i"), [(1, 3), (2, 5), (3, 4), (4, 6), (2, 2), (1, 0)])
def test_tightening_matches_brute_force(M: int, i: int) -> None:
    """h_{E_i^M} (open loop then virtual feedback) equals enumeration of vertex sequences."""
    rng = np.random.default_rng(10 * M + i)
    C = rng.normal(size=(5, 2))
    got = error_set_support(A, B, K, W, C, M=M, i=i)
    want = [brute_force_error_support(c, M, i) for c in C]
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_input_and_terminal_tightening_use_K_and_omega() -> None:
    """The input rows are tightened by K E_i^M (only for i >= M) and Ω rows by E_N^M."""
    ctrl = make(horizon=8)
    for M in (1, 3):
        t = ctrl.tightening(M)
        for i in (M, M + 2):
            want = error_set_support(A, B, K, W, U.A @ K, M=M, i=i)
            np.testing.assert_allclose(t["input"][i], want, rtol=1e-12, atol=1e-12)
        want = error_set_support(A, B, K, W, OMEGA.A, M=M, i=8)
        np.testing.assert_allclose(t["terminal"][8], want, rtol=1e-12, atol=1e-12)


def uncondensed_slack(ctrl, M, x, u):  # type: ignore[no-untyped-def]
    """Smallest slack of P_M(x) (baselines.md §2.4) for inputs u, built without condensing."""
    N = ctrl.horizon
    slacks = []
    xb = np.array(x, dtype=float)
    for i in range(N):
        hu = U.b if i < M else U.b - error_set_support(A, B, K, W, U.A @ K, M=M, i=i)
        slacks.append(hu - U.A @ u[i])
        xb = A @ xb + B @ u[i]
        if i + 1 < N:
            hx = X.b - error_set_support(A, B, K, W, X.A, M=M, i=i + 1)
            slacks.append(hx - X.A @ xb)
    slacks.append(OMEGA.b - error_set_support(A, B, K, W, OMEGA.A, M=M, i=N) - OMEGA.A @ xb)
    return float(np.min(np.concatenate(slacks)))


@pytest.mark.parametrize("mode", ["zoh", "sequence"])
@pytest.mark.parametrize("M", [1, 2, 4])
def test_condensed_constraints_match_definition(mode: str, M: int) -> None:
    """The condensed QP rows G z <= c - S x accept exactly the inputs that satisfy §2.4."""
    ctrl = make(input_mode=mode, horizon=8)
    cand = ctrl._cands[M]
    rng = np.random.default_rng(M)
    x = np.array([3.0, -2.0])
    for _ in range(200):
        z = rng.normal(size=cand.T.shape[1]) * rng.choice([0.5, 2.0, 5.0])
        u = (cand.T @ z).reshape(-1, 1)
        if mode == "zoh":
            assert np.all(u[:M] == u[0])
        condensed = float(np.min(cand.c - cand.S @ x - cand.G @ z))
        assert condensed == pytest.approx(uncondensed_slack(ctrl, M, x, u), abs=1e-9)


@pytest.mark.parametrize("mode", ["zoh", "sequence"])
@pytest.mark.parametrize("rule", ["A", "B"])
@pytest.mark.parametrize("seed", range(4))
def test_recursive_feasibility_and_constraints(mode: str, rule: str, seed: int) -> None:
    """Along random-vertex-disturbance runs: x in X, u in U, 1 in F(x), no raise until Ω."""
    ctrl = make(input_mode=mode, rule=rule)
    decisions, _ = run_closed_loop(ctrl, X0, np.random.default_rng(seed))
    assert decisions
    assert all(1 <= d.hold <= 4 for d in decisions)


@pytest.mark.parametrize("seed", range(3))
def test_recursive_feasibility_from_other_states(seed: int) -> None:
    """Recursive feasibility also holds from random feasible initial states in X."""
    rng = np.random.default_rng(100 + seed)
    ctrl = make()
    started = 0
    while started < 3:
        x0 = rng.uniform([-20, -8], [20, 8])
        if ctrl.candidate_costs(x0)[1][0] is not Status.OPTIMAL:
            continue
        started += 1
        run_closed_loop(ctrl, x0, rng)


def test_triggering_reduces_samples_on_example1() -> None:
    """With this Ω the self-triggered controller holds for more than one step somewhere."""
    decisions, _ = run_closed_loop(make(rule="B"), X0, np.random.default_rng(0))
    assert max(d.hold for d in decisions) > 1


@pytest.mark.parametrize("mode", ["zoh", "sequence"])
def test_rules_agree_for_huge_beta(mode: str) -> None:
    """Rule A with beta = 1e12 picks the same hold and inputs as rule B."""
    a = make(rule="A", beta=1e12, input_mode=mode)
    b = make(rule="B", input_mode=mode)
    rng = np.random.default_rng(3)
    _, states = run_closed_loop(b, X0, rng)
    for x in states[:-1]:
        if a.candidate_costs(x)[1][0] is not Status.OPTIMAL:
            continue
        da, db = a.decide(0, x), b.decide(0, x)
        assert da.hold == db.hold
        np.testing.assert_allclose(da.inputs, db.inputs, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("beta", [1.0, 1.05, 1.25, 2.0])
def test_rule_a_picks_largest_admissible_hold(beta: float) -> None:
    """Rule A's M is the largest feasible M with V_M <= beta V_1 (checked against all QPs)."""
    ctrl = make(rule="A", beta=beta)
    rng = np.random.default_rng(7)
    _, states = run_closed_loop(make(rule="B"), X0, rng)
    for x in states[:-1]:
        costs = ctrl.candidate_costs(x)
        if costs[1][0] is not Status.OPTIMAL:
            continue
        V1 = costs[1][1]
        admissible = [M for M, (s, V) in costs.items()
                      if s is Status.OPTIMAL and beta * V1 + 1e-9 * max(1.0, V1) >= V]
        d = ctrl.decide(0, x)
        assert d.hold == max(admissible)
        assert d.info["V"][d.hold] == pytest.approx(costs[d.hold][1], rel=1e-9, abs=1e-9)


def test_zoh_inputs_constant_over_hold() -> None:
    """In zoh mode all inputs of a decision are identical; sequence mode may vary them."""
    rng = np.random.default_rng(5)
    decisions, _ = run_closed_loop(make(input_mode="zoh", rule="B"), X0, rng)
    for d in decisions:
        assert np.all(d.inputs == d.inputs[0])
        np.testing.assert_array_equal(d.u, d.inputs[0])
    seq, _ = run_closed_loop(make(input_mode="sequence", rule="B"), X0,
                             np.random.default_rng(5))
    assert any(d.hold > 1 and np.ptp(d.inputs) > 1e-6 for d in seq)


@pytest.mark.parametrize("mode", ["zoh", "sequence"])
def test_reported_cost_equals_direct_evaluation(mode: str) -> None:
    """V_M from the condensed QP equals the cost of the nominal prediction it returns."""
    ctrl = make(input_mode=mode, rule="B")
    d = ctrl.decide(0, X0)
    u = d.info["nominal_inputs"]
    x, V = X0.copy(), 0.0
    for ui in u:
        V += float(x @ Q @ x + ui @ R @ ui)
        x = A @ x + B @ ui
    V += float(x @ P @ x)
    assert d.info["V"][d.hold] == pytest.approx(V, rel=1e-9)
    # The nominal end point lies in Ω shrunk by the terminal tube E_N^M.
    tight = ctrl.tightening(d.hold)["terminal"][ctrl.horizon]
    assert np.all(OMEGA.A @ x <= OMEGA.b - tight + 1e-9)


@pytest.mark.parametrize("rule", ["A", "B"])
def test_infeasible_initial_state_raises(rule: str) -> None:
    """At x = (20, 8) no input keeps x1 <= 20: decide raises InfeasibleProblemError."""
    ctrl = make(rule=rule)
    with pytest.raises(InfeasibleProblemError, match="outside the feasible set"):
        ctrl.decide(0, np.array([20.0, 8.0]))


def test_mrpi_terminal_set_caps_hold_length() -> None:
    """With Ω = outer ε-mRPI, E_4^4 (2.5 along x1) cannot fit: the first sample holds < 4."""
    ctrl = make(terminal=OMEGA_MRPI, rule="B")
    costs = ctrl.candidate_costs(X0)
    assert costs[1][0] is Status.OPTIMAL
    assert ctrl.decide(0, X0).hold < 4


def test_periodic_holds_one_step_and_matches_p1() -> None:
    """The periodic MPC samples every step and applies the first input of P_1."""
    per = PeriodicRobustMPC(A, B, X=X, U=U, W=W, terminal=OMEGA, Q=Q, R=R, K=K, P=P)
    rst = make(input_mode="sequence")
    decisions, states = run_closed_loop(per, X0, np.random.default_rng(2))
    assert all(d.hold == 1 for d in decisions)
    for x, d in zip(states, decisions, strict=False):
        s = rst._solve(1, x)
        assert s.u is not None
        np.testing.assert_allclose(d.inputs[0], s.u[0], rtol=1e-9, atol=1e-9)
    assert per.name == "periodic-rmpc"
    assert per.M_max == 1


def test_controller_protocol_and_info() -> None:
    """Decisions follow the Controller protocol and record costs, statuses and timing."""
    ctrl = make()
    assert isinstance(ctrl, Controller)
    d = ctrl.decide(3, X0)
    assert isinstance(d, Decision)
    assert d.next_sample == 3 + d.hold
    assert d.solve_time > 0
    assert 1 in d.info["feasible"]
    assert d.info["qp_solves"] == len(d.info["solved"])
    assert d.certificate is not None and d.certificate.margin >= 0
    assert "RECONSTRUCTION" in RECONSTRUCTION_NOTE
    assert ctrl.RECONSTRUCTION_NOTE == RECONSTRUCTION_NOTE
    assert "RECONSTRUCTION" in (RobustSelfTriggeredMPC.__doc__ or "")


@pytest.mark.skipif("daqp" not in available_backends(), reason="daqp not installed")
def test_backends_give_same_decisions() -> None:
    """daqp and HiGHS lead to the same holds and (to solver accuracy) the same inputs."""
    a, b = make(qp_solver="daqp"), make(qp_solver="highspy")
    _, states = run_closed_loop(a, X0, np.random.default_rng(4))
    for x in states[:-1]:
        da, db = a.decide(0, x), b.decide(0, x)
        assert da.hold == db.hold
        np.testing.assert_allclose(da.inputs, db.inputs, rtol=1e-5, atol=1e-5)


def test_pickled_controller_decides_identically() -> None:
    """A controller survives pickling (campaign workers) and gives the same decision."""
    ctrl = make()
    d0 = ctrl.decide(0, X0)
    clone = pickle.loads(pickle.dumps(ctrl))
    d1 = clone.decide(0, X0)
    assert d0.hold == d1.hold
    np.testing.assert_allclose(d0.inputs, d1.inputs, rtol=1e-12, atol=1e-12)


def test_default_gain_is_lqr() -> None:
    """Without K and P the constructor uses the LQR gain and DARE solution."""
    ctrl = RobustSelfTriggeredMPC(A, B, X=X, U=U, W=W, terminal=OMEGA, Q=Q, R=R)
    np.testing.assert_allclose(ctrl.K, K, rtol=1e-8)
    np.testing.assert_allclose(ctrl.P, P, rtol=1e-8)


def test_non_rpi_terminal_set_rejected() -> None:
    """A terminal box smaller than W cannot be RPI and is rejected with a clear message."""
    tiny = Polytope.box([-0.1, -0.1], [0.1, 0.1])
    with pytest.raises(InvalidInputError, match="`terminal` fails A_K"):
        make(terminal=tiny)
    big = Polytope.box([-30.0, -30.0], [30.0, 30.0])
    with pytest.raises(InvalidInputError, match="`terminal` fails"):
        make(terminal=big)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"horizon": 3}, "`horizon` must be >= M_max"),
        ({"M_max": 0}, "`M_max` must be an int >= 1"),
        ({"input_mode": "hold"}, "`input_mode`"),
        ({"rule": "C"}, "`rule`"),
        ({"beta": 0.5}, "`beta` must be >= 1"),
        ({"R": np.zeros((1, 1))}, "`R` must be positive definite"),
        ({"K": np.zeros((1, 2))}, "Schur"),
        ({"backoff": 0.0}, "`backoff`"),
    ],
)
def test_constructor_validation(kw: dict, match: str) -> None:
    """Invalid options raise InvalidInputError naming the argument."""
    with pytest.raises(InvalidInputError, match=match):
        make(**kw)
