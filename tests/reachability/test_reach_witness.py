"""The Minkowski route's witness inputs (``_step.SumWitness``): valid, no SVD per vertex."""

from __future__ import annotations

import numpy as np

from selftrig.reachability import _exact, _step
from selftrig.sets import Polytope
from selftrig.tolerance import DEFAULT_TOL


def test_barycentric_weights_reproduce_the_point():
    """Weights of points of random facet simplices (3-6 D) sum to 1 and rebuild the point."""
    rng = np.random.default_rng(7)
    for n in (2, 3, 4, 6):
        P = rng.normal(size=(50, n, n))
        lam_true = rng.dirichlet(np.ones(n), size=50)
        y = np.einsum("rk,rkj->rj", lam_true, P)
        # the facet normal: orthogonal to the simplex's edges
        G = np.array([np.linalg.svd(p[1:] - p[0])[2][-1] for p in P])
        lam = _step._barycentric(P, G, y)
        assert np.allclose(lam.sum(axis=1), 1.0)
        assert np.allclose(lam, lam_true, atol=1e-8)


def test_barycentric_degenerate_simplex_falls_back_to_least_squares():
    """A flat simplex (two equal points) gives finite weights that still rebuild the point."""
    P = np.array([[[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 0.0, 1.0]]])
    y = np.array([[0.5, 0.0, 1.0]])
    lam = _step._barycentric(P, np.array([[0.0, 0.0, 1.0]]), y)
    assert np.all(np.isfinite(lam))
    assert np.allclose(lam @ P[0], y[0]) and np.isclose(lam.sum(), 1.0)


def test_sum_witness_certifies_every_vertex_without_lps():
    """3-D, two inputs: every vertex of P ∩ X gets a witness input with slack >= 0."""
    rng = np.random.default_rng([20240611, 3, 2])
    A = rng.normal(size=(3, 3))
    B = rng.normal(size=(3, 2))
    U = Polytope.box(-np.ones(2), np.ones(2))
    X = Polytope.box(-2 * np.ones(3), 2 * np.ones(3))  # cuts the sum: faces of M too
    Q = Polytope.box(-np.ones(3), np.ones(3))
    info = _step.predecessor_info(Q, A, B, U, within=X, tol=DEFAULT_TOL, prefer="minkowski")
    assert info.method == "minkowski" and info.witness is not None
    V = np.asarray(info.set.vertices())
    Uw = info.witness(V, A)
    assert not np.isnan(Uw).any()
    s = _exact._slack(V, Uw, A, B, Q, U, X)
    assert s.min() >= -1e-9
    cert = _exact.certify_set(info.set, Q, A, B, U, X, k=0, margin=0.0, tol=DEFAULT_TOL,
                              witness=info.witness, method="minkowski")
    assert cert.ok and cert.lp_solves == 0
