"""LPModel: many objectives and right-hand sides over fixed constraints."""

from __future__ import annotations

import numpy as np
import pytest

from selftrig.optim import LPModel, Status, solve_lp


def _random_polytope(rng, n=3, m=15):
    # Random unit normals around the origin with positive offsets: bounded with
    # overwhelming probability for m >> n, and contains the origin.
    A = rng.normal(size=(m, n))
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    b = rng.uniform(0.5, 1.5, size=m)
    return A, b


def test_box_support_closed_form():
    """Support values of a box are sum_i max(d_i l_i, d_i u_i)."""
    lo, hi = np.array([-1.0, -2.0, 0.5]), np.array([3.0, 1.0, 2.0])
    A = np.vstack([np.eye(3), -np.eye(3)])
    b = np.concatenate([hi, -lo])
    D = np.random.default_rng(0).normal(size=(25, 3))
    values, statuses = LPModel(A, b).maximize_many(D)
    expect = np.maximum(D * lo, D * hi).sum(axis=1)
    assert all(s is Status.OPTIMAL for s in statuses)
    assert np.allclose(values, expect, atol=1e-9)


def test_matches_solve_lp_on_random_polytopes():
    """minimize/maximize/minimize_many agree with fresh solve_lp calls."""
    rng = np.random.default_rng(1)
    for _ in range(5):
        A, b = _random_polytope(rng)
        model = LPModel(A, b)
        C = rng.normal(size=(12, 3))
        mins, st = model.minimize_many(C)
        maxs, _ = model.maximize_many(C)
        for i, c in enumerate(C):
            ref = solve_lp(c, A, b)
            assert st[i] is ref.status
            if ref.status is Status.OPTIMAL:
                assert mins[i] == pytest.approx(ref.fun, abs=1e-8)
                assert maxs[i] == pytest.approx(-solve_lp(-c, A, b).fun, abs=1e-8)
                one = model.minimize(c)
                assert one.fun == pytest.approx(ref.fun, abs=1e-8)
                assert np.all(A @ one.x <= b + 1e-7)
                top = model.maximize(c)
                assert top.fun == pytest.approx(maxs[i], abs=1e-8)
                assert c @ top.x == pytest.approx(top.fun, abs=1e-8)


def test_solve_many_returns_points():
    """solve_many gives one OptResult with a feasible x per objective."""
    rng = np.random.default_rng(2)
    A, b = _random_polytope(rng)
    C = rng.normal(size=(6, 3))
    results = LPModel(A, b).solve_many(C, maximize=True)
    values, _ = LPModel(A, b).maximize_many(C)
    for res, v, c in zip(results, values, C, strict=True):
        assert res.status is Status.OPTIMAL
        assert res.fun == pytest.approx(v, abs=1e-8)
        assert c @ res.x == pytest.approx(v, abs=1e-8)


def test_unbounded_directions_are_infinite():
    """Over a half-plane, directions leaving it are +inf (max) and -inf (min)."""
    model = LPModel([[0.0, 1.0]], [1.0])
    values, statuses = model.maximize_many([[1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    assert statuses == (Status.UNBOUNDED, Status.OPTIMAL, Status.UNBOUNDED)
    assert values[0] == np.inf and values[1] == pytest.approx(1.0) and values[2] == np.inf
    mins, mst = model.minimize_many([[0.0, 1.0], [0.0, -1.0]])
    assert mst == (Status.UNBOUNDED, Status.OPTIMAL)
    assert mins[0] == -np.inf and mins[1] == pytest.approx(-1.0)


def test_set_rhs_matches_rebuild():
    """After set_rhs the values equal a model built with the new right-hand side."""
    rng = np.random.default_rng(3)
    A, b = _random_polytope(rng)
    D = rng.normal(size=(10, 3))
    model = LPModel(A, b)
    model.maximize_many(D)  # leave a basis behind
    b2 = b * rng.uniform(0.3, 2.0, size=b.size)
    model.set_rhs(b2)
    warm, _ = model.maximize_many(D)
    cold, _ = LPModel(A, b2).maximize_many(D)
    assert np.allclose(warm, cold, atol=1e-8)


def test_infeasible_then_feasible_again():
    """An emptied model answers INFEASIBLE for every direction; restoring b revives it."""
    A = np.vstack([np.eye(2), -np.eye(2)])
    model = LPModel(A, np.ones(4))
    D = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    model.set_rhs([-1.0, 1.0, -1.0, 1.0])  # x <= -1 and x >= 1
    values, statuses = model.maximize_many(D)
    assert statuses == (Status.INFEASIBLE,) * 3
    assert np.all(values == -np.inf)
    mins, _ = model.minimize_many(D)
    assert np.all(mins == np.inf)
    assert model.minimize([1.0, 0.0]).status is Status.INFEASIBLE
    model.set_rhs(np.ones(4))
    values, statuses = model.maximize_many(D)
    assert statuses == (Status.OPTIMAL,) * 3
    assert np.allclose(values, [1.0, 1.0, 2.0])


def test_equalities_and_bounds():
    """Equality rows, their rhs change and variable bounds are honoured."""
    model = LPModel(np.zeros((0, 3)), np.zeros(0), A_eq=[[1.0, 1.0, 1.0]], b_eq=[1.0],
                    bounds=(0.0, np.inf))
    assert model.n == 3 and model.n_ub == 0 and model.n_eq == 1
    res = model.maximize([1.0, 2.0, 3.0])
    assert res.fun == pytest.approx(3.0)
    model.set_rhs(b_eq=[2.0])
    assert model.maximize([1.0, 2.0, 3.0]).fun == pytest.approx(6.0)


def test_crossed_bounds_stay_infeasible():
    """lower > upper makes every solve INFEASIBLE, also after a rhs change."""
    model = LPModel([[1.0]], [5.0], bounds=([1.0], [0.0]))
    assert model.minimize([1.0]).status is Status.INFEASIBLE
    model.set_rhs([10.0])
    assert model.maximize([1.0]).status is Status.INFEASIBLE


def test_unbounded_or_infeasible_state_is_cached_per_rhs():
    """Feasibility learnt from one objective is forgotten when the rhs changes."""
    model = LPModel([[1.0, 0.0], [-1.0, 0.0]], [1.0, 1.0])  # y free: unbounded in y
    assert model.maximize([0.0, 1.0]).status is Status.UNBOUNDED
    model.set_rhs([-1.0, -1.0])  # now empty
    assert model.maximize([0.0, 1.0]).status is Status.INFEASIBLE
    assert model.maximize([1.0, 0.0]).status is Status.INFEASIBLE
