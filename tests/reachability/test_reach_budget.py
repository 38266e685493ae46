"""The tube's time budget across single qhull calls (issue #11): estimate, refuse, fall back.

No test here measures time: the clocks are fakes, or the per-facet cost is planted so large
that every guarded qhull call is over any budget, so the verdicts are deterministic.
"""

from __future__ import annotations

import itertools
import logging
import pickle
import re
from types import SimpleNamespace

import numpy as np
import pytest
from reach_helpers import example1

from selftrig.reachability import _exact, _step, compute_tube
from selftrig.reachability import tube as tube_mod
from selftrig.sets import Polytope, ProjectionBudgetError
from selftrig.sets import _projection as proj
from selftrig.sets._projection import (
    QHULL_MERGE_FACTOR,
    estimate_qhull_seconds,
    guard_hull,
    guard_time,
    load_factor,
    remaining_time,
    time_budget,
)
from selftrig.tolerance import DEFAULT_TOL


class _Clock:
    """A settable fake clock (wall or CPU)."""

    def __init__(self, t: float = 0.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t


def _stand_in(calls):
    """A stand-in for selftrig.reachability.inner_tube (the exact set, tagged; no budget)."""

    def inner_terminal(X_N, *, complexity, margin, tol=None, **kw):
        calls.append(("terminal",))
        return SimpleNamespace(set=X_N.minimal(), certificate=("cert", "N"), seconds=0.0)

    def inner_step(target, A, B, U, W, X, *, k, complexity, margin, tol=None, **kw):
        calls.append(("step", k))
        Q = _step.robust_target(target, W, k=k, tol=DEFAULT_TOL, margin=margin)
        S = _step.predecessor(Q, A, B, U, within=X, tol=DEFAULT_TOL, margin=margin)
        return SimpleNamespace(set=S, certificate=("cert", k), seconds=0.0)

    return SimpleNamespace(inner_terminal=inner_terminal, inner_step=inner_step,
                           default_complexity=lambda n: 2 * n)


def test_guard_time_refuses_when_the_estimate_exceeds_the_time_left():
    """Fake clock: 8 of 10 s spent, a 3 s call is refused with its numbers, a 1 s call runs."""
    wall, cpu = _Clock(100.0), _Clock(0.0)
    with time_budget(10.0, clock=wall, cpu_clock=cpu) as deadline:
        assert deadline == 110.0
        wall.t, cpu.t = 108.0, 8.0  # load factor 1
        assert remaining_time() == pytest.approx(2.0)
        guard_time(1.0, "a small hull")
        with pytest.raises(ProjectionBudgetError, match=r"^a big hull is estimated at 3 s "
                           r"\(3 s CPU x load 1.00\) > the 2 s left") as info:
            guard_time(3.0, "a big hull")
    err = info.value
    assert (err.estimate, err.remaining, err.seconds, err.budget) == (3.0, 2.0, 8.0, 10.0)
    assert remaining_time() is None
    guard_time(1e9, "anything")  # no scope: no time check


def test_load_factor_scales_the_estimate_and_is_clipped():
    """Wall/CPU ratio of the scope: 1 early on, 2.5 when contended, at most 4."""
    wall, cpu = _Clock(0.0), _Clock(0.0)
    with time_budget(100.0, clock=wall, cpu_clock=cpu):
        wall.t, cpu.t = 0.1, 0.01
        assert load_factor() == 1.0  # too short to measure
        wall.t, cpu.t = 10.0, 4.0
        assert load_factor() == 2.5
        with pytest.raises(ProjectionBudgetError) as info:
            guard_time(40.0, "a hull")  # 100 s > the 90 s left only with the load
        assert info.value.estimate == pytest.approx(100.0)
        wall.t, cpu.t = 50.0, 1.0
        assert load_factor() == 4.0
        wall.t, cpu.t = 50.0, 80.0  # several threads: never below the CPU estimate
        assert load_factor() == 1.0
    assert load_factor() == 1.0


def test_time_budget_none_suspends_an_enclosing_budget():
    """`time_budget(None)` inside a budget runs its block without any time check."""
    with time_budget(1e-9, clock=_Clock(0.0)):
        with time_budget(None):
            assert remaining_time() is None
            guard_time(1e9, "anything")
        with pytest.raises(ProjectionBudgetError):
            guard_time(1.0, "anything")


def test_estimate_follows_the_memory_guards_size_model():
    """Seconds grow with points and dimension; the wide-merge retry costs the merge factor."""
    base = estimate_qhull_seconds(1169, 6)
    assert base == pytest.approx(proj.estimate_hull_facets(1169, 6)
                                 * proj.QHULL_SECONDS_PER_FACET)
    assert estimate_qhull_seconds(2000, 6) > base > estimate_qhull_seconds(1169, 4)
    assert estimate_qhull_seconds(1169, 6, options="Qx Q12") == pytest.approx(
        QHULL_MERGE_FACTOR * base)
    assert estimate_qhull_seconds(1169, 6, options="QJ") == pytest.approx(base)


def test_guard_hull_checks_time_and_names_the_options():
    """guard_hull refuses in time as well as in memory, naming the qhull options."""
    with time_budget(1.0, clock=_Clock(0.0)):
        guard_hull(10, 3, "a tiny hull")
        with pytest.raises(ProjectionBudgetError, match=r"about 187,040 facets\) with qhull "
                           r"options 'Qx Q12' is estimated at"):
            guard_hull(1169, 6, "the hull", options="Qx Q12")


def test_repair_hull_is_refused_before_qhull_starts(monkeypatch):
    """The vertex repair's hull (chain6's 80 s call) is refused without calling qhull."""
    def no_qhull(*a, **k):
        raise AssertionError("qhull ran although the estimate was over the budget")
    monkeypatch.setattr(_exact, "ConvexHull", no_qhull)
    V = np.random.default_rng(0).normal(size=(1169, 6))
    with time_budget(5.0, clock=_Clock(0.0)), pytest.raises(ProjectionBudgetError) as info:
        _exact._hull_rows(V, "the vertex repair's hull of X*_8")
    assert info.value.estimate > 5.0 and "1,169 points in 6-D" in str(info.value)


def test_budget_error_pickles_with_its_fields():
    """The error crosses process boundaries (campaign workers) with step and estimate."""
    err = ProjectionBudgetError("X*_3 stopped", seconds=1.5, estimate=9.0, remaining=2.0,
                                step=3, budget=4.0)
    back = pickle.loads(pickle.dumps(err))
    assert (str(back), back.seconds, back.estimate, back.remaining, back.step,
            back.budget) == ("X*_3 stopped", 1.5, 9.0, 2.0, 3, 4.0)


@pytest.fixture
def expensive_qhull(monkeypatch):
    """Plant a per-facet cost (1000 s) that puts every guarded qhull call over an hour."""
    monkeypatch.setattr(proj, "QHULL_SECONDS_PER_FACET", 1e3)


def test_exact_with_budget_raises_typed_error_naming_step_time_and_estimate(expensive_qhull):
    """method='exact' + budget_seconds: the refused call is a one-line typed error."""
    with pytest.raises(ProjectionBudgetError) as info:
        compute_tube(example1(3), method="exact", budget_seconds=3600.0)
    err = info.value
    msg = str(err)
    assert "\n" not in msg
    assert re.match(r"X\*_2 stopped after [\d.]+ s during its (projection|certificate) by "
                    r"budget_seconds = 3600; estimate [\d.e+]+ s for a call that cannot be "
                    r"interrupted: .* is estimated at", msg), msg
    assert "--tube-method auto" in msg
    assert err.step == 2 and err.budget == 3600.0
    assert err.estimate is not None and err.estimate > 3600.0
    assert 0.0 <= err.seconds < 3600.0


def test_auto_switches_at_the_refused_step_and_records_it(expensive_qhull, monkeypatch,
                                                          caplog):
    """method='auto': inner sets from the refused step on; log and tube metadata say so."""
    calls = []
    monkeypatch.setattr(tube_mod, "_inner_module", lambda: _stand_in(calls))
    with caplog.at_level(logging.WARNING, logger="selftrig.reachability"):
        tube = compute_tube(example1(3), method="auto", budget_seconds=3600.0)
    assert [s.method for s in tube.stats] == ["inner", "inner", "inner", "exact"]
    assert calls[0] == ("step", 2)
    assert tube.inner_from == 2
    assert tube.switch_reason.startswith("X*_2 stopped after")
    assert "is estimated at" in tube.switch_reason
    assert "switching to inner sets for X*_2..X*_0" in caplog.text
    assert "is estimated at" in caplog.text
    back = pickle.loads(pickle.dumps(tube))
    assert (back.inner_from, back.switch_reason) == (2, tube.switch_reason)


def test_generous_budget_changes_nothing_exact():
    """Example 1 under a generous budget: the same exact sets, bit for bit, nothing switched."""
    ref = compute_tube(example1(8))
    for method in ("exact", "auto"):
        tube = compute_tube(example1(8), method=method, budget_seconds=3600.0)
        assert all(s.method == "exact" for s in tube.stats)
        assert tube.inner_from is None and tube.switch_reason == ""
        for S, R in zip(tube.sets, ref.sets, strict=True):
            assert np.array_equal(S.A, R.A) and np.array_equal(S.b, R.b)
    assert ref.inner_from is None and ref.switch_reason == ""


def test_minkowski_refused_in_time_falls_back_to_fourier_motzkin():
    """A Minkowski route refused by the time guard gives the same set by interruptible FM."""
    rng = np.random.default_rng([20240611, 3, 2])
    A = rng.normal(size=(3, 3))
    B = rng.normal(size=(3, 2))
    U = Polytope.box(-np.ones(2), np.ones(2))
    X = Polytope.box(-10 * np.ones(3), 10 * np.ones(3))
    Q = Polytope.box(-np.ones(3), np.ones(3))
    ref = _step.predecessor_info(Q, A, B, U, within=X, tol=DEFAULT_TOL)
    assert ref.method == "minkowski"
    with time_budget(1e-6, clock=_Clock(0.0)):
        got = _step.predecessor_info(Q, A, B, U, within=X, tol=DEFAULT_TOL)
    assert got.method == "fourier-motzkin"
    assert got.set.is_equivalent(ref.set)


def test_inner_method_records_where_inner_sets_start(monkeypatch):
    """method='inner': inner_from = N and the reason names the method."""
    monkeypatch.setattr(tube_mod, "_inner_module", lambda: _stand_in([]))
    tube = compute_tube(example1(2), method="inner")
    assert tube.inner_from == 2 and tube.switch_reason == "method='inner'"


def test_slow_completeness_check_goes_to_the_interruptible_repair(monkeypatch):
    """Little time left: the vertex list is proven by the repair, not the backends' check."""
    def no_backend(self, *a, **k):
        raise AssertionError("the backends' uninterruptible enumeration ran")
    monkeypatch.setattr(Polytope, "vertices", no_backend)
    box = Polytope.box(-np.ones(4), np.ones(4))
    # 0.01 s left: the hull of 16 points (5.6 ms) fits, its worst-case LPs (0.17 s) do not
    with time_budget(0.01, clock=_Clock(0.0)):
        V = _exact._vertices(box, DEFAULT_TOL, k=0)
    corners = {tuple(c) for c in np.array(np.meshgrid(*[[-1.0, 1.0]] * 4)).reshape(4, -1).T}
    assert {tuple(np.round(v, 9)) for v in V} == corners


# ---------------------------------------------------------------- facet budget (issue #11)
# example1(3): X*_3..X*_0 have 4, 6, 8, 8 facets


def test_exact_with_facet_budget_raises_typed_error_naming_step_and_facets():
    """method='exact' + budget_facets: the first set over it is a one-line typed error."""
    with pytest.raises(ProjectionBudgetError) as info:
        compute_tube(example1(3), method="exact", budget_facets=6)
    err = info.value
    msg = str(err)
    assert "\n" not in msg
    assert msg.startswith("X*_1 has 8 facets > budget_facets = 6; method='exact' does not "
                          "fall back"), msg
    assert "--tube-method auto" in msg
    assert (err.step, err.facets, err.budget_facets, err.budget) == (1, 8, 6, None)
    assert err.estimate is None and err.seconds >= 0.0
    back = pickle.loads(pickle.dumps(err))
    assert (str(back), back.step, back.facets, back.budget_facets) == (msg, 1, 8, 6)


def test_exact_facet_budget_on_the_terminal_set():
    """A terminal set over the facet budget stops exact at step N, before any step."""
    with pytest.raises(ProjectionBudgetError, match=r"^X\*_3 has 4 facets > budget_facets "
                       r"= 3") as info:
        compute_tube(example1(3), method="exact", budget_facets=3)
    assert (info.value.step, info.value.facets) == (3, 4)


def test_exact_facet_budget_met_changes_nothing():
    """A facet budget every set meets (8 = the largest): the same exact sets, bit for bit."""
    ref = compute_tube(example1(3))
    tube = compute_tube(example1(3), method="exact", budget_facets=8)
    assert tube.inner_from is None and tube.switch_reason == ""
    for S, R in zip(tube.sets, ref.sets, strict=True):
        assert np.array_equal(S.A, R.A) and np.array_equal(S.b, R.b)


def test_auto_switches_at_the_step_over_the_facet_budget(monkeypatch):
    """method='auto' + budget_facets: inner sets from the first step over it, reason says so."""
    calls = []
    monkeypatch.setattr(tube_mod, "_inner_module", lambda: _stand_in(calls))
    tube = compute_tube(example1(3), method="auto", budget_facets=6)
    assert [s.method for s in tube.stats] == ["inner", "inner", "exact", "exact"]
    assert tube.inner_from == 1 and calls[0] == ("step", 1)
    assert tube.switch_reason == "X*_1 has 8 facets > budget_facets = 6"


def test_facet_budget_checked_again_after_a_recomputation(monkeypatch):
    """A set recomputed after a failed certificate is held to the facet budget too."""
    ang = 2 * np.pi * np.arange(12) / 12
    twelve = Polytope(np.c_[np.cos(ang), np.sin(ang)], np.full(12, 3.0))  # 12 facets

    def recompute(self, k, Q, cert):
        return twelve, "vertices", cert
    monkeypatch.setattr(tube_mod._TubeRun, "_recompute", recompute)
    monkeypatch.setattr(_exact.ExactCertificate, "ok", property(lambda self: False))
    with pytest.raises(ProjectionBudgetError, match=r"^X\*_2 has 12 facets > budget_facets "
                       r"= 10") as info:
        compute_tube(example1(3), method="exact", budget_facets=10)
    assert (info.value.step, info.value.facets) == (2, 12)


# ------------------------------------------- estimates of the calls sized since session 5


def _no_call(what):
    def fail(*a, **k):
        raise AssertionError(f"{what} ran although its estimate was over the budget")
    return fail


def test_raw_halfspace_intersection_is_refused_before_qhull(expensive_qhull, monkeypatch):
    """The raw vertex count (qhull halfspace intersection) is sized in time first."""
    monkeypatch.setattr(proj, "HalfspaceIntersection", _no_call("the intersection"))
    box = Polytope.box(-np.ones(4), np.ones(4))
    with time_budget(5.0, clock=_Clock(0.0)), pytest.raises(ProjectionBudgetError) as info:
        proj._vertices_full_dim(np.asarray(box.A), np.asarray(box.b), DEFAULT_TOL)
    assert "a raw halfspace intersection of 8 rows in 4-D is estimated at" in str(info.value)
    assert info.value.estimate > 5.0
    assert proj.estimate_halfspace_seconds(8, 4) == pytest.approx(
        proj.estimate_qhull_seconds(8, 4))


def test_candidates_skip_both_intersections_when_over_budget(expensive_qhull, monkeypatch):
    """The repair's candidates: neither the exact nor the joggled intersection starts."""
    import scipy.spatial

    monkeypatch.setattr(proj, "HalfspaceIntersection", _no_call("the intersection"))
    monkeypatch.setattr(scipy.spatial, "HalfspaceIntersection", _no_call("the QJ one"))
    box = Polytope.box(-np.ones(3), np.ones(3))
    with time_budget(5.0, clock=_Clock(0.0)):
        Z = _exact._candidates(np.asarray(box.A), np.asarray(box.b), DEFAULT_TOL)
    assert Z.shape == (0, 3)
    # the repair then finds the 8 corners by its LPs (no time budget on the LPs here)
    V = _exact.repair_vertices(np.asarray(box.A), np.asarray(box.b), DEFAULT_TOL, start=Z)
    assert {tuple(np.round(v, 9)) for v in V} == set(
        itertools.product([-1.0, 1.0], repeat=3))


def _cut_cube():
    """The 3-cube with its corner (1, 1, 1) cut off by x + y + z <= 2.5 (10 vertices)."""
    A = np.vstack([np.eye(3), -np.eye(3), np.ones((1, 3)) / np.sqrt(3.0)])
    b = np.concatenate([np.ones(6), [2.5 / np.sqrt(3.0)]])
    return Polytope(A, b)


def test_cdd_fallback_is_sized_and_replaced_by_the_repair(monkeypatch):
    """An incomplete list (cut facet untouched): cdd is refused by its estimate, the repair
    completes the list instead."""
    S = _cut_cube()
    corners = [v for v in itertools.product([-1.0, 1.0], repeat=3) if sum(v) < 2.5]
    partial = np.array(corners)  # the 7 corners, none of the cut triangle's 3 vertices

    def fake_vertices(self, backend="auto", tol=None):
        if backend == "cdd":
            raise AssertionError("cdd ran although its estimate was over the budget")
        return partial
    monkeypatch.setattr(Polytope, "vertices", fake_vertices)
    monkeypatch.setattr(proj, "CDD_SECONDS_PER_VERTEX_ROW", 1e3)  # 7 x 7 x 1e3 s
    assert proj.estimate_cdd_seconds(7, 7) == pytest.approx(49e3)
    with time_budget(100.0, clock=_Clock(0.0)):
        V = _exact._vertices(S, DEFAULT_TOL, k=0)
    assert V.shape[0] == 10
    assert np.allclose(np.sort(V.sum(axis=1))[-3:], 2.5)


def _many_rows(m: int = 80):
    """m tangent planes of the unit sphere in 3-D (all irredundant), the LP path forced."""
    rng = np.random.default_rng(3)
    D = rng.normal(size=(m, 3))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    return D, np.ones(m)


def test_redundancy_lp_loop_is_refused_by_its_estimate(monkeypatch):
    """remove_redundant's LP loop: refused before its first LP by a planted per-LP cost."""
    from selftrig.sets import _redundancy

    monkeypatch.setattr(proj, "LP_SECONDS_MIN", 1e3)
    assert proj.estimate_lp_seconds(80, 80) == pytest.approx(8e4)
    A, b = _many_rows()
    with time_budget(100.0, clock=_Clock(0.0)), pytest.raises(
            ProjectionBudgetError, match=r"^the redundancy LPs of 80 rows in 3-D is "
                                         r"estimated at .*; so the loop was not started$"):
        _redundancy.remove_redundant(A, b, DEFAULT_TOL, method="lp")
    keep = _redundancy.remove_redundant(A, b, DEFAULT_TOL, method="lp")  # no budget: runs
    assert keep is not None and keep[0].shape[0] == 80


def test_redundancy_lp_loop_stops_between_lps_when_time_runs_out(monkeypatch):
    """The loop is checked every 64 LPs: a clock past the deadline stops it there."""
    from selftrig.sets import _redundancy

    A, b = _many_rows()
    clock = _Clock(0.0)
    guard = proj.guard_time

    def guard_then_late(*a, **k):  # the estimate passes; then the time runs out
        guard(*a, **k)
        clock.t = 1e5
    monkeypatch.setattr(proj, "guard_time", guard_then_late)
    with time_budget(1e4, clock=clock, cpu_clock=_Clock(0.0)), pytest.raises(
            ProjectionBudgetError, match=r"^the redundancy LPs of 80 rows in 3-D passed its "
                                         r"time budget \(10000 s, 1e\+05 s spent\)"):
        _redundancy.remove_redundant(A, b, DEFAULT_TOL, method="lp")
