"""Cross-checks of the exact projection methods (adjacency FM, chunked FM, vertices)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from selftrig.errors import SelfTrigError
from selftrig.sets import Polytope, ProjectionTooLargeError
from selftrig.sets._projection import (
    ProjectionBudgetError,
    adjacency_eliminate,
    choose_elimination,
    eliminate_auto,
    fm_eliminate,
    fm_step,
    vertex_eliminate,
)
from selftrig.tolerance import DEFAULT_TOL


def _random_polytope(rng: np.random.Generator, n: int, m: int) -> Polytope:
    """A random compact polytope: m random halfspaces around the origin plus a box."""
    A = rng.normal(size=(m, n))
    b = rng.uniform(0.5, 1.5, size=m)
    box = np.vstack([np.eye(n), -np.eye(n)])
    return Polytope(np.vstack([A, box]), np.concatenate([b, 3.0 * np.ones(2 * n)]))


def _lifted(rng: np.random.Generator, nx: int, nu: int, m: int) -> Polytope:
    """A lifted predecessor set {(z, u) : Q(Az + Bu) in Q, u in [-1, 1]^nu, z in X}."""
    Q = _random_polytope(rng, nx, m)
    A = rng.normal(size=(nx, nx))
    B = rng.normal(size=(nx, nu))
    rows = [np.hstack([Q.A @ A, Q.A @ B]),
            np.hstack([np.zeros((2 * nu, nx)), np.vstack([np.eye(nu), -np.eye(nu)])]),
            np.hstack([np.vstack([np.eye(nx), -np.eye(nx)]), np.zeros((2 * nx, nu))])]
    rhs = [Q.b, np.ones(2 * nu), 10.0 * np.ones(2 * nx)]
    return Polytope(np.vstack(rows), np.concatenate(rhs))


CASES = [(3, 1, 12), (3, 2, 10), (4, 1, 12), (4, 2, 10), (5, 1, 10), (5, 2, 8), (6, 1, 8),
         (6, 2, 7)]


@pytest.mark.parametrize(("nx", "nu", "m"), CASES)
def test_methods_agree_on_lifted_sets(nx: int, nu: int, m: int) -> None:
    """Adjacency, FM and vertex projections of random lifted 3-D..6-D sets are equal."""
    rng = np.random.default_rng([nx, nu, m, 7])
    L = _lifted(rng, nx, nu, m)
    dims = list(range(nx, nx + nu))
    E_adj = L.eliminate(dims, method="adjacency")
    E_fm = L.eliminate(dims, method="fourier-motzkin")
    assert E_adj.dim == nx
    assert E_adj.is_equivalent(E_fm)
    if nx <= 5:  # the 6-D hull of projected (degenerate) vertices takes minutes in qhull
        assert E_adj.is_equivalent(L.eliminate(dims, method="vertices"))
    # and against the definition: support of the projection = support of L on (d, 0)
    D = rng.normal(size=(20, nx))
    assert np.allclose(E_adj.support(D), L.support(np.hstack([D, np.zeros((20, nu))])),
                       atol=1e-7)


@pytest.mark.parametrize(("n", "drop"), [(3, [0]), (4, [1, 3]), (5, [4]), (6, [2, 5])])
def test_adjacency_output_is_nearly_minimal(n: int, drop: list[int]) -> None:
    """Every adjacency row is tight on the projection and the minimal form drops none."""
    rng = np.random.default_rng([n, 11])
    P = _random_polytope(rng, n, 3 * n).minimal()
    red = adjacency_eliminate(np.array(P.A), np.array(P.b), drop, DEFAULT_TOL)
    assert red is not None
    A, b = red
    keep = [j for j in range(n) if j not in drop]
    lift = np.zeros((A.shape[0], n))
    lift[:, keep] = A
    assert np.allclose(P.support(lift), b, atol=1e-7)  # every row touches the set
    E = Polytope(A, b)
    assert E.minimal().n_constraints == E.n_constraints  # generic input: all facets


def test_adjacency_declines_unbounded_and_fm_handles_it() -> None:
    """Unbounded input: adjacency declines (None) and eliminate falls back to exact FM."""
    P = Polytope([[1, 1, 0], [-1, 1, 0], [0, -1, 1]], [1, 1, 0])
    assert adjacency_eliminate(np.array(P.A), np.array(P.b), [2], DEFAULT_TOL) is None
    E = P.eliminate([2], method="adjacency")
    assert E.is_equivalent(Polytope([[1, 1], [-1, 1]], [1, 1]))


def test_fm_row_limit_raises_typed_error() -> None:
    """An FM product above the row limit raises ProjectionTooLargeError with the count."""
    rng = np.random.default_rng(3)
    P = _random_polytope(rng, 4, 40)
    with pytest.raises(ProjectionTooLargeError) as info:
        P.eliminate([3], method="fourier-motzkin", row_limit=5)
    assert info.value.rows > 5 and info.value.limit == 5
    assert isinstance(info.value, SelfTrigError) and isinstance(info.value, RuntimeError)


def test_fm_step_box_prefilter_keeps_projection() -> None:
    """The box prefilter of fm_step drops rows but never changes the projected set."""
    rng = np.random.default_rng(5)
    P = _random_polytope(rng, 4, 30).minimal()
    A, b = np.array(P.A), np.array(P.b)
    lo, hi = -P.support(-np.eye(4)), P.support(np.eye(4))
    A1, b1 = fm_step(A, b, 2, DEFAULT_TOL)
    A2, b2 = fm_step(A, b, 2, DEFAULT_TOL, box=(np.delete(lo, 2), np.delete(hi, 2)))
    assert A2.shape[0] < A1.shape[0]
    assert Polytope(A1, b1).is_equivalent(Polytope(A2, b2))


def test_fm_eliminate_empty_and_bounded_paths_agree() -> None:
    """fm_eliminate with and without the bounding-box pruning gives the same set."""
    rng = np.random.default_rng(9)
    P = _random_polytope(rng, 5, 12).minimal()
    r1 = fm_eliminate(np.array(P.A), np.array(P.b), [1, 4], DEFAULT_TOL, bounded=True)
    r2 = fm_eliminate(np.array(P.A), np.array(P.b), [1, 4], DEFAULT_TOL, bounded=False)
    assert r1 is not None and r2 is not None
    assert Polytope(*r1).is_equivalent(Polytope(*r2))
    empty = Polytope([[1, 0], [-1, 0], [0, 1]], [0, -1, 1])  # x <= 0 and x >= 1
    assert empty.eliminate([1], method="fourier-motzkin").is_empty()
    assert empty.eliminate([1], method="adjacency").is_empty()


def test_degenerate_box_projection() -> None:
    """A box (every vertex degenerate in the lifted sense) projects to its face box."""
    B = Polytope.box(-np.ones(5), [1, 2, 3, 4, 5])
    E = B.eliminate([0, 3], method="adjacency")
    assert E.is_equivalent(Polytope.box([-1, -1, -1], [2, 3, 5]))
    assert E.minimal().n_constraints == 6


def test_unknown_method_is_rejected() -> None:
    """An unknown method name raises InvalidInputError naming the choices."""
    with pytest.raises(ValueError, match="adjacency"):
        Polytope.box([0, 0], [1, 1]).eliminate([0], method="esp")  # type: ignore[arg-type]


@pytest.mark.parametrize(("nx", "nu", "m"), [(3, 2, 10), (4, 2, 10), (5, 1, 10)])
def test_vertex_route_and_eliminate_auto_agree_with_fm(nx: int, nu: int, m: int) -> None:
    """vertex_eliminate and every eliminate_auto choice give the FM projection."""
    rng = np.random.default_rng(100 * nx + nu)
    L = _lifted(rng, nx, nu, m).minimal()
    drop = list(range(nx, nx + nu))
    ref = Polytope(*fm_eliminate(np.array(L.A), np.array(L.b), drop, DEFAULT_TOL))
    out = vertex_eliminate(np.array(L.A), np.array(L.b), drop, DEFAULT_TOL)
    assert out is not None and out[0] is not None
    assert Polytope(*out[0]).is_equivalent(ref)
    V = out[1]
    assert V.shape[1] == nx + nu and np.all(L.b[:, None] + 1e-9 >= L.A @ V.T)
    for prefer in (None, "vertices", "fourier-motzkin"):
        red, method, _ = eliminate_auto(np.array(L.A), np.array(L.b), drop, DEFAULT_TOL,
                                        bounded=True, prefer=prefer)
        assert red is not None and Polytope(*red).is_equivalent(ref), method


def test_vertex_route_declines_unbounded_and_thin_sets() -> None:
    """An unbounded or flat set makes the vertex route decline (None), not guess."""
    half = Polytope(np.array([[1.0, 0.0, 0.0]]), np.array([1.0]))
    assert vertex_eliminate(np.array(half.A), np.array(half.b), [2], DEFAULT_TOL) is None
    flat = Polytope.box([0, 0, 0], [1, 1, 1e-12])
    assert vertex_eliminate(np.array(flat.A), np.array(flat.b), [2], DEFAULT_TOL) is None


def test_choose_elimination_prefers_vertices_for_several_inputs() -> None:
    """One input with few pairs: FM; two inputs or many pairs: the vertex route."""
    assert choose_elimination(60, 5, 1, 100, True) == "fourier-motzkin"
    assert choose_elimination(60, 5, 2, 100, True) == "vertices"
    assert choose_elimination(600, 4, 1, 90_000, True) == "vertices"
    assert choose_elimination(600, 5, 2, 100, False) == "fourier-motzkin"
    assert choose_elimination(600, 12, 2, 100, True) == "fourier-motzkin"


def test_fm_deadline_raises_budget_error() -> None:
    """A passed deadline stops Fourier-Motzkin with ProjectionBudgetError."""
    rng = np.random.default_rng(7)
    L = _lifted(rng, 3, 2, 10).minimal()
    with pytest.raises(ProjectionBudgetError):
        fm_eliminate(np.array(L.A), np.array(L.b), [3, 4], DEFAULT_TOL,
                     deadline=time.perf_counter() - 1.0)


def test_numerically_failed_redundancy_lp_keeps_or_resolves_the_row(monkeypatch) -> None:
    """A NUMERICAL_ERROR of the warm model is re-solved cold; an unprovable row is kept."""
    from selftrig.optim import LPModel, OptResult, Status
    from selftrig.sets import _redundancy

    rng = np.random.default_rng(3)
    P = _random_polytope(rng, 7, 40)  # 7-D: the LP path (no polar hull)
    ref = _redundancy.remove_redundant(np.array(P.A), np.array(P.b), DEFAULT_TOL)
    assert ref is not None
    real = LPModel.maximize
    fails = {"n": 0}

    def flaky(self, c):
        fails["n"] += 1
        if fails["n"] % 3 == 0:
            return OptResult(Status.NUMERICAL_ERROR, None, float("nan"), "highspy",
                             "Unknown")
        return real(self, c)

    monkeypatch.setattr(LPModel, "maximize", flaky)
    out = _redundancy.remove_redundant(np.array(P.A), np.array(P.b), DEFAULT_TOL)
    assert out is not None and fails["n"] > 3
    assert Polytope(*out).is_equivalent(Polytope(*ref))
    # if the cold re-solves fail too, the row is kept: never a larger set
    monkeypatch.setattr(_redundancy, "retry_max",
                        lambda c, A, rhs: (Status.NUMERICAL_ERROR, float("nan")))
    kept = _redundancy.remove_redundant(np.array(P.A), np.array(P.b), DEFAULT_TOL)
    assert kept is not None and kept[0].shape[0] >= ref[0].shape[0]
    assert Polytope(*kept).is_equivalent(Polytope(*ref))
