"""Random polytopes and an independent support oracle shared by the tests of this folder."""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog

from selftrig.sets import Polytope

Arr = NDArray[np.float64]


def sphere_hull_rows(rng: np.random.Generator, n: int, k: int, shift: float = 0.0
                     ) -> tuple[Arr, Arr]:
    """Facets of the hull of k points on a stretched sphere around ``shift`` (simplicial)."""
    U = rng.normal(size=(k, n))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    P = Polytope.from_vertices(U * rng.uniform(0.5, 2.0, size=n) + shift)
    return np.array(P.A), np.array(P.b)


def simple_rows(rng: np.random.Generator, n: int, m: int) -> tuple[Arr, Arr]:
    """Random tangent half-spaces of a ball plus a box (generic: simple vertices)."""
    U = rng.normal(size=(m, n))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    A = np.vstack([U, np.eye(n), -np.eye(n)])
    b = np.concatenate([np.ones(m), 1.3 * np.ones(2 * n) + 0.01 * rng.uniform(size=2 * n)])
    P = Polytope(A, b).minimal()
    return np.array(P.A), np.array(P.b)


def scipy_support(A: Arr, b: Arr, D: Arr) -> Arr:
    """max d'x over {A x <= b}, one cold scipy HiGHS LP per direction (inf if unbounded):
    an independent solver path for a few directions."""
    out = np.empty(D.shape[0])
    for i, d in enumerate(D):
        res = linprog(-d, A_ub=A, b_ub=b, bounds=(None, None), method="highs")
        assert res.status in (0, 3), res.message
        out[i] = np.inf if res.status == 3 else -res.fun
    return out


def brute_vertices(A: Arr, b: Arr) -> Arr:
    """Every feasible basic solution of an n-row subsystem, deduplicated (the reference:
    all C(m, n) subsystems, batched)."""
    m, n = A.shape
    idx = np.array(list(itertools.combinations(range(m), n))).reshape(-1, n)
    M = A[idx]
    ok = np.abs(np.linalg.det(M)) >= 1e-10
    X = np.linalg.solve(M[ok], b[idx[ok]][:, :, None])[:, :, 0]
    P = X[np.all(b + 1e-9 * (1.0 + np.abs(b)) >= X @ A.T, axis=1)]
    _, keep = np.unique(np.round(P, 7), axis=0, return_index=True)
    return P[np.sort(keep)]


def same_points(U: Arr, W: Arr, atol: float = 1e-7) -> bool:
    """Whether two point lists are equal as sets (up to atol), duplicates counted."""
    if U.shape != W.shape:
        return False
    d = np.abs(U[:, None, :] - W[None, :, :]).max(axis=2)
    return bool(np.all(d.min(axis=1) <= atol) and np.all(d.min(axis=0) <= atol))


def unit(A: Arr) -> Arr:
    """Rows scaled to unit 2-norm."""
    return np.asarray(A / np.linalg.norm(A, axis=1, keepdims=True), dtype=np.float64)
