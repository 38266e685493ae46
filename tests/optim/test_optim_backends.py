"""Backend parity: the same LP/MILP cases through highspy and scipy, plus QP checks."""

from __future__ import annotations

import numpy as np
import pytest

from selftrig.optim import Status, solve_lp, solve_milp, solve_qp

# The square [-1, 1]^2 cut by x + y <= 1.5; min/max values are known in closed form.
A_SQ = np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1], [1, 1]])
B_SQ = np.array([1.0, 1, 1, 1, 1.5])


def _feasible(x, A_ub=None, b_ub=None, A_eq=None, b_eq=None, tol=1e-7):
    ok = True
    if A_ub is not None:
        ok &= bool(np.all(np.asarray(A_ub) @ x <= np.asarray(b_ub) + tol))
    if A_eq is not None:
        ok &= bool(np.allclose(np.asarray(A_eq) @ x, b_eq, atol=tol))
    return ok


def _market_split(seed: int = 3, m: int = 4, n: int = 40):
    # Cornuejols-Dawande market split: equality knapsacks that branch and bound
    # needs far more than a millisecond for.
    rng = np.random.default_rng(seed)
    A = rng.integers(0, 100, size=(m, n)).astype(float)
    b = np.floor(A.sum(axis=1) / 2)
    c = rng.integers(1, 10, size=n).astype(float)
    return c, A, b


class CommonCases:
    """LP and MILP cases every backend must answer alike (by value and feasibility)."""

    backend: str

    def test_bounded_lp(self):
        """min x + y over the cut square is -2 at a feasible point."""
        res = solve_lp([1.0, 1.0], A_SQ, B_SQ, backend=self.backend)
        assert res.status is Status.OPTIMAL
        assert res.fun == pytest.approx(-2.0, abs=1e-9)
        assert _feasible(res.x, A_SQ, B_SQ)

    def test_degenerate_direction(self):
        """max x + y touches the cut facet (non-unique argmin; only the value is compared)."""
        res = solve_lp([-1.0, -1.0], A_SQ, B_SQ, backend=self.backend)
        assert res.status is Status.OPTIMAL
        assert -res.fun == pytest.approx(1.5, abs=1e-9)
        assert res.x[0] + res.x[1] == pytest.approx(1.5, abs=1e-7)

    def test_equality_and_bounds(self):
        """Equality row and variable bounds are honoured."""
        res = solve_lp([1.0, 2.0, 0.0], A_eq=[[1.0, 1.0, 1.0]], b_eq=[1.0],
                       bounds=(0.0, np.inf), backend=self.backend)
        assert res.status is Status.OPTIMAL
        assert res.fun == pytest.approx(0.0, abs=1e-9)
        assert _feasible(res.x, A_eq=[[1.0, 1.0, 1.0]], b_eq=[1.0])
        assert np.all(res.x >= -1e-9)

    def test_unbounded(self):
        """A free direction of decrease is UNBOUNDED, without x."""
        res = solve_lp([-1.0, 0.0], [[0.0, 1.0]], [1.0], backend=self.backend)
        assert res.status is Status.UNBOUNDED
        assert res.x is None and np.isnan(res.fun)

    def test_infeasible(self):
        """x <= -1 and -x <= -1 is INFEASIBLE."""
        res = solve_lp([1.0, 0.0], [[1.0, 0], [-1.0, 0]], [-1.0, -1.0], backend=self.backend)
        assert res.status is Status.INFEASIBLE
        with pytest.raises(Exception, match="infeasible"):
            res.require_optimal("toy LP")

    def test_crossed_bounds_infeasible(self):
        """lower > upper is an infeasible problem, not an input error."""
        res = solve_lp([1.0], bounds=([1.0], [0.0]), backend=self.backend)
        assert res.status is Status.INFEASIBLE

    def test_random_lps_agree_with_other_backend(self):
        """Random bounded LPs: value equals the other backend's, x feasible."""
        other = "scipy" if self.backend == "highspy" else "highspy"
        rng = np.random.default_rng(11)
        for _ in range(10):
            n, m = 3, 12
            A = rng.normal(size=(m, n))
            b = rng.uniform(0.5, 2.0, size=m)
            c = rng.normal(size=n)
            mine = solve_lp(c, A, b, bounds=(-5.0, 5.0), backend=self.backend)
            ref = solve_lp(c, A, b, bounds=(-5.0, 5.0), backend=other)
            assert mine.status is ref.status is Status.OPTIMAL
            assert mine.fun == pytest.approx(ref.fun, abs=1e-7)
            assert _feasible(mine.x, A, b)
            assert np.all(np.abs(mine.x) <= 5.0 + 1e-9)

    def test_milp_optimum(self):
        """A small knapsack: integer optimum differs from the LP relaxation."""
        c = -np.array([5.0, 4.0, 3.0])
        A, b = [[2.0, 3.0, 1.0]], [5.0]
        res = solve_milp(c, A, b, bounds=(0.0, 1.0), integrality=[1, 1, 1],
                         backend=self.backend)
        assert res.status is Status.OPTIMAL
        assert res.fun == pytest.approx(-9.0, abs=1e-9)
        assert np.allclose(res.x, np.round(res.x))
        lp = solve_lp(c, A, b, bounds=(0.0, 1.0), backend=self.backend)
        assert lp.fun < res.fun - 0.5

    def test_milp_integer_infeasible(self):
        """2y = 1 with y integer is INFEASIBLE although the relaxation is feasible."""
        res = solve_milp([0.0, 1.0], A_eq=[[0.0, 2.0]], b_eq=[1.0], bounds=(-10.0, 10.0),
                         integrality=[0, 1], backend=self.backend)
        assert res.status is Status.INFEASIBLE

    def test_milp_unbounded_or_infeasible_is_decided_unbounded(self):
        """HiGHS's 'unbounded or infeasible' on an unbounded MILP ends as UNBOUNDED."""
        res = solve_milp([-1.0, 0.0], [[0.0, 1.0]], [1.0], integrality=[1, 1],
                         backend=self.backend)
        assert res.status is Status.UNBOUNDED
        assert "feasibility re-solve" in res.message  # the disambiguation path ran

    def test_milp_unbounded_relaxation_but_integer_infeasible(self):
        """Unbounded relaxation plus integer infeasibility must be INFEASIBLE, not UNBOUNDED."""
        res = solve_milp([-1.0, 0.0], A_eq=[[0.0, 2.0]], b_eq=[1.0], integrality=[1, 1],
                         backend=self.backend)
        assert res.status is Status.INFEASIBLE

    def test_milp_time_limit_is_limit(self):
        """A market-split MILP stopped by a tiny time limit is LIMIT with no x."""
        c, A, b = _market_split()
        res = solve_milp(c, A_eq=A, b_eq=b, bounds=(0.0, 1.0), integrality=np.ones(c.size),
                         time_limit=0.01, backend=self.backend)
        assert res.status is Status.LIMIT
        assert res.x is None and np.isnan(res.fun)

    def test_time_limit_does_not_leak(self):
        """After a time-limited MILP the next LP is solved normally."""
        c, A, b = _market_split()
        solve_milp(c, A_eq=A, b_eq=b, bounds=(0.0, 1.0), integrality=np.ones(c.size),
                   time_limit=0.01, backend=self.backend)
        res = solve_lp([1.0, 1.0], A_SQ, B_SQ, backend=self.backend)
        assert res.status is Status.OPTIMAL

    def test_huge_coefficient_is_numerical_error(self):
        """A coefficient HiGHS refuses (1e16) is NUMERICAL_ERROR, never INFEASIBLE."""
        res = solve_lp([1.0, 1.0], [[1e16, 1.0]], [1.0], backend=self.backend)
        assert res.status is Status.NUMERICAL_ERROR


class TestHighspy(CommonCases):
    """Common cases through the direct highspy adapter."""

    backend = "highspy"


class TestScipy(CommonCases):
    """Common cases through scipy.optimize.milp."""

    backend = "scipy"


class TestQP:
    """QPs (highspy only) against closed forms."""

    def test_equality_constrained_kkt(self):
        """min 1/2 x'Hx + c'x s.t. Ex = f equals the KKT solution."""
        rng = np.random.default_rng(5)
        n, p = 5, 2
        M = rng.normal(size=(n, n))
        H = M @ M.T + n * np.eye(n)
        c = rng.normal(size=n)
        E = rng.normal(size=(p, n))
        f = rng.normal(size=p)
        K = np.block([[H, E.T], [E, np.zeros((p, p))]])
        sol = np.linalg.solve(K, np.concatenate([-c, f]))
        x_star = sol[:n]
        res = solve_qp(H, c, A_eq=E, b_eq=f)
        assert res.status is Status.OPTIMAL
        assert np.allclose(res.x, x_star, atol=1e-6)
        assert res.fun == pytest.approx(0.5 * x_star @ H @ x_star + c @ x_star, abs=1e-7)

    def test_active_bound(self):
        """min 1/2|x|^2 - 3 x_0 with x_0 <= 1: the bound is active, x = (1, 0)."""
        res = solve_qp(np.eye(2), [-3.0, 0.0], bounds=([-np.inf, -np.inf], [1.0, np.inf]))
        assert res.status is Status.OPTIMAL
        assert np.allclose(res.x, [1.0, 0.0], atol=1e-7)
        assert res.fun == pytest.approx(0.5 - 3.0, abs=1e-9)

    def test_asymmetric_h_uses_symmetric_part(self):
        """Only (H + H')/2 enters x'Hx, so an asymmetric H gives the symmetric answer."""
        H = np.array([[2.0, 1.0], [-1.0, 2.0]])
        res = solve_qp(H, [-2.0, -2.0])
        assert res.status is Status.OPTIMAL
        assert np.allclose(res.x, [1.0, 1.0], atol=1e-7)

    def test_qp_then_lp_drops_hessian(self):
        """The reused solver forgets the Hessian: an LP after a QP is a pure LP."""
        solve_qp(np.eye(2), [1.0, 1.0], A_SQ, B_SQ)
        res = solve_lp([1.0, 1.0], A_SQ, B_SQ)
        assert res.fun == pytest.approx(-2.0, abs=1e-9)

    def test_infeasible_qp(self):
        """Contradictory rows make the QP INFEASIBLE."""
        res = solve_qp(np.eye(1), [0.0], [[1.0], [-1.0]], [-1.0, -1.0])
        assert res.status is Status.INFEASIBLE

    def test_scipy_backend_refuses_qp(self):
        """The scipy adapter has no QP solver and says so instead of solving an LP."""
        from selftrig.optim import _scipy

        res = _scipy.solve(np.zeros(1), np.zeros((0, 1)), np.zeros(0), np.zeros(0),
                           np.zeros(1), np.ones(1), hessian=np.eye(1))
        assert res.status is Status.NUMERICAL_ERROR
