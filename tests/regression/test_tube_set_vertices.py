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

from selftrig.sets import Polytope
from selftrig.sets._lp import lp_support

DATA = Path(__file__).parent / "data" / "tube_sets_cdd_wrong.npz"
SETS = {"3x2x10 X*_5": ("A3", "b3", 96), "4x2x10 X*_8": ("A4", "b4", 182),
        "4x2x10 X*_7": ("A4f", "b4f", 175)}


def _rows(key: str) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    a, b, k = SETS[key]
    d = np.load(DATA)
    return np.asarray(d[a]), np.asarray(d[b]), k


@pytest.mark.parametrize("key", sorted(SETS))
def test_vertices_equal_the_qhull_route_and_the_lp_supports(key: str) -> None:
    """The proven vertex list: the qhull route's points (its clusters once), every one
    feasible, and the supports of HiGHS in 60 seeded directions."""
    A, b, k = _rows(key)
    V = np.asarray(Polytope(A, b).vertices())
    Q = np.asarray(Polytope(A, b).vertices(backend="qhull"))
    assert Q.shape[0] == k and V.shape[0] <= k
    gap = np.abs(V[:, None, :] - Q[None, :, :]).max(axis=2)
    # every listed point is one of the qhull route's; each of those is listed or lies
    # within 1e-7 of a listed point on the same rows (a degenerate vertex that the
    # qhull route lists as a cluster: 3x2x10 X*_5 has four such pairs, 1e-9 to 1.6e-8
    # apart, which the walk lists once)
    assert gap.min(axis=1).max() <= 1e-9 and gap.min(axis=0).max() <= 1e-7
    P = Polytope(A, b)
    assert float((V @ np.asarray(P.A).T - np.asarray(P.b)).max()) <= 1e-9
    D = np.random.default_rng(3).normal(size=(60, A.shape[1]))
    lp, _ = lp_support(np.asarray(P.A), np.asarray(P.b), D)
    np.testing.assert_allclose((V @ D.T).max(axis=0), lp, atol=1e-9)
