"""Regression: the exact tube fails typed and early, or repairs, where it used to crash.

* The scaling system of issue #11 (n_x = 6, n_u = 2, seed 20240611): X*_48 of N = 50 asked
  for a 30.8 GiB array (shape (829500, 4981)) in a vertex check and died with MemoryError.
  The memory guard now refuses the step before any large qhull call; ``auto`` turns it
  into inner steps. X*_k depends only on N - k, so N = 2 reaches the same step.
* A 4-D random system of the conservatism benchmark (``random_problem(4, 2, 10, 20261215 +
  2)``): no backend could list the vertices of X*_6 completely (qhull: wide merge; cdd:
  54 of its 2,600+ vertices), so the step raised CertificationError. The LP-maximiser
  repair now completes and proves the list (data: ``data/random4_seed2_X6_uncertifiable``,
  the step's S, Q, A, B, U, X; 4 rounds, about 2,660 points; slow: minutes).
* The issue #14 user cases (own re-creations, ``examples/cartpole4.toml``,
  ``examples/chain6.toml``): ``auto`` gives a certified tube.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from selftrig.experiments.commands import load_suite
from selftrig.reachability import _exact, compute_tube
from selftrig.sets import ProjectionTooLargeError
from selftrig.sets._lp import lp_support
from selftrig.systems import Problem
from selftrig.tolerance import DEFAULT_TOL

DATA = Path(__file__).parent / "data" / "random4_seed2_X6_uncertifiable.npz"
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _scaling_system(N: int) -> Problem:
    """The benchmark's scaling system n_x = 6, n_u = 2 (seed 20240611), from the suite itself."""
    random_problem = load_suite().random_problem
    return random_problem(6, 2, N, 20240611)


@pytest.mark.slow
def test_scaling_system_fails_typed_before_allocating():
    """6x2: exact raises a one-line ProjectionTooLargeError at X*_0 (= X*_48 of N = 50)."""
    with pytest.raises(ProjectionTooLargeError) as info:
        compute_tube(_scaling_system(2), method="exact")
    msg = str(info.value)
    assert msg.startswith("X*_0: ") and "\n" not in msg
    # refused by the Minkowski route (20,936 summed points) or, when qhull declines Q's
    # vertices, by the lifted vertex route: either way before the hull is built
    assert "points in 6-D" in msg and info.value.nbytes > 2**30


@pytest.mark.slow
def test_scaling_system_auto_switches_to_inner_at_that_step():
    """6x2: auto keeps the exact X*_1 and builds X*_0 by the inner method."""
    tube = compute_tube(_scaling_system(2), method="auto")
    assert [s.method for s in tube.stats] == ["inner", "exact", "exact"]
    assert tube.stats[1].facets == 114


def _saved_step() -> dict[str, np.ndarray]:
    return dict(np.load(DATA))


@pytest.mark.slow
def test_uncertifiable_set_is_repaired_and_proven_complete():
    """X*_6 of the 4-D system: the repaired vertex list gives the LP supports everywhere."""
    d = _saved_step()
    A, b = d["SA"], d["Sb"]
    V = _exact.repair_vertices(A, b, DEFAULT_TOL)
    D = np.random.default_rng(0).normal(size=(300, 4))
    lp, _ = lp_support(A, b, D)
    assert np.all((D @ V.T).max(axis=1) >= lp - 1e-6 * (1.0 + np.abs(lp)))
    assert np.all(b + 1e-9 * (1.0 + np.abs(b)) >= V @ A.T)


def _example(name: str, N: int | None = None) -> Problem:
    from selftrig.scenarios import build_problem, load

    pb = build_problem(load(str(EXAMPLES / name))).problem
    if N is None:
        return pb
    return Problem.time_invariant(pb.A[0], pb.B[0], U=pb.U[0], W=pb.W[0], X=pb.X[1],
                                  terminal=pb.X[pb.N], horizon=N, x0=pb.x0)


@pytest.mark.parametrize(("name", "N"), [("cartpole4.toml", 2), ("chain6.toml", 1)])
def test_user_cases_exact_at_small_horizon(name, N):
    """The issue #14 user cases at a small N: the exact tube is built and certified."""
    tube = compute_tube(_example(name, N), method="exact")
    assert all(c is None or c.ok for c in tube.certificates)
    assert all(s.method == "exact" for s in tube.stats)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["cartpole4.toml", "chain6.toml"])
def test_user_cases_auto_give_a_tube(name):
    """The issue #14 user cases at their horizon: auto gives a certified tube holding x0."""
    pb = _example(name)
    tube = compute_tube(pb, method="auto", budget_seconds=5.0, budget_facets=2000)
    assert tube.contains(0, pb.x0)
    assert tube.stats[pb.N].method == "exact"
    assert all(c is None or getattr(c, "ok", True) for c in tube.certificates)


@pytest.mark.slow
def test_chain6_budget_holds_across_the_repair_hull():
    """chain6's X*_8 (= X*_0 of N = 2): the 80 s qhull call is refused by its estimate."""
    from selftrig.sets import ProjectionBudgetError

    pb = _example("chain6.toml", 2)
    with pytest.raises(ProjectionBudgetError) as info:
        compute_tube(pb, method="exact", budget_seconds=20.0)
    err = info.value
    assert err.step == 0 and err.budget == 20.0
    assert err.estimate is not None and "6-D" in str(err)
    tube = compute_tube(pb, method="auto", budget_seconds=20.0, budget_facets=2000)
    assert [s.method for s in tube.stats] == ["inner", "exact", "exact"]
    assert tube.inner_from == 0 and "is estimated at" in tube.switch_reason
