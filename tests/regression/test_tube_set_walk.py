"""Regression: the walk through degenerate vertices and its certificate on exact-tube sets
(#16, session 9).

X*_6 of a random 3x2x10 tube and X*_5..X*_7 of a random 4x2x10 tube
(``bench_suite.random_problem``, seed 20240611, session 9's tubes; copied here) have
degenerate vertices, nearly parallel rows and, on 4x2x10, rows of nearly dependent
normals (singular values down to 2e-11 at a vertex). Raw cdd fails on two of them; before
session 9 the LP route answered in 4-14 ms. The edge walk must list them and a
certificate prove the list (on 3x2x10 X*_6 only the second attempt with the fine window:
a listed point lies 1.08e-9 inside a row it is counted on at 1e-9 (1 + |b|)). Checked
independently: every point feasible, HiGHS's supports in 60 seeded directions, and every
vertex of the qhull route within 1e-9 of conv(V).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.optimize import linprog

from selftrig.sets import Polytope, _lines3, _pivot, _pulled
from selftrig.sets._lp import lp_support
from selftrig.sets.polytope import _pivot_vertices
from selftrig.tolerance import DEFAULT_TOL

DATA = Path(__file__).parent / "data" / "tube_sets_walk.npz"
SETS = {"3x2x10 X*_6": "36", "4x2x10 X*_5": "45", "4x2x10 X*_6": "46", "4x2x10 X*_7": "47"}


def _rows(key: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    d = np.load(DATA)
    P = Polytope(d["A" + SETS[key]], d["b" + SETS[key]])
    return np.array(P.A), np.array(P.b)


def _distance_to_hull(q: NDArray[np.float64], V: NDArray[np.float64]) -> float:
    """min |V' lam - q|_inf over lam >= 0, sum lam = 1 (one scipy HiGHS LP)."""
    k, n = V.shape
    c = np.zeros(k + 1)
    c[-1] = 1.0
    ones = np.ones((n, 1))
    res = linprog(c, A_ub=np.vstack([np.hstack([V.T, -ones]), np.hstack([-V.T, -ones])]),
                  b_ub=np.concatenate([q, -q]),
                  A_eq=np.hstack([np.ones((1, k)), np.zeros((1, 1))]), b_eq=[1.0],
                  bounds=[(0.0, None)] * k + [(None, None)], method="highs")
    assert res.status == 0
    return float(res.fun)


@pytest.mark.skipif(not _lines3.HAVE_KERNEL, reason="compiled kernel not built")
@pytest.mark.parametrize("key", sorted(SETS))
def test_walk_lists_and_proves_tube_sets(key: str) -> None:
    """The walk's route answers, and its list is right by independent checks."""
    A, b = _rows(key)
    V = _pivot_vertices(A, b, DEFAULT_TOL)
    assert V is not None
    assert float((V @ A.T - b).max()) <= 1e-10
    D = np.random.default_rng(3).normal(size=(60, A.shape[1]))
    lp, _ = lp_support(A, b, D)
    np.testing.assert_allclose((V @ D.T).max(axis=0), lp, atol=1e-9)
    Q = np.asarray(Polytope(A, b).vertices(backend="qhull"))
    assert max(_distance_to_hull(q, V) for q in Q) <= 1e-9
    np.testing.assert_allclose(np.asarray(Polytope(A, b).vertices()), V, atol=0)


def test_fine_window_is_needed_on_one_set() -> None:
    """On 3x2x10 X*_6 the default window's proof declines (its bound) and the fine
    window's proves the fine walk's list; the numpy specification agrees."""
    A, b = _rows("3x2x10 X*_6")
    walk = _pivot.vertices_walk(A, b, np.zeros(3))
    assert walk is not None and not walk[1]
    assert not _pulled.pulled_certificate(walk[0], A, b, DEFAULT_TOL)
    fine = _pivot.WALK_FINE_WINDOW
    walk = _pivot.vertices_walk(A, b, np.zeros(3), window=fine)
    assert walk is not None
    assert _pulled.pulled_certificate(walk[0], A, b, DEFAULT_TOL, window=fine)
