"""Closed-loop stress of Algorithm 1: random systems, states on and near facets, long loops.

Shared by the default and the slow reliability tests and by ``docs/reliability.md``
(``python tests/reliability/stress.py STEPS`` prints the figures). Every step of every run
is checked by :func:`selftrig.simulation.simulate` (state in X_k, input in U_k, disturbance
in W_k); a refusal of the controller is a lost feasibility.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from selftrig.control import SelfTriggeredController
from selftrig.errors import EmptySetError, SolverError
from selftrig.reachability import CertificationError, compute_tube
from selftrig.sets import Polytope
from selftrig.simulation import Vertices, WorstCase, simulate
from selftrig.systems import Problem


@dataclass
class StressCounts:
    """What a stress run checked and found."""

    problems: int = 0
    empty_tubes: int = 0
    tube_errors: list[str] = field(default_factory=list)
    runs: int = 0
    steps: int = 0
    decisions: int = 0
    violations: int = 0
    refusals: int = 0
    failures: list[str] = field(default_factory=list)


def random_problem(seed: int, max_horizon: int = 20) -> Problem:
    """A random 2-3 state, 1-3 input problem: rotated boxes, sometimes singular/time-varying A."""
    rng = np.random.default_rng(seed)
    nx = int(rng.integers(2, 4))
    nu = int(rng.integers(1, 4))
    N = int(rng.integers(6, max_horizon + 1))
    segments = int(rng.integers(1, 3))
    As, Bs = [], []
    for _ in range(segments):
        A = rng.normal(size=(nx, nx)) * 0.45 + np.eye(nx) * rng.uniform(0.6, 1.1)
        if rng.random() < 0.25:  # singular A_k
            u, s, vt = np.linalg.svd(A)
            s[-1] = 0.0
            A = (u * s) @ vt
        B = rng.normal(size=(nx, nu))
        As.append(A)
        Bs.append(B / np.linalg.norm(B, axis=0, keepdims=True))
    cut = sorted(rng.integers(1, N, size=segments - 1).tolist())
    idx = np.searchsorted(cut, np.arange(N), side="right")

    def rotated_box(half: NDArray[np.float64]) -> Polytope:
        Q, _ = np.linalg.qr(rng.normal(size=(half.size, half.size)))
        return Q @ Polytope.box(-half, half)

    X = rotated_box(rng.uniform(3.0, 6.0, nx))
    U = rotated_box(rng.uniform(0.5, 1.5, nu))
    W = rotated_box(rng.uniform(0.01, 0.06, nx))
    T = rotated_box(rng.uniform(0.6, 1.5, nx))
    return Problem(A=tuple(As[i] for i in idx), B=tuple(Bs[i] for i in idx), U=(U,) * N,
                   W=(W,) * N, X=(X,) * N + (T,), name=f"stress-{seed}")


def boundary_states(S: Polytope, rng: np.random.Generator, n: int) -> list[NDArray[np.float64]]:
    """States exactly on the boundary of S (vertices, facet points) and just inside it.

    A vertex computed in floating point may violate ``A x <= b`` by an ulp; it is moved
    toward the Chebyshev centre by the smallest step (bisection) after which ``A x <= b``
    holds exactly, so the state is on the boundary as far as floating point can tell.
    """
    c, _ = S.chebyshev_ball()
    V = S.vertices()
    out: list[NDArray[np.float64]] = []
    picks = V[rng.choice(V.shape[0], size=min(n, V.shape[0]), replace=False)]
    for v in picks:
        lam = rng.dirichlet(np.ones(V.shape[0]))
        facet_pt = 0.5 * (v + V[int(np.argmax(lam))])  # a point of an edge or a chord
        for p in (v, facet_pt):
            out.append(_pull_inside(S, c, p))
        out.append(c + (1.0 - 1e-9) * (v - c))
    return out


def _pull_inside(S: Polytope, c: NDArray[np.float64],
                 p: NDArray[np.float64]) -> NDArray[np.float64]:
    if np.all(S.A @ p <= S.b):
        return p
    lo, hi = 0.0, 1.0  # fraction of the way from p to c
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if np.all(S.A @ (p + mid * (c - p)) <= S.b):
            hi = mid
        else:
            lo = mid
    return p + hi * (c - p)


def stress(target_steps: int, seed: int = 0, *, starts: int = 2, max_horizon: int = 20,
           solver: str = "exact") -> StressCounts:
    # `starts` vertices per problem, each giving a vertex, an edge point and a point 1e-9
    # inside; every start runs with vertex and with worst-case disturbances
    """Run closed loops until ``target_steps`` steps were checked; count what was found."""
    counts = StressCounts()
    pseed = seed * 1_000_003
    while counts.steps < target_steps:
        pseed += 1
        problem = random_problem(pseed, max_horizon)
        counts.problems += 1
        try:
            tube = compute_tube(problem)
        except EmptySetError:
            counts.empty_tubes += 1
            continue
        except (SolverError, CertificationError) as exc:  # failed loudly, never a wrong set
            counts.tube_errors.append(f"{problem.name}: {type(exc).__name__}: {exc}")
            continue
        ctrl = SelfTriggeredController(tube, solver=solver)
        rng = np.random.default_rng(pseed)
        for i, x0 in enumerate(boundary_states(tube.sets[0], rng, starts)):
            for model in (Vertices(), WorstCase()):
                rec = simulate(ctrl, problem, model, pseed * 100 + i, x0=x0, stop="horizon")
                counts.runs += 1
                counts.steps += rec.inputs.shape[0]
                counts.decisions += len(rec.sampling_instants)
                counts.violations += len(rec.violations)
                if rec.failed:
                    counts.refusals += 1
                    counts.failures.append(f"{problem.name} start {i} {model.name}: {rec.cause}")
    return counts


if __name__ == "__main__":  # pragma: no cover - prints the figures of docs/reliability.md
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    t0 = time.perf_counter()
    res = stress(steps, seed=int(sys.argv[2]) if len(sys.argv) > 2 else 0,
                 starts=int(sys.argv[3]) if len(sys.argv) > 3 else 2)
    print(f"{res.problems} problems ({res.empty_tubes} with an empty tube), {res.runs} runs, "
          f"{res.steps} steps checked, {res.decisions} decisions, {res.violations} violations, "
          f"{res.refusals} refusals, {time.perf_counter() - t0:.0f} s")
    for f in res.failures[:20]:
        print("  ", f)
