"""The fast small-kernel hold search equals its plain reference bit for bit (nu = 2, 3).

``hold_search`` (cached Gram matrix, scalar reads without numpy calls) must return every
field of ``hold_search_reference`` unchanged, and the controller's public ``decide`` with
either kernel must return the same hold, input, inputs, certificate and info (backend
``SmallHold(fast=False)``; the fused kernel, equal up to rounding, is checked in
``test_hold_fast.py``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from ctrl_instances import nested_hold_table, random_instance, random_point_in

import selftrig.control.backends.small as small_backend
from selftrig.control import SelfTriggeredController
from selftrig.control._smalllp import hold_search, hold_search_reference
from selftrig.errors import InfeasibleProblemError
from selftrig.sets import Polytope
from selftrig.systems import Problem


def _same_result(a, b):
    """Every field of two HoldResults is identical (NaN margins count as equal)."""
    assert (a.M, a.status, a.iterations) == (b.M, b.status, b.iterations)
    assert (a.u is None) == (b.u is None)
    if a.u is not None:
        assert np.array_equal(a.u, b.u)
    assert (math.isnan(a.margin) and math.isnan(b.margin)) or a.margin == b.margin
    for f in ("rows", "y"):
        x, y = getattr(a, f), getattr(b, f)
        assert (x is None) == (y is None)
        if x is not None:
            assert np.array_equal(x, y)


@pytest.mark.parametrize("nu", [2, 3])
@pytest.mark.parametrize("parallel", [False, True])
def test_hold_search_equals_reference_on_random_nested_lps(nu, parallel):
    """Same M, status, point, iterations and certificate on random (and thin-slab) LPs."""
    rng = np.random.default_rng(500 + 10 * nu + parallel)
    statuses = set()
    for trial in range(60):
        A, b, ends, step0 = nested_hold_table(rng, nu, steps=15, per_step=6,
                                              shift=(0.02, 0.08, 0.3)[trial % 3], parallel=parallel)
        ref = rng.normal(size=nu) * (0.0 if trial % 4 == 0 else 2.0)
        kw = {"u_bound": 1.0, "row_scale": 1.0 + np.abs(A).sum(axis=1)}
        fast = hold_search(A, b, ends, step0, ref, **kw)
        plain = hold_search_reference(A, b, ends, step0, ref, **kw)
        _same_result(fast, plain)
        statuses.add(fast.status)
        capped = hold_search(A, b, ends, step0, ref, max_iter=3, **kw)
        _same_result(capped, hold_search_reference(A, b, ends, step0, ref, max_iter=3, **kw))
    assert "infeasible" in statuses


def test_thin_slabs_are_decided_without_highs():
    """Near-antiparallel rows (3 inputs): the kernel is certain and its hold is HiGHS's."""
    from selftrig.optim import Status, solve_lp

    rng = np.random.default_rng(77)
    for trial in range(40):
        A, b, ends, step0 = nested_hold_table(rng, 3, steps=10, per_step=6,
                                              shift=(0.02, 0.08)[trial % 2], parallel=True)
        res = hold_search(A, b, ends, step0, np.zeros(3), u_bound=1.0,
                          row_scale=1.0 + np.abs(A).sum(axis=1))
        assert res.status != "unsure"
        M = 0
        for t, e in enumerate(ends, start=1):
            lp = solve_lp(np.zeros(3), A[:e], b[:e])
            assert lp.status in (Status.OPTIMAL, Status.INFEASIBLE)
            if lp.status is not Status.OPTIMAL:
                break
            M = t
        assert res.M == M


def _decisions(ctrl, states):
    out = []
    for k, x in states:
        try:
            out.append(ctrl.decide(k, x))
        except InfeasibleProblemError as err:
            out.append(type(err))
    return out


def _assert_same_decisions(ctrl, states, monkeypatch):
    """decide with the fast kernel and with the reference kernel: identical decisions.

    Both runs use the backend without the fused kernel (``SmallHold(fast=False)``): this
    file checks the bit-identical pair; ``test_hold_fast.py`` checks the fused one.
    """
    if isinstance(ctrl.backend, small_backend.SmallHold):
        ctrl.backend = small_backend.SmallHold(ctrl.backend.K, fast=False)
    fast = _decisions(ctrl, states)
    monkeypatch.setattr(small_backend, "hold_search", hold_search_reference)
    plain = _decisions(ctrl, states)
    monkeypatch.undo()
    decided = 0
    for d, r in zip(fast, plain, strict=True):
        if isinstance(d, type) or isinstance(r, type):
            assert d is r
            continue
        decided += 1
        assert d.hold == r.hold and d.next_sample == r.next_sample
        assert np.array_equal(d.u, r.u) and np.array_equal(d.inputs, r.inputs)
        assert d.certificate == r.certificate
        assert d.info == r.info
    assert decided >= len(states) // 2


def _states(tube, rng, per_k, ks):
    return [(k, random_point_in(rng, tube.sets[k])) for k in ks for _ in range(per_k)]


@pytest.mark.parametrize("rule", ["least-cost", "closest-to-feedback", "solver"])
def test_decide_equals_reference_on_a_three_input_system(rule, monkeypatch):
    """A random time-varying 3-input system (polytope W): same decisions with both kernels."""
    rng = np.random.default_rng(31)
    tube = random_instance(rng, nx=3, nu=3, N=6, disturbance="poly")
    ctrl = SelfTriggeredController(tube, solver="exact", input_rule=rule)
    assert ctrl.small
    _assert_same_decisions(ctrl, _states(tube, rng, 6, range(6)), monkeypatch)


def test_decide_equals_reference_on_example3(monkeypatch):
    """Example 3 (2 inputs, N = 140, exact tube): same decisions with both kernels."""
    from selftrig import scenarios

    tube = scenarios.build_problem(scenarios.load("example3")).target_tube()
    ctrl = SelfTriggeredController(tube, solver="exact")
    assert ctrl.small
    rng = np.random.default_rng(32)
    _assert_same_decisions(ctrl, _states(tube, rng, 3, (0, 30, 70, 110, 139)), monkeypatch)


def test_decide_equals_reference_on_example1(monkeypatch):
    """Example 1 (scalar input): the LP path's decisions are unchanged by the kernel swap."""
    from selftrig import scenarios

    tube = scenarios.build_problem(scenarios.load("example1")).target_tube()
    rng = np.random.default_rng(33)
    states = _states(tube, rng, 4, range(tube.problem.N))
    for kw in ({}, {"scalar_closed_form": False}):
        _assert_same_decisions(SelfTriggeredController(tube, solver="exact", **kw), states,
                               monkeypatch)


@pytest.mark.slow
def test_decide_equals_reference_on_an_inner_tube(monkeypatch):
    """An inner tube (2 states, 3 inputs): same decisions with both kernels."""
    from selftrig.reachability import compute_tube

    rng = np.random.default_rng(34)
    A = np.array([[1.0, 0.3], [-0.2, 1.02]])
    B = rng.normal(size=(2, 3))
    problem = Problem.time_invariant(
        A, B, U=Polytope.box(-np.ones(3), np.ones(3)),
        W=Polytope.box(-0.02 * np.ones(2), 0.02 * np.ones(2)),
        X=Polytope.box(-10 * np.ones(2), 10 * np.ones(2)),
        terminal=Polytope.box(-np.ones(2), np.ones(2)), horizon=8)
    tube = compute_tube(problem, method="inner")
    ctrl = SelfTriggeredController(tube, solver="exact")
    assert ctrl.small
    _assert_same_decisions(ctrl, _states(tube, rng, 4, range(0, 8, 2)), monkeypatch)


def test_input_filter_skip_equals_the_filter(monkeypatch):
    """choose_input_small with the offline dead-row count equals the per-call row filter."""
    import dataclasses

    from selftrig.control.input_rules import choose_input_small

    rng = np.random.default_rng(35)
    tube = random_instance(rng, nx=2, nu=2, N=5, disturbance="box")
    ctrl = SelfTriggeredController(tube, solver="exact")
    for k in range(5):
        plan = ctrl.plans[k]
        assert plan.small is not None and plan.small.dead_rows is not None
        no_count = dataclasses.replace(plan.small, dead_rows=None)
        for _ in range(4):
            x = random_point_in(rng, tube.sets[k])
            b = plan.table.rhs(x)
            for M in range(1, plan.table.horizon + 1):
                got = [choose_input_small("least-cost", plan.table, sr, b, M, x=x,
                                          cost=plan.cost, K=None, u_kernel=None)
                       for sr in (plan.small, no_count)]
                (u1, r1), (u2, r2) = got
                assert r1 == r2 and ((u1 is None and u2 is None) or np.array_equal(u1, u2))
