"""Issue #16 (session 5): the cheaper operation routes against independent LP checks.

* ``_lp.feasible_bases`` / ``bases_support`` (closed-form 2-3-D adjugates, one certified
  basis per direction, measured residual, outward rounding) -- the supports of a fresh
  Pontryagin subtrahend -- against scipy's ``linprog`` on the defining rows;
* ``_hv.polygon_sum`` (edge merging with the bisector check) and the full-dimensional
  ``hrep_of_points`` route (qhull's merged facets, the Gram test) against LP supports of
  the operands;
* ``_hv._merge_parallel``'s hash test against ``dedupe_rows``;
* planted faults (a corrupted inverse, an H-representation missing an edge, a hash
  collision) that the checks must catch.

Every random source is a seeded numpy Generator; hypothesis draws the seeds.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.typing import NDArray
from set_cases import scipy_support, unit

from selftrig.sets import Polytope, _hv, _lp
from selftrig.tolerance import DEFAULT_TOL
from strategies import same_points

Arr = NDArray[np.float64]
seeds = st.integers(0, 2**32 - 1)


def dirs(rng: np.random.Generator, n: int, k: int = 20) -> Arr:
    """Seeded unit directions with the axes."""
    return unit(np.vstack([np.eye(n), -np.eye(n), rng.normal(size=(k, n))]))


def subtrahend(rng: np.random.Generator, n: int, kind: str) -> tuple[Arr, Arr]:
    """Unit rows of a small set of the given kind (degenerate ones included)."""
    if kind == "cross":  # the cross-polytope: every vertex on 2^(n-1) facets (non-simple)
        S = np.array(np.meshgrid(*[[-1.0, 1.0]] * n)).reshape(n, -1).T
        A, b = unit(S), np.full(S.shape[0], 1.0 / np.sqrt(n)) * rng.uniform(0.2, 2.0)
    elif kind == "pyramid":  # a square pyramid's apex lies on 2^(n-1) facets
        P = Polytope.from_vertices(np.vstack([
            np.array(np.meshgrid(*[[-1.0, 1.0]] * (n - 1))).reshape(n - 1, -1).T @ np.eye(
                n - 1, n), 2.0 * np.eye(n)[-1]]))
        A, b = np.array(P.A), np.array(P.b)
    elif kind == "box":
        lo = rng.normal(size=n)
        A = np.vstack([np.eye(n), -np.eye(n)])
        b = np.concatenate([lo + rng.uniform(0.1, 1.0, size=n), -lo])
    elif kind == "flat":  # a slab of zero width: the equality pair x_n = c
        V = rng.normal(size=(n + 3, n))
        V[:, -1] = 0.3
        P = Polytope.from_vertices(V)
        A, b = np.array(P.A), np.array(P.b)
    elif kind == "point":
        x = rng.normal(size=n)
        A = np.vstack([np.eye(n), -np.eye(n)])
        b = np.concatenate([x, -x])
    else:  # "random": the hull of a few points
        P = Polytope.from_vertices(rng.normal(size=(n + 1 + int(rng.integers(0, 5)), n)))
        A, b = np.array(P.A), np.array(P.b)
    return A, b


KINDS = ("random", "cross", "pyramid", "box", "flat", "point")


@given(seeds, st.integers(2, 5), st.sampled_from(KINDS))
def test_bases_support_is_proven_and_tight(seed: int, n: int, kind: str) -> None:
    """Decided values are never below the LP support and within 1e-9 (1 + |h|) of it."""
    rng = np.random.default_rng(seed)
    A, b = subtrahend(rng, n, kind)
    D = dirs(rng, n)
    got = _lp.basis_support(A, b, D)
    if got is None:  # declined (too many bases): nothing decided
        return
    h, ok = got
    truth = scipy_support(A, b, D)
    assert ok.mean() >= 0.9  # the optimal basis is found for nearly every direction
    scale = 1.0 + np.abs(truth[ok])
    # the unsafe side: a value below the true support (beyond HiGHS's own 1e-7)
    assert np.all(h[ok] >= truth[ok] - 1e-7 * scale)
    assert np.all(h[ok] <= truth[ok] + 1e-7 * scale)
    # against the exact support from a known vertex list where there is one
    if kind in ("box", "point", "cross"):
        V = Polytope(A, b).vertices()
        exact = (D @ V.T).max(axis=1)
        assert np.all(h[ok] >= exact[ok] - 1e-13 * (1.0 + np.abs(exact[ok])))
        assert np.all(h[ok] <= exact[ok] + 1e-9 * (1.0 + np.abs(exact[ok])))


@given(seeds, st.integers(2, 3))
def test_closed_form_adjugates_match_lapack(seed: int, n: int) -> None:
    """The 2-D and 3-D closed-form determinants and inverses agree with LAPACK's."""
    rng = np.random.default_rng(seed)
    A = unit(rng.normal(size=(7, n)))
    M, det, adj = _lp._adjugates(A, 7, n)
    Mm = M.reshape(-1, n, n)
    np.testing.assert_allclose(det, np.linalg.det(Mm), atol=1e-13)
    good = np.abs(det) > 1e-3
    np.testing.assert_allclose(adj.reshape(-1, n, n)[good] / det[good, None, None],
                               np.linalg.inv(Mm[good]).transpose(0, 2, 1), atol=1e-9)


def test_unbounded_and_empty_subtrahends() -> None:
    """Unbounded directions stay undecided; an empty set has no feasible basis."""
    A = np.array([[0.0, -1.0], [0.0, 1.0], [-1.0, 0.0]])  # the half-strip x >= 0, 0 <= y <= 1
    b = np.array([0.0, 1.0, 0.0])
    got = _lp.basis_support(A, b, np.array([[0.0, 1.0], [0.0, -1.0], [1.0, 0.0]]))
    assert got is not None
    h, ok = got
    assert ok[0] and h[0] == pytest.approx(1.0, abs=1e-12)
    assert ok[1] and h[1] == pytest.approx(0.0, abs=1e-12)
    assert not ok[2] and np.isnan(h[2])  # +x is unbounded: undecided, not a number
    E = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]])
    assert _lp.feasible_bases(E, np.array([-1.0, -1.0, 1.0])) is None


@pytest.mark.parametrize("n", [2, 3, 4])
def test_planted_inaccurate_inverse_is_caught(n: int, monkeypatch: pytest.MonkeyPatch
                                              ) -> None:
    """Basis inverses planted 1e-6 too small shrink every basic point and multiplier:
    without the measured residual the certificate would accept supports 1e-6 too small
    (the unsafe side); with it those directions stay undecided (or are still valid)."""
    rng = np.random.default_rng(11)
    V0 = rng.normal(size=(n + 3, n))  # few points: few facets, few bases
    P0 = Polytope.from_vertices(V0 - V0.mean(axis=0))
    A, b = np.array(P0.A), np.array(P0.b)
    assert np.all(b > 0.0)  # the origin is inside: shrunken basic points stay feasible
    D = dirs(rng, n)
    truth = scipy_support(A, b, D)
    shrink = 1.0 - 1e-6
    if n <= 3:
        real = _lp._adjugates

        def shrunk(A_: Arr, m: int, k: int) -> tuple[Arr, Arr, Arr]:
            M, det, adj = real(A_, m, k)
            return M, det, adj * shrink

        monkeypatch.setattr(_lp, "_adjugates", shrunk)
    else:
        solve = np.linalg.solve
        monkeypatch.setattr(np.linalg, "solve", lambda M, R: solve(M, R) * shrink)
    bases = _lp.feasible_bases(A, b)
    assert bases is not None
    X, _, _, aux = bases
    # the fault is real: the plain dual values are too small by about 1e-6 |h|
    naive = (X @ D.T).max(axis=0)
    assert np.all(naive < truth - 1e-8)
    assert float(aux[:, 0].min()) > 1e-7  # ... and the residual sees it
    got = _lp.bases_support(bases, D)
    assert got is not None
    h, ok = got
    assert np.all(h[ok] >= truth[ok] - 1e-9 * (1.0 + np.abs(truth[ok])))


@given(seeds, st.integers(2, 5), st.sampled_from(KINDS))
def test_difference_with_fresh_subtrahend(seed: int, n: int, kind: str) -> None:
    """P ⊖ Q (Q built fresh from rows) keeps P's rows with offsets b - h_Q from LPs;
    never larger than the true difference."""
    rng = np.random.default_rng(seed)
    P = Polytope.from_vertices(rng.normal(size=(12, n)) * 2.0)
    AQ, bQ = subtrahend(rng, n, kind)
    Pf = Polytope(np.array(P.A), np.array(P.b))  # fresh: no cached facts
    R = Pf.pontryagin_difference(Polytope(AQ, bQ))
    truth = np.array(Pf.b) - scipy_support(AQ, bQ, np.array(Pf.A))
    np.testing.assert_array_equal(R.A, Pf.A)
    assert np.all(np.array(R.b) <= truth + 1e-7 * (1.0 + np.abs(truth)))
    assert np.all(np.array(R.b) >= truth - 1e-7 * (1.0 + np.abs(truth)))


def polygon(rng: np.random.Generator, k: int, kind: str) -> Polytope:
    """A polygon given by its vertices (random, a rotated box, or a segment)."""
    if kind == "box":
        c, s = np.cos(0.3), np.sin(0.3)
        V = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float) * rng.uniform(0.2, 2.0, 2)
        return Polytope.from_vertices(V @ np.array([[c, -s], [s, c]]))
    if kind == "segment":
        return Polytope.from_vertices(np.array([[0.0, 0.0], rng.normal(size=2)]))
    return Polytope.from_vertices(rng.normal(size=(k, 2)))


@given(seeds, st.integers(3, 30), st.integers(3, 30),
       st.sampled_from(("random", "box", "segment")), st.sampled_from(("random", "box")),
       st.booleans())
def test_polygon_sum_route(seed: int, k1: int, k2: int, kind1: str, kind2: str,
                           fresh: bool) -> None:
    """2-D P ⊕ Q by edge merging: every row is valid for the true sum (contains it), the
    supports equal h_P + h_Q from LPs, the rows are irredundant, the vertices are cached."""
    rng = np.random.default_rng(seed)
    P, Q = polygon(rng, k1, kind1), polygon(rng, k2, kind2)
    if fresh:  # H-only operands: their vertices come from the LP-free sweep
        P, Q = Polytope(np.array(P.A), np.array(P.b)), Polytope(np.array(Q.A), np.array(Q.b))
    S = P + Q
    G, g = np.array(S.A), np.array(S.b)
    A1, b1, A2, b2 = (np.array(x) for x in (P.A, P.b, Q.A, Q.b))
    hG = scipy_support(A1, b1, G) + scipy_support(A2, b2, G)
    assert np.all(g >= hG - 1e-12 * (1.0 + np.abs(hG)))  # nothing of the sum cut off
    assert np.all(g <= hG + 1e-9 * (1.0 + np.abs(hG)))
    D = dirs(rng, 2)
    truth = scipy_support(A1, b1, D) + scipy_support(A2, b2, D)
    np.testing.assert_allclose(S.support(D), truth, atol=1e-7 * (1 + np.abs(truth).max()))
    assert S._facts.minimal and S.minimal().n_constraints == S.n_constraints
    V = S.vertices()
    assert np.all(g + 1e-9 >= V @ G.T)


def test_polygon_sum_planted_missing_edge_is_caught() -> None:
    """Rows that miss an edge normal of an operand describe a larger set: the bisector
    check must refuse them (the caller then takes the hull route)."""
    rng = np.random.default_rng(3)
    P, Q = polygon(rng, 9, "random"), polygon(rng, 7, "random")
    A1, V1, A2, V2 = np.array(P.A), np.array(P.vertices()), np.array(Q.A), np.array(Q.vertices())
    assert _hv.polygon_sum(A1, V1, A2, V2) is not None
    assert _hv.polygon_sum(A1[1:], V1, A2, V2) is None  # one facet of P dropped


@given(seeds, st.integers(3, 5), st.sampled_from(("sum", "cube", "elongated")))
def test_full_dimensional_hull_route(seed: int, n: int, kind: str) -> None:
    """hrep_of_points on full-dimensional points: rows contain every point (outward),
    are the facets of the hull (no duplicates, LP-tight), and the extreme points match."""
    rng = np.random.default_rng(seed)
    if kind == "cube":  # every facet triangulated by qhull: merged rows must be exact
        V = np.array(np.meshgrid(*[[0.0, 1.0]] * n)).reshape(n, -1).T
        V = np.vstack([V, rng.uniform(0.2, 0.8, size=(5, n))])
    else:
        V = rng.normal(size=(12, n))
        if kind == "sum":
            V = (V[:, None, :] + 0.3 * rng.normal(size=(5, n))[None, :, :]).reshape(-1, n)
        else:
            V[:, 0] *= 50.0
    A, b, ext = _hv.hrep_of_points(V, DEFAULT_TOL)
    assert np.all(b >= V @ A.T)  # exactly, after the outward rounding
    key = np.round(A * 1e9)
    assert np.unique(key, axis=0).shape[0] == A.shape[0]  # no parallel duplicates
    h = (A @ V.T).max(axis=1)
    np.testing.assert_allclose(b, h, atol=1e-12)
    from scipy.spatial import ConvexHull
    assert sorted(map(tuple, ext.tolist())) == sorted(
        map(tuple, V[ConvexHull(V).vertices].tolist()))
    if kind == "cube":
        assert A.shape[0] == 2 * n


@given(seeds, st.integers(2, 6), st.booleans())
def test_merge_parallel_hash_matches_dedupe(seed: int, n: int, planted: bool) -> None:
    """``_merge_parallel``'s hash test (no two rows in one 1e-12 cell) against
    ``dedupe_rows``' ``np.unique`` on the same grid: the same rows, in the same order,
    smallest b kept; with planted duplicates (shifted by less than the grid) and without."""
    from selftrig.sets._redundancy import dedupe_rows

    rng = np.random.default_rng(seed)
    A = unit(rng.normal(size=(30, n)))
    b = rng.uniform(0.5, 2.0, size=30)
    if planted:
        k = rng.integers(0, 30, size=5)
        A = np.vstack([A, A[k] + 1e-15 * rng.normal(size=(5, n))])
        b = np.concatenate([b, b[k] + rng.uniform(-0.1, 0.1, size=5)])
    got = _hv._merge_parallel(A, b)
    ref = dedupe_rows(A, b, DEFAULT_TOL)
    np.testing.assert_array_equal(got[0], ref[0])
    np.testing.assert_array_equal(got[1], ref[1])


def test_merge_parallel_hash_collision_falls_back(monkeypatch: pytest.MonkeyPatch) -> None:
    """A planted hash collision (every cell hashed to 0) goes to the lexsort, which keeps
    the distinct rows: a collision never merges two different rows."""
    rng = np.random.default_rng(5)
    A = unit(rng.normal(size=(12, 3)))
    b = rng.uniform(0.5, 2.0, size=12)
    A = np.vstack([A, A[:2]])
    b = np.concatenate([b, b[:2] - 0.25])
    monkeypatch.setattr(_hv, "_CELL_KEY", np.zeros(64, dtype=np.int64))
    G, g = _hv._merge_parallel(A, b)
    assert G.shape[0] == 12
    # the tighter copies (rows 12, 13) survive; the survivors keep their order
    np.testing.assert_array_equal(G, A[2:])
    np.testing.assert_array_equal(g, b[2:])


@given(seeds, st.sampled_from([1.0, 1e-2, 1e-4, 1e-7, 0.0]))
def test_gram_test_agrees_with_eigenvalues(seed: int, thin: float) -> None:
    """The Python 3-D Gram test never calls a cloud round that eigvalsh would not."""
    rng = np.random.default_rng(seed)
    V = rng.normal(size=(30, 3)) * np.array([1.0, 1.0, thin])
    Vc = V - V.mean(axis=0)
    scale = max(1.0, float(np.abs(V).max()))
    ev = np.linalg.eigvalsh(Vc.T @ Vc)
    want = bool(ev[0] > 1e-6 * max(ev[-1], scale * scale * 1e-12) and ev[0] > 0.0)
    assert _hv._gram_round(Vc, 30, 3, scale) is want


@given(seeds, st.integers(3, 5))
def test_linear_image_onto_fewer_dims(seed: int, n: int) -> None:
    """M P for M of shape (n-1, n): supports equal h_P(M'd) from LPs and every row is
    valid for the true image."""
    rng = np.random.default_rng(seed)
    P0 = Polytope.from_vertices(rng.normal(size=(12, n)))
    A, b = np.array(P0.A), np.array(P0.b)
    M = rng.normal(size=(n - 1, n))
    Y = M @ Polytope(A, b)
    G, g = np.array(Y.A), np.array(Y.b)
    hG = scipy_support(A, b, G @ M)
    assert np.all(g >= hG - 1e-9 * (1.0 + np.abs(hG)))
    D = dirs(rng, n - 1)
    truth = scipy_support(A, b, D @ M)
    np.testing.assert_allclose(Y.support(D), truth, atol=1e-7 * (1 + np.abs(truth).max()))


@given(seeds, st.integers(1, 6), st.integers(0, 8))
def test_merge_identical_rows_is_exact(seed: int, n: int, copies: int) -> None:
    """``merge_identical_rows`` against brute force: rows with bit-identical normals
    merged to the smallest offset, nothing else touched (a normal moved by one ulp stays),
    the order kept."""
    rng = np.random.default_rng(seed)
    A = unit(rng.normal(size=(10, n)))
    b = rng.uniform(0.5, 2.0, size=10)
    k = rng.integers(0, 10, size=copies)
    A = np.vstack([A, A[k], np.nextafter(A[:1], 2.0)])  # exact copies, and a near one
    b = np.concatenate([b, b[k] + rng.uniform(-0.5, 0.5, size=copies), b[:1]])
    G, g = _hv.merge_identical_rows(A, b)
    keep = []
    for i in range(A.shape[0]):
        same = [j for j in range(A.shape[0]) if np.array_equal(A[j], A[i])]
        best = min(same, key=lambda j: (b[j], j))
        if best == i:
            keep.append(i)
    np.testing.assert_array_equal(G, A[keep])
    np.testing.assert_array_equal(g, b[keep])


def test_kernel_retry_after_merging_copies(monkeypatch: pytest.MonkeyPatch) -> None:
    """A 3-D box with loosened copies of its rows (the lines kernel declines three
    same-direction rows): the vertices come from the kernel on the merged rows."""
    from selftrig.sets import _lines3

    if not _lines3.HAVE_KERNEL:
        pytest.skip("compiled kernel not built")
    A = np.vstack([np.eye(3), -np.eye(3)])
    b = np.array([1.0, 2.0, 3.0, 0.0, 0.0, 0.0])
    A2 = np.vstack([A, A[[0, 0, 1, 4]]])
    b2 = np.concatenate([b, b[[0, 0, 1, 4]] + np.array([0.5, 1.0, 0.25, 2.0])])
    calls: list[int] = []
    real = _lines3.vertices_3d_fast

    def counted(A: Arr, b: Arr, tol: object) -> Arr | None:
        calls.append(A.shape[0])
        return real(A, b, tol)  # type: ignore[arg-type]

    monkeypatch.setattr(_lines3, "vertices_3d_fast", counted)
    V = Polytope(A2, b2).vertices()
    assert calls == [10, 6]
    want = np.array(np.meshgrid([0.0, 1.0], [0.0, 2.0], [0.0, 3.0])).reshape(3, -1).T
    assert sorted(map(tuple, np.round(V, 12))) == sorted(map(tuple, want))


@given(seeds, st.integers(1, 6), st.booleans())
def test_box_given_by_rows(seed: int, n: int, flat: bool) -> None:
    """A box given only by shuffled +-e_i rows (with looser copies, one side possibly
    degenerate): vertices are its corners, minimal() is its 2n tightest rows and is
    idempotent; from 4-D the box fact is learnt."""
    rng = np.random.default_rng(seed)
    lo = rng.uniform(-2.0, 0.0, size=n)
    hi = lo + rng.uniform(0.1, 2.0, size=n)
    if flat:
        hi[0] = lo[0]
    A = np.vstack([np.eye(n), -np.eye(n), np.eye(n), -np.eye(n)])
    b = np.concatenate([hi, -lo, hi + 0.5, -lo + 0.25])
    p = rng.permutation(A.shape[0])
    P = Polytope(A[p], b[p])
    V = P.vertices()
    want = Polytope.box(lo, hi).vertices()
    assert sorted(map(tuple, np.round(V, 12))) == sorted(map(tuple, np.round(want, 12)))
    M = P.minimal()
    assert M.n_constraints == 2 * n and M.minimal() is M
    assert M.is_equivalent(Polytope.box(lo, hi))
    if n >= 4:  # learnt before the basic kernel (2-D/3-D: the sweep or lines answer first)
        assert P._facts.box is not None


def test_not_a_box_and_empty_box() -> None:
    """A row with two non-zeros, or a coordinate bounded on one side only, is not a box
    (the general routes answer); lo > hi makes minimal() empty."""
    from selftrig.sets.polytope import _axis_box

    A = np.vstack([np.eye(2), -np.eye(2)])
    assert _axis_box(np.vstack([A, [[0.6, 0.8]]]), np.ones(5)) is None
    assert _axis_box(A[:3], np.ones(3)) is None
    assert Polytope(A, np.array([1.0, 1.0, -2.0, 0.0])).minimal().is_empty()
    half = Polytope([[1.0, 2.0]], [1.0])
    assert half.minimal() is half
    assert not half.is_empty() and not half.is_bounded()


def box_with_rows(rng: np.random.Generator, n: int, k: int, gap: float
                  ) -> tuple[Arr, Arr, Arr, Arr]:
    """A box's shuffled +-e_i rows and k random rows whose offset is the box's support
    (by LP, independent of the closed form) plus ``gap``."""
    from scipy.optimize import linprog

    lo = rng.uniform(-2.0, 0.0, size=n)
    hi = lo + rng.uniform(0.1, 2.0, size=n)
    G = unit(rng.normal(size=(k, n)))
    h = np.array([-linprog(-g, bounds=list(zip(lo, hi, strict=True)), method="highs").fun
                  for g in G])
    A = np.vstack([np.eye(n), -np.eye(n), G])
    b = np.concatenate([hi, -lo, h + gap])
    p = rng.permutation(A.shape[0])
    return A[p], b[p], lo, hi


@given(seeds, st.integers(2, 6), st.integers(1, 12), st.sampled_from([1e-6, 0.01, 1.0]))
def test_box_with_redundant_rows(seed: int, n: int, k: int, gap: float) -> None:
    """A box plus rows above its support (by gap): the vertices are its corners (as the
    cdd route finds them; from 4-D by the box fact), minimal() keeps the 2n box rows."""
    from selftrig.sets.polytope import _axis_box

    rng = np.random.default_rng(seed)
    A, b, lo, hi = box_with_rows(rng, n, k, gap)
    box = _axis_box(A, b, others=True)
    assert box is not None
    np.testing.assert_array_equal(box[0], lo)
    np.testing.assert_array_equal(box[1], hi)
    assert _axis_box(A, b) is None  # not without others
    P = Polytope(A, b)
    V = np.asarray(P.vertices())
    if _hv.have_cdd():
        ref = np.asarray(Polytope(A, b).vertices(backend="cdd"))
        assert same_points(V, ref, tol=1e-9)
    assert V.shape[0] == 2 ** n
    if n >= 4:  # 2-D/3-D: the sweep or the lines kernel answers first
        assert P._facts.box is not None
    M = Polytope(A, b).minimal()
    assert M.n_constraints == 2 * n and M.is_equivalent(Polytope.box(lo, hi))


@given(seeds, st.integers(2, 5), st.sampled_from([0.0, -1e-9, -1e-3]))
def test_box_with_a_touching_or_cutting_row(seed: int, n: int, gap: float) -> None:
    """A row tangent to the box (offset equal to its support) or cutting a corner is not
    proven redundant: no box fact, and the vertices are still right (the LP route)."""
    from selftrig.sets.polytope import _axis_box

    rng = np.random.default_rng(seed)
    lo = rng.uniform(-2.0, 0.0, size=n)
    hi = lo + rng.uniform(0.5, 2.0, size=n)
    g = unit(rng.uniform(0.2, 1.0, size=(1, n)))[0]  # all positive: the corner hi binds
    A = np.vstack([np.eye(n), -np.eye(n), g])
    b = np.concatenate([hi, -lo, [float(g @ hi) + gap]])
    assert _axis_box(A, b, others=True) is None
    P = Polytope(A, b)
    V = np.asarray(P.vertices())
    assert P._facts.box is None
    ref = np.asarray(Polytope(A, b).vertices(backend="qhull"))
    assert same_points(V, ref, tol=1e-7)
    if gap == -1e-3:  # the corner hi is cut off: n new vertices instead of one
        assert V.shape[0] == 2 ** n - 1 + n


@given(seeds, st.integers(2, 5), st.sampled_from(["same", "opposite", "free"]),
       st.floats(-2.0, 2.0), st.floats(-2.0, 2.0))
def test_two_rows_minimal_as_the_lp_route(seed: int, n: int, kind: str, b1: float,
                                          b2: float) -> None:
    """Two rows (the same normal, exactly opposite ones, or independent ones): minimal()
    in closed form keeps the rows the LP route keeps and gives the same set."""
    from selftrig.sets._redundancy import remove_redundant

    rng = np.random.default_rng(seed)
    a = unit(rng.normal(size=(1, n)))[0]
    a2 = {"same": a, "opposite": -a, "free": unit(rng.normal(size=(1, n)))[0]}[kind]
    A, b = np.vstack([a, a2]), np.array([b1, b2])
    if kind == "opposite" and b1 + b2 < 0.0:  # the LP route decides (empty, or thin)
        return
    M = Polytope(A, b).minimal()
    red = remove_redundant(np.array(Polytope(A, b).A), np.array(Polytope(A, b).b), DEFAULT_TOL)
    assert red is not None
    assert M.n_constraints == red[0].shape[0]
    assert M.minimal() is M
    assert M.is_equivalent(Polytope(A, b))


def test_empty_box_with_other_rows() -> None:
    """lo > hi on one side makes the set empty whatever the other rows are."""
    A = np.vstack([np.eye(2), -np.eye(2), unit(np.array([[1.0, 1.0]]))])
    P = Polytope(A, np.array([1.0, 1.0, -2.0, 0.0, 5.0]))
    assert P.minimal().is_empty()


@given(seeds, st.booleans(), st.integers(0, 6))
def test_flat_polygon_against_the_lp_route(seed: int, point: bool, extra: int) -> None:
    """A 2-D segment or point given by two opposite rows, bounding rows and redundant
    ones: ``flat_polygon_vertices`` gives the LP route's vertices (``backend="qhull"``,
    which finds the affine hull by LPs) to 1e-9, and so does ``vertices()``."""
    rng = np.random.default_rng(seed)
    p, q = rng.uniform(-2.0, 2.0, size=2), rng.uniform(-2.0, 2.0, size=2)
    if point:
        q = p
    d = (q - p) if not point else rng.normal(size=2)
    a = unit(np.array([[-d[1], d[0]]]))[0]
    t = unit(d[None, :])[0]
    rows = [a, -a, t, -t]
    rhs = [a @ p, -(a @ p), max(t @ p, t @ q), -min(t @ p, t @ q)]
    for _ in range(extra):  # redundant rows: random directions above the support
        g = unit(rng.normal(size=(1, 2)))[0]
        rows.append(g)
        rhs.append(max(g @ p, g @ q) + rng.uniform(0.01, 1.0))
    A, b = np.array(rows), np.array(rhs)
    P = Polytope(A, b)
    V = _hv.flat_polygon_vertices(P.A, P.b)
    assert V is not None
    ref = np.asarray(Polytope(A, b).vertices(backend="qhull"))
    assert V.shape == ref.shape and same_points(V, ref, tol=1e-9)
    got = np.asarray(P.vertices())
    assert got.shape == ref.shape and same_points(got, ref, tol=1e-9)


def test_flat_polygon_declines() -> None:
    """Not flat, a ray (unbounded), an empty line, a pair of rows not exactly opposite:
    None (the LP route decides)."""
    sq = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    assert _hv.flat_polygon_vertices(sq, np.ones(4)) is None
    ray = np.array([[0.0, 1.0], [0.0, -1.0], [1.0, 0.0]])
    assert _hv.flat_polygon_vertices(ray, np.array([0.0, 0.0, 1.0])) is None
    assert _hv.flat_polygon_vertices(sq, np.array([1.0, -2.0, 0.0, 0.0])) is None
    tilt = sq.copy()
    tilt[3] = unit(np.array([[1e-9, -1.0]]))[0]
    assert _hv.flat_polygon_vertices(tilt, np.array([1.0, 1.0, 0.0, 0.0])) is None
