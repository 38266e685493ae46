"""Tests of the exact tube: margin, vertex certificate, convergence reuse, dispatch (#11, #14)."""

from __future__ import annotations

import logging
import pickle
import time
from types import SimpleNamespace

import numpy as np
import pytest
from reach_helpers import EX1_A, EX1_B, EX1_U, EX1_W, EX1_X, EX1_X0, example1, example2

from selftrig.errors import InvalidInputError
from selftrig.reachability import (
    DEFAULT_MARGIN,
    StepStats,
    _exact,
    _step,
    compute_tube,
    minimal_horizon_tube,
)
from selftrig.reachability import tube as tube_mod
from selftrig.reachability._exact import CertificationError, ExactCertificate
from selftrig.sets import Polytope, ProjectionTooLargeError
from selftrig.systems import Problem
from selftrig.tolerance import DEFAULT_TOL


@pytest.fixture(scope="module")
def tube2():
    """Example 2 (runnable terminal 0.1) with the default margin and certificate."""
    return compute_tube(example2(0.1))


# ------------------------------------------------------------------ margin (task A)
def test_default_margin_is_recorded_and_tightens_every_robust_target(tube2):
    """Q[k] = (X*_{k+1} ⊖ W_k) with every minimal row tightened by ε (1 + |b|)."""
    assert DEFAULT_MARGIN == 1e-8 and tube2.margin == DEFAULT_MARGIN
    assert isinstance(tube2.margin, float)
    p = tube2.problem
    for k in range(p.N):
        raw = tube2.sets[k + 1].pontryagin_difference(p.W[k]).minimal()
        Q = tube2.Q[k]
        assert Q.n_constraints == raw.n_constraints
        for a, b in zip(raw.A, raw.b, strict=True):
            i = int(np.argmin(np.linalg.norm(Q.A - a, axis=1)))
            assert np.allclose(Q.A[i], a, atol=1e-12)
            assert Q.b[i] == pytest.approx(b - 1e-8 * (1 + abs(b)), abs=1e-13)
        Ut = tube2.input_set(k)
        assert np.allclose(Ut.b, p.U[k].b - 1e-8 * (1 + np.abs(p.U[k].b)), atol=1e-15)


def test_margin_zero_gives_the_larger_exact_sets(tube2):
    """margin=0 is the untightened tube: each set contains the margin tube's, by ~1e-8 only."""
    exact = compute_tube(example2(0.1), margin=0.0)
    assert exact.margin == 0.0
    for S0, S in zip(exact.sets, tube2.sets, strict=True):
        assert S.is_subset(S0)
        # the difference is of the order of the margin, not more
        d = S0.support(S0.A) - S.support(S0.A)
        assert np.all(d >= -1e-12) and np.all(d <= 1e-6)


def test_state_margin_keeps_the_old_call_spelling(tube2):
    """tube.margin is the float ε, and tube.margin(k, x) still returns the state margin."""
    c, r = tube2.sets[0].chebyshev_ball()
    assert tube2.margin(0, c) == pytest.approx(r, abs=1e-9)
    assert tube2.state_margin(0, c) == pytest.approx(r, abs=1e-9)
    back = pickle.loads(pickle.dumps(tube2))
    assert back.margin == tube2.margin and back.state_margin(0, c) == pytest.approx(r)


@pytest.mark.parametrize("bad", [-1e-9, float("nan"), 0.5, "x"])
def test_invalid_margin_is_refused(bad):
    """A negative, non-finite, huge or non-numeric margin raises InvalidInputError naming it."""
    with pytest.raises(InvalidInputError, match="`margin`"):
        compute_tube(example2(0.1), margin=bad)


def test_minimal_horizon_tube_records_the_margin():
    """The horizon search runs on the tightened problem and records ε."""
    tube = minimal_horizon_tube(EX1_A, EX1_B, U=EX1_U, W=EX1_W, X=EX1_X,
                                terminal=Polytope.box([-2, -2], [2, 2]), x0=EX1_X0)
    assert tube.margin == DEFAULT_MARGIN
    assert tube.state_margin(0, EX1_X0) >= 0.0


# ------------------------------------------------------------------ certificate (task C)
def test_every_exact_step_is_certified(tube2):
    """Each X*_k (k < N) has an ExactCertificate that holds; the slack is in StepStats."""
    assert tube2.certificates[-1] is None
    for k in range(tube2.N):
        cert = tube2.certificates[k]
        assert isinstance(cert, ExactCertificate) and cert.ok
        assert cert.vertices == tube2.sets[k].vertices().shape[0]
        assert tube2.stats[k].certified_slack == cert.worst_slack
        assert cert.threshold == DEFAULT_MARGIN / 4


def test_certify_false_records_no_certificate():
    """certify=False skips the check (and the cost)."""
    tube = compute_tube(example2(0.1), certify=False)
    assert all(c is None for c in tube.certificates)
    assert all(s.certified_slack is None for s in tube.stats)


def test_certificate_catches_an_enlarged_set(tube2):
    """A set grown by 1e-6 beyond X*_k fails its certificate; X*_k itself passes."""
    p = tube2.problem
    k = 2
    Q, Ut = tube2.Q[k], tube2.input_set(k)
    ok = _exact.certify_set(tube2.sets[k], Q, p.A[k], p.B[k], Ut, p.X[k], k=k,
                            margin=tube2.margin, tol=DEFAULT_TOL)
    assert ok.ok
    S = tube2.sets[k]
    big = Polytope(S.A, S.b + 1e-6)
    bad = _exact.certify_set(big, Q, p.A[k], p.B[k], Ut, None, k=k, margin=tube2.margin,
                             tol=DEFAULT_TOL)
    assert not bad.ok and bad.worst_slack < -1e-8


def _planted(monkeypatch, bad_methods, grow=1e-4):
    """Make predecessor_info return an enlarged set for the given projection methods."""
    real = _step.predecessor_info
    calls = []

    def fake(*args, **kwargs):
        info = real(*args, **kwargs)
        calls.append(info.method)
        if info.method in bad_methods:
            S = info.set
            info = _step.Predecessor(Polytope(S.A, S.b + grow), info.method, None,
                                     info.lifted_rows)
        return info

    monkeypatch.setattr(_step, "predecessor_info", fake)
    return calls


def test_planted_fault_is_recomputed_by_another_method(monkeypatch, caplog):
    """An enlarged Fourier-Motzkin result is caught and the step redone by another method."""
    ref = compute_tube(example2(0.1))
    calls = _planted(monkeypatch, {"fourier-motzkin"})
    with caplog.at_level(logging.WARNING, logger="selftrig.reachability"):
        tube = compute_tube(example2(0.1))
    assert "failed its certificate" in caplog.text
    assert "fourier-motzkin" in calls and len(calls) > ref.N
    for k in range(tube.N):
        assert tube.stats[k].projection != "fourier-motzkin"
        assert tube.certificates[k].ok
        assert tube.sets[k].is_equivalent(ref.sets[k])


def test_planted_fault_in_every_method_fails_loudly(monkeypatch):
    """When every exact method returns an enlarged set, CertificationError names the step."""
    _planted(monkeypatch, {"fourier-motzkin", "minkowski", "vertices", "adjacency"})
    with pytest.raises(CertificationError, match=r"X\*_9 failed its vertex certificate") as e:
        compute_tube(example2(0.1))
    assert e.value.step == 9 and e.value.slack < 0


# ------------------------------------------------------------------ convergence (task D)
def test_converged_stretch_reuses_the_same_object():
    """Example 1 converges: earlier sets are the same object, flagged reused, and correct."""
    tube = compute_tube(example1(12))
    ref = compute_tube(example1(12), certify=False)
    first = max(k for k in range(12) if tube.stats[k].reused)
    assert first < 11
    for k in range(first + 1):
        assert tube.sets[k] is tube.sets[first + 1]
        assert tube.stats[k].reused and tube.stats[k].seconds == 0.0
        assert tube.certificates[k] is tube.certificates[first + 1]
        assert tube.Q[k] is tube.Q[first + 1]
    for S, R in zip(tube.sets, ref.sets, strict=True):
        assert S.is_equivalent(R)


def test_long_horizon_is_fast_and_shares_sets():
    """N = 100,000 takes seconds and holds a handful of distinct set objects."""
    pb = example1(100_000)
    t0 = time.perf_counter()
    tube = compute_tube(pb)
    dt = time.perf_counter() - t0
    assert dt < 30.0
    assert len({id(S) for S in tube.sets}) < 12
    assert sum(s.reused for s in tube.stats) > 99_980


def test_time_varying_step_breaks_the_reuse():
    """A different U at one step stops the reuse there: that step is recomputed, exactly."""
    N, j = 14, 5
    base = example1(N)
    small_u = Polytope.box([-2.0], [2.0])
    U = tuple(small_u if k == j else base.U[k] for k in range(N))
    pb = Problem(A=base.A, B=base.B, U=U, W=base.W, X=base.X, x0=base.x0)
    tube = compute_tube(pb)
    assert not tube.stats[j].reused and not tube.stats[j - 1].reused
    # X*_j recomputed from scratch with its own data
    Q = _step.robust_target(tube.sets[j + 1], pb.W[j], k=j, tol=DEFAULT_TOL,
                            margin=tube.margin)
    S = _step.predecessor(Q, pb.A[j], pb.B[j], small_u, within=pb.X[j], tol=DEFAULT_TOL,
                          margin=tube.margin)
    assert tube.sets[j].is_equivalent(S)
    assert not tube.sets[j].is_equivalent(tube.sets[j + 1])


def test_same_step_data_compares_values_not_only_identity():
    """Equal arrays and equal H-forms count as the same data; a changed entry does not."""
    pb = example1(3)
    assert _exact.same_step_data(pb, 0, 1)
    A2 = pb.A[1].copy()
    A2[0, 1] += 1e-12
    other = Problem(A=(pb.A[0], A2, pb.A[2]), B=pb.B, U=pb.U, W=pb.W, X=pb.X)
    assert not _exact.same_step_data(other, 0, 1)


# ------------------------------------------------------------------ dispatch (task E)
def _stand_in(calls):
    """A stand-in for selftrig.reachability.inner_tube (returns the exact set, tagged)."""

    def box_in(P, k):
        return SimpleNamespace(set=P.minimal(), certificate=("cert", k), seconds=0.0)

    def inner_terminal(X_N, *, complexity, margin, tol=None, **kw):
        calls.append(("terminal", complexity, margin))
        return box_in(X_N, "N")

    def inner_step(target, A, B, U, W, X, *, k, complexity, margin, tol=None, **kw):
        calls.append(("step", k, complexity, margin))
        S = _step.predecessor(_step.robust_target(target, W, k=k, tol=DEFAULT_TOL,
                                                  margin=margin), A, B, U, within=X,
                              tol=DEFAULT_TOL, margin=margin)
        return box_in(S, k)

    return SimpleNamespace(inner_terminal=inner_terminal, inner_step=inner_step,
                           default_complexity=lambda n: 2 * n)


def test_method_inner_builds_every_step_with_the_inner_method(monkeypatch):
    """method='inner': inner_terminal then inner_step for k = N-1..0, metadata says so."""
    calls = []
    monkeypatch.setattr(tube_mod, "_inner_module", lambda: _stand_in(calls))
    tube = compute_tube(example1(6), method="inner", complexity=7)
    assert tube.method == "inner"
    assert calls[0] == ("terminal", 7, DEFAULT_MARGIN)
    assert [c[1] for c in calls[1:]] == list(range(5, -1, -1))
    assert all(s.method == "inner" for s in tube.stats)
    assert tube.certificates[3] == ("cert", 3)


def test_method_auto_switches_at_the_facet_budget(monkeypatch, caplog):
    """method='auto': exact while within budget_facets, inner from the first step over it."""
    calls = []
    monkeypatch.setattr(tube_mod, "_inner_module", lambda: _stand_in(calls))
    exact = compute_tube(example2(0.1))
    over = max(k for k in range(10) if exact.stats[k].facets > 6)
    with caplog.at_level(logging.WARNING, logger="selftrig.reachability"):
        tube = compute_tube(example2(0.1), method="auto", budget_facets=6)
    assert "switching to inner sets" in caplog.text
    methods = [s.method for s in tube.stats]
    assert methods[over + 1:] == ["exact"] * (10 - over)
    assert methods[:over + 1] == ["inner"] * (over + 1)
    assert calls[0] == ("step", over, 4, DEFAULT_MARGIN)  # target: the last exact set
    assert tube.sets[over + 1] is not None and tube.sets[over + 1].is_equivalent(
        exact.sets[over + 1])


def test_method_auto_within_budget_is_exact():
    """method='auto' with a generous budget gives the exact tube."""
    tube = compute_tube(example2(0.1), method="auto", budget_facets=1000, budget_seconds=60)
    assert tube.method == "auto" and all(s.method == "exact" for s in tube.stats)


def test_progress_callback_and_info_logging(caplog):
    """A callable progress gets one StepStats per step; INFO lines name facets and method."""
    seen = []
    with caplog.at_level(logging.INFO, logger="selftrig.reachability"):
        compute_tube(example2(0.1), progress=seen.append)
    assert [s.k for s in seen] == list(range(10, -1, -1))
    assert all(isinstance(s, StepStats) for s in seen)
    assert "X*_0:" in caplog.text and "facets" in caplog.text and "exact" in caplog.text


def test_geometric_growth_warns(caplog):
    """Facet counts growing x3+ for 3 steps produce one warning with the advice."""
    run = tube_mod._TubeRun(example2(0.1), method="exact", complexity=None,
                            budget_seconds=None, budget_facets=None, eps=0.0,
                            tol=DEFAULT_TOL, cells=None, progress=False, certify=False)
    f = {10: 4, 9: 13, 8: 40, 7: 130, 6: 400}
    with caplog.at_level(logging.WARNING, logger="selftrig.reachability"):
        for k in (10, 9, 8, 7, 6):
            run.stats[k] = StepStats(k, f[k], 0.0)
            if k < 10:
                run._growth(k)
    assert caplog.text.count("grow geometrically") == 1
    assert "--tube-method auto" in caplog.text


def test_projection_too_large_gives_actionable_advice(monkeypatch):
    """ProjectionTooLargeError from an exact step says how to switch to method 'auto'."""
    def boom(*a, **k):
        raise ProjectionTooLargeError("Fourier-Motzkin elimination of x_2 exceeds the row "
                                      "limit", rows=3, limit=2)
    monkeypatch.setattr(_step, "predecessor_info", boom)
    with pytest.raises(ProjectionTooLargeError) as e:
        compute_tube(example2(0.1))
    msg = str(e.value)
    assert msg.startswith("X*_9:") and '[tube] method = "auto"' in msg
    assert "--tube-method auto" in msg and "budget_facets" in msg


@pytest.mark.parametrize("kw, name", [({"method": "fast"}, "`method`"),
                                      ({"budget_facets": 0}, "`budget_facets`"),
                                      ({"budget_seconds": -1.0}, "`budget_seconds`"),
                                      ({"complexity": 1.5}, "`complexity`"),
                                      ({"progress": 3}, "`progress`")])
def test_invalid_options_are_refused(kw, name):
    """Each bad keyword raises InvalidInputError naming the argument."""
    with pytest.raises(InvalidInputError, match=name):
        compute_tube(example2(0.1), **kw)


def test_method_auto_switches_at_the_time_budget(monkeypatch):
    """A step over budget_seconds is discarded and every earlier step is inner."""
    calls = []
    monkeypatch.setattr(tube_mod, "_inner_module", lambda: _stand_in(calls))
    tube = compute_tube(example2(0.1), method="auto", budget_seconds=1e-9)
    assert tube.stats[10].method == "exact"
    assert all(tube.stats[k].method == "inner" for k in range(10))
    assert calls[0][:2] == ("step", 9)
