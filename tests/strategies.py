"""Hypothesis strategies and independent oracles for polytope tests.

Polytopes are built constructively (STYLE B6): ``c + R diag(s) u_i`` for points ``u_i`` on
the unit sphere, a random rotation ``R`` and scales ``s`` bounded away from zero, so every
drawn set is compact, full-dimensional and well-conditioned without ``assume`` filters.
The numpy parts are driven by a hypothesis-drawn seed (numpy Generator, never global state).
"""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import strategies as st
from numpy.typing import NDArray

from selftrig.sets import Polytope


def rotation(rng: np.random.Generator, n: int) -> NDArray[np.float64]:
    """Return a random orthogonal matrix (QR of a Gaussian matrix, sign-fixed)."""
    Q, R = np.linalg.qr(rng.normal(size=(n, n)))
    return Q * np.sign(np.diag(R))


def sphere_points(rng: np.random.Generator, k: int, n: int) -> NDArray[np.float64]:
    """Return k points uniformly distributed on the unit sphere of R^n."""
    X = rng.normal(size=(k, n))
    return X / np.linalg.norm(X, axis=1, keepdims=True)


def point_cloud(seed: int, n: int, k: int, scale_lo: float = 0.3, scale_hi: float = 2.0,
                centre: float = 1.0) -> NDArray[np.float64]:
    """Return ``c + R diag(s) u_i`` (k points, full-dimensional)."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(-centre, centre, size=n)
    s = rng.uniform(scale_lo, scale_hi, size=n)
    R = rotation(rng, n)
    U = sphere_points(rng, k, n)
    # the 2n points +-e_i guarantee full dimension however the sphere sample falls
    U = np.vstack([U, np.eye(n), -np.eye(n)])
    return np.asarray(c + (U * s) @ R.T, dtype=np.float64)


def hrep_only(P: Polytope) -> Polytope:
    """Return the same set rebuilt from its H-representation (no cached vertices)."""
    return Polytope(P.A, P.b)


_DIMS = st.integers(2, 3)
_POINTS = st.integers(4, 10)
_BOOLS = st.booleans()


@st.composite
def polytopes(draw: st.DrawFn, dim: st.SearchStrategy[int] | int = _DIMS,
              points: st.SearchStrategy[int] = _POINTS,
              hrep: st.SearchStrategy[bool] = _BOOLS,
              centre: float = 1.0) -> Polytope:
    """Draw a compact full-dimensional polytope (V-built, optionally stripped to H-rep)."""
    n = dim if isinstance(dim, int) else draw(dim)
    seed = draw(st.integers(0, 2**32 - 1))
    k = draw(points)
    P = Polytope.from_vertices(point_cloud(seed, n, k, centre=centre))
    return hrep_only(P) if draw(hrep) else P


@st.composite
def small_polytopes(draw: st.DrawFn, dim: int) -> Polytope:
    """Draw a compact polytope of scale ~0.1 around the origin (a disturbance set)."""
    seed = draw(st.integers(0, 2**32 - 1))
    k = draw(st.integers(3, 6))
    V = point_cloud(seed, dim, k, scale_lo=0.02, scale_hi=0.15, centre=0.05)
    P = Polytope.from_vertices(V)
    return hrep_only(P) if draw(st.booleans()) else P


@st.composite
def matrices(draw: st.DrawFn, rows: int, cols: int, rank: int | None = None
             ) -> NDArray[np.float64]:
    """Draw a well-scaled matrix, of the given rank when ``rank`` is set."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if rank is None:
        return rng.normal(size=(rows, cols))
    return rng.normal(size=(rows, rank)) @ rng.normal(size=(rank, cols))


@st.composite
def directions(draw: st.DrawFn, dim: int, count: int = 16) -> NDArray[np.float64]:
    """Draw ``count`` unit directions in R^dim."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    return sphere_points(rng, count, dim)


# ---------------------------------------------------------------------- oracles
def brute_vertices(A: NDArray[np.float64], b: NDArray[np.float64], tol: float = 1e-7
                   ) -> NDArray[np.float64]:
    """Return the vertices of a bounded {A x <= b} by solving every n-subset of rows.

    Independent of qhull/cdd/HiGHS: meant for small m only (C(m, n) solves).
    """
    m, n = A.shape
    pts = []
    for rows in itertools.combinations(range(m), n):
        S = A[list(rows)]
        if abs(np.linalg.det(S)) < 1e-12:
            continue
        x = np.linalg.solve(S, b[list(rows)])
        if np.all(A @ x <= b + tol * (1 + np.abs(b))):
            pts.append(x)
    if not pts:
        return np.zeros((0, n))
    return unique_points(np.array(pts), 1e-7)


def unique_points(X: NDArray[np.float64], tol: float) -> NDArray[np.float64]:
    """Return the points of X with near-duplicates (within tol, inf-norm) removed."""
    out: list[NDArray[np.float64]] = []
    for x in X:
        if not any(np.max(np.abs(x - y)) <= tol for y in out):
            out.append(x)
    return np.array(out).reshape(-1, X.shape[1])


def same_points(X: NDArray[np.float64], Y: NDArray[np.float64], tol: float = 1e-6) -> bool:
    """Return whether two point sets agree as sets (order-free, up to tol per coordinate)."""
    X = unique_points(np.asarray(X, dtype=float), tol)
    Y = unique_points(np.asarray(Y, dtype=float), tol)
    if X.shape != Y.shape:
        return False
    if X.shape[0] == 0:
        return True
    D = np.abs(X[:, None, :] - Y[None, :, :]).max(axis=2)
    return bool(np.all(D.min(axis=1) <= tol) and np.all(D.min(axis=0) <= tol))
