"""Solver state must not leak between solves of one thread's HiGHS session (issue #14.2).

HiGHS 1.16 leaves ``primal_feasibility_tolerance`` at the MIP's 1e-6 after a branch and
bound; every solve must set every option it relies on.
"""

from __future__ import annotations

import threading

import numpy as np

from selftrig.optim import Status, solve_lp, solve_milp, solve_qp
from selftrig.optim._highs import PRIMAL_FEASIBILITY_TOLERANCE, session


def _in_fresh_thread(fn):
    """Run fn() in a new thread (a new per-thread session) and return its result."""
    out, err = [], []

    def work():
        try:
            out.append(fn())
        except BaseException as exc:
            err.append(exc)

    t = threading.Thread(target=work)
    t.start()
    t.join()
    if err:
        raise err[0]
    return out[0]


def _milp():
    return solve_milp(np.ones(2), -np.eye(2), -0.5 * np.ones(2),
                      bounds=(np.zeros(2), 3 * np.ones(2)), integrality=[1, 1])


def _infeasible_by_5e7():
    """x <= 0 and x >= 5e-7: infeasible by 5e-7 (feasible only within a 1e-6 tolerance)."""
    return solve_lp(np.zeros(1), np.array([[1.0], [-1.0]]), np.array([0.0, -5e-7]))


def test_lp_after_milp_runs_with_the_lp_tolerance():
    """After a MILP, the next LP of the thread sees primal_feasibility_tolerance = 1e-7."""

    def run():
        assert _milp().status is Status.OPTIMAL
        res = _infeasible_by_5e7()
        tol = session().highs.getOptionValue("primal_feasibility_tolerance")[1]
        return res.status, tol

    status, tol = _in_fresh_thread(run)
    assert tol == PRIMAL_FEASIBILITY_TOLERANCE
    assert status is Status.INFEASIBLE
    assert _in_fresh_thread(lambda: _infeasible_by_5e7().status) is Status.INFEASIBLE


def _random_lps(seed, count=12):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        n = int(rng.integers(2, 4))
        A = rng.normal(size=(3 * n, n))
        b = rng.uniform(0.5, 1.5, 3 * n)
        out.append((rng.normal(size=n), A, b))
    return out


def test_interleaved_milp_qp_lp_give_identical_results():
    """LPs interleaved with MILPs and QPs return bit-identical points to LPs run alone."""
    lps = _random_lps(3)

    def alone():
        return [(solve_lp(c, A, b, bounds=(-5.0, 5.0)).x.tobytes(), _infeasible_by_5e7().status)
                for c, A, b in lps]

    def interleaved():
        out = []
        for c, A, b in lps:
            assert _milp().status is Status.OPTIMAL
            n = c.size
            assert solve_qp(np.eye(n), c, A, b).status is Status.OPTIMAL
            out.append((solve_lp(c, A, b, bounds=(-5.0, 5.0)).x.tobytes(),
                        _infeasible_by_5e7().status))
        return out

    assert _in_fresh_thread(alone) == _in_fresh_thread(interleaved)
