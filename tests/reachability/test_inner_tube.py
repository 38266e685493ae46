"""Certified inner tubes (issue #11): chain inclusion by independent LPs, rows, faults."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray
from reach_helpers import example1, robust_slack
from scipy.optimize import linprog

from selftrig.errors import EmptySetError, InvalidInputError, SolverError
from selftrig.reachability import compute_tube
from selftrig.reachability.inner_tube import (
    InnerStep,
    check_certificate,
    check_template,
    default_complexity,
    inner_chain,
    inner_step,
    inner_terminal,
    template,
)
from selftrig.sets import Polytope
from selftrig.systems import Problem

EPS = 1e-8


# --------------------------------------------------------------------------- oracles
def _tightened(P: Polytope, eps: float) -> Polytope:
    """P with every row tightened by eps (1 + |b|) (the contract's input rows)."""
    return Polytope(P.A, P.b - eps * (1.0 + np.abs(P.b)))


def _robust_target(target: Polytope, W: Polytope, eps: float) -> Polytope:
    """F x <= f - eps (1 + |f - h_W(F)|): the shift by h_W is applied by robust_slack."""
    hw = np.max(np.asarray(W.vertices()) @ target.A.T, axis=0)
    return Polytope(target.A, target.b - eps * (1.0 + np.abs(target.b - hw)))


def _support_points(P: Polytope, rng: np.random.Generator, k: int) -> NDArray[np.float64]:
    """Maximisers of k random directions over P (scipy, independent of selftrig.optim)."""
    pts = []
    for _ in range(k):
        d = rng.normal(size=P.dim)
        res = linprog(-d, A_ub=P.A, b_ub=P.b, bounds=[(None, None)] * P.dim, method="highs")
        assert res.status == 0
        pts.append(res.x)
    return np.array(pts)


def _test_points(Y: Polytope, rng: np.random.Generator) -> NDArray[np.float64]:
    """All vertices for n <= 3 (test-only enumeration), else support points."""
    if Y.dim <= 3:
        return np.asarray(Y.vertices())
    return _support_points(Y, rng, 12)


def _worst_violation(problem: Problem, steps: tuple[InnerStep, ...], eps: float,
                     rng: np.random.Generator) -> float:
    """Largest violation of Y_k ⊆ X_k ∩ Pre(Y_{k+1} ⊖ W_k) (tightened) at test points.

    For each test point an LP (scipy) minimises over u in the tightened U_k the worst row
    of the tightened target over every vertex of W_k; > 0 means no admissible input.
    """
    worst = -np.inf
    N = problem.N
    VN = _test_points(steps[N].set, rng)
    worst = max(worst, float(np.max(VN @ problem.X[N].A.T - problem.X[N].b)))
    for k in range(N):
        Y, nxt = steps[k].set, steps[k + 1].set
        W = problem.W[k]
        Q = _robust_target(nxt, W, eps)
        Ut = _tightened(problem.U[k], eps)
        WV = np.asarray(W.vertices())
        for x in _test_points(Y, rng):
            worst = max(worst, robust_slack(x, problem.A[k], problem.B[k], Ut, WV, Q))
            worst = max(worst, float(np.max(problem.X[k].A @ x - problem.X[k].b)))
    return worst


# --------------------------------------------------------------------------- problems
def _random_problem(seed: int, nx: int, N: int, *, singular: bool, varying: bool) -> Problem:
    """Random boxes; A_k possibly singular and time-varying; a W that matters."""
    rng = np.random.default_rng(seed)
    nu = int(rng.integers(1, 3))
    As, Bs = [], []
    A0 = rng.uniform(-1.0, 1.0, (nx, nx)) / np.sqrt(nx) + 0.5 * np.eye(nx)
    for k in range(N):
        A = A0 + (0.1 * rng.normal(size=(nx, nx)) if varying else 0.0)
        if singular and k % 2 == 0:
            A[:, -1] = A[:, 0] * rng.uniform(-1, 1)  # rank deficient
        As.append(A)
        Bs.append(rng.uniform(-1.0, 1.0, (nx, nu)))
    U = Polytope.box(-rng.uniform(0.5, 1.5, nu), rng.uniform(0.5, 1.5, nu))
    W = Polytope.box(-rng.uniform(0.02, 0.1, nx), rng.uniform(0.02, 0.1, nx))
    X = Polytope.box(-rng.uniform(3.0, 5.0, nx), rng.uniform(3.0, 5.0, nx))
    c = rng.uniform(-0.3, 0.3, nx)
    T = Polytope.box(c - rng.uniform(0.8, 1.5, nx), c + rng.uniform(0.8, 1.5, nx))
    return Problem(A=tuple(As), B=tuple(Bs), U=(U,) * N, W=(W,) * N, X=(X,) * N + (T,))


@st.composite
def small_problems(draw: st.DrawFn) -> tuple[Problem, int, int]:
    """(problem with n_x in 2..3, complexity, seed)."""
    seed = draw(st.integers(0, 2**32 - 1))
    nx = draw(st.integers(2, 3))
    N = draw(st.integers(1, 3))
    p = _random_problem(seed, nx, N, singular=draw(st.booleans()), varying=draw(st.booleans()))
    m = draw(st.sampled_from([2 * nx + 2, 3 * nx, 4 * nx]))
    return p, m, seed


def _chain_or_skip(problem: Problem, m: int, **kw: float) -> tuple[InnerStep, ...]:
    try:
        return inner_chain(problem, complexity=m, **kw)  # type: ignore[arg-type]
    except EmptySetError as exc:
        assert exc.step is not None and 0 <= exc.step < problem.N
        assume(False)
        raise


# --------------------------------------------------------------------------- properties
@settings(max_examples=10)
@given(small_problems())
def test_random_chain_inclusion_rows_and_certificates(data):
    """Random 2-3 state systems: every vertex of Y_k is robustly steerable (scipy LP)."""
    problem, m, seed = data
    steps = _chain_or_skip(problem, m)
    for k, s in enumerate(steps):
        assert s.set.n_constraints <= max(m, problem.X[problem.N].n_constraints)
        if k < problem.N:
            assert s.set.n_constraints <= m
            np.testing.assert_array_equal(s.certificate.H, s.set.A)
            np.testing.assert_array_equal(s.certificate.h, s.set.b)
            check_certificate(s.certificate, steps[k + 1].set, problem.A[k], problem.B[k],
                              problem.U[k], problem.W[k], problem.X[k], margin=EPS)
            assert s.certificate.min_relative_slack >= 1e-9
    assert _worst_violation(problem, steps, EPS, np.random.default_rng(seed)) <= 1e-7


@pytest.mark.slow
@given(small_problems())
def test_random_chain_inclusion_full_profile(data):
    """Same chain-inclusion property with the profile's number of examples (slow)."""
    problem, _m, seed = data
    steps = _chain_or_skip(problem, _m)
    assert _worst_violation(problem, steps, EPS, np.random.default_rng(seed)) <= 1e-7


@settings(max_examples=6)
@given(small_problems())
def test_random_chain_inside_exact_tube(data):
    """Y_k ⊆ X*_k wherever the exact tube exists."""
    problem, m, _ = data
    try:
        exact = compute_tube(problem)
    except EmptySetError:
        assume(False)
        return
    steps = _chain_or_skip(problem, m)
    for k in range(problem.N + 1):
        assert steps[k].set.is_subset(exact.sets[k])


@pytest.mark.parametrize("nx", [4, 6])
def test_larger_systems_sampled_points(nx):
    """n_x = 4, 6 (singular, time-varying A_k): support points of Y_k pass the LP check."""
    problem = _random_problem(11 * nx, nx, 2, singular=True, varying=True)
    steps = inner_chain(problem, complexity=3 * nx)
    for k in range(problem.N):
        assert steps[k].set.n_constraints <= 3 * nx
    assert _worst_violation(problem, steps, EPS, np.random.default_rng(nx)) <= 1e-7


# --------------------------------------------------------------------------- planted faults
def _variant_chain(problem: Problem, m: int, variant: str, eps: float) -> tuple[InnerStep, ...]:
    """The correct construction or a deliberately broken one (for the fault tests)."""
    if variant == "correct":
        return inner_chain(problem, complexity=m, margin=eps)
    N = problem.N
    out: list[InnerStep] = [inner_terminal(problem.X[N], complexity=m, margin=eps)]
    for k in range(N - 1, -1, -1):
        W = Polytope.point(np.zeros(problem.nx)) if variant == "no_pontryagin" else problem.W[k]
        margin = 0.0 if variant == "no_margin" else eps
        out.insert(0, inner_step(out[0].set, problem.A[k], problem.B[k], problem.U[k], W,
                                 problem.X[k], k=k, complexity=m, margin=margin))
    return tuple(out)


@pytest.mark.parametrize("variant", ["correct", "no_pontryagin", "no_margin"])
def test_planted_faults_are_caught(variant):
    """The independent LP check passes the correct chain and catches dropped ⊖W / margin."""
    # ε = 1e-3 so that a skipped margin is visible to an LP with a 1e-7 tolerance
    eps = 1e-3
    problem = example1(4)
    steps = _variant_chain(problem, 8, variant, eps)
    worst = _worst_violation(problem, steps, eps, np.random.default_rng(0))
    if variant == "correct":
        assert worst <= 1e-7
    else:
        assert worst > 1e-5, f"the {variant} fault was not caught (worst {worst:.3g})"


@pytest.mark.parametrize("variant", ["no_pontryagin", "no_margin"])
def test_certificate_check_rejects_faulty_steps(variant):
    """check_certificate against the true data refuses a step built without ⊖W / margin."""
    eps = 1e-3
    problem = example1(2)
    steps = _variant_chain(problem, 8, variant, eps)
    with pytest.raises(SolverError, match="certificate of step"):
        for k in range(problem.N):
            check_certificate(steps[k].certificate, steps[k + 1].set, problem.A[k],
                              problem.B[k], problem.U[k], problem.W[k], problem.X[k],
                              margin=eps)


def test_tampered_certificate_is_rejected():
    """Enlarging the certified set (h + 0.1) makes the re-check fail."""
    problem = example1(2)
    steps = inner_chain(problem, complexity=8)
    cert = steps[0].certificate
    bad = dataclasses.replace(cert, h=cert.h + 0.1)
    check_certificate(cert, steps[1].set, problem.A[0], problem.B[0], problem.U[0],
                      problem.W[0], problem.X[0], margin=EPS)
    with pytest.raises(SolverError, match="certificate of step 0 fails"):
        check_certificate(bad, steps[1].set, problem.A[0], problem.B[0], problem.U[0],
                          problem.W[0], problem.X[0], margin=EPS)


# --------------------------------------------------------------------------- examples
@pytest.mark.slow  # > 5 s since the 2-D default complexity is 16 rows
def test_example2_runs_and_is_inside_exact():
    """Example 2 (singular A_k, scenario file) gives a certified chain inside X*_k."""
    from selftrig.scenarios import build_problem, load

    problem = build_problem(load("example2")).problem
    steps = inner_chain(problem)
    exact = compute_tube(problem)
    for k in range(problem.N + 1):
        assert steps[k].set.is_subset(exact.sets[k])
        assert steps[k].set.n_constraints <= default_complexity(problem.nx)
    assert _worst_violation(problem, steps, EPS, np.random.default_rng(2)) <= 1e-7


def test_example1_volume_ratio_is_reported_not_trivial():
    """Example 1, N = 10: Y_0 covers a sizeable part of X*_0 (regression guard, >= 0.5)."""
    problem = example1(10)
    steps = inner_chain(problem, complexity=8)
    exact = compute_tube(problem)
    ratio = steps[0].set.volume() / exact.sets[0].volume()
    assert 0.5 <= ratio <= 1.0 + 1e-9


# --------------------------------------------------------------------------- terminal / API
def test_terminal_is_kept_or_fitted():
    """X_N with <= m rows is returned as is; with more rows a certified m-row subset."""
    X = Polytope.box([-1.0, -2.0], [1.0, 2.0])
    kept = inner_terminal(X, complexity=4, margin=EPS)
    assert kept.set is X
    check_certificate(kept.certificate, None, None, None, None, None, X, margin=EPS)
    ang = np.linspace(0, 2 * np.pi, 13)[:-1]
    disc = Polytope(np.c_[np.cos(ang), np.sin(ang)], np.ones(12))
    fit = inner_terminal(disc, complexity=6, margin=EPS)
    assert fit.set.n_constraints == 6
    assert fit.set.is_subset(disc)
    assert fit.set.volume() > 0.6 * disc.volume()
    check_certificate(fit.certificate, None, None, None, None, None, disc, margin=EPS)


def test_template_structure():
    """Template: complexity rows, ±e_i first, deterministic, bounded."""
    T = template(3, 11)
    assert T.shape == (11, 3)
    np.testing.assert_array_equal(T[:6], np.vstack([np.eye(3), -np.eye(3)]))
    np.testing.assert_array_equal(T, template(3, 11))


def test_collapse_is_a_typed_error():
    """A disturbance wider than the target is reported with the step."""
    p = Problem.time_invariant(np.eye(2), np.eye(2), U=Polytope.box([-1, -1], [1, 1]),
                               W=Polytope.box([-0.5, -0.5], [0.5, 0.5]),
                               X=Polytope.box([-3, -3], [3, 3]),
                               terminal=Polytope.box([-0.2, -0.2], [0.2, 0.2]), horizon=2)
    with pytest.raises(EmptySetError, match=r"inner step 1: Y_2 ⊖ W_1") as info:
        inner_chain(p)
    assert info.value.step == 1


def test_bad_arguments():
    """Complexity below 2 n_x, a negative margin, wrong types are refused by name."""
    X = Polytope.box([-1.0, -1.0], [1.0, 1.0])
    U = Polytope.box([-1.0], [1.0])
    with pytest.raises(InvalidInputError, match="`complexity` must be >= 2 n_x = 4"):
        inner_terminal(X, complexity=3, margin=EPS)
    with pytest.raises(InvalidInputError, match="`margin` must be finite and >= 0"):
        inner_step(X, np.eye(2), np.ones((2, 1)), U, X, X, k=0, complexity=4, margin=-1.0)
    with pytest.raises(InvalidInputError, match="`target` must be a Polytope"):
        inner_step("X", np.eye(2), np.ones((2, 1)), U, X, X, k=0, complexity=4,  # type: ignore[arg-type]
                   margin=EPS)


def test_shrink_path_keeps_certificate(monkeypatch):
    """Without the LP's inward margin the set is shrunk until certified, and stays sound."""
    import selftrig.reachability.inner_tube as it

    monkeypatch.setattr(it, "_DELTA_LP", 0.0)
    problem = example1(3)
    steps = inner_chain(problem, complexity=8)
    for k in range(problem.N):
        cert = steps[k].certificate
        assert cert.shrink in (0.0, *it._SHRINKS)
        check_certificate(cert, steps[k + 1].set, problem.A[k], problem.B[k], problem.U[k],
                          problem.W[k], problem.X[k], margin=EPS)
    assert any(s.certificate.shrink > 0 for s in steps[:-1])
    assert _worst_violation(problem, steps, EPS, np.random.default_rng(3)) <= 1e-7


def test_exact_target_and_polytopic_disturbance():
    """An exact target (auto mode) and an H-only polytopic W: certified and sound."""
    base = example1(3)
    exact = compute_tube(base)
    W = Polytope.from_vertices([[0.25, 0.0], [0.0, 0.25], [-0.25, -0.1], [0.1, -0.25]])
    W = Polytope(W.A, W.b)  # H-representation only: no closed form, no cached vertices
    st_ = inner_step(exact.sets[1], base.A[0], base.B[0], base.U[0], W, base.X[0], k=0,
                     complexity=8, margin=EPS)
    check_certificate(st_.certificate, exact.sets[1], base.A[0], base.B[0], base.U[0], W,
                      base.X[0], margin=EPS)
    Q = _robust_target(exact.sets[1], W, EPS)
    Ut = _tightened(base.U[0], EPS)
    WV = np.asarray(W.vertices())
    for x in np.asarray(st_.set.vertices()):
        assert robust_slack(x, base.A[0], base.B[0], Ut, WV, Q) <= 1e-7


# --------------------------------------------------------------------------- room for W_{k-1}
def _scenario(name: str) -> Problem:
    from selftrig.scenarios import build_problem, load

    problem: Problem = build_problem(load(name)).problem
    return problem


@pytest.mark.slow  # > 5 s since the 2-D default complexity is 16 rows
def test_example1_scenario_chain_survives_its_horizon():
    """Regression: Example 1 (RPI terminal, N = 6) died at k = 4; now a sound chain to k = 0."""
    problem = _scenario("example1")
    steps = inner_chain(problem)
    N = problem.N
    # the 8-row fit of the 28-row X_N left Y_N ⊖ W_{N-1} a short sliver: X_N is kept
    assert steps[N].set is problem.X[N]
    check_certificate(steps[N].certificate, None, None, None, None, None, problem.X[N],
                      margin=EPS)
    for k in range(N):
        assert steps[k].set.n_constraints <= default_complexity(problem.nx)
        check_certificate(steps[k].certificate, steps[k + 1].set, problem.A[k], problem.B[k],
                          problem.U[k], problem.W[k], problem.X[k], margin=EPS)
    assert _worst_violation(problem, steps, EPS, np.random.default_rng(6)) <= 1e-7
    exact = compute_tube(problem)
    for k in range(N + 1):
        assert steps[k].set.is_subset(exact.sets[k])
    Y0 = steps[0].set
    assert np.max(Y0.A @ problem.x0 - Y0.b) < 0.0  # x0 is inside Y_0 (margin ~0.018)


def test_terminal_without_next_w_is_the_volume_fit():
    """Without W_{N-1} the terminal is the m-row volume fit (old behaviour, documented)."""
    problem = _scenario("example1")
    XN = problem.X[problem.N]
    fit = inner_terminal(XN, complexity=8, margin=EPS)
    assert fit.set.n_constraints == 8
    kept = inner_terminal(XN, complexity=8, margin=EPS, next_W=problem.W[problem.N - 1])
    assert kept.set is XN


@pytest.mark.slow  # > 5 s since the 2-D default complexity is 16 rows
def test_compute_tube_inner_example1_scenario():
    """compute_tube(method='inner') on Example 1: succeeds, chain inclusion at the vertices."""
    problem = _scenario("example1")
    tube = compute_tube(problem, method="inner")
    steps = tuple(InnerStep(s, c, 0.0) for s, c in zip(tube.sets, tube.certificates, strict=True))
    assert _worst_violation(problem, steps, EPS, np.random.default_rng(7)) <= 1e-7


def test_width_rows_are_a_sufficient_condition():
    """A fit with width rows d' E (z+ - z-) >= w has width >= w along every d (support LPs)."""
    import selftrig.reachability.inner_tube as it

    X = Polytope.box([-3.0, -0.5], [3.0, 0.5])
    rows = it._terminal_rows(X)
    T = template(2, 8)
    _, E0 = it._box_shape(X)
    D = it._unit_rows(np.array([[1.0, 1.0], [1.0, -1.0], [0.0, 1.0], [1.0, 0.3]]))
    plain = it._fit(rows, T, E0, iters=8, k=0, what="in X")
    Yp = it._hrep(plain.c, plain.E, T, 0)[0]
    wp = Yp.support(D) + Yp.support(-D)
    wx = X.support(D) + X.support(-D)
    j = int(np.argmax(wx - wp))
    assert wx[j] - wp[j] > 0.05  # room to ask for more along d_j
    need = np.array([0.5 * (wp[j] + wx[j])])
    fit = it._fit(rows, T, E0, iters=8, k=0, what="in X", widths=it._Widths(D[j:j + 1], need))
    Y = it._hrep(fit.c, fit.E, T, 0)[0]
    wy = Y.support(D[j]) + Y.support(-D[j])
    assert wy >= need[0] - 1e-7  # and the plain fit was narrower: the rows changed the fit
    Y_cert, _ = it._certify(rows, T, fit, k=0, kind="terminal", margin=EPS)
    assert Y_cert.is_subset(X)


def test_contain_puts_x0_inside_y0(monkeypatch):
    """Example 1 (RPI terminal, N = 10): the plain Y_0 misses x0, contain= puts it inside."""
    import selftrig.reachability.inner_tube as it

    # the single-policy path: with the piecewise input the plain Y_0 already holds x0, so
    # the point rows would not be exercised
    monkeypatch.setattr(it, "default_pieces", lambda n: False)
    monkeypatch.setattr(it, "_OUTER_ROUNDS", 0)
    base = _scenario("example1")
    p = Problem.time_invariant(base.A[0], base.B[0], U=base.U[0], W=base.W[0], X=base.X[0],
                               terminal=base.X[base.N], horizon=10, x0=base.x0)
    steps = inner_chain(p, complexity=8)
    Y0 = steps[0].set
    assert np.max(Y0.A @ p.x0 - Y0.b) < 0.0
    plain = inner_step(steps[1].set, p.A[0], p.B[0], p.U[0], p.W[0], p.X[0], k=0,
                       complexity=8, margin=EPS, warm=steps[1].certificate)
    assert np.max(plain.set.A @ p.x0 - plain.set.b) > 0.0  # the point rows did the work
    check_certificate(steps[0].certificate, steps[1].set, p.A[0], p.B[0], p.U[0], p.W[0],
                      p.X[0], margin=EPS)
    assert _worst_violation(p, steps, EPS, np.random.default_rng(10)) <= 1e-7


# --------------------------------------------------------------------------- data-driven templates
def test_check_template_refuses_non_compact():
    """Planted fault: an unbounded template (missing directions, rank-deficient) is refused."""
    check_template(template(3, 12))
    with pytest.raises(InvalidInputError, match="unbounded"):
        check_template(np.eye(2))  # only z_i <= 1: a quadrant
    with pytest.raises(InvalidInputError, match="unbounded"):
        check_template(np.array([[1.0, 0.0], [-1.0, 0.0], [2.0, 0.0]]))  # a slab
    with pytest.raises(InvalidInputError, match="finite"):
        check_template(np.array([[np.nan, 1.0], [1.0, 0.0]]))


def test_select_rows_keeps_a_compact_subset():
    """The row selection drops redundant rows first and never returns an unbounded set."""
    import selftrig.reachability.inner_tube as it

    box = np.vstack([np.eye(2), -np.eye(2)])
    far = np.array([[1.0, 1.0], [-1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]]) / np.sqrt(2.0)
    g = np.vstack([far, box])
    o = np.concatenate([np.full(4, 5.0), np.ones(4)])  # the diagonal rows are redundant
    sel = it._select_rows(g, o, np.zeros(2), 4, np.random.default_rng(0))
    assert sel is not None
    assert sorted(sel[0].tolist()) == [4, 5, 6, 7]
    # with one box row too many to drop, the kept rows must still be compact
    sel = it._select_rows(g, o, np.zeros(2), 3, np.random.default_rng(0))
    assert sel is None or Polytope(g[sel[0]], o[sel[0]]).is_bounded()


def test_non_compact_data_template_falls_back(monkeypatch):
    """Planted fault: a selection that is not compact is refused; the step stays certified."""
    import selftrig.reachability.inner_tube as it

    def half(g, o, c, m, rng):  # keep only rows with a positive first component
        idx = np.flatnonzero(g[:, 0] > 0.0)[:m]
        return idx, np.zeros((0, g.shape[1]))

    monkeypatch.setattr(it, "_select_rows", half)
    problem = example1(3)
    steps = inner_chain(problem, complexity=8)
    for k in range(problem.N):
        assert steps[k].certificate.template is None  # the default template was kept
        check_certificate(steps[k].certificate, steps[k + 1].set, problem.A[k], problem.B[k],
                          problem.U[k], problem.W[k], problem.X[k], margin=EPS)


@pytest.mark.parametrize("seed", [3, 8])
def test_data_driven_chain_inclusion_at_vertices(seed):
    """Data-driven templates are used, rows <= m, and every vertex of Y_k is steerable (LP)."""
    problem = _random_problem(seed, 2, 4, singular=seed == 8, varying=True)
    m = 8
    steps = inner_chain(problem, complexity=m)
    used = [k for k in range(problem.N) if steps[k].certificate.template is not None]
    assert used, "no step used a data-driven template: the test would not exercise it"
    for k in range(problem.N):
        cert = steps[k].certificate
        assert steps[k].set.n_constraints <= m
        if cert.template is not None:
            assert cert.template.shape[0] <= m
            check_template(cert.template)
        check_certificate(cert, steps[k + 1].set, problem.A[k], problem.B[k], problem.U[k],
                          problem.W[k], problem.X[k], margin=EPS)
    assert _worst_violation(problem, steps, EPS, np.random.default_rng(seed)) <= 1e-7


def test_data_rounds_do_not_lose_volume():
    """One step from the same target: the data-driven set is never (materially) smaller.

    The choice is made on a sampled volume estimate, so a 3 % tolerance is allowed; on
    Example 1 (N = 6) the whole chain gains (0.81 -> 0.91 of X*_0 with the scenario).
    """
    problem = example1(6)
    base = inner_chain(problem, complexity=8, data=0)
    for k in range(problem.N):
        kw = {"k": k, "complexity": 8, "margin": EPS, "warm": base[k + 1].certificate}
        args = (base[k + 1].set, problem.A[k], problem.B[k], problem.U[k], problem.W[k],
                problem.X[k])
        plain = inner_step(*args, data=0, **kw)  # type: ignore[arg-type]
        data = inner_step(*args, data=1, **kw)  # type: ignore[arg-type]
        assert data.set.volume() >= 0.97 * plain.set.volume()
    chain = inner_chain(problem, complexity=8)
    assert chain[0].set.volume() >= base[0].set.volume()


def test_data_argument_is_validated():
    """`data` must be a non-negative integer."""
    X = Polytope.box([-1.0, -1.0], [1.0, 1.0])
    U = Polytope.box([-1.0], [1.0])
    W = Polytope.box([-0.01, -0.01], [0.01, 0.01])
    for bad in (-1, 1.5):
        with pytest.raises(InvalidInputError, match="`data` must be an integer >= 0"):
            inner_step(X, np.eye(2), np.ones((2, 1)), U, W, X, k=0, complexity=4,
                       margin=EPS, data=bad)  # type: ignore[arg-type]


def test_more_rows_do_not_lose_volume_on_example1():
    """Example 1 (N = 6): vol(Y_0)/vol(X*_0) does not drop as the complexity grows 4 -> 8 -> 16.

    Not a theorem (the selection is a heuristic); a regression guard for the start template
    being capped at 4 n_x rows (uncapped, 16 rows gave a worse start and a smaller Y_0 on
    random 2-state systems), and for the data-driven gain (fixed template, data=0: 0.745 at
    m = 8 and 0.716 at m = 16; data-driven: 0.916 and 0.960).
    """
    problem = example1(6)
    exact = compute_tube(problem).sets[0].volume()
    ratios = [inner_chain(problem, complexity=m)[0].set.volume() / exact for m in (4, 8, 16)]
    assert ratios[1] >= ratios[0] - 0.01
    assert ratios[2] >= ratios[1] - 0.01
    assert ratios[1] >= 0.85
    assert ratios[2] <= 1.0 + 1e-9


# --------------------------------------------------------------------------- piecewise input
def _step_pair(problem: Problem, k: int, base: tuple[InnerStep, ...], **kw: object
               ) -> InnerStep:
    args = (base[k + 1].set, problem.A[k], problem.B[k], problem.U[k], problem.W[k],
            problem.X[k])
    return inner_step(*args, k=k, complexity=8, margin=EPS,  # type: ignore[arg-type]
                      warm=base[k + 1].certificate, **kw)  # type: ignore[arg-type]


def test_piecewise_refit_never_returns_a_smaller_set(monkeypatch):
    """Same target: the piecewise-input refit is kept only if larger (exact volumes)."""
    import selftrig.reachability.inner_tube as it

    monkeypatch.setattr(it, "_OUTER_ROUNDS", 0)  # isolate the exact (same-template) choice
    problem = example1(6)
    base = inner_chain(problem, complexity=8, data=0)
    used = 0
    for k in range(problem.N):
        plain = _step_pair(problem, k, base, data=0, pieces=False)
        pw = _step_pair(problem, k, base, data=0, pieces=True)
        assert pw.set.volume() >= plain.set.volume() * (1.0 - 1e-9)
        used += pw.certificate.cover is not None
        if pw.certificate.cover is not None:
            assert pw.set.volume() > plain.set.volume()
    assert used, "no step took the piecewise input: the test would not exercise it"


@pytest.mark.slow
def test_outer_template_rounds_do_not_lose_volume(monkeypatch):
    """Same target: the outer-template rounds' choice (sampled) is not materially smaller."""
    import selftrig.reachability.inner_tube as it

    problem = _random_problem(3, 2, 3, singular=False, varying=True)
    base = inner_chain(problem, complexity=8, data=0)
    rounds = it._OUTER_ROUNDS
    assert rounds > 0
    for k in range(problem.N):
        monkeypatch.setattr(it, "_OUTER_ROUNDS", 0)
        plain = _step_pair(problem, k, base)
        monkeypatch.setattr(it, "_OUTER_ROUNDS", rounds)
        full = _step_pair(problem, k, base)
        # the outer-template choice is made on a sampled volume estimate: 3 % tolerance
        assert full.set.volume() >= 0.97 * plain.set.volume()


def test_piecewise_certificate_rechecks_and_catches_tampering():
    """A piecewise certificate re-checks from its data; a wrong piece input is refused."""
    # seed 9: steps 1 and 2 take the piecewise input (seed 8 no longer does: since session 5
    # its data-driven single-policy sets are already the largest the pieces LP finds)
    problem = _random_problem(9, 2, 3, singular=True, varying=True)
    steps = inner_chain(problem, complexity=8)
    ks = [k for k in range(problem.N) if steps[k].certificate.cover is not None]
    assert ks, "no piecewise certificate: the test would not exercise it"
    k = ks[0]
    cert = steps[k].certificate
    data = (steps[k + 1].set, problem.A[k], problem.B[k], problem.U[k], problem.W[k],
            problem.X[k])
    check_certificate(cert, *data, margin=EPS)
    assert cert.K.ndim == 3 and cert.K.shape[0] == cert.H.shape[0]
    bad_K = cert.K.copy()
    bad_K[0] += 50.0
    with pytest.raises(SolverError, match="certificate of step"):
        check_certificate(dataclasses.replace(cert, K=bad_K), *data, margin=EPS)
    with pytest.raises(SolverError, match="certificate of step"):
        check_certificate(dataclasses.replace(cert, h=cert.h + 0.5), *data, margin=EPS)
    assert _worst_violation(problem, steps, EPS, np.random.default_rng(8)) <= 1e-7


# --------------------------------------------------------------------------- session 5
def _bench_random2(seed: int) -> Problem:
    """``random_problem(2, 1, 10, 20261215 + seed)`` of the benchmark suite (same data)."""
    rng = np.random.default_rng([20261215 + seed, 2, 1])
    while True:
        A = rng.normal(size=(2, 2))
        A *= 1.05 / max(abs(np.linalg.eigvals(A)))
        B = rng.normal(size=(2, 1))
        if np.linalg.matrix_rank(np.hstack([B, A @ B])) == 2:
            break
    return Problem.time_invariant(
        A, B, U=Polytope.box([-1.0], [1.0]), W=Polytope.box([-0.02] * 2, [0.02] * 2),
        X=Polytope.box([-10.0] * 2, [10.0] * 2), terminal=Polytope.box([-1.0] * 2, [1.0] * 2),
        horizon=10, name="random2x1")


def _one_step_exact(target: Polytope, problem: Problem, k: int) -> Polytope:
    """X_k ∩ Pre(target ⊖ W_k) by projection (the test's oracle only, never the method)."""
    import selftrig.reachability.inner_tube as it

    rows = it._lifted_rows(target, problem.A[k], problem.B[k], problem.U[k], problem.W[k],
                           problem.X[k], EPS)
    L = Polytope(np.hstack([rows.a_x, rows.a_u]), rows.b)
    return L.project(list(range(problem.nx))).minimal()


def test_active_set_rows_are_valid_and_tight():
    """Every row of _outer_rows bounds the one-step set (LP) and touches it (tight)."""
    import selftrig.reachability.inner_tube as it

    problem = _bench_random2(2)
    N = problem.N
    Y1 = inner_terminal(problem.X[N], complexity=8, margin=EPS, k=N).set
    rows = it._lifted_rows(Y1, problem.A[N - 1], problem.B[N - 1], problem.U[N - 1],
                           problem.W[N - 1], problem.X[N - 1], EPS)
    D = it._unit_rows(np.random.default_rng(4).normal(size=(24, 2)))
    G, o = it._outer_rows(rows, D)
    assert G.shape[0] > D.shape[0], "no active-set rows: the test would not exercise them"
    L = np.hstack([rows.a_x, rows.a_u])
    for g, off in zip(G, o, strict=True):
        res = linprog(-np.concatenate([g, [0.0]]), A_ub=L, b_ub=rows.b,
                      bounds=[(None, None)] * 3, method="highs")
        assert res.status == 0
        assert -res.fun <= off + 1e-7 * (1.0 + abs(off))  # valid: the set lies below
        assert -res.fun >= off - 1e-6 * (1.0 + abs(off))  # tight: it touches the row


def test_one_step_from_a_box_reaches_the_exact_one_step_set():
    """The piecewise fit on active-set templates fills the one-step set (was 0.937)."""
    problem = _bench_random2(2)
    N = problem.N
    Y1 = inner_terminal(problem.X[N], complexity=8, margin=EPS, k=N).set
    k = N - 1
    args = (Y1, problem.A[k], problem.B[k], problem.U[k], problem.W[k], problem.X[k])
    st_ = inner_step(*args, k=k, complexity=8, margin=EPS)
    S1 = _one_step_exact(Y1, problem, k)
    assert S1.n_constraints <= 8  # the exact set fits the row budget
    assert st_.set.volume() >= 0.99 * S1.volume()
    assert st_.set.n_constraints <= 8
    cert = st_.certificate
    assert cert.cover is not None and cert.template is not None
    check_certificate(cert, *args, margin=EPS)
    bad_u0 = cert.u0.copy()
    bad_u0[0] += 5.0
    with pytest.raises(SolverError, match="certificate of step"):
        check_certificate(dataclasses.replace(cert, u0=bad_u0), *args, margin=EPS)
    with pytest.raises(SolverError, match="certificate of step"):
        check_certificate(dataclasses.replace(cert, h=cert.h * 1.05 + 0.01), *args,
                          margin=EPS)


def test_default_complexity_formula_and_row_bound():
    """Default rows: 8 n_x for n_x <= 2, else 4 n_x; a default chain keeps to it."""
    assert [default_complexity(n) for n in (1, 2, 3, 4, 6, 10)] == [8, 16, 12, 16, 24, 40]
    problem = _bench_random2(3)
    tube = compute_tube(_short(problem, 2), method="inner")
    m = default_complexity(2)
    assert all(S.n_constraints <= m for S in tube.sets[:-1])
    assert max(S.n_constraints for S in tube.sets[:-1]) > 8  # the larger default is used


def _short(problem: Problem, N: int) -> Problem:
    return Problem.time_invariant(problem.A[0], problem.B[0], U=problem.U[0], W=problem.W[0],
                                  X=problem.X[0], terminal=problem.X[problem.N], horizon=N)
