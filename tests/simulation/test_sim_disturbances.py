"""Tests of the disturbance models."""

from __future__ import annotations

import numpy as np
import pytest

from selftrig.control.base import Certificate, Decision
from selftrig.errors import InvalidInputError
from selftrig.sets import Polytope
from selftrig.simulation import (
    Callable,
    DisturbanceContext,
    Fixed,
    TruncatedGaussian,
    Uniform,
    Vertices,
    WorstCase,
    disturbance_from_name,
)

BOX = Polytope.box([-1.0, -2.0], [1.0, 2.0])
TRIANGLE = Polytope.from_vertices([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
# A rotated square: not axis-aligned, so Uniform must triangulate.
DIAMOND = Polytope.from_vertices([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])


def draw(model, W, n, seed=0, context=None):
    rng = np.random.default_rng(seed)
    return np.array([model.sample(0, W, rng, context) for _ in range(n)])


@pytest.mark.parametrize("W", [BOX, TRIANGLE, DIAMOND], ids=["box", "triangle", "diamond"])
def test_uniform_stays_in_W(W):
    """Every uniform sample lies in W (exact membership, no slack)."""
    S = draw(Uniform(), W, 3000)
    assert np.all(W.violation(S) <= 1e-12)


@pytest.mark.parametrize(("W", "centre"), [(BOX, [0.0, 0.0]), (TRIANGLE, [1 / 3, 1 / 3]),
                                           (DIAMOND, [0.0, 0.0])],
                         ids=["box", "triangle", "diamond"])
def test_uniform_mean_is_centroid(W, centre):
    """The sample mean approaches the centroid (std of the mean here is < 0.02)."""
    S = draw(Uniform(), W, 4000, seed=1)
    np.testing.assert_allclose(S.mean(axis=0), centre, atol=0.06, rtol=0)


def test_uniform_covers_subregions_by_area():
    """The fraction of samples in a sub-triangle equals its area fraction (uniformity)."""
    S = draw(Uniform(), TRIANGLE, 8000, seed=2)
    # {x + y <= 1/2} has 1/4 of the triangle's area; {x >= 1/2} has 1/4 too.
    np.testing.assert_allclose(np.mean(S.sum(axis=1) <= 0.5), 0.25, atol=0.02, rtol=0)
    np.testing.assert_allclose(np.mean(S[:, 0] >= 0.5), 0.25, atol=0.02, rtol=0)
    # Diamond: the quadrant x >= 0, y >= 0 holds a quarter of the area.
    D = draw(Uniform(), DIAMOND, 8000, seed=3)
    np.testing.assert_allclose(np.mean((D[:, 0] >= 0) & (D[:, 1] >= 0)), 0.25, atol=0.02,
                               rtol=0)


def test_uniform_degenerate_sets():
    """{0} returns 0; a segment and a flat square are sampled inside, within their hull."""
    rng = np.random.default_rng(0)
    assert np.array_equal(Uniform().sample(0, Polytope.point([0.0, 0.0]), rng), [0.0, 0.0])
    seg = Polytope.from_vertices([[0.0, 0.0], [1.0, 2.0]])
    S = draw(Uniform(), seg, 2000)
    np.testing.assert_allclose(S[:, 1], 2 * S[:, 0], atol=1e-12, rtol=0)
    np.testing.assert_allclose(S[:, 0].mean(), 0.5, atol=0.03, rtol=0)
    flat = Polytope.from_vertices([[0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 1.0]])
    F = draw(Uniform(), flat, 2000)
    assert flat.contains(F).all()
    np.testing.assert_allclose(F.mean(axis=0), [0.5, 0.5, 1.0], atol=0.03, rtol=0)


def test_uniform_rejection_and_hit_and_run_fallbacks():
    """Above the triangulation limit, rejection (then hit-and-run) still stays inside W."""
    # A 7-D cross-polytope is not a box and exceeds the triangulation dimension.
    V = np.vstack([np.eye(7), -np.eye(7)])
    P = Polytope.from_vertices(V)
    S = draw(Uniform(max_tries=20_000), P, 40)
    assert P.contains(S).all()
    H = draw(Uniform(max_tries=1), P, 40)  # forces hit-and-run almost always
    assert P.contains(H).all()
    assert np.abs(H).sum(axis=1).max() <= 1 + 1e-9


def test_uniform_same_seed_same_samples():
    """Sampling is a function of the generator state only."""
    assert np.array_equal(draw(Uniform(), DIAMOND, 50, seed=7), draw(Uniform(), DIAMOND, 50,
                                                                        seed=7))


def test_vertices_returns_vertices_and_all_of_them():
    """Bang-bang samples are vertices of W and every vertex appears."""
    S = draw(Vertices(), BOX, 400)
    corners = {(sx, sy) for sx in (-1.0, 1.0) for sy in (-2.0, 2.0)}
    assert {tuple(s) for s in S} == corners


def _ctx(k, row, step, sets, kind="state", problem=None):
    cert = Certificate(binding_step=step, binding_row=row, binding_kind=kind, margin=0.1)
    dec = Decision(u=np.zeros(1), inputs=np.zeros((1, 1)), hold=1, next_sample=k + 1,
                   certificate=cert)
    return DisturbanceContext(k=k, x=np.zeros(2), decision=dec, problem=problem, sets=sets)


def test_worst_case_picks_the_maximiser():
    """With j = k + 1 the model returns argmax_v a'v over the vertices of W."""
    X = Polytope(np.array([[2.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]), np.array([5.0, 1.0, 1.0]))
    sets = [X, X, X]
    for row in range(3):
        a = X.A[row]
        w = WorstCase().sample(0, DIAMOND, np.random.default_rng(0), _ctx(0, row, 1, sets))
        V = DIAMOND.vertices()
        assert a @ w == pytest.approx(np.max(V @ a), abs=1e-12)
    w = WorstCase().sample(0, DIAMOND, np.random.default_rng(0), _ctx(0, 0, 1, sets))
    np.testing.assert_allclose(w, [1.0, 0.0], atol=1e-12, rtol=0)


def test_worst_case_propagates_through_dynamics(problem):
    """For j = k + 2 the direction is A' a (w_k reaches x_{k+2} through A_{k+1})."""
    X = Polytope(np.array([[0.0, 1.0]]), np.array([10.0]))  # a = e2; A' e2 = (0, 1)
    Y = Polytope(np.array([[1.0, 0.0]]), np.array([10.0]))  # a = e1; A' e1 = (1, 1)
    W = Polytope.from_vertices([[1.0, -0.9], [0.0, 0.8], [-1.0, 0.0]])
    rng = np.random.default_rng(0)
    # One step: a = e1 picks (1, -0.9). Two steps: A'e1 = (1, 1) scores 0.1, 0.8, -1 -> (0, 0.8).
    w1 = WorstCase().sample(0, W, rng, _ctx(0, 0, 1, [Y, Y, Y], problem=problem))
    w2 = WorstCase().sample(0, W, rng, _ctx(0, 0, 2, [Y, Y, Y], problem=problem))
    np.testing.assert_allclose(w1, [1.0, -0.9], atol=1e-12, rtol=0)
    np.testing.assert_allclose(w2, [0.0, 0.8], atol=1e-12, rtol=0)
    w3 = WorstCase().sample(0, W, rng, _ctx(0, 0, 2, [X, X, X], problem=problem))
    np.testing.assert_allclose(w3, [0.0, 0.8], atol=1e-12, rtol=0)


@pytest.mark.parametrize("case", ["none", "input", "past", "row"])
def test_worst_case_falls_back_to_a_vertex(case):
    """Without a usable state certificate the model returns some vertex of W."""
    sets = [BOX, BOX]
    ctx = {"none": None, "input": _ctx(0, 0, 1, sets, kind="input"),
           "past": _ctx(1, 0, 1, sets), "row": _ctx(0, 99, 1, sets)}[case]
    assert WorstCase().direction(0 if case != "past" else 1, ctx) is None
    w = WorstCase().sample(0, BOX, np.random.default_rng(0), ctx)
    assert np.allclose(np.abs(w), [1.0, 2.0])


def test_truncated_gaussian_in_W_and_centred():
    """Samples lie in W and, for a symmetric box, centre at 0; large sigma fails loudly."""
    S = draw(TruncatedGaussian(0.5), BOX, 3000)
    assert BOX.contains(S).all()
    np.testing.assert_allclose(S.mean(axis=0), [0.0, 0.0], atol=0.05, rtol=0)
    assert S[:, 0].std() < 0.5  # truncation shrinks the spread below sigma
    with pytest.raises(InvalidInputError, match="sigma"):
        draw(TruncatedGaussian(1e6, max_tries=20), TRIANGLE, 5)
    with pytest.raises(InvalidInputError, match="sigma"):
        TruncatedGaussian(-1.0)


def test_fixed_and_callable():
    """Fixed replays its sequence and refuses k beyond it; Callable forwards to fn."""
    seq = np.array([[0.1, 0.2], [0.3, 0.4]])
    f = Fixed(seq)
    assert np.array_equal(f.sample(1, BOX, np.random.default_rng(0)), [0.3, 0.4])
    with pytest.raises(InvalidInputError, match="length 2"):
        f.sample(2, BOX, np.random.default_rng(0))
    c = Callable(lambda k, W, rng, ctx: np.full(2, 0.01 * k), name="ramp")
    assert np.allclose(c.sample(3, BOX, np.random.default_rng(0)), [0.03, 0.03])
    assert c.to_dict()["name"] == "ramp"
    assert f.to_dict()["sequence"] == seq.tolist()


def test_disturbance_from_name():
    """Names map to models; unknown names and parameters raise naming them."""
    assert isinstance(disturbance_from_name("uniform"), Uniform)
    assert isinstance(disturbance_from_name("bang-bang"), Vertices)
    assert isinstance(disturbance_from_name("worst-case"), WorstCase)
    g = disturbance_from_name("gaussian", sigma=0.1)
    assert isinstance(g, TruncatedGaussian) and g.to_dict()["sigma"] == [0.1]
    with pytest.raises(InvalidInputError, match="unknown disturbance model"):
        disturbance_from_name("pink-noise")
    with pytest.raises(InvalidInputError, match="sigmaa"):
        disturbance_from_name("gaussian", sigmaa=0.1)
    with pytest.raises(InvalidInputError, match="requires the parameter `sigma`"):
        disturbance_from_name("gaussian")
