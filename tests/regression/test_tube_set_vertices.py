"""Regression: vertices of exact-tube sets where raw cdd is wrong or fails (#16, sessions 8-9).

The sets X*_5 of a random 3x2x10 tube and X*_7, X*_8 of a random 4x2x10 tube
(``bench_suite.random_problem``, seed 20240611; copied here) have degenerate vertices and
nearly parallel rows. Raw cdd returned 92 of 96 and 154 of 182 points with some off by
3e-7, and failed ("numerical inconsistency") on X*_7. selftrig's list must equal the qhull
route's (up to its clusters: four of the 96 points of X*_5 are second copies, 1e-9 to
1.6e-8 away, of degenerate vertices on the same rows; since session 9 the walk through
degenerate vertices lists 92, proven by the pulled radial certificate) and give HiGHS's
supports, whichever route answers (the edge walk, the kernels, the certificates or the
LP route).

Session 9 (data in ``tube_sets_walk.npz``): the walk through degenerate vertices and
its certificate on X*_6 of a random 3x2x10 tube and X*_5..X*_7 of a random 4x2x10 tube
(session 9's tubes), with degenerate vertices, nearly parallel rows and, on 4x2x10, rows
of nearly dependent normals (singular values down to 2e-11 at a vertex). Raw cdd fails on
two of them; before session 9 the LP route answered in 4-14 ms. The edge walk must list
them and a certificate prove the list (on 3x2x10 X*_6 only the second attempt with the
fine window: a listed point lies 1.08e-9 inside a row it is counted on at 1e-9 (1 +
|b|)). Checked independently: every point feasible, HiGHS's supports in 60 seeded
directions, and every vertex of the qhull route within 1e-9 of conv(V).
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

DATA = Path(__file__).parent / "data" / "tube_sets_cdd_wrong.npz"
SETS = {"3x2x10 X*_5": ("A3", "b3", 96), "4x2x10 X*_8": ("A4", "b4", 182),
        "4x2x10 X*_7": ("A4f", "b4f", 175)}
WALK_DATA = Path(__file__).parent / "data" / "tube_sets_walk.npz"
WALK_SETS = {"3x2x10 X*_6": "36", "4x2x10 X*_5": "45", "4x2x10 X*_6": "46", "4x2x10 X*_7": "47"}


def _rows(key: str) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    a, b, k = SETS[key]
    d = np.load(DATA)
    return np.asarray(d[a]), np.asarray(d[b]), k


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


@pytest.mark.parametrize("key", sorted(SETS))
def test_vertices_equal_the_qhull_route_and_the_lp_supports(key: str) -> None:
    """The proven vertex list: the qhull route's points (its clusters once), every one
    feasible, and the supports of HiGHS in 60 seeded directions."""
    A, b, k = _rows(key)
    V = np.asarray(Polytope(A, b).vertices())
    Q = np.asarray(Polytope(A, b).vertices(backend="qhull"))
    assert Q.shape[0] == k and V.shape[0] <= k
    gap = np.abs(V[:, None, :] - Q[None, :, :]).max(axis=2)
    # every listed point is one of the qhull route's (to 1e-7: on 4x2x10 X*_7 a vertex of
    # nearly dependent rows, singular value 2e-11, moves 1.2e-8 along them for a slack
    # change of 1e-18; the walk solves it on well-conditioned rows), and each of those
    # lies in conv(V) to 1e-9: the qhull route lists clusters of a degenerate vertex
    # (3x2x10 X*_5: four second copies 1e-9 to 1.6e-8 away, on the same rows) and points
    # of nearly dependent rows inside a face (4x2x10 X*_7: 175 points for 142 vertices)
    assert gap.min(axis=1).max() <= 1e-7
    assert max(_distance_to_hull(q, V) for q in Q) <= 1e-9
    P = Polytope(A, b)
    assert float((V @ np.asarray(P.A).T - np.asarray(P.b)).max()) <= 1e-9
    D = np.random.default_rng(3).normal(size=(60, A.shape[1]))
    lp, _ = lp_support(np.asarray(P.A), np.asarray(P.b), D)
    np.testing.assert_allclose((V @ D.T).max(axis=0), lp, atol=1e-9)


def _walk_rows(key: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    d = np.load(WALK_DATA)
    P = Polytope(d["A" + WALK_SETS[key]], d["b" + WALK_SETS[key]])
    return np.array(P.A), np.array(P.b)


@pytest.mark.skipif(not _lines3.HAVE_KERNEL, reason="compiled kernel not built")
@pytest.mark.parametrize("key", sorted(WALK_SETS))
def test_walk_lists_and_proves_tube_sets(key: str) -> None:
    """The walk's route answers, and its list is right by independent checks."""
    A, b = _walk_rows(key)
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
    A, b = _walk_rows("3x2x10 X*_6")
    walk = _pivot.vertices_walk(A, b, np.zeros(3))
    assert walk is not None and not walk[1]
    assert not _pulled.pulled_certificate(walk[0], A, b, DEFAULT_TOL)
    fine = _pivot.WALK_FINE_WINDOW
    walk = _pivot.vertices_walk(A, b, np.zeros(3), window=fine)
    assert walk is not None
    assert _pulled.pulled_certificate(walk[0], A, b, DEFAULT_TOL, window=fine)
