"""Memory guard, vertex repair and certified horizon search of the exact tube (issue #11)."""

from __future__ import annotations

import numpy as np
import pytest
from reach_helpers import EX1_A, EX1_B, EX1_TERMINAL, EX1_U, EX1_W, EX1_X, EX1_X0

from selftrig.errors import InvalidInputError, SolverError
from selftrig.reachability import ExactCertificate, _exact, compute_tube, minimal_horizon_tube
from selftrig.sets import Polytope, ProjectionTooLargeError
from selftrig.sets._projection import (
    estimate_hull_facets,
    guard_allocation,
    guard_hull,
    max_vertices,
    memory_budget,
    set_memory_budget,
)
from selftrig.systems import Problem
from selftrig.tolerance import DEFAULT_TOL


def _random3x2(N: int) -> Problem:
    """A seeded 3-state, 2-input system whose exact steps use the Minkowski route."""
    rng = np.random.default_rng([20240611, 3, 2])
    while True:
        A = rng.normal(size=(3, 3))
        A *= 1.05 / max(abs(np.linalg.eigvals(A)))
        B = rng.normal(size=(3, 2))
        if np.linalg.matrix_rank(np.hstack([B, A @ B, A @ A @ B])) == 3:
            break
    return Problem.time_invariant(
        A, B, U=Polytope.box(-np.ones(2), np.ones(2)),
        W=Polytope.box(-0.02 * np.ones(3), 0.02 * np.ones(3)),
        X=Polytope.box(-10 * np.ones(3), 10 * np.ones(3)),
        terminal=Polytope.box(-np.ones(3), np.ones(3)), horizon=N)


def test_guard_allocation_refuses_before_allocating():
    """An estimate above the budget raises ProjectionTooLargeError with its size."""
    guard_allocation(1000, 10, "small")
    with pytest.raises(ProjectionTooLargeError, match=r"huge would need about .* GiB") as info:
        guard_allocation(829_500, 4_981, "huge")
    assert info.value.nbytes == 829_500 * 4_981 * 8
    assert info.value.limit * 4_981 * 8 <= memory_budget()


def test_set_memory_budget_restores_and_validates():
    """The planted budget applies inside the block only; a bad value is a typed error."""
    old = memory_budget()
    with set_memory_budget(1234) as prev:
        assert prev == old
        assert memory_budget() == 1234
        with pytest.raises(ProjectionTooLargeError):
            guard_hull(10, 3, "a tiny hull")
    assert memory_budget() == old
    with pytest.raises(InvalidInputError, match="nbytes"), set_memory_budget(0):
        pass


def test_hull_estimate_and_vertex_bound():
    """The hull estimate grows with the dimension; McMullen's bound is exact for boxes."""
    assert estimate_hull_facets(1000, 6) > estimate_hull_facets(1000, 4) > 1000
    assert max_vertices(6, 3) == 8  # the cube: 2m - 4
    assert max_vertices(8, 4) >= 16  # the 4-cube (16 vertices) is below the bound


def test_planted_budget_gives_typed_error_with_exact_and_inner_steps_with_auto():
    """Planted small budget: exact fails in one typed line naming the step; auto goes inner."""
    pb = _random3x2(3)
    with set_memory_budget(4_000):
        with pytest.raises(ProjectionTooLargeError) as info:
            compute_tube(pb, method="exact")
        msg = str(info.value)
        assert msg.startswith("X*_2") and "\n" not in msg and "GiB" in msg
        assert info.value.nbytes is not None and info.value.nbytes > 4_000
        tube = compute_tube(pb, method="auto")
    assert tube.stats[3].method == "exact"
    assert [tube.stats[k].method for k in range(3)] == ["inner"] * 3
    ref = compute_tube(pb, method="exact")  # the default budget: exact throughout
    assert all(s.method == "exact" for s in ref.stats)
    for k in range(3):
        V = tube.sets[k].vertices()
        assert np.all(ref.sets[k].contains(V))


def test_guard_does_not_change_exact_sets():
    """Under the default budget the guarded tube equals the tube with certify=False."""
    pb = _random3x2(3)
    a, b = compute_tube(pb), compute_tube(pb, certify=False)
    for P, R in zip(a.sets, b.sets, strict=True):
        assert P.is_equivalent(R)


def _poly3() -> Polytope:
    rng = np.random.default_rng(5)
    D = rng.normal(size=(40, 3))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    return Polytope(D, np.ones(40) + 0.1 * rng.random(40))


def test_repair_completes_a_list_with_missing_vertices():
    """Planted fault: a vertex list without 10 vertices is completed by LP maximisers."""
    P = _poly3()
    V = np.asarray(P.vertices())
    R = _exact.repair_vertices(np.asarray(P.A), np.asarray(P.b), DEFAULT_TOL, start=V[10:])
    assert R.shape[0] == V.shape[0]
    D = np.random.default_rng(1).normal(size=(300, 3))
    np.testing.assert_allclose((D @ R.T).max(axis=1), P.support(D), atol=1e-9)


def test_repair_from_nothing_finds_every_vertex():
    """Started from no candidate list, the repair still finds every vertex."""
    P = _poly3()
    R = _exact.repair_vertices(np.asarray(P.A), np.asarray(P.b), DEFAULT_TOL,
                               start=np.zeros((0, 3)))
    assert R.shape[0] == np.asarray(P.vertices()).shape[0]


def test_certificate_repairs_when_every_backend_fails(monkeypatch):
    """When qhull and cdd both fail, the certificate still runs on a repaired, proven list."""
    pb = _random3x2(2)
    tube = compute_tube(pb)

    def broken(self, backend="auto", tol=None):
        raise SolverError("planted: no backend")

    monkeypatch.setattr(Polytope, "vertices", broken)
    k = 0
    cert = _exact.certify_set(tube.sets[k], tube.Q[k], pb.A[k], pb.B[k], tube.input_set(k),
                              pb.X[k], k=k, margin=float(tube.margin), tol=DEFAULT_TOL)
    assert cert.ok
    # every true vertex is certified (the repaired list may hold extra points of the set)
    assert cert.vertices >= tube.certificates[k].vertices


def test_minimal_horizon_tube_is_certified():
    """Every set of the minimal-horizon tube carries a passing vertex certificate."""
    tube = minimal_horizon_tube(EX1_A, EX1_B, U=EX1_U, W=EX1_W, X=EX1_X,
                                terminal=EX1_TERMINAL, x0=EX1_X0)
    assert tube.certificates[tube.N] is None
    for k in range(tube.N):
        c = tube.certificates[k]
        assert isinstance(c, ExactCertificate) and c.ok and c.vertices > 0
        assert tube.stats[k].certified_slack == c.worst_slack
        assert tube.stats[k].projection


def test_minimal_horizon_search_fails_loudly_on_a_planted_bad_certificate(monkeypatch):
    """Planted fault: a certificate that never holds raises CertificationError (not a tube)."""
    bad = ExactCertificate(k=0, vertices=1, worst_slack=-1.0, threshold=1e-9, lp_solves=0,
                           seconds=0.0, method="planted")
    monkeypatch.setattr(_exact, "certify_set", lambda *a, **kw: bad)
    with pytest.raises(_exact.CertificationError, match="horizon search"):
        minimal_horizon_tube(EX1_A, EX1_B, U=EX1_U, W=EX1_W, X=EX1_X,
                             terminal=EX1_TERMINAL, x0=EX1_X0)
