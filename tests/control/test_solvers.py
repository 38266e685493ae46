"""Agreement of the hold solvers (exact closed form, LP binary search, MILPs, brute force)."""

import numpy as np
import pytest
from ctrl_instances import brute_hold, random_instance, random_point_in

from selftrig.control import TriggerTables
from selftrig.control.precompute import SmallRows
from selftrig.control.solvers import lp_hold, milp_hold, scalar_hold, scalar_hold_x, small_hold

# (seed, nx, nu, N, disturbance): small random systems with random polytope sequences.
CASES = [
    (0, 2, 1, 5, "box"),
    (1, 2, 1, 6, "zero"),
    (2, 2, 2, 5, "poly"),
    pytest.param(23, 3, 1, 4, "poly", marks=pytest.mark.slow),
    (4, 3, 2, 3, "box"),
    (5, 2, 1, 6, "poly"),
    (6, 3, 1, 3, "poly"),
    (9, 2, 2, 4, "zero"),
    (8, 2, 3, 5, "poly"),
]


def _instance(seed, nx, nu, N, dist):
    rng = np.random.default_rng(seed)
    tube = random_instance(rng, nx=nx, nu=nu, N=N, disturbance=dist)
    tables = TriggerTables(tube.problem, tube.sets)
    tables.ensure_paper()
    return rng, tube, tables


@pytest.mark.parametrize(("seed", "nx", "nu", "N", "dist"), CASES)
def test_all_solvers_give_the_same_hold(seed, nx, nu, N, dist):
    """exact (closed form / small kernel / LP search) == exact-milp == brute force; paper <=."""
    rng, tube, tables = _instance(seed, nx, nu, N, dist)
    holds = []
    unsure = 0
    for k in range(N):
        tab = tables.tables[k]
        for _ in range(4):
            x = random_point_in(rng, tube.sets[k])
            b = tab.rhs(x)
            M_lp, _ = lp_hold(tab, b)
            M_milp, _ = milp_hold(tab, b, tables.gamma(k, "exact"))
            M_brute = brute_hold(tube, k, x)
            assert M_lp == M_milp == M_brute, (k, x, M_lp, M_milp, M_brute)
            if nu in (2, 3):
                # "unsure" is the kernel's documented hand-over to HiGHS (rare); when it
                # answers, it must answer right
                M_small, _, status = small_hold(tab, SmallRows.build(tab), b)
                unsure += status == "unsure"
                assert status == "unsure" or M_small == M_lp
            if nu == 1:
                assert scalar_hold(tab, b)[0] == M_lp
                assert scalar_hold_x(tab, x)[0] == M_lp
            M_paper, _ = milp_hold(tab, tab.rhs(x, "paper"), tables.gamma(k, "paper"))
            assert M_paper <= M_lp
            holds.append((M_lp, N - k))
    # the instance must exercise a hold strictly between 0 and the horizon somewhere, or an
    # infeasible first step, otherwise the comparison above proves little
    assert any(0 < m < t for m, t in holds) or any(m == 0 for m, _ in holds)
    assert unsure <= len(holds) // 4


def test_paper_rows_are_strictly_conservative_in_3d():
    """LP (10) gives f - S v <= f - h_Z, strictly for some facet of a 3-D instance."""
    _, _tube, tables = _instance(3, 3, 1, 4, "poly")
    gaps = [np.max(t.b_exact - t.b_paper) for t in tables.tables]
    mins = [np.min(t.b_exact - t.b_paper) for t in tables.tables]
    assert min(mins) >= 0.0
    assert max(gaps) > 1e-3


def test_paper_rows_equal_exact_for_box_disturbance():
    """For W a box (and W = {0}), LP (10) is exact at the first step: S v = h_W(F)."""
    for dist in ("box", "zero"):
        _, _tube, tables = _instance(0, 2, 1, 4, dist)
        for t in tables.tables:
            first = slice(0, int(t.ends[0]))
            np.testing.assert_allclose(t.b_paper[first], t.b_exact[first], atol=1e-9)


def test_support_tables_match_explicit_minkowski_sums():
    """h_Z(F_j) from supports of W equals the support of the explicitly built Z_[k,j]."""
    _, tube, tables = _instance(2, 2, 2, 5, "poly")
    p = tube.problem
    for k in (0, 2):
        Z = None
        tab = tables.tables[k]
        for t in range(1, p.N - k + 1):
            j = k + t
            Z = p.W[j - 1] if Z is None else p.A[j - 1] @ Z + p.W[j - 1]
            F = tube.sets[j].A
            sl = slice(int(tab.ends[t - 1]) - F.shape[0], int(tab.ends[t - 1]))
            hz = tube.sets[j].b - tab.b_exact[sl]
            np.testing.assert_allclose(hz, Z.support(F), atol=1e-9)


def test_scalar_hold_is_monotone_in_the_prefix():
    """The closed form's M is the first step whose running interval is empty."""
    rng, tube, tables = _instance(0, 2, 1, 5, "box")
    tab = tables.tables[0]
    x = random_point_in(rng, tube.sets[0])
    b = tab.rhs(x)
    M, lo, hi = scalar_hold(tab, b)
    for t in range(1, tab.horizon + 1):
        e = int(tab.ends[t - 1])
        a, bb = tab.A_u[:e, 0], b[:e]
        up = np.min(bb[a > 0] / a[a > 0])
        dn = np.max(bb[a < 0] / a[a < 0])
        assert (dn <= up) == (t <= M)
    if M:
        assert lo <= hi
