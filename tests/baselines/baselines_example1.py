"""Example 1 data (seed paper, erratum B = [0.5; 1]) and a verified RPI terminal set."""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numpy.typing import NDArray
from scipy.spatial import ConvexHull

from selftrig.sets import Polytope

A = np.array([[1.0, 1.0], [0.0, 1.0]])
B = np.array([[0.5], [1.0]])
Q = np.eye(2)
R = np.array([[0.1]])
X = Polytope.box([-20.0, -8.0], [20.0, 8.0])
U = Polytope.box([-4.5], [4.5])
W = Polytope.box([-0.25, -0.25], [0.25, 0.25])
X0 = np.array([10.0, 6.0])
W_VERTICES = np.array([[s1 * 0.25, s2 * 0.25] for s1 in (-1, 1) for s2 in (-1, 1)])


def lqr_gain() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return (K, P) of the DARE with u = K x (private to the tests, scipy only)."""
    P = scipy.linalg.solve_discrete_are(A, B, Q, R)
    K = -np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    return K, P


def mrpi_outer(AK: NDArray[np.float64], s: int = 12, scale: float = 1.0) -> Polytope:
    """Return scale * (1 - alpha)^-1 F_s (Raković et al. 2005), an RPI set of (AK, W).

    F_s is built from vertex sums (2-D hull); any scale >= 1 of an RPI set containing W
    (0 in W) is again RPI, so larger terminal sets can be made from it.
    """
    pts = np.zeros((1, 2))
    for i in range(s):
        Vi = W_VERTICES @ np.linalg.matrix_power(AK, i).T
        pts = (pts[:, None, :] + Vi[None, :, :]).reshape(-1, 2)
        pts = pts[ConvexHull(pts).vertices]
    As = np.linalg.matrix_power(AK, s)
    # alpha°(s) = max_i h_W((A^s)' f_i) / g_i for the box W (f_i = ±e_i, g_i = 0.25).
    alpha = max(float(np.abs(As[r]).sum() * 0.25 / 0.25) for r in range(2))
    assert alpha < 1.0
    return Polytope.from_vertices(pts * (scale / (1.0 - alpha)))
