"""Random instances and an independent brute-force reference for the control tests.

The brute force does not use selftrig.control: it builds Z_[k,j] as a polytope (Minkowski
sums of linear images), evaluates its support by LP, and solves one feasibility LP per hold
with scipy's linprog (a different code path from the library's highspy adapter).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from selftrig.sets import Polytope
from selftrig.systems import Problem


@dataclass
class Tube:
    """A stand-in TargetTube: any sequence of polytopes as X*_0..X*_N."""

    problem: Problem
    sets: tuple[Polytope, ...]


def random_polytope(rng: np.random.Generator, n: int, *, center=None, scale=1.0,
                    extra: int = 4) -> Polytope:
    """A random bounded polytope containing a ball around `center` (box rows + random rows)."""
    c = np.zeros(n) if center is None else np.asarray(center, float)
    dirs = rng.normal(size=(extra, n))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    A = np.vstack([np.eye(n), -np.eye(n), dirs])
    r = scale * np.concatenate([rng.uniform(1.0, 2.5, 2 * n), rng.uniform(0.6, 1.5, extra)])
    return Polytope(A, A @ c + r)


def random_instance(rng: np.random.Generator, *, nx: int, nu: int, N: int,
                    disturbance: str = "box") -> Tube:
    """Random time-varying system, input boxes, disturbances and a random polytope tube."""
    As, Bs = [], []
    for _ in range(N):
        A = rng.normal(size=(nx, nx))
        A *= rng.uniform(0.9, 1.4) / max(np.abs(np.linalg.eigvals(A)).max(), 1e-9)
        As.append(A)
        Bs.append(rng.normal(size=(nx, nu)) * 0.8)
    U = tuple(Polytope.box(-rng.uniform(0.5, 1.5, nu), rng.uniform(0.5, 1.5, nu))
              for _ in range(N))
    if disturbance == "zero":
        W = tuple(Polytope.point(np.zeros(nx)) for _ in range(N))
    elif disturbance == "box":
        W = tuple(Polytope.box(-rng.uniform(0.01, 0.1, nx), rng.uniform(0.01, 0.1, nx))
                  for _ in range(N))
    else:  # a random (non-box) polytope: makes LP (10) strictly conservative
        W = tuple(random_polytope(rng, nx, scale=0.12, extra=3) for _ in range(N))
    X = tuple(random_polytope(rng, nx, center=rng.normal(size=nx) * 0.3,
                              scale=rng.uniform(0.8, 2.0)) for _ in range(N + 1))
    problem = Problem(A=tuple(As), B=tuple(Bs), U=U, W=W, X=X)
    return Tube(problem=problem, sets=X)


def random_point_in(rng: np.random.Generator, P: Polytope) -> np.ndarray:
    """A random point in the interior of P (Dirichlet combination of its vertices)."""
    V = P.vertices()
    w = rng.dirichlet(np.ones(V.shape[0]))
    c = V.mean(axis=0)
    return 0.98 * (w @ V) + 0.02 * c


def brute_conditions(tube: Tube, k: int, x: np.ndarray, M: int):
    """Rows (A, b) over u of all conditions of steps k+1..k+M, built from sets directly."""
    p = tube.problem
    nx, nu = p.nx, p.nu
    G, H = np.eye(nx), np.zeros((nx, nu))
    Z = None
    rows, rhs = [], []
    for j in range(k + 1, k + M + 1):
        m = j - 1
        rows.append(p.U[m].A)
        rhs.append(p.U[m].b)
        G, H = p.A[m] @ G, p.A[m] @ H + p.B[m]
        Z = p.W[m] if Z is None else (p.A[m] @ Z) + p.W[m]
        F, f = tube.sets[j].A, tube.sets[j].b
        hz = np.array([Z.support(Fl) for Fl in F])
        rows.append(F @ H)
        rhs.append(f - hz - F @ G @ x)
    return np.vstack(rows), np.concatenate(rhs)


def brute_hold(tube: Tube, k: int, x: np.ndarray) -> int:
    """Largest M such that one LP over u is feasible for all conditions up to k+M."""
    best = 0
    for M in range(1, tube.problem.N - k + 1):
        A, b = brute_conditions(tube, k, x, M)
        res = linprog(np.zeros(A.shape[1]), A_ub=A, b_ub=b, bounds=[(None, None)] * A.shape[1],
                      method="highs")
        if res.status != 0:
            break
        best = M
    return best


def tube_vertices_inside(tube: Tube, k: int, x: np.ndarray, u: np.ndarray, M: int) -> float:
    """Smallest slack of the propagated tube vertices (c + Z) in X*_j and of u in U_{j-1}."""
    p = tube.problem
    c = x.copy()
    Zv = np.zeros((1, p.nx))
    worst = np.inf
    for j in range(k + 1, k + M + 1):
        m = j - 1
        worst = min(worst, float(np.min(p.U[m].b - p.U[m].A @ u)))
        c = p.A[m] @ c + p.B[m] @ u
        Wv = p.W[m].vertices()
        Zv = (Zv @ p.A[m].T)[:, None, :] + Wv[None, :, :]
        Zv = Zv.reshape(-1, p.nx)
        if Zv.shape[0] > 200:  # keep the vertex cloud small: hull vertices only
            Zv = Polytope.from_vertices(Zv).vertices()
        P = tube.sets[j]
        worst = min(worst, float(np.min(P.b[None, :] - (c + Zv) @ P.A.T)))
    return worst


def nested_hold_table(rng, nu, steps, per_step, shift, parallel):
    """Box rows first, then per step random rows (optionally near-(anti)parallel copies of
    earlier ones: thin slabs, the ill-conditioned case of inner tubes)."""
    A = [np.vstack([np.eye(nu), -np.eye(nu)])]
    b = [np.ones(2 * nu)]
    for t in range(steps):
        a = rng.normal(size=(per_step, nu))
        if parallel and t:
            base = A[-1][: max(1, per_step // 2)]
            a[: base.shape[0]] = -base * rng.uniform(0.5, 2.0) + 1e-3 * rng.normal(size=base.shape)
        A.append(a)
        b.append(rng.uniform(0.0, 1.0, per_step) - shift * t)
    ends = np.cumsum([2 * nu + per_step] + [per_step] * (steps - 1)).astype(np.int64)
    step0 = np.concatenate([np.zeros(2 * nu, np.int64)]
                           + [np.full(per_step, t, np.int64) for t in range(steps)])
    return np.vstack(A), np.concatenate(b), ends, step0
