"""Tests of the parametric QP adapter (daqp and HiGHS backends)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from selftrig.baselines.qp import ParametricQP, available_backends, default_backend
from selftrig.errors import DimensionMismatchError, InvalidInputError
from selftrig.optim import Status

BACKENDS = available_backends()


def _random_qp(rng: np.random.Generator, n: int, m: int):  # type: ignore[no-untyped-def]
    L = rng.normal(size=(n, n))
    H = L @ L.T + 0.5 * np.eye(n)
    G = rng.normal(size=(m, n))
    return H, G


def test_default_backend_is_daqp_when_installed() -> None:
    """DAQP is preferred (measured ~100x faster than HiGHS on the RSTMPC QPs)."""
    assert default_backend() == BACKENDS[0]
    assert "highspy" in BACKENDS


@pytest.mark.parametrize("seed", range(8))
def test_backends_agree_on_random_qps(seed: int) -> None:
    """Both backends give the same status and optimal value on random strictly convex QPs."""
    rng = np.random.default_rng(seed)
    H, G = _random_qp(rng, 5, 12)
    qps = {b: ParametricQP(H, G, backend=b) for b in ("daqp", "highspy") if b in BACKENDS}
    for _ in range(10):
        f = rng.normal(size=5) * 3
        # A shifted right-hand side makes some instances infeasible.
        h = rng.normal(size=12) + rng.uniform(-1.0, 1.5)
        res = {b: q.solve(f, h) for b, q in qps.items()}
        statuses = {r.status for r in res.values()}
        assert len(statuses) == 1, res
        if statuses == {Status.OPTIMAL}:
            funs = [r.fun for r in res.values()]
            np.testing.assert_allclose(funs, funs[0], rtol=1e-6, atol=1e-7)
            for r in res.values():
                assert r.x is not None
                assert np.max(G @ r.x - h) <= 1e-6


@pytest.mark.parametrize("backend", BACKENDS)
def test_infeasible_qp_is_typed_infeasible(backend: str) -> None:
    """x <= -1 and -x <= -1 (x >= 1) is recognised as INFEASIBLE, never as a solution."""
    qp = ParametricQP(np.eye(1), np.array([[1.0], [-1.0]]), backend=backend)  # type: ignore[arg-type]
    res = qp.solve([0.0], [-1.0, -1.0])
    assert res.status is Status.INFEASIBLE
    assert res.x is None
    assert np.isnan(res.fun)
    # The same object still solves a feasible instance afterwards.
    ok = qp.solve([0.0], [2.0, 1.0])
    assert ok.status is Status.OPTIMAL
    assert ok.x is not None
    np.testing.assert_allclose(ok.x, [0.0], atol=1e-9)


@pytest.mark.parametrize("backend", BACKENDS)
def test_known_optimum(backend: str) -> None:
    """min 1/2 x'(2I)x - (2, 4)'x s.t. x1 + x2 <= 1 has x = (0, 1) and value -3."""
    qp = ParametricQP(2 * np.eye(2), np.array([[1.0, 1.0]]), backend=backend)  # type: ignore[arg-type]
    res = qp.solve([-2.0, -4.0], [1.0])
    assert res.status is Status.OPTIMAL
    assert res.x is not None
    np.testing.assert_allclose(res.x, [0.0, 1.0], atol=1e-7)
    # 1/2 x'Hx + f'x = 1 - 4 = -3
    assert res.fun == pytest.approx(-3.0, abs=1e-7)


@pytest.mark.parametrize("backend", BACKENDS)
def test_pickle_round_trip(backend: str) -> None:
    """A QP that has been solved can be pickled (campaign workers) and still solves."""
    qp = ParametricQP(np.eye(2), np.array([[1.0, 0.0]]), backend=backend)  # type: ignore[arg-type]
    first = qp.solve([1.0, 1.0], [-2.0])
    clone = pickle.loads(pickle.dumps(qp))
    second = clone.solve([1.0, 1.0], [-2.0])
    assert first.status is second.status is Status.OPTIMAL
    assert first.fun == pytest.approx(second.fun, rel=1e-9)


def test_validation_errors() -> None:
    """Bad H, bad backend and wrong lengths raise typed errors naming the argument."""
    with pytest.raises(InvalidInputError, match="`H` must be positive definite"):
        ParametricQP(np.diag([1.0, 0.0]), np.eye(2))
    with pytest.raises(InvalidInputError, match="`backend`"):
        ParametricQP(np.eye(2), np.eye(2), backend="cvxpy")  # type: ignore[arg-type]
    qp = ParametricQP(np.eye(2), np.eye(2))
    with pytest.raises(DimensionMismatchError, match="`h` must have length 2"):
        qp.solve([0.0, 0.0], [1.0])
    with pytest.raises(InvalidInputError, match="`h` contains NaN"):
        qp.solve([0.0, 0.0], [1.0, np.nan])
