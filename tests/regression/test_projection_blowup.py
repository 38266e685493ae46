"""Regression of issue #14 part 3: an exact tube whose Fourier-Motzkin projection exploded.

Data: a copy of the reporter's reproducer (3 states, 2 inputs, N = 8, time-varying,
non-box sets). Before the fix compute_tube ran 45-135 s and 1.9 GB, then raised
ProjectionTooLargeError at X*_1 (3.3M FM rows).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

from selftrig.reachability import compute_tube
from selftrig.sets import Polytope
from selftrig.systems import Problem

DATA = Path(__file__).with_name("projection_blowup_data.json")


def _problem() -> Problem:
    d = json.loads(DATA.read_text())

    def poly(s: dict) -> Polytope:
        return Polytope(np.array(s["A"]), np.array(s["b"]))

    return Problem(A=tuple(np.array(a) for a in d["A"]), B=tuple(np.array(b) for b in d["B"]),
                   U=tuple(map(poly, d["U"])), W=tuple(map(poly, d["W"])),
                   X=tuple(map(poly, d["X"])))


def _best_slack(x, A, B, U, Wv, target):
    """max over u in U of min over (w vertex, row) of f - F (A x + B u + w) (scipy, no selftrig)."""
    nu = B.shape[1]
    F, f = np.asarray(target.A), np.asarray(target.b)
    rows = [np.hstack([F @ B, np.ones((F.shape[0], 1))]) for _ in Wv]
    rhs = [f - F @ (A @ x + w) for w in Wv]
    rows.append(np.hstack([np.asarray(U.A), np.zeros((U.n_constraints, 1))]))
    rhs.append(np.asarray(U.b))
    c = np.zeros(nu + 1)
    c[-1] = -1.0
    res = linprog(c, A_ub=np.vstack(rows), b_ub=np.concatenate(rhs),
                  bounds=[(None, None)] * nu + [(None, 1.0)], method="highs")
    assert res.status == 0, res.message
    return -float(res.fun)


@pytest.mark.slow
def test_reproducer_finishes_in_seconds_with_certified_sets():
    """All X*_k in seconds (was 135 s then an error), each certified, checked independently."""
    pb = _problem()
    t0 = time.perf_counter()
    tube = compute_tube(pb)
    dt = time.perf_counter() - t0
    assert dt < 90.0  # about 8 s on a loaded 2-core machine; the old code never finished
    facets = [S.n_constraints for S in tube.sets]
    assert facets[-1] == 24 and 1500 <= facets[0] <= 3500  # the answer is ~2,000 facets
    for k in range(pb.N):
        assert tube.certificates[k].ok, k
        assert tube.stats[k].projection in ("minkowski", "vertices", "adjacency")
    # independent check (scipy only) on a seeded sample of vertices and facet points:
    # vertices are robustly steerable into X*_{k+1}; points 1e-4 outside a facet are not
    rng = np.random.default_rng(14)
    for k in (0, 3, 6):
        S, T = tube.sets[k], tube.sets[k + 1]
        Wv = np.asarray(pb.W[k].vertices())
        V = np.asarray(S.vertices())
        for v in V[rng.choice(V.shape[0], size=8, replace=False)]:
            assert _best_slack(v, pb.A[k], pb.B[k], pb.U[k], Wv, T) >= -1e-9
        for i in rng.choice(S.n_constraints, size=6, replace=False):
            a, b = S.A[i], S.b[i]
            on = V[np.abs(V @ a - b) <= 1e-7 * (1 + abs(b))]
            y = on.mean(axis=0) + 1e-4 * a
            outside_x = float(pb.X[k].violation(y))
            assert outside_x > 1e-9 or _best_slack(y, pb.A[k], pb.B[k], pb.U[k], Wv, T) < 0


def test_reproducer_first_steps_match_fourier_motzkin():
    """The first three steps (fast) equal the plain Fourier-Motzkin answer, step by step."""
    from selftrig.reachability import _step
    from selftrig.tolerance import DEFAULT_TOL

    pb = _problem()
    N = pb.N
    short = Problem(A=pb.A[N - 3:], B=pb.B[N - 3:], U=pb.U[N - 3:], W=pb.W[N - 3:],
                    X=pb.X[N - 3:])
    t0 = time.perf_counter()
    tube = compute_tube(short)
    assert time.perf_counter() - t0 < 20.0
    assert {tube.stats[k].projection for k in range(3)} == {"minkowski"}
    for k in range(2, -1, -1):
        info = _step.predecessor_info(tube.Q[k], short.A[k], short.B[k], short.U[k],
                                      within=short.X[k], tol=DEFAULT_TOL,
                                      margin=tube.margin, prefer="fourier-motzkin")
        assert info.method == "fourier-motzkin"
        assert tube.sets[k].is_equivalent(info.set)
        assert tube.certificates[k].ok
