"""Regression: Polytope.volume on a vertex list qhull's exact hull rejects (dupridge).

The exact tube of ``random_problem(4, 2, 10, 20261215)`` (the inner conservatism bench's
4-D seed 0) has an X*_0 whose proven vertex list (820 points, kept in the data file with
the set's rows) holds near-duplicate vertices; ``ConvexHull`` raised a raw ``QhullError``
("qh_check_dupridge: wide merge") out of ``volume()``, which the bench reported as an error.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from selftrig.errors import SolverError
from selftrig.sets import Polytope
from selftrig.sets.polytope import _hull_volume

DATA = Path(__file__).parent / "data" / "random4x2_X0_volume_dupridge.npz"


def test_volume_of_dupridge_vertex_list_matches_a_fresh_enumeration() -> None:
    """The merged/joggled fallback gives the volume a fresh vertex list gives, to 1e-8."""
    d = np.load(DATA)
    V = d["V"]
    fresh = Polytope(d["A"], d["b"]).volume()
    got = _hull_volume(V - V.mean(axis=0))
    assert fresh > 0.0
    assert abs(got - fresh) <= 1e-8 * fresh
    assert abs(ConvexHull(V, qhull_options="QJ").volume - fresh) <= 1e-6 * fresh


def test_volume_failure_is_a_typed_solver_error() -> None:
    """Points qhull cannot hull in any mode (all equal) raise SolverError, not QhullError."""
    with pytest.raises(SolverError, match="qhull failed"):
        _hull_volume(np.zeros((6, 3)))
