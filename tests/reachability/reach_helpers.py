"""Example data and independent LP checks for the reachability tests (scipy only)."""

from __future__ import annotations

import itertools

import numpy as np
import scipy.linalg
from numpy.typing import NDArray
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

from selftrig.sets import Polytope
from selftrig.systems import Problem

# Example 1 (erratum 1: B = [0.5; 1])
EX1_A = np.array([[1.0, 1.0], [0.0, 1.0]])
EX1_B = np.array([[0.5], [1.0]])
EX1_X = Polytope.box([-20.0, -8.0], [20.0, 8.0])
EX1_U = Polytope.box([-4.5], [4.5])
EX1_W = Polytope.box([-0.25, -0.25], [0.25, 0.25])
EX1_X0 = np.array([10.0, 6.0])
EX1_TERMINAL = Polytope.box([-2.0, -2.0], [2.0, 2.0])  # compact test target, not RPI

# Example 2 as printed (terminal 0.01 is infeasible, erratum 5) or runnable (0.1)
EX2_X0 = np.array([10.0, -2.0])


def example1(horizon: int = 10, terminal: Polytope = EX1_TERMINAL) -> Problem:
    """Example 1 with a given terminal set and horizon."""
    return Problem.time_invariant(EX1_A, EX1_B, U=EX1_U, W=EX1_W, X=EX1_X, terminal=terminal,
                                  horizon=horizon, x0=EX1_X0, name="example1")


def example2(terminal_halfwidth: float = 0.1) -> Problem:
    """Example 2 (N = 10) with the terminal box |z_i| <= terminal_halfwidth."""
    A1 = np.array([[1.0, 1.0], [0.0, 1.0]])
    A2 = np.array([[1.0, 0.0], [1.0, 0.0]])  # singular, k = 6..9
    B = np.array([[1.0], [0.5]])
    h = terminal_halfwidth
    return Problem(
        A=(A1,) * 6 + (A2,) * 4,
        B=(B,) * 10,
        U=(Polytope.box([-1.0], [1.0]),) * 6 + (Polytope.box([-0.2], [0.2]),) * 4,
        W=(Polytope.box([-0.03, -0.03], [0.03, 0.03]),) * 10,
        X=(Polytope.box([-10.0, -2.0], [10.0, 2.0]),) * 10 + (Polytope.box([-h, -h], [h, h]),),
        x0=EX2_X0, name=f"example2(terminal {h})")


def ex1_rpi_terminal(s: int = 10) -> Polytope:
    """An RPI set of Example 1 under the LQR gain: (1 - alpha)^-1 F_s (Rakovic et al. 2005)."""
    P = scipy.linalg.solve_discrete_are(EX1_A, EX1_B, np.eye(2), np.array([[0.1]]))
    K = -np.linalg.solve(0.1 + EX1_B.T @ P @ EX1_B, EX1_B.T @ P @ EX1_A)
    AK = EX1_A + EX1_B @ K
    VW = np.array(list(itertools.product([-0.25, 0.25], repeat=2)))
    pts = np.zeros((1, 2))
    for i in range(s):
        pts = (pts[:, None, :] + (VW @ np.linalg.matrix_power(AK, i).T)[None]).reshape(-1, 2)
        pts = pts[ConvexHull(pts).vertices]
    As = np.linalg.matrix_power(AK, s)
    alpha = float(np.abs(As).sum(axis=1).max())  # h_W(A^s' e_i) / 0.25 for the box W
    assert alpha < 1.0
    omega = Polytope.from_vertices(pts / (1.0 - alpha))
    # admissible: K omega inside U and omega inside X, so omega is robust control invariant
    assert np.abs(omega.vertices() @ K.T).max() <= 4.5
    assert omega.is_subset(EX1_X)
    return omega


def robust_slack(x: NDArray[np.float64], A: NDArray[np.float64], B: NDArray[np.float64],
                 U: Polytope, W_vertices: NDArray[np.float64], target: Polytope) -> float:
    """min over u in U of max_{v, i} (F (A x + B u + v) - f)_i: <= 0 iff x is robustly steerable.

    Checks every vertex of W (enough for a convex target). Independent of selftrig.optim.
    """
    nu = B.shape[1]
    F, f = target.A, target.b
    rows, rhs = [], []
    for v in W_vertices:
        rows.append(np.hstack([F @ B, -np.ones((F.shape[0], 1))]))
        rhs.append(f - F @ (A @ x + v))
    rows.append(np.hstack([U.A, np.zeros((U.n_constraints, 1))]))
    rhs.append(U.b)
    c = np.zeros(nu + 1)
    c[-1] = 1.0
    res = linprog(c, A_ub=np.vstack(rows), b_ub=np.concatenate(rhs),
                  bounds=[(None, None)] * (nu + 1), method="highs")
    assert res.status == 0, res.message
    return float(res.fun)


def box_vertices(P: Polytope) -> NDArray[np.float64]:
    """Vertices of a (possibly degenerate) disturbance set."""
    return np.asarray(P.vertices())


def sample_points(P: Polytope, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
    """Vertices, the Chebyshev centre and random convex combinations of vertices of P."""
    V = np.asarray(P.vertices())
    c, _ = P.chebyshev_ball()
    lam = rng.dirichlet(np.ones(V.shape[0]), size=n)
    return np.vstack([V, c[None, :], lam @ V])


def facet_points(P: Polytope) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """For every facet of P: (a point in its relative interior, its unit outer normal)."""
    V = np.asarray(P.vertices())
    out = []
    for a, b in zip(P.A, P.b, strict=True):
        on = V[np.abs(V @ a - b) <= 1e-7 * (1 + abs(b))]
        if on.shape[0]:
            out.append((on.mean(axis=0), a))
    return out
