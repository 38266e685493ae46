"""Property-based tests of the geometric identities (STYLE B6), hypothesis profile `ci`."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from selftrig.sets import Polytope
from strategies import directions, hrep_only, matrices, polytopes, small_polytopes

TOL = dict(rtol=1e-6, atol=1e-6)


@given(st.data())
def test_support_of_minkowski_sum(data: st.DataObject) -> None:
    """h_{P⊕Q}(d) = h_P(d) + h_Q(d)."""
    n = data.draw(st.integers(2, 3))
    P = data.draw(polytopes(dim=n))
    Q = data.draw(polytopes(dim=n, points=st.integers(3, 6)))
    D = data.draw(directions(n))
    S = hrep_only(P + Q)
    np.testing.assert_allclose(S.support(D), P.support(D) + Q.support(D), **TOL)


@given(st.data())
def test_support_of_linear_image(data: st.DataObject) -> None:
    """h_{MP}(d) = h_P(M'd) for square, singular and non-square M."""
    n = data.draw(st.integers(2, 3))
    p = data.draw(st.integers(1, 4))
    rank = data.draw(st.one_of(st.none(), st.integers(1, min(n, p))))
    M = data.draw(matrices(p, n, rank))
    P = data.draw(polytopes(dim=n))
    D = data.draw(directions(p))
    Y = hrep_only(M @ P)
    np.testing.assert_allclose(Y.support(D), P.support(D @ M), **TOL)


@given(st.data())
def test_pontryagin_then_sum_is_inside(data: st.DataObject) -> None:
    """(P ⊖ Q) ⊕ Q ⊆ P."""
    n = data.draw(st.integers(2, 3))
    P = data.draw(polytopes(dim=n))
    Q = data.draw(small_polytopes(n))
    R = P.pontryagin_difference(Q)
    if R.is_empty():
        # then no translate of Q fits: the Chebyshev radius of P is below Q's inradius
        assert P.chebyshev_ball()[1] <= Q.support(np.vstack([np.eye(n), -np.eye(n)])).max()
        return
    assert (R + Q).is_subset(P)


@given(polytopes(dim=st.integers(2, 4)))
def test_self_difference_is_a_point(P: Polytope) -> None:
    """P ⊖ P = {0}: non-empty, a single point (peers.md §3.4; MPT returns ∅)."""
    R = P.pontryagin_difference(P)
    assert not R.is_empty()
    V = R.vertices()
    np.testing.assert_allclose(V, np.zeros((1, P.dim)), atol=1e-7)


@given(st.data())
def test_cancellation_law(data: st.DataObject) -> None:
    """(P ⊕ Q) ⊖ Q = P for compact convex P, Q."""
    n = data.draw(st.integers(2, 3))
    P = data.draw(polytopes(dim=n))
    Q = data.draw(polytopes(dim=n, points=st.integers(3, 6)))
    R = hrep_only(P + Q).pontryagin_difference(Q)
    assert R.is_equivalent(P)


@given(polytopes(dim=st.integers(2, 4), hrep=st.just(True)))
def test_h_to_v_to_h_round_trip(P: Polytope) -> None:
    """H -> V -> H gives an equivalent set and every vertex lies in P."""
    V = P.vertices()
    assert P.contains(V).all()
    assert Polytope.from_vertices(V).is_equivalent(P)


@given(polytopes(dim=st.integers(2, 4), hrep=st.just(True)))
def test_vertices_on_at_least_n_facets(P: Polytope) -> None:
    """Each vertex of the minimal H-rep touches >= n facets, each facet >= n vertices."""
    Pm = P.minimal()
    V = Pm.vertices()
    act = np.abs(V @ Pm.A.T - Pm.b) <= 1e-7
    assert np.all(act.sum(axis=1) >= P.dim)
    assert np.all(act.sum(axis=0) >= P.dim)


@given(polytopes(dim=st.integers(2, 4), hrep=st.just(True)))
def test_qhull_and_cdd_agree(P: Polytope) -> None:
    """qhull and cdd vertex enumerations describe the same set."""
    Vq = P.vertices("qhull")
    Vc = P.vertices("cdd")
    assert Vq.shape[0] == Vc.shape[0]
    assert Polytope.from_vertices(Vq).is_equivalent(Polytope.from_vertices(Vc))


@given(st.data())
def test_preimage_rank_deficient(data: st.DataObject) -> None:
    """pre_M(P) agrees with {x : A M x <= b - A t} and is unbounded for singular M."""
    n = data.draw(st.integers(2, 4))
    r = data.draw(st.integers(1, n - 1))
    M = data.draw(matrices(n, n, r))
    P = data.draw(polytopes(dim=n))
    c = P.chebyshev_ball()[0]
    t = c - M @ c  # keeps the pre-image non-empty (contains c)
    R = P.preimage(M, t)
    direct = Polytope(P.A @ M, P.b - P.A @ t)
    assert R.is_equivalent(direct)
    assert not R.is_empty()
    assert not R.is_bounded()
    rng = np.random.default_rng(data.draw(st.integers(0, 2**31)))
    X = c + rng.normal(size=(300, n))
    np.testing.assert_array_equal(R.contains(X), P.contains(X @ M.T + t))


@given(st.data())
def test_projection_methods_agree(data: st.DataObject) -> None:
    """Fourier-Motzkin projection equals vertex projection on random 3-D/4-D sets."""
    n = data.draw(st.integers(3, 4))
    P = data.draw(polytopes(dim=n, points=st.integers(6, 12), hrep=st.just(True)))
    k = data.draw(st.integers(1, min(3, n - 1)))
    drop = data.draw(st.lists(st.integers(0, n - 1), min_size=k, max_size=k, unique=True))
    E_fm = P.eliminate(drop)
    E_v = P.eliminate(drop, method="vertices")
    assert E_fm.is_equivalent(E_v)
    keep = [j for j in range(n) if j not in drop]
    D = data.draw(directions(len(keep)))
    Dfull = np.zeros((D.shape[0], n))
    Dfull[:, keep] = D
    np.testing.assert_allclose(E_fm.support(D), P.support(Dfull), **TOL)


@given(st.data())
def test_intersection_is_subset(data: st.DataObject) -> None:
    """P ∩ Q ⊆ P and P ∩ Q ⊆ Q."""
    n = data.draw(st.integers(2, 3))
    P = data.draw(polytopes(dim=n))
    Q = data.draw(polytopes(dim=n))
    R = P & Q
    assert R.is_subset(P) and R.is_subset(Q)


@given(polytopes(dim=st.integers(2, 3)), st.floats(0.1, 10.0), st.data())
def test_support_scales(P: Polytope, alpha: float, data: st.DataObject) -> None:
    """h_{αP}(d) = α h_P(d) for α > 0."""
    D = data.draw(directions(P.dim))
    np.testing.assert_allclose(P.scale(alpha).support(D), alpha * P.support(D), **TOL)
