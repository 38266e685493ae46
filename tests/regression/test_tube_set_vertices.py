"""Regression: vertices of exact-tube sets where raw cdd is wrong or fails (#16, session 8).

The sets X*_5 of a random 3x2x10 tube and X*_7, X*_8 of a random 4x2x10 tube
(``bench_suite.random_problem``, seed 20240611; copied here) have degenerate vertices and
nearly parallel rows. Raw cdd returned 92 of 96 and 154 of 182 points with some off by
3e-7, and failed ("numerical inconsistency") on X*_7. selftrig's list must equal the qhull
route's (up to its clusters: four of the 96 points of X*_5 are second copies, 1e-9 to
1.6e-8 away, of degenerate vertices on the same rows; since session 9 the walk through
degenerate vertices lists 92, proven by the pulled radial certificate) and give HiGHS's
supports, whichever route answers (the edge walk, the kernels, the certificates or the
LP route).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.optimize import linprog

from selftrig.sets import Polytope
from selftrig.sets._lp import lp_support

DATA = Path(__file__).parent / "data" / "tube_sets_cdd_wrong.npz"
SETS = {"3x2x10 X*_5": ("A3", "b3", 96), "4x2x10 X*_8": ("A4", "b4", 182),
        "4x2x10 X*_7": ("A4f", "b4f", 175)}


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
