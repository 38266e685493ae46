"""Sets with huge coordinates: qhull runs on a power-of-two scaled copy (session 7).

scipy's qhull raises precision errors from about 1e60 and crashes the process (a
segmentation fault) from about 1e120 in 4-D and 5-D. ``_hv.qhull_scale`` divides such
point clouds by a power of two before every qhull call of ``hrep_of_points``,
``qhull_merged``, the polar route and ``volume()``, and ``Polytope`` enumerates the
vertices of a set that reaches beyond 2^64 on its exactly scaled copy. Dividing by a
power of two is exact, so the results must be the scaled results of the moderate set:
the same rows, the offsets and vertices times the scale.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import strategies
from selftrig.sets import Polytope, _hv
from selftrig.tolerance import DEFAULT_TOL

SCALES = [2.0**70, 2.0**200, 2.0**400, 2.0**1000]


def cloud(n: int, seed: int = 2) -> np.ndarray:
    """Twelve seeded points in general position."""
    return np.random.default_rng(seed).normal(size=(12, n))


def same_points(P: np.ndarray, Q: np.ndarray) -> bool:
    """The same point sets (as many rows, in any order), each within 1e-9 of the other's."""
    return P.shape == Q.shape and strategies.same_points(P, Q, tol=1e-9)


@pytest.mark.parametrize("n", [2, 3, 4, 5])
@pytest.mark.parametrize("s", SCALES)
def test_hull_of_huge_points_is_the_scaled_hull(n: int, s: float) -> None:
    """``hrep_of_points(s V)``: the rows of ``hrep_of_points(V)``, offsets times s (outward
    over the original points), extreme points times s."""
    V = cloud(n)
    A1, b1, e1 = _hv.hrep_of_points(V, DEFAULT_TOL)
    A2, b2, e2 = _hv.hrep_of_points(V * s, DEFAULT_TOL)
    assert np.array_equal(A1, A2)
    np.testing.assert_allclose(b2 / s, b1, rtol=1e-12)
    assert np.all(b2[:, None] >= A2 @ (V * s).T)  # outward, in the original units
    assert same_points(e2 / s, e1)


@pytest.mark.parametrize("n", [2, 3, 4, 5])
@pytest.mark.parametrize("s", SCALES)
def test_operations_on_huge_sets(n: int, s: float) -> None:
    """From vertices, vertices of the H-form, Minkowski sum, image: no crash, and the
    vertices are the moderate set's times s."""
    V = cloud(n)
    P0 = Polytope.from_vertices(V)
    big = Polytope.from_vertices(V * s)
    assert same_points(np.asarray(big.vertices()) / s, np.asarray(P0.vertices()))
    H = Polytope(P0.A, P0.b * s)  # H-form only: every vertex route on the scaled copy
    assert same_points(np.asarray(H.vertices()) / s, np.asarray(P0.vertices()))
    S = P0.scale(s) + P0.scale(s)
    assert same_points(np.asarray(S.vertices()) / (2 * s), np.asarray(P0.vertices()))
    M = np.random.default_rng(5).normal(size=(max(n - 1, 1), n))
    image = M @ P0.scale(s)
    ref = M @ P0
    assert same_points(np.asarray(image.vertices()) / s, np.asarray(ref.vertices()))


@pytest.mark.parametrize("n", [2, 3, 4])
def test_volume_of_a_huge_set(n: int) -> None:
    """``volume()`` of a huge set is the moderate set's times s^n, inf when that
    overflows."""
    V = cloud(n)
    P0 = Polytope.from_vertices(V)
    s = 2.0**70
    assert math.isclose(Polytope.from_vertices(V * s).volume(), P0.volume() * s**n,
                        rel_tol=1e-9)
    assert Polytope.from_vertices(V * 2.0**1000).volume() == math.inf


def test_qhull_scale() -> None:
    """A power of two above max |P| beyond 2^64; 1.0 for moderate, empty or non-finite
    input."""
    assert _hv.qhull_scale(np.array([[1e10, -3.0]])) == 1.0
    assert _hv.qhull_scale(np.zeros((0, 2))) == 1.0
    assert _hv.qhull_scale(np.array([[np.inf, 1.0]])) == 1.0
    s = _hv.qhull_scale(np.array([[-3e30, 1.0]]))
    assert s == 2.0 ** math.frexp(3e30)[1] and 3e30 <= s < 6e30


@pytest.mark.parametrize("backend", ["auto", "qhull", "cdd"])
def test_enumeration_route_of_a_huge_set(backend: str) -> None:
    """The general enumeration (no closed form: 5-D, 60 rows) of a set scaled by 2^200:
    the moderate set's vertices times the scale, its emptiness and boundedness decided on
    the scaled copy (HiGHS rejects the original's bounds)."""
    rng = np.random.default_rng(8)
    V = rng.normal(size=(40, 5))
    P0 = Polytope.from_vertices(V)
    s = 2.0**200
    big = Polytope(P0.A, P0.b * s)
    got = np.asarray(big.vertices(backend=backend)) / s
    assert same_points(got, np.asarray(P0.vertices()))
    # a_0 x >= (b_0 + 1) s beside a_0 x <= b_0 s: empty
    empty = Polytope(np.vstack([P0.A, -P0.A[:1]]), np.concatenate([P0.b, -P0.b[:1] - 1.0]) * s)
    assert np.asarray(empty.vertices(backend=backend)).shape == (0, 5)
