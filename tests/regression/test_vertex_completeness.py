"""Regression: a vertex list that misses vertices is never accepted (found on a user's msd4).

On X*_0 of a 4-state mass-spring-damper (868 rows, degenerate vertices) qhull's hull of the
halfspace intersections failed ("dupridge") and cdd returned 39 of the set's 1,341 vertices;
the list passed the inside-only check, was cached, and `support` under-reported by 1.3.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from selftrig.errors import SolverError
from selftrig.sets import Polytope
from selftrig.sets._hv import _verify_complete, have_cdd, vertices_cdd
from selftrig.sets._lp import lp_support
from selftrig.tolerance import DEFAULT_TOL

DATA = Path(__file__).parent / "data" / "msd4_cdd_missing_vertices.npz"


def _set() -> Polytope:
    d = np.load(DATA)
    return Polytope(d["A"], d["b"])


def test_supports_from_vertices_match_lps() -> None:
    """The vertices of the degenerate 4-D set give the LP's support in 200 directions."""
    P = _set()
    V = P.vertices()
    D = np.random.default_rng(0).normal(size=(200, 4))
    lp, _ = lp_support(np.asarray(P.A), np.asarray(P.b), D)
    assert V.shape[0] > 1000
    np.testing.assert_allclose(P.support(D), lp, atol=1e-8)


@pytest.mark.skipif(not have_cdd(), reason="cdd backend (pycddlib) not installed")
def test_cdd_never_returns_an_incomplete_list() -> None:
    """cdd either finds every vertex or raises SolverError (never a short list)."""
    P = _set()
    try:
        V = vertices_cdd(np.asarray(P.A), np.asarray(P.b), DEFAULT_TOL)
    except SolverError as exc:
        assert "missed vertices" in str(exc)
    else:
        D = np.vstack([np.eye(4), -np.eye(4)])
        lp, _ = lp_support(np.asarray(P.A), np.asarray(P.b), D)
        np.testing.assert_allclose((D @ V.T).max(axis=1), lp, atol=1e-8)


def test_dropping_one_vertex_is_caught() -> None:
    """Planted fault: a cube's vertex list without one vertex fails the completeness check."""
    P = Polytope.box(-np.ones(3), np.ones(3))
    V = P.vertices()
    _verify_complete(V, np.asarray(P.A), np.asarray(P.b), DEFAULT_TOL, "test")
    with pytest.raises(SolverError, match="missed vertices"):
        _verify_complete(V[1:], np.asarray(P.A), np.asarray(P.b), DEFAULT_TOL, "test")
