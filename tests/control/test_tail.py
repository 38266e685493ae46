"""The tail after N (issue #12): checks of the tail set, holds crossing N, shared tables."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from selftrig.control import NotInvariantError, SelfTriggeredController, Tail
from selftrig.errors import InvalidInputError
from selftrig.optim import solve_lp
from selftrig.reachability import compute_tube
from selftrig.sets import Polytope
from selftrig.systems import Problem
from selftrig.systems.lqr import lqr

A2 = np.array([[1.0, 0.5], [0.0, 1.0]])
B2 = np.array([[0.125], [0.5]])
U2 = Polytope.box([-1.0], [1.0])
W2 = Polytope.box([-0.02, -0.02], [0.02, 0.02])
X2 = Polytope.box([-5.0, -2.0], [5.0, 2.0])


def _problem(terminal: Polytope, N: int = 6) -> Problem:
    return Problem.time_invariant(A2, B2, U=U2, W=W2, X=X2, terminal=terminal, horizon=N,
                                  x0=[2.0, 0.0])


def _gain() -> np.ndarray:
    return np.asarray(lqr(A2, B2, np.eye(2), np.eye(1)).K)


def _max_rpi_problem(N: int = 6) -> tuple[Problem, Tail]:
    """A problem whose terminal set is the tail set (maximal RPI with room for the margin)."""
    tail = Tail.maximal_rpi(_problem(X2, N), _gain())
    return _problem(tail.T, N), tail


def test_non_invariant_tail_set_is_refused() -> None:
    """A declared T that (A + B K) T ⊕ W leaves is refused with the failing row named."""
    p = _problem(Polytope.box([-0.5, -0.5], [0.5, 0.5]))
    bad = Tail(A=A2, B=B2, U=U2, W=W2, T=Polytope.box([-0.5, -0.5], [0.5, 0.5]),
               K=np.zeros((1, 2)))
    with pytest.raises(NotInvariantError, match="not robustly invariant") as info:
        SelfTriggeredController(compute_tube(p), tail=bad)
    assert info.value.kind == "state" and info.value.excess > 0 and info.value.row >= 0


def test_tail_input_violation_is_refused() -> None:
    """A gain that leaves U on T (K T ⊄ U) is refused as an input failure."""
    p, tail = _max_rpi_problem()
    big = Tail(A=A2, B=B2, U=U2, W=W2, T=tail.T, K=50.0 * _gain())
    with pytest.raises(NotInvariantError) as info:
        SelfTriggeredController(compute_tube(p), tail=big)
    assert info.value.kind in ("input", "state")


def test_tail_must_contain_last_tube_set() -> None:
    """T must contain X*_N: the tube hands over x_N in X*_N."""
    p, tail = _max_rpi_problem()
    small = Tail(A=A2, B=B2, U=U2, W=W2, T=tail.T, K=_gain())
    p_big = _problem(Polytope.box([-4.9, -1.9], [4.9, 1.9]))
    with pytest.raises(NotInvariantError, match="does not contain X\\*_N") as info:
        SelfTriggeredController(compute_tube(p_big), tail=small)
    assert info.value.kind == "entry"
    del p


def test_feedback_tail_needs_gain() -> None:
    """A feedback tail without K is an InvalidInputError naming `tail.K`."""
    p, tail = _max_rpi_problem()
    with pytest.raises(InvalidInputError, match=r"tail\.K"):
        SelfTriggeredController(compute_tube(p), tail=Tail(A=A2, B=B2, U=U2, W=W2, T=tail.T))


def test_unknown_tail_name_is_refused() -> None:
    """An unknown tail name is refused."""
    p, _ = _max_rpi_problem()
    with pytest.raises(InvalidInputError, match="tail"):
        SelfTriggeredController(compute_tube(p), tail="forever")


def test_tight_rpi_set_is_inflated() -> None:
    """A set RPI without the margin's slack (the minimal RPI) passes as θ T, θ - 1 tiny."""
    from selftrig.invariant import minimal_rpi

    K = _gain()
    omega = minimal_rpi(A2 + B2 @ K, W2, epsilon=1e-3).set.minimal()
    c = SelfTriggeredController(compute_tube(_problem(omega)), tail="terminal-rpi",
                                reference_gain=K)
    assert c.tail is not None and 1.0 <= c.tail.theta <= 1.0 + 1e-4
    assert c.tail.info["slack"] >= 0.0


def test_decide_every_k_and_one_tail_table() -> None:
    """decide(k) works for k >= N; every k >= N uses one plan; tables do not grow."""
    p, tail = _max_rpi_problem()
    c = SelfTriggeredController(compute_tube(p), tail=tail, max_hold=5)
    assert len(c.tables.tables) == p.N + 1 and len(c.plans) == p.N + 1
    x = np.array([0.05, -0.02])
    ds = [c.decide(k, x) for k in (p.N, p.N + 1, 10**6)]
    assert len({(d.hold, float(d.u[0])) for d in ds}) == 1
    assert all(1 <= d.hold <= 5 for d in ds)
    assert ds[2].next_sample == 10**6 + ds[2].hold
    with pytest.raises(InvalidInputError, match="`k`"):
        c.decide(-1, x)
    plain = SelfTriggeredController(compute_tube(p))
    with pytest.raises(InvalidInputError, match="`k`"):
        plain.decide(p.N, x)


def _brute_hold(ctrl: SelfTriggeredController, tail: Tail, k: int,
                x: np.ndarray) -> tuple[int, bool]:
    """Largest hold by enumeration of the vertex disturbance sequences (scalar u).

    Returns ``(M, clear)``: ``clear`` is False when the interval of M is thinner than 1e-7
    or that of M + 1 misses by less (ambiguous to round-off).
    """
    p, eps, N = ctrl.problem, ctrl.margin, ctrl.problem.N
    Wv = [np.asarray(W.vertices()) for W in p.W] + [np.asarray(tail.W.vertices())]

    def model(m: int) -> tuple[np.ndarray, np.ndarray, Polytope, np.ndarray]:
        if m < N:
            return p.A[m], p.B[m], p.U[m], Wv[m]
        return tail.A, tail.B, tail.U, Wv[-1]

    def S(j: int) -> Polytope:
        return ctrl.sets[j] if j <= N else ctrl.tail.T  # type: ignore[union-attr]

    rows_A: list[np.ndarray] = []
    rows_b: list[float] = []
    best, clear = 0, True
    for M in range(1, ctrl.max_hold + 1):  # type: ignore[operator]
        j = k + M
        # nominal x_j = G x + H u; disturbance part: sum over vertex sequences
        G, H = np.eye(p.nx), np.zeros((p.nx, 1))
        for m in range(k, j):
            Am, Bm, _, _ = model(m)
            G, H = Am @ G, Am @ H + Bm
        _, _, Um, _ = model(j - 1)
        for a, e in zip(Um.A, Um.b, strict=True):
            rows_A.append(a)
            rows_b.append(e - eps * (1 + abs(e)))
        Sj = S(j)
        # worst disturbance per row: enumerate all vertex sequences (small cases only)
        seqs = itertools.product(*[range(len(model(m)[3])) for m in range(k, j)])
        worst = np.full(Sj.n_constraints, -np.inf)
        for seq in seqs:
            z = np.zeros(p.nx)
            for m, idx in zip(range(k, j), seq, strict=True):
                z = model(m)[0] @ z + model(m)[3][idx]
            worst = np.maximum(worst, Sj.A @ z)
        braw = Sj.b - worst
        for i in range(Sj.n_constraints):
            rows_A.append(Sj.A[i] @ H)
            rows_b.append(braw[i] - eps * (1 + abs(braw[i])) - Sj.A[i] @ G @ x)
        Au, bu = np.array(rows_A), np.array(rows_b)
        lo = solve_lp(np.array([1.0]), Au, bu)
        hi = solve_lp(np.array([-1.0]), Au, bu)
        if not (lo.is_optimal and hi.is_optimal):
            # infeasible: was it clearly so?  (max slack LP)
            w = np.ones(len(bu))
            r = solve_lp(np.array([0.0, -1.0]), np.hstack([Au, w[:, None]]), bu,
                         bounds=(np.array([-np.inf, -np.inf]), np.array([np.inf, 1.0])))
            if r.is_optimal and r.fun is not None and -r.fun > -1e-7:
                clear = False
            return best, clear
        if float(-hi.fun) - float(lo.fun) < 1e-7:
            clear = False
        best = M
    return best, clear


@pytest.mark.parametrize("seed", [0, 1])
def test_holds_crossing_N_match_brute_force(seed: int) -> None:
    """Holds at instants 0 .. N + 2 (windows crossing N) equal the vertex-enumeration optimum."""
    from selftrig.invariant import minimal_rpi

    K = _gain()
    # 1.5 x the minimal RPI set is RPI with slack 0.5 h_W: short, varied holds
    T = minimal_rpi(A2 + B2 @ K, W2, epsilon=1e-2).set.minimal().scale(1.5)
    p = _problem(T, N=4)
    c = SelfTriggeredController(compute_tube(p), tail="terminal-rpi", reference_gain=K,
                                max_hold=5)
    rng = np.random.default_rng(seed)
    checked, holds, crossing = 0, set(), 0
    for k in range(p.N + 3):
        P = c.sets[k] if k < p.N else c.tail.T  # type: ignore[union-attr]
        V = np.asarray(P.vertices())
        for _ in range(4):
            x = rng.dirichlet(0.5 * np.ones(len(V))) @ V * rng.uniform(0.3, 1.0)
            d = c.decide(k, x)
            M, clear = _brute_hold(c, c.tail, k, x)  # type: ignore[arg-type]
            if clear:
                assert d.hold == M, (k, x, d.hold, M)
                checked += 1
                holds.add(M)
                crossing += int(k < p.N < k + M)
    assert checked >= 20 and len(holds) >= 2 and crossing >= 3


def test_fused_path_equals_reference_with_tail() -> None:
    """With a tail, the fused scalar kernel equals the reference closed form bit for bit."""
    p, tail = _max_rpi_problem()
    tube = compute_tube(p)
    fast = SelfTriggeredController(tube, tail=tail, max_hold=6)
    ref = SelfTriggeredController(tube, tail=tail, max_hold=6, fused_scalar=False)
    assert fast.plans[p.N].fused is not None
    rng = np.random.default_rng(3)
    for k in (0, p.N - 3, p.N - 1, p.N, p.N + 7):
        P = fast.sets[k] if k < p.N else fast.tail.T  # type: ignore[union-attr]
        V = np.asarray(P.vertices())
        for _ in range(20):
            x = rng.dirichlet(np.ones(len(V))) @ V
            a, b = fast.decide(k, x), ref.decide(k, x)
            assert a.hold == b.hold and a.u.tobytes() == b.u.tobytes()
            assert a.certificate == b.certificate


def test_converged_tail() -> None:
    """tail='converged' uses the tube's converged set (an RCI set) and runs past N."""
    A = np.diag([0.5, 0.6])
    B = np.eye(2)
    U = Polytope.box([-1.0, -1.0], [1.0, 1.0])
    W = Polytope.box([-0.1, -0.1], [0.1, 0.1])
    X = Polytope.box([-1.0, -1.0], [1.0, 1.0])
    p = Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=X, horizon=4, x0=[0.9, -0.9])
    tube = compute_tube(p)
    c = SelfTriggeredController(tube, tail="converged", max_hold=3)
    assert c.tail is not None and c.tail.policy == "rci"
    x = np.array([0.99, -0.99])
    for k in range(0, 40):
        d = c.decide(k, x)
        x = A @ x + B @ d.u + np.array([0.1, -0.1])
        assert c.tail.T.contains(x)


def test_converged_tail_without_convergence_is_refused() -> None:
    """tail='converged' on a tube that did not converge is refused."""
    p, _ = _max_rpi_problem()
    with pytest.raises(NotInvariantError, match="did not converge"):
        SelfTriggeredController(compute_tube(p), tail="converged")
