"""Closed-loop harness of the recursive-feasibility tests: adversarial vertex disturbances.

Independent of selftrig.simulation: the state is propagated here, the disturbance at every
step is the vertex of W_k that minimises the smallest slack of the next state in X*_{k+1}
(the worst case for the next decision), and every check is exact (``A x <= b``, no
tolerance).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from selftrig.errors import InfeasibleProblemError
from selftrig.sets import Polytope
from selftrig.systems import Problem


def random_system(seed: int, nu: int, N: int, nx: int = 2) -> Problem:
    """A time-invariant random system with polytopic U and W (non-box) and box X, target."""
    rng = np.random.default_rng(seed)
    A = np.eye(nx) + 0.3 * rng.normal(size=(nx, nx))
    A *= rng.uniform(1.0, 1.15) / max(np.abs(np.linalg.eigvals(A)))
    B = rng.normal(size=(nx, nu))
    B *= 0.8 / np.linalg.norm(B, 2)
    d = rng.normal(size=(3, nu))
    d /= np.linalg.norm(d, axis=1)[:, None]
    U = Polytope(np.vstack([np.eye(nu), -np.eye(nu), d]),
                 np.concatenate([rng.uniform(0.8, 1.2, 2 * nu), rng.uniform(0.9, 1.3, 3)]))
    e = rng.normal(size=(4, nx))
    e /= np.linalg.norm(e, axis=1)[:, None]
    W = Polytope(np.vstack([np.eye(nx), -np.eye(nx), e]),
                 np.concatenate([rng.uniform(0.02, 0.04, 2 * nx), rng.uniform(0.02, 0.05, 4)]))
    X = Polytope.box(-rng.uniform(3, 5, nx), rng.uniform(3, 5, nx))
    T = Polytope.box(-rng.uniform(0.6, 1.0, nx), rng.uniform(0.6, 1.0, nx))
    return Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=T, horizon=N)


def boundary_states(P: Polytope, rng: np.random.Generator, count: int) -> list[np.ndarray]:
    """Vertices, facet points and points just inside facets of P, all with ``A x <= b``."""
    V = P.vertices()
    out = [v for v in V]
    for _ in range(count):
        i, j = rng.choice(V.shape[0], size=2, replace=False)
        lam = rng.uniform()
        out.append(lam * V[i] + (1 - lam) * V[j])  # on a facet (or a chord: inside)
    c = V.mean(axis=0)
    for v in V:
        out.append(v + rng.choice([1e-12, 1e-10, 1e-9]) * (c - v))  # just inside a vertex
    kept = []
    for x in out:
        y = x.copy()
        for _ in range(4):  # pull back onto the set by whole violations (exact membership)
            viol = P.A @ y - P.b
            i = int(np.argmax(viol))
            if viol[i] <= 0.0:
                break
            y = y - 2.0 * viol[i] * P.A[i]
        if np.all(P.A @ y <= P.b):
            kept.append(y)
    return kept


@dataclass
class LoopStats:
    """Outcome of closed-loop runs."""

    decisions: int = 0
    steps: int = 0
    refusals: list[tuple[int, list[float], str]] = field(default_factory=list)
    violations: list[tuple[int, str, float]] = field(default_factory=list)
    min_true_slack: float = np.inf


def run_worst_case(ctrl, problem: Problem, sets, x0: np.ndarray, stats: LoopStats) -> None:
    """Run from x0 to N with worst-case vertex disturbances; record every failure."""
    N = problem.N
    Wv = [problem.W[k].vertices() for k in range(N)]
    x, k = np.array(x0, dtype=float), 0
    while k < N:
        try:
            d = ctrl.decide(k, x)
        except InfeasibleProblemError as err:
            stats.refusals.append((k, x.tolist(), str(err)[:120]))
            return
        stats.decisions += 1
        for t in range(d.hold):
            j = k + t
            u = d.inputs[t]
            Uj = problem.U[j]
            su = float(np.min(Uj.b - Uj.A @ u))
            if su < 0.0:
                stats.violations.append((j, "input", su))
            nominal = problem.A[j] @ x + problem.B[j] @ u
            nxt = nominal[None, :] + Wv[j]
            S = sets[j + 1]
            slack = (S.b[None, :] - nxt @ S.A.T).min(axis=1)
            w = int(np.argmin(slack))  # the worst vertex for the next decision
            x = nxt[w]
            stats.steps += 1
            Xj = problem.X[j + 1]
            if np.any(Xj.A @ x > Xj.b):
                stats.violations.append((j + 1, "state", float(np.max(Xj.A @ x - Xj.b))))
            # every step of a hold is in X*_j (the hold rows cover each step), exactly
            stats.min_true_slack = min(stats.min_true_slack, float(slack[w]))
            if slack[w] < 0.0:
                stats.violations.append((j + 1, "tube", float(slack[w])))
        k += d.hold
