"""Regression: the exact 4x1x10 tube (the scaling table's first 4-D row) stays cheap.

``random_problem(4, 1, 10, 20240611)`` took 80-218 s (session 4/5 code) against 46-52 s for
the session-2 code: the vertex list of X*_4 (1,183 rows, 3,165 vertices, data
``data/random4x1_X4_dupridge.npz``, the step's S to the bit) has near-duplicate vertices
1.7e-9 apart on which qhull's exact hull fails ("dupridge"); the completeness check then
took a joggled hull without its simplices, so none of its 17,594 facets could be proven by
a row without an LP (15 s of LPs), one LP failed numerically, and the list went to cdd
(which failed) and to the LP repair (13,349 LPs). The joggled hull now keeps its simplices
(16,608 sliver facets on a row, no LP) and a failed batch LP is re-solved cold.
"""

from __future__ import annotations

import itertools
import logging
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

from selftrig.errors import SolverError
from selftrig.optim import Status
from selftrig.sets import Polytope, _hv
from selftrig.tolerance import DEFAULT_TOL

DATA = Path(__file__).parent / "data" / "random4x1_X4_dupridge.npz"


class _CountingModel(_hv.LPModel):
    """LPModel counting the support LPs of the completeness check."""

    solved = 0

    def maximize_many(self, C):
        """Count, then solve."""
        type(self).solved += len(C)
        return super().maximize_many(C)


def _cube(n: int = 3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    A = np.vstack([np.eye(n), -np.eye(n)])
    V = np.array(list(itertools.product([-1.0, 1.0], repeat=n)))
    return A, np.ones(2 * n), V


def test_dupridge_vertex_list_is_proven_without_lps(monkeypatch):
    """X*_4's list: the exact hull fails, the joggled one's simplices prove it (< 100 LPs)."""
    monkeypatch.setattr(_CountingModel, "solved", 0)
    monkeypatch.setattr(_hv, "LPModel", _CountingModel)
    failed = []
    point_hull = _hv._point_hull

    def spy(V, tol):
        try:
            return point_hull(V, tol)
        except SolverError:
            failed.append(V.shape[0])
            raise
    monkeypatch.setattr(_hv, "_point_hull", spy)
    d = np.load(DATA)
    S = Polytope._raw(d["A"], d["b"], unit_rows=True)
    V = np.asarray(S.vertices(backend="qhull"))
    assert failed, "the exact hull of the list no longer fails: the test lost its case"
    assert _CountingModel.solved < 100
    # independently: supports of the list reach those of the set (scipy LPs)
    rng = np.random.default_rng(0)
    for c in rng.normal(size=(40, 4)):
        res = linprog(-c, A_ub=d["A"], b_ub=d["b"], bounds=[(None, None)] * 4,
                      method="highs")
        h = -res.fun
        assert (V @ c).max() >= h - 1e-6 * (1.0 + abs(h))


@pytest.fixture
def no_exact_hull(monkeypatch):
    """The exact hull of the list fails and the LP-free certificate declines."""
    def fail(V, tol):
        raise SolverError("qhull failed (planted)", backend="qhull")
    monkeypatch.setattr(_hv, "_point_hull", fail)
    monkeypatch.setattr(_hv, "_certified", lambda V, A, b, tol: False)


def test_joggled_fallback_proves_facets_on_rows_without_lps(no_exact_hull, monkeypatch):
    """The cube's complete list through the joggled hull: every simplex on a row, no LP."""
    def no_lp(*a, **k):
        raise AssertionError("an LP ran although every hull simplex lies on a row")
    monkeypatch.setattr(_hv, "LPModel", no_lp)
    A, b, V = _cube()
    X, worst = _hv._beyond(V, A, b, DEFAULT_TOL, "qhull")
    assert X.shape == (0, 3) and worst == -np.inf


def test_joggled_fallback_still_finds_a_missing_vertex(no_exact_hull):
    """A cube list missing one corner: the joggled route's LPs find and add it."""
    A, b, V = _cube()
    out = _hv._complete_list(V[1:], A, b, DEFAULT_TOL, "qhull")
    assert {tuple(np.round(v, 9)) for v in out} == {tuple(v) for v in V}


def test_failed_batch_lp_is_resolved_cold(monkeypatch):
    """A numerical failure in the batch of support LPs is re-solved, not fatal."""
    monkeypatch.setattr(_hv, "_certified", lambda V, A, b, tol: False)
    many = _hv.LPModel.maximize_many
    fails = []

    def flaky(self, C):
        h, st = many(self, C)
        h = h.copy()
        h[0] = np.nan
        fails.append(1)
        return h, (Status.NUMERICAL_ERROR, *st[1:])
    monkeypatch.setattr(_hv.LPModel, "maximize_many", flaky)
    A, b, V = _cube()
    out = _hv._complete_list(V[1:], A, b, DEFAULT_TOL, "qhull")
    assert fails
    assert {tuple(np.round(v, 9)) for v in out} == {tuple(v) for v in V}


@pytest.mark.slow
def test_random_4x1x10_tube_needs_no_vertex_repair(caplog):
    """The whole tube: every step certified, no backend failure, no LP repair of a list."""
    from selftrig.experiments.commands import load_suite
    from selftrig.reachability import compute_tube

    pb = load_suite().random_problem(4, 1, 10, 20240611)
    with caplog.at_level(logging.INFO, logger="selftrig.reachability"):
        tube = compute_tube(pb)
    assert all(c is None or c.ok for c in tube.certificates)
    assert "repairing it by LP maximisers" not in caplog.text
    assert "vertex repair round" not in caplog.text
