"""The tube's time budget across single qhull calls (issue #11): estimate, refuse, fall back.

No test here measures time: the clocks are fakes, or the per-facet cost is planted so large
that every guarded qhull call is over any budget, so the verdicts are deterministic.
"""

from __future__ import annotations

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
