"""The fused scalar hot path of SelfTriggeredController: same decisions as the reference path."""

import dataclasses
import pickle

import numpy as np
import pytest
from ctrl_instances import Tube, random_instance, random_point_in

from selftrig.control import INPUT_RULES, SelfTriggeredController
from selftrig.control.base import Decision
from selftrig.control.fused import fused_scalar_decision
from selftrig.control.precompute import FusedScalarRows
from selftrig.errors import DimensionMismatchError, InfeasibleProblemError, InvalidInputError
from selftrig.sets import Polytope
from selftrig.systems import Problem


def _outcome(fn, k, x):
    """The decision, or the type, message and margin of the error raised."""
    try:
        return fn(k, x)
    except (InfeasibleProblemError, InvalidInputError) as err:
        return (type(err), str(err), getattr(err, "margin", None))


def _assert_same(d, r):
    """Fused decision ``d`` equals reference ``r`` bit for bit (except solve_time)."""
    if not isinstance(r, Decision):
        assert d == r
        return
    assert isinstance(d, Decision)
    assert d.hold == r.hold and d.next_sample == r.next_sample
    assert d.u.tobytes() == r.u.tobytes(), (d.u, r.u)
    assert d.inputs.shape == r.inputs.shape and np.array_equal(d.inputs, r.inputs)
    assert d.certificate == r.certificate
    assert d.info == r.info


def _states(rng, sets, N, per_step):
    """Random points of X*_k (spread towards the vertices), some just outside, at each k."""
    out = []
    for k in range(N):
        V = sets[k].vertices()
        for _ in range(per_step):
            w = rng.dirichlet(np.full(V.shape[0], 0.3))
            out.append((k, (w @ V) * rng.uniform(0.97, 1.02)))
    return out


def _check_controller(c, ref, states, lp=None):
    """Every state: fused == reference; the hold is the LP path's; u passes the exact rows."""
    used = 0
    for k, x in states:
        d = _outcome(c.decide, k, x)
        r = _outcome(ref.decide, k, x)  # the reference closed form (fused_scalar=False)
        _assert_same(d, r)
        if not isinstance(d, Decision):
            continue
        used += fused_scalar_decision(c.plans[k].fused, x) is not None
        A, b = c.hold_conditions(k, x, d.hold)
        s = b - A @ d.u
        assert np.all(s >= 0.0)  # the exact check, no tolerance
        assert d.certificate.margin == s.min()
        if lp is not None:
            assert lp.decide(k, x).hold == d.hold
    return used


@pytest.fixture(scope="module", params=["example1", "example2"])
def offline(request):
    """Offline data of a scenario (tube and tables)."""
    from selftrig.experiments.common import compute_offline
    from selftrig.scenarios import build_problem, load

    return compute_offline(build_problem(load(request.param)))


@pytest.mark.parametrize("rule", INPUT_RULES)
def test_fused_path_equals_reference_on_examples(offline, rule):
    """Examples 1 and 2, every input rule: fused == reference closed form == LP path's hold."""
    from selftrig.experiments.common import make_controller

    c = make_controller("algorithm1-exact", offline, input_rule=rule)
    ref = make_controller("algorithm1-exact", offline, input_rule=rule, fused_scalar=False)
    lp = make_controller("algorithm1-exact", offline, input_rule=rule, scalar_closed_form=False)
    N = c.problem.N
    assert all(p.fused is not None for p in c.plans)
    assert all(p.fused is None for p in ref.plans)
    rng = np.random.default_rng(20261213)
    states = _states(rng, c.sets, N, 60 if rule == "least-cost" else 25)
    used = _check_controller(c, ref, states, lp if rule == "least-cost" else None)
    assert used >= 0.8 * len(states)  # the fused path decided, not the fallback


def test_fused_path_on_closed_loop_states(offline):
    """The states a closed loop visits (the benchmark's states): fused == reference."""
    from selftrig.experiments.common import make_controller
    from selftrig.simulation import Uniform, simulate

    c = make_controller("algorithm1-exact", offline)
    ref = make_controller("algorithm1-exact", offline, fused_scalar=False)
    states = []
    for seed in range(5):
        rec = simulate(c, offline.built.problem, Uniform(), seed, stop="terminal",
                       terminal=offline.built.terminal)
        states += [(int(k), rec.states[k]) for k in rec.sampling_instants if k < c.problem.N]
    assert len(states) >= 10
    assert _check_controller(c, ref, states) == len(states)


@pytest.mark.parametrize(("seed", "dist"), [(30, "box"), (31, "zero"), (32, "poly"),
                                            (33, "box")])
def test_fused_path_on_random_scalar_instances(seed, dist):
    """Random time-varying scalar-input tubes (holds 0..N): fused == reference, LP hold."""
    rng = np.random.default_rng(seed)
    tube = random_instance(rng, nx=2, nu=1, N=6, disturbance=dist)
    for rule in INPUT_RULES:
        c = SelfTriggeredController(tube, input_rule=rule, reference_gain=[[-0.3, 0.2]])
        ref = SelfTriggeredController(tube, input_rule=rule, reference_gain=[[-0.3, 0.2]],
                                      fused_scalar=False)
        lp = SelfTriggeredController(tube, input_rule=rule, reference_gain=[[-0.3, 0.2]],
                                     scalar_closed_form=False)
        states = _states(rng, tube.sets, 6, 8)
        states += [(k, random_point_in(rng, tube.sets[k])) for k in range(6)]
        _check_controller(c, ref, states, lp)


def _zero_row_tube(N=6):
    """x2 grows uncontrolled (B has no x2 part): the x2 facets give u-independent rows."""
    A = np.array([[1.0, 0.3], [0.0, 1.2]])
    B = np.array([[1.0], [0.0]])
    X = Polytope.box([-2.0, -1.0], [2.0, 1.0])
    pb = Problem(A=(A,) * N, B=(B,) * N, U=(Polytope.box([-1.0], [1.0]),) * N,
                 W=(Polytope.box([-0.01, -0.01], [0.01, 0.01]),) * N, X=(X,) * (N + 1))
    return Tube(problem=pb, sets=(X,) * (N + 1))


def test_u_independent_rows_limit_the_hold():
    """Violated u-independent rows end the hold at their step, as in the reference."""
    tube = _zero_row_tube()
    c = SelfTriggeredController(tube)
    ref = SelfTriggeredController(tube, fused_scalar=False)
    lp = SelfTriggeredController(tube, scalar_closed_form=False)
    assert c.tables.tables[0].scalar.t_zero.size > 0
    rng = np.random.default_rng(5)
    states = [(k, np.array([rng.uniform(-1.5, 1.5), rng.uniform(-0.95, 0.95)]))
              for k in range(6) for _ in range(15)]
    holds = [d.hold for d in (_outcome(c.decide, k, x) for k, x in states)
             if isinstance(d, Decision)]
    assert any(h < 6 - k for (k, _), h in zip(states, holds, strict=False))
    _check_controller(c, ref, states, lp)
    # |x2| = 0.9 leaves X after one step of x2 -> 1.2 x2: infeasible first step (M = 0)
    d = _outcome(c.decide, 0, np.array([0.0, 0.9]))
    assert d[0] is InfeasibleProblemError


def test_inputs_outside_the_fast_path_give_the_reference_outcome():
    """Lists, np.int64 steps, float32, NaN, far-outside states: as the general path."""
    rng = np.random.default_rng(7)
    tube = random_instance(rng, nx=2, nu=1, N=4, disturbance="box")
    c = SelfTriggeredController(tube)
    general = SelfTriggeredController(tube, fused_scalar=False)
    x = random_point_in(rng, tube.sets[1])
    ref = general.decide(1, x)
    for k, xx in ((1, x.tolist()), (np.int64(1), x), (1, x.astype(np.float32).astype(float)),
                  (1, np.asfortranarray(x)), (1, x[::1])):
        _assert_same(c.decide(k, xx), general.decide(k, xx))
    _assert_same(c.decide(1, x.tolist()), ref)
    for bad in (np.array([np.nan, 0.0]), np.array([np.inf, 0.0]), x * 100.0):
        assert _outcome(c.decide, 1, bad) == _outcome(general.decide, 1, bad)
    with pytest.raises(InvalidInputError, match="`x` must be finite"):
        c.decide(1, np.array([np.nan, 0.0]))
    with pytest.raises(InvalidInputError, match="`k`"):
        c.decide(4, x)
    with pytest.raises(DimensionMismatchError, match="`x`"):
        c.decide(1, np.zeros(3))


def test_exact_check_is_enforced_on_the_fused_path():
    """Bounds that are too loose make the fused input fail the exact check: no unsafe u."""
    rng = np.random.default_rng(11)
    tube = random_instance(rng, nx=2, nu=1, N=5, disturbance="box")
    c = SelfTriggeredController(tube, input_rule="max-margin")
    ref = SelfTriggeredController(tube, input_rule="max-margin", fused_scalar=False)
    states = [(k, random_point_in(rng, tube.sets[k])) for k in range(5) for _ in range(4)]
    ok = [(k, x) for k, x in states if isinstance(_outcome(c.decide, k, x), Decision)]
    assert ok
    # raise every pre-divided upper bound by 10: the midpoint then leaves U (|u| <= 1.5)
    plans = list(c.plans)
    for k, plan in enumerate(plans):
        tab = c.tables.tables[k]
        off = plan.fused.rows.off.copy()
        R, m, n_up = tab.G_x.shape[0], c.sets[k].A.shape[0], int(tab.scalar.starts[tab.horizon])
        off[R + m:R + m + n_up] += 10.0
        rows = dataclasses.replace(plan.fused.rows, off=off)
        plans[k] = dataclasses.replace(plan, fused=dataclasses.replace(plan.fused, rows=rows))
    c.plans = tuple(plans)
    rejected = 0
    for k, x in ok:
        rejected += fused_scalar_decision(c.plans[k].fused, x) is None
        _assert_same(c.decide(k, x), ref.decide(k, x))  # the fallback decides
    assert rejected == len(ok)


def test_fused_decisions_are_plain_dataclasses():
    """Fused decisions pickle and compare like the reference's (ordinary frozen dataclasses)."""
    rng = np.random.default_rng(13)
    tube = random_instance(rng, nx=2, nu=1, N=4, disturbance="box")
    c = SelfTriggeredController(tube)
    ref = SelfTriggeredController(tube, fused_scalar=False)
    for k in range(4):
        x = random_point_in(rng, tube.sets[k])
        d, r = _outcome(c.decide, k, x), _outcome(ref.decide, k, x)
        if not isinstance(d, Decision):
            continue
        assert fused_scalar_decision(c.plans[k].fused, x) is not None
        back = pickle.loads(pickle.dumps(d))
        assert back.certificate == r.certificate and hash(back.certificate) == hash(d.certificate)
        assert repr(d.certificate) == repr(r.certificate)
        with pytest.raises(dataclasses.FrozenInstanceError):
            d.hold = 2  # still frozen


def test_fused_rows_layout():
    """v = off - mat x holds b(x), the membership slacks and the divided bounds, in order."""
    rng = np.random.default_rng(3)
    tube = random_instance(rng, nx=2, nu=1, N=4, disturbance="poly")
    c = SelfTriggeredController(tube)
    tab, P = c.tables.tables[0], tube.sets[0]
    fr = FusedScalarRows.build(tab, P.A, P.b)
    x = random_point_in(rng, P)
    v = fr.off - fr.mat.dot(x)
    R, m = tab.G_x.shape[0], P.A.shape[0]
    assert np.array_equal(v[:R], tab.rhs(x))
    assert np.array_equal(v[R:R + m], P.b - P.A @ x)
    sr = tab.scalar
    assert np.array_equal(v[R + m:R + m + sr.D.shape[0]], sr.c - sr.D @ x)
    seg = np.minimum.reduceat(v, fr.seg_starts)
    assert seg[0] == (P.b - P.A @ x).min()
    with pytest.raises(InvalidInputError):
        FusedScalarRows.build(tab, P.A[:0], P.b[:0])
