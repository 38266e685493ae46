"""Small dense kernel of the multi-input path (2 <= nu <= 3) against HiGHS and brute force."""

import numpy as np
import pytest
from ctrl_instances import brute_hold, random_instance, random_point_in

from selftrig.control import INPUT_RULES, SelfTriggeredController, TriggerTables
from selftrig.control._smalllp import (
    HOLD_FEASIBLE,
    HOLD_INFEASIBLE,
    HOLD_UNSURE,
    chebyshev_point,
    farkas_margin,
    hold_search,
    qp_point,
)
from selftrig.control.precompute import SmallRows
from selftrig.control.solvers import lp_hold, milp_hold, small_hold
from selftrig.optim import Status, solve_lp


def _highs_feasible(A, b):
    res = solve_lp(np.zeros(A.shape[1]), A, b)
    assert res.status in (Status.OPTIMAL, Status.INFEASIBLE)
    return res.status is Status.OPTIMAL


def _random_lp(rng, nu, steps, rows_per_step, shift):
    """Box rows of u first, then random rows whose offsets shrink with the step (nested)."""
    box = np.vstack([np.eye(nu), -np.eye(nu)])
    A = [box]
    b = [np.ones(2 * nu)]
    for t in range(steps):
        a = rng.normal(size=(rows_per_step, nu))
        A.append(a)
        b.append(rng.uniform(0.0, 1.0, rows_per_step) - shift * t)
    A = np.vstack(A)
    ends = np.cumsum([2 * nu + rows_per_step] + [rows_per_step] * (steps - 1))
    step0 = np.concatenate([np.zeros(2 * nu, int)]
                           + [np.full(rows_per_step, t) for t in range(steps)])
    return A, np.concatenate(b), ends.astype(np.int64), step0.astype(np.int64)


def _run_kernel(A, b, ends, step0, u_ref=None):
    nu = A.shape[1]
    ref = np.zeros(nu) if u_ref is None else u_ref
    return hold_search(A, b, ends, step0, ref, u_bound=1.0,
                       row_scale=1.0 + np.abs(A).sum(axis=1))


def _highs_hold(A, b, ends):
    M = 0
    for t, e in enumerate(ends, start=1):
        if not _highs_feasible(A[:e], b[:e]):
            break
        M = t
    return M


@pytest.mark.parametrize("nu", [2, 3])
@pytest.mark.parametrize("shift", [0.02, 0.08, 0.3])
def test_kernel_hold_equals_highs_on_random_nested_lps(nu, shift):
    """hold_search's M equals the first HiGHS-infeasible prefix; points and certificates check."""
    rng = np.random.default_rng(100 + nu + int(100 * shift))
    seen = set()
    for _ in range(25):
        A, b, ends, step0 = _random_lp(rng, nu, steps=12, rows_per_step=6, shift=shift)
        res = _run_kernel(A, b, ends, step0, rng.normal(size=nu))
        assert res.status in (HOLD_FEASIBLE, HOLD_INFEASIBLE)
        assert _highs_hold(A, b, ends) == res.M
        seen.add(res.status)
        if res.M:
            e = int(ends[res.M - 1])
            assert np.min(b[:e] - A[:e] @ res.u) >= -1e-9
        if res.status == HOLD_INFEASIBLE:
            assert res.margin > 0 and np.all(res.y >= 0)
            assert int(step0[res.rows].max()) == res.M  # certificate inside step M + 1
            assert farkas_margin(A, b, res.rows, res.y, 1.0) == pytest.approx(res.margin)
    assert HOLD_INFEASIBLE in seen


@pytest.mark.parametrize("nu", [2, 3])
def test_kernel_point_is_the_projection(nu):
    """For a feasible prefix the kernel's point is the projection of u_ref (DAQP agrees)."""
    rng = np.random.default_rng(7 + nu)
    for _ in range(20):
        A, b, ends, step0 = _random_lp(rng, nu, steps=4, rows_per_step=5, shift=0.0)
        b = b + 0.5  # feasible
        ref = 3.0 * rng.normal(size=nu)
        res = _run_kernel(A, b, ends, step0, ref)
        assert res.status == HOLD_FEASIBLE
        q = qp_point(np.eye(nu), -ref, A, b)
        assert q is not None
        np.testing.assert_allclose(res.u, q, atol=1e-7)


def test_kernel_handles_duplicate_and_parallel_rows():
    """Repeated, parallel and zero-width rows (degenerate) give the HiGHS verdict or 'unsure'."""
    A0 = np.vstack([np.eye(2), -np.eye(2)])
    b0 = np.ones(4)
    # step 1: the line u1 + u2 = 0.5 as two opposite rows (a zero-width strip), repeated
    a = np.array([[1.0, 1.0], [-1.0, -1.0]]) / np.sqrt(2)
    rows = np.vstack([A0, a, a, a, [[1.0, 1.0]]])
    rhs = np.concatenate([b0, [0.5, -0.5] / np.sqrt(2), [0.5, -0.5] / np.sqrt(2),
                          [0.5, -0.5] / np.sqrt(2), [0.2]])
    ends = np.array([6, 10, 11], dtype=np.int64)
    step0 = np.array([0] * 6 + [1] * 4 + [2], dtype=np.int64)
    res = _run_kernel(rows, rhs, ends, step0, np.array([2.0, -3.0]))
    assert res.status in (HOLD_INFEASIBLE, HOLD_UNSURE)
    if res.status == HOLD_INFEASIBLE:
        assert res.M == 2 == _highs_hold(rows, rhs, ends)
    # an infeasible first step (U_k and a row cutting it off)
    rows2 = np.vstack([A0, [[1.0, 0.0]]])
    rhs2 = np.concatenate([b0, [-2.0]])
    res2 = _run_kernel(rows2, rhs2, np.array([5]), np.zeros(5, dtype=np.int64))
    assert res2.status == HOLD_INFEASIBLE and res2.M == 0 and res2.u is None


def test_gap_below_tolerance_is_feasible_and_a_clear_gap_is_certified():
    """A gap of 1e-15 is within the kernel's 1e-11 tolerance; a 1e-6 gap is certified empty."""
    A0 = np.vstack([np.eye(2), -np.eye(2)])
    rows = np.vstack([A0, [[1.0, 0.0], [-1.0, 0.0]]])
    rhs = np.concatenate([np.ones(4), [0.3, -0.3 - 1e-15]])
    ends, step0 = np.array([4, 6]), np.array([0] * 4 + [1] * 2)
    res = _run_kernel(rows, rhs, ends, step0)
    assert res.status == HOLD_FEASIBLE and res.M == 2
    assert np.min(rhs - rows @ res.u) >= -1e-11 * 3
    rhs[-1] = -0.3 - 1e-6
    res = _run_kernel(rows, rhs, ends, step0)
    assert res.status == HOLD_INFEASIBLE and res.M == 1 and res.margin > 1e-7


def test_iteration_cap_is_unsure():
    """Hitting the iteration cap reports 'unsure' (the caller then uses HiGHS)."""
    rng = np.random.default_rng(5)
    A, b, ends, step0 = _random_lp(rng, 2, steps=6, rows_per_step=6, shift=0.1)
    res = hold_search(A, b, ends, step0, np.array([5.0, 5.0]), u_bound=1.0,
                      row_scale=1.0 + np.abs(A).sum(axis=1), max_iter=1)
    assert res.status == HOLD_UNSURE


def test_controller_falls_back_to_highs_when_unsure(monkeypatch):
    """An 'unsure' kernel verdict gives the LP path's decision, flagged in Decision.info."""
    import selftrig.control.backends.small as st

    rng = np.random.default_rng(44)
    tube = random_instance(rng, nx=2, nu=2, N=4, disturbance="box")
    ctrl = SelfTriggeredController(tube)
    ref = SelfTriggeredController(tube, small_kernel=False)
    monkeypatch.setattr(st, "small_hold", lambda *a, **kw: (0, None, HOLD_UNSURE))
    x = random_point_in(rng, tube.sets[0])
    d, d_ref = ctrl.decide(0, x), ref.decide(0, x)
    assert d.info.get("small_kernel") == "unsure"
    assert d.hold == d_ref.hold
    np.testing.assert_allclose(d.u, d_ref.u)


def test_chebyshev_point_matches_the_inscribed_ball():
    """DAQP's Chebyshev centre of a box has the box's half-width as radius."""
    A = np.vstack([np.eye(2), -np.eye(2)])
    b = np.array([1.0, 0.5, 1.0, 0.5])
    c, r = chebyshev_point(A, b, radius_cap=1e6)
    assert r == pytest.approx(0.5, abs=1e-6)
    assert abs(c[1]) <= 1e-6 and np.all(A @ c <= b)
    assert chebyshev_point(A, np.array([1.0, -0.6, -1.2, 0.5]), radius_cap=1e6) is None


CASES = [(30, 2, 2, 5, "box"), (31, 3, 2, 4, "poly"), (32, 2, 3, 5, "box"),
         (35, 2, 3, 4, "zero"), (34, 2, 2, 6, "poly")]


@pytest.mark.parametrize(("seed", "nx", "nu", "N", "dist"), CASES)
def test_small_hold_equals_lp_milp_and_brute_force(seed, nx, nu, N, dist):
    """small_hold == lp_hold == exact-milp == brute force for nu = 2, 3."""
    rng = np.random.default_rng(seed)
    tube = random_instance(rng, nx=nx, nu=nu, N=N, disturbance=dist)
    tables = TriggerTables(tube.problem, tube.sets)
    holds = []
    for k in range(N):
        tab = tables.tables[k]
        sr = SmallRows.build(tab)
        for _ in range(3):
            x = random_point_in(rng, tube.sets[k])
            b = tab.rhs(x)
            M, u, status = small_hold(tab, sr, b)
            assert status != "unsure"
            M_lp, _ = lp_hold(tab, b)
            M_milp, _ = milp_hold(tab, b, tables.gamma(k, "exact"))
            assert M == M_lp == M_milp == brute_hold(tube, k, x), (k, M, M_lp, M_milp)
            if M:
                e = int(tab.ends[M - 1])
                assert np.min(b[:e] - tab.A_u[:e] @ u) >= -1e-9
            holds.append((M, N - k))
    assert any(0 < m < t for m, t in holds) or any(m == 0 for m, _ in holds)


@pytest.mark.parametrize(("seed", "nu"), [(40, 2), (41, 3)])
def test_controller_fast_path_equals_lp_path(seed, nu):
    """Decisions of the small kernel and of the HiGHS path: same hold, exact-feasible input."""
    rng = np.random.default_rng(seed)
    tube = random_instance(rng, nx=3, nu=nu, N=5, disturbance="box")
    K = 0.1 * rng.normal(size=(nu, 3))
    for rule in INPUT_RULES:
        fast = SelfTriggeredController(tube, input_rule=rule, reference_gain=K)
        slow = SelfTriggeredController(tube, input_rule=rule, reference_gain=K,
                                       small_kernel=False)
        milp = SelfTriggeredController(tube, solver="exact-milp", input_rule=rule,
                                       reference_gain=K)
        assert fast.small and not slow.small
        for k in range(5):
            for _ in range(3):
                x = random_point_in(rng, tube.sets[k])
                try:
                    d1 = fast.decide(k, x)
                except Exception as exc:  # the LP path must refuse the same states
                    with pytest.raises(type(exc)):
                        slow.decide(k, x)
                    continue
                d2, d3 = slow.decide(k, x), milp.decide(k, x)
                assert d1.hold == d2.hold == d3.hold
                A, b = fast.hold_conditions(k, x, d1.hold)
                assert np.all(b - A @ d1.u >= 0.0)
                assert d1.certificate.margin >= 0.0
                assert "small_kernel" not in d1.info
                if rule in ("least-cost", "closest-to-feedback"):  # unique QP optimum
                    np.testing.assert_allclose(d1.u, d2.u, atol=1e-5)
