"""``max_hold`` (issue #11): holds capped, tables of O(N max_hold) rows, shared tables."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from closed_loop import boundary_states, random_system

from selftrig.control import SelfTriggeredController
from selftrig.control import precompute as pc
from selftrig.errors import InvalidInputError
from selftrig.reachability import compute_tube
from selftrig.sets import Polytope
from selftrig.systems import Problem


@pytest.fixture(scope="module", params=[1, 2], ids=["nu1", "nu2"])
def tube(request):
    """A random system with long holds (horizon 40, default margin)."""
    return compute_tube(random_system(2, request.param, 40))


def _states(tube, rng, per_k=3):
    out = []
    for k in range(0, tube.N, 3):
        S = tube.sets[k]
        V = S.vertices()
        for _ in range(per_k):
            out.append((k, rng.dirichlet(np.full(V.shape[0], 0.5)) @ V))
    out += [(0, x) for x in boundary_states(tube.sets[0], rng, 3)]
    return out


@pytest.mark.parametrize("solver", ["exact", "exact-milp"])
def test_max_hold_caps_every_hold(tube, solver):
    """Holds are min(unrestricted hold, cap); a binding cap is reported, no limiting step."""
    cap = 3
    full = SelfTriggeredController(tube, solver=solver)
    capped = SelfTriggeredController(tube, solver=solver, max_hold=cap)
    assert capped.max_hold == cap
    rng = np.random.default_rng(11)
    states = _states(tube, rng, 3 if solver == "exact" else 1)
    bound = 0
    for k, x in states:
        d, c = full.decide(k, x), capped.decide(k, x)
        assert c.hold == min(d.hold, cap)
        if d.hold >= cap:  # reaching the cap is reported as capped (documented)
            bound += 1
            assert c.info["hold_capped"] == cap
            assert c.certificate.limiting_step is None
        else:
            assert "hold_capped" not in c.info
            assert c.certificate.limiting_step == d.certificate.limiting_step
            np.testing.assert_allclose(c.u, d.u, rtol=1e-9, atol=1e-12)
    assert bound >= len(states) // 3  # the cap binds often here: the test can see it


def test_tables_hold_only_the_window_rows(tube):
    """Table k covers steps k+1..min(N, k+cap): its rows and horizon, and no more."""
    cap = 4
    ctrl = SelfTriggeredController(tube, max_hold=cap)
    p = tube.problem
    for k, tab in enumerate(ctrl.tables.tables):
        T = min(tube.N - k, cap)
        assert tab.horizon == T
        rows = sum(p.U[j - 1].n_constraints + tube.sets[j].n_constraints
                   for j in range(k + 1, k + T + 1))
        assert tab.A_u.shape[0] == rows
        assert int(tab.step.max()) - tab.k == T


def test_max_hold_rejects_bad_values(tube):
    """max_hold must be an integer >= 1."""
    for bad in (0, -2, 1.5, True):
        with pytest.raises(InvalidInputError, match="max_hold"):
            SelfTriggeredController(tube, max_hold=bad)


def _outcome(ctrl, k, x):
    d = ctrl.decide(k, x)
    return d.hold, d.u.tobytes(), d.certificate, d.info


@pytest.mark.parametrize(("solver", "cap"), [("exact", 5), ("paper-milp", 2)])
def test_shared_tables_decide_like_distinct_tables(tube, solver, cap, monkeypatch):
    """Instants sharing a table decide exactly as with one table per instant."""
    shared = SelfTriggeredController(tube, solver=solver, max_hold=cap)
    assert shared.tables.n_distinct < tube.N  # the converged stretch shares tables
    monkeypatch.setattr(pc.TriggerTables, "_window_key", lambda self, k: k)
    distinct = SelfTriggeredController(tube, solver=solver, max_hold=cap)
    assert distinct.tables.n_distinct == tube.N
    rng = np.random.default_rng(5)
    for k, x in _states(tube, rng, 2 if solver == "exact" else 1):
        assert _outcome(shared, k, x) == _outcome(distinct, k, x)


@dataclass
class _Tube:
    problem: Problem
    sets: tuple[Polytope, ...]
    margin: float


@pytest.mark.parametrize("N", [20_000, pytest.param(100_000, marks=pytest.mark.slow)])
def test_converged_long_horizon_builds_few_tables(N):
    """N = 2 10^4 (10^5 slow), converged sets, max_hold = 20: a few dozen tables."""
    base = compute_tube(random_system(1, 2, 60))
    k0 = next(k for k in range(base.N) if base.sets[k] is not base.sets[k + 1])
    tail = base.sets[k0:]
    p = base.problem
    pb = Problem.time_invariant(p.A[0], p.B[0], U=p.U[0], W=p.W[0], X=p.X[1],
                                terminal=p.X[-1], horizon=N)
    sets = (base.sets[0],) * (N + 1 - len(tail)) + tuple(tail)
    ctrl = SelfTriggeredController(_Tube(pb, sets, float(base.margin)), max_hold=20)
    assert ctrl.tables.n_distinct <= 20 + len(tail) + 1
    x = base.sets[0].chebyshev_ball()[0]
    for k in (0, 777, N // 2, N - len(tail) - 20):
        d = ctrl.decide(k, x)
        assert 1 <= d.hold <= 20
        assert d.certificate.binding_step in range(k, k + d.hold + 1)
