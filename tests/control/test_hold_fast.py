"""The fused hold kernel ``hold_search_fast`` against the plain specification.

Relaxed equivalence (issue #11): the same status and hold as ``hold_search_reference``, the
point within 1e-9, and every answer valid on the original rows by an independent check
(the point's slack, the certificate's Farkas margin in exact rational arithmetic, and
scipy's LP for the hold on a sample); planted faults must be caught by that check or by
the kernel's own answer check.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from ctrl_instances import nested_hold_table
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import linprog

import selftrig.control._smalllp as sl
from selftrig.control._smalllp import (
    HOLD_FEASIBLE,
    HOLD_INFEASIBLE,
    HOLD_UNSURE,
    HoldInput,
    HoldResult,
    hold_search_fast,
    hold_search_reference,
)
from selftrig.control.numerics import SMALL_KERNEL_VIOL


def _inp(A, b, ends, step0, ref, **kw):
    return HoldInput(A, b, ends, step0, ref, 1.0, 1.0 + np.abs(A).sum(axis=1), **kw)


def _plain(inp: HoldInput) -> HoldResult:
    return hold_search_reference(inp.A, inp.b, inp.ends, inp.step_of_row, inp.u_ref,
                                 u_bound=inp.u_bound, row_scale=inp.row_scale,
                                 max_iter=inp.max_iter)


def _exact_farkas(A, b, rows, y) -> bool:
    """True if ``y >= 0`` on ``rows`` proves ``{u : A u <= b, ||u||_inf <= 1}`` empty
    (in exact rational arithmetic: ``y'b < -||y'A||_1``)."""
    if np.any(y < 0) or not np.any(y > 0):
        return False
    yf = [Fraction(float(v)) for v in y]
    res = [sum((yf[i] * Fraction(float(A[r, c])) for i, r in enumerate(rows)), Fraction(0))
           for c in range(A.shape[1])]
    yb = sum((yf[i] * Fraction(float(b[r])) for i, r in enumerate(rows)), Fraction(0))
    return yb < -sum(abs(v) for v in res)


def _valid(A, b, ends, res: HoldResult) -> bool:
    """The independent check of an answer on the rows (A, b) (not the kernel's own code).

    FEASIBLE / INFEASIBLE: the point violates no row of its M steps by more than the
    kernel's tolerance; INFEASIBLE: the certificate's rows lie in the first M + 1 steps
    and prove them empty (the box rows bound u by 1). UNSURE is always valid (no claim).
    """
    if res.status == HOLD_UNSURE:
        return True
    T = ends.size
    if res.status == HOLD_FEASIBLE and res.M != T:
        return False
    if res.M:
        e = int(ends[res.M - 1])
        if res.u is None:
            return False
        scale = 1.0 + np.abs(A[:e]).sum(axis=1) + np.abs(b[:e])
        if np.any(b[:e] - A[:e] @ res.u < -SMALL_KERNEL_VIOL * scale):
            return False
    if res.status == HOLD_INFEASIBLE:
        if res.M >= T or res.rows is None or res.y is None:
            return False
        if np.any(res.rows >= ends[res.M]):
            return False
        return _exact_farkas(A, b, res.rows, res.y)
    return True


def _lp_hold(A, b, ends) -> int:
    """The largest hold by scipy's LP (HiGHS through linprog, another code path)."""
    M = 0
    for t, e in enumerate(ends, start=1):
        lp = linprog(np.zeros(A.shape[1]), A_ub=A[:e], b_ub=b[:e], bounds=(None, None),
                     method="highs")
        if lp.status != 0:
            break
        M = t
    return M


def _agree(fast: HoldResult, ref: HoldResult) -> None:
    """Same status and hold; points within 1e-9 (both present or both absent)."""
    assert (fast.status, fast.M) == (ref.status, ref.M)
    assert (fast.u is None) == (ref.u is None)
    if fast.u is not None and ref.u is not None:
        assert np.abs(fast.u - ref.u).max() <= 1e-9


@pytest.mark.parametrize("nu", [2, 3])
@pytest.mark.parametrize("parallel", [False, True])
def test_fast_agrees_with_reference_on_random_nested_lps(nu, parallel):
    """Same status and hold, point within 1e-9, answers valid; HiGHS's hold on a sample."""
    rng = np.random.default_rng(900 + 10 * nu + parallel)
    statuses = set()
    for trial in range(80):
        A, b, ends, step0 = nested_hold_table(rng, nu, steps=15, per_step=6,
                                              shift=(0.02, 0.08, 0.3, -0.05)[trial % 4],
                                              parallel=parallel)
        ref = rng.normal(size=nu) * (0.0 if trial % 5 == 0 else 2.0)
        inp = _inp(A, b, ends, step0, ref)
        fast, plain = hold_search_fast(inp), _plain(inp)
        if plain.status != HOLD_UNSURE:
            _agree(fast, plain)
        assert _valid(A, b, ends, fast)
        statuses.add(fast.status)
        if trial % 8 == 0 and fast.status != HOLD_UNSURE:
            assert _lp_hold(A, b, ends) == fast.M
    assert {HOLD_FEASIBLE, HOLD_INFEASIBLE} <= statuses


@given(seed=st.integers(0, 2**32 - 1), nu=st.sampled_from([2, 3]),
       steps=st.integers(1, 12), per_step=st.integers(1, 8),
       shift=st.floats(0.0, 0.4), parallel=st.booleans())
def test_fast_agrees_with_reference_hypothesis(seed, nu, steps, per_step, shift, parallel):
    """Any random nested table: the fast kernel agrees with the reference and is valid."""
    rng = np.random.default_rng(seed)
    A, b, ends, step0 = nested_hold_table(rng, nu, steps, per_step, shift, parallel)
    inp = _inp(A, b, ends, step0, rng.normal(size=nu))
    fast, plain = hold_search_fast(inp), _plain(inp)
    assert _valid(A, b, ends, fast)
    if plain.status != HOLD_UNSURE and fast.status != HOLD_UNSURE:
        _agree(fast, plain)


def test_edge_cases_thin_slab_degenerate_rows_and_infeasible_first_step():
    """Thin slab, zero rows, duplicate rows, an empty first step, the whole horizon."""
    box = np.vstack([np.eye(3), -np.eye(3)])
    slab = np.array([[1.0, 1.0, 0.0], [-1.0, -1.0 + 1e-9, 0.0]])  # width ~1e-9
    cases = {
        "thin slab": (np.vstack([box, slab, [[0.0, 0.0, 1.0]]]),
                      np.concatenate([np.ones(6), [0.3, -0.3 + 1e-10, 0.1]])),
        "zero rows, b >= 0": (np.vstack([box, np.zeros((2, 3)), [[1.0, 0.0, 0.0]]]),
                              np.concatenate([np.ones(6), [0.0, 1.0, 0.5]])),
        "zero row, b < 0": (np.vstack([box, np.zeros((1, 3)), [[1.0, 0.0, 0.0]]]),
                            np.concatenate([np.ones(6), [-1e-3, 0.5]])),
        "duplicate rows": (np.vstack([box, [[1.0, 2.0, 0.0]] * 3]),
                           np.concatenate([np.ones(6), [0.1, 0.1, 0.1]])),
        "empty first step": (np.vstack([box, [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]]),
                             np.concatenate([np.ones(6), [-0.5, -0.5]])),
    }
    for name, (A, b) in cases.items():
        ends = np.array([6 + (A.shape[0] - 6) // 2, A.shape[0]], dtype=np.int64)
        if name == "empty first step":
            ends = np.array([A.shape[0]], dtype=np.int64)
        step0 = np.searchsorted(ends, np.arange(A.shape[0]), side="right").astype(np.int64)
        inp = _inp(A, b, ends, step0, np.array([0.9, -0.8, 0.7]))
        fast, plain = hold_search_fast(inp), _plain(inp)
        assert _valid(A, b, ends, fast), name
        if plain.status != HOLD_UNSURE and fast.status != HOLD_UNSURE:
            _agree(fast, plain)
        if name == "empty first step":
            assert fast.status == HOLD_INFEASIBLE and fast.M == 0 and fast.u is None
        if name == "zero row, b < 0":
            assert fast.M == 0 or fast.status == HOLD_UNSURE


def test_unsure_on_nan_reference_and_iteration_cap():
    """A NaN reference or a cap of one change: UNSURE (the caller falls back), no claim."""
    rng = np.random.default_rng(5)
    A, b, ends, step0 = nested_hold_table(rng, 3, steps=8, per_step=6, shift=0.2, parallel=False)
    assert hold_search_fast(_inp(A, b, ends, step0, np.full(3, np.nan))).status == HOLD_UNSURE
    res = hold_search_fast(_inp(A, b, ends, step0, np.array([5.0, -5.0, 5.0]), max_iter=1))
    assert res.status == HOLD_UNSURE


def test_planted_fault_dropped_row_is_caught():
    """Dropping a certificate row changes the answer; the independent check rejects it."""
    rng = np.random.default_rng(11)
    caught = 0
    for _ in range(60):
        A, b, ends, step0 = nested_hold_table(rng, 3, steps=10, per_step=6, shift=0.1,
                                              parallel=False)
        inp = _inp(A, b, ends, step0, rng.normal(size=3))
        good = hold_search_fast(inp)
        if good.status != HOLD_INFEASIBLE:
            continue
        assert _valid(A, b, ends, good)
        drop = int(good.rows[0])
        keep = np.arange(A.shape[0]) != drop
        ends_d = ends - (ends > drop)
        bad = hold_search_fast(_inp(A[keep], b[keep], ends_d, step0[keep], inp.u_ref))
        # read back on the original rows (indices shifted past the dropped row)
        if bad.rows is not None:
            bad = HoldResult(bad.M, bad.u, bad.status, bad.margin,
                             bad.rows + (bad.rows >= drop), bad.y, bad.iterations)
        if (bad.status, bad.M) != (good.status, good.M) or not np.allclose(
                bad.u if bad.u is not None else 0.0, good.u if good.u is not None else 0.0,
                atol=1e-9):
            assert not _valid(A, b, ends, bad)
            caught += 1
    assert caught >= 10


def test_kernel_answer_check_catches_a_corrupted_point(monkeypatch):
    """A fault planted in the pass (the point moved off the rows) ends UNSURE, never wrong."""
    rng = np.random.default_rng(12)
    real = sl._checked

    def corrupt(inp, inv, M, u, it, **kw):
        if u is not None:
            u = tuple(c + 0.05 for c in u)
        return real(inp, inv, M, u, it, **kw)

    monkeypatch.setattr(sl, "_checked", corrupt)
    unsure = 0
    for _ in range(30):
        A, b, ends, step0 = nested_hold_table(rng, 3, steps=10, per_step=6, shift=0.1,
                                              parallel=False)
        res = hold_search_fast(_inp(A, b, ends, step0, rng.normal(size=3)))
        assert _valid(A, b, ends, res)
        unsure += res.status == HOLD_UNSURE
    assert unsure >= 10


def test_weak_certificate_is_unsure(monkeypatch):
    """A certificate whose verified margin is too small is not trusted (UNSURE)."""
    rng = np.random.default_rng(13)
    monkeypatch.setattr(sl, "farkas_margin", lambda *a, **k: -math.inf)
    seen = 0
    for _ in range(30):
        A, b, ends, step0 = nested_hold_table(rng, 2, steps=10, per_step=6, shift=0.2,
                                              parallel=False)
        res = hold_search_fast(_inp(A, b, ends, step0, rng.normal(size=2)))
        assert res.status != HOLD_INFEASIBLE
        seen += res.status == HOLD_UNSURE
    assert seen > 0


def _decide_all(ctrl, states):
    from selftrig.errors import InfeasibleProblemError

    out = []
    for k, x in states:
        try:
            out.append(ctrl.decide(k, x))
        except InfeasibleProblemError:
            out.append(None)
    return out


def _controller_pair(tube, rule):
    from selftrig.control import SelfTriggeredController
    from selftrig.control.backends import SmallHold

    new = SelfTriggeredController(tube, solver="exact", input_rule=rule)
    old = SelfTriggeredController(tube, solver="exact", input_rule=rule)
    assert isinstance(new.backend, SmallHold) and new.backend.fast
    old.backend = SmallHold(old.backend.K, fast=False)
    return new, old


def _assert_decisions_agree(new, old, states):
    """Same hold, next sample, info keys and binding row; inputs within 1e-9; feasible."""
    decided = 0
    for (k, x), dn, do in zip(states, _decide_all(new, states), _decide_all(old, states),
                              strict=True):
        assert (dn is None) == (do is None)
        if dn is None:
            continue
        decided += 1
        assert (dn.hold, dn.next_sample) == (do.hold, do.next_sample)
        assert dn.info.keys() == do.info.keys()
        assert np.abs(dn.u - do.u).max() <= 1e-9
        c1, c2 = dn.certificate, do.certificate
        assert (c1.binding_step, c1.binding_kind, c1.limiting_step) == \
            (c2.binding_step, c2.binding_kind, c2.limiting_step)
        A, b = new.hold_conditions(k, x, dn.hold)
        allow = new.tables.tables[k].allowance(A.shape[0])
        assert np.all(b - A @ dn.u >= -allow)  # independent of the controller's own test
    assert decided >= len(states) // 2


@pytest.mark.parametrize("rule", ["least-cost", "closest-to-feedback", "solver"])
def test_decide_fast_agrees_on_a_three_input_system(rule):
    """A random time-varying 3-input system: the fused kernel's decisions agree."""
    from ctrl_instances import random_instance, random_point_in

    rng = np.random.default_rng(41)
    tube = random_instance(rng, nx=3, nu=3, N=6, disturbance="poly")
    new, old = _controller_pair(tube, rule)
    states = [(k, random_point_in(rng, tube.sets[k])) for k in range(6) for _ in range(6)]
    _assert_decisions_agree(new, old, states)


def test_decide_fast_agrees_on_example3():
    """Example 3 (2 inputs, N = 140, exact tube): the fused kernel's decisions agree."""
    from ctrl_instances import random_point_in

    from selftrig import scenarios

    tube = scenarios.build_problem(scenarios.load("example3")).target_tube()
    rng = np.random.default_rng(42)
    for rule in ("least-cost", "solver"):
        new, old = _controller_pair(tube, rule)
        states = [(k, random_point_in(rng, tube.sets[k])) for k in (0, 30, 70, 110, 139)
                  for _ in range(3)]
        _assert_decisions_agree(new, old, states)
