"""Random polytopes and an independent support oracle shared by the tests of this folder."""

from __future__ import annotations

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
