"""Regression (issue #14.1-2): a state of X*_0 near its boundary was refused, n_u = 2.

Data of step k=3 of the adversarial problem seed 20240948 (one step, 2 states, 2 inputs),
copied from the reproducer. Before the fix: the state, inside X*_0 by 9.2e-9, had an input
with slack +5.0e-9 on the hold-1 rows, yet every solver and rule raised
InfeasibleProblemError (the boundary LP point, accurate to 1e-7, was judged against 1e-9);
and after one exact-milp decision HiGHS kept the MIP feasibility tolerance (1e-6) for every
later LP of the thread.
"""

from __future__ import annotations

import threading

import numpy as np
import pytest
from scipy.spatial import HalfspaceIntersection

from selftrig import Polytope, Problem, SelfTriggeredController
from selftrig.control import INPUT_RULES
from selftrig.reachability import compute_tube

# ruff: noqa: E501 - the reproducer's data, copied verbatim

A = np.array([[1.0834362324078208, 0.1776219809626297], [-0.32419196121130445, 0.7986896118891678]])
B = np.array([[-0.00773534771780998, 0.35839218803506856], [-0.868746446865556, -0.05469156505517009]])
UA = np.array([[-0.5026598091642909, 0.8644843065382499], [0.8669584325217164, 0.498380453348131],
               [-0.9040810691389352, -0.42736099544132483], [0.40133748712241596, -0.9159302492167538],
               [-0.33868191721715557, -0.9409009294023], [-0.4193707084181343, -0.9078150741868479],
               [0.9629155603312662, -0.26980293488382145], [0.9296339739266817, -0.36848429345263245]])
Ub = np.array([0.8432324332380047, 0.6192972686005648, 0.7300544323183409, 0.6486711174401212,
               0.8822154890615989, 0.8834980741671334, 0.8431442776313522, 0.8466838925786011])
WA = np.array([[0.3992737678842613, 0.9168317502571043], [-0.5886627598879215, -0.8083787201065694],
               [0.9953836629941799, -0.09597584823427711], [-0.9615282866956932, -0.2747059407512786],
               [-0.8637849714864573, -0.5038606186577198], [0.1080139790305506, -0.9941493752620819],
               [0.612721782909383, -0.7902986883124299], [-0.9987396218151342, 0.05019131216219413],
               [-0.9267654488648467, 0.37564052336021925], [-0.6251782332639423, 0.7804820155858659],
               [-0.8016089274602556, 0.5978487496148326]])
Wb = np.array([0.02436489276278887, 0.02554972307781097, 0.03108514733468044, 0.02206615116526916,
               0.02360917378411979, 0.03462622050762766, 0.03908750933698345, 0.02256482647514186,
               0.02450616534298427, 0.02870866871515047, 0.02697682809886847])
X0A = np.array([[-0.9889349785764145, -0.148349614586849], [0.14834961458684892, -0.9889349785764145],
                [-0.14834961458684895, 0.9889349785764144], [0.9889349785764145, 0.14834961458684906]])
X0b = np.array([4.0912396168965, 2.8433842656258235, 3.2749233254689507, 3.606371923655698])
X1A = np.array([[-0.00665036786316371, -0.9999778860591292], [-0.9999778860591292, 0.00665036786316354],
                [0.9999778860591292, -0.00665036786316354], [0.00665036786316371, 0.9999778860591292]])
X1b = np.array([0.5465189303253444, 0.6934740413151692, 0.7074636576006501, 0.6783928690287881])
x = np.array([-1.0551586927016112, 0.5855495986068372])
x2 = np.array([-1.0551586723070137, 0.5855495967587152])  # inside X*_0 (no margin) by 2.9e-8

SOLVERS = ("exact", "exact-milp", "paper-milp")


def _problem() -> Problem:
    return Problem(A=(A,), B=(B,), U=(Polytope(UA, Ub),), W=(Polytope(WA, Wb),),
                   X=(Polytope(X0A, X0b), Polytope(X1A, X1b)))


def _true_rows():
    """Independent hold-1 rows over u (qhull vertices of W, not selftrig): (Au, b0, Gx)."""
    Wv = HalfspaceIntersection(np.hstack([WA, -Wb[:, None]]), np.zeros(2)).intersections
    nU = np.linalg.norm(UA, axis=1)
    nX = np.linalg.norm(X1A, axis=1)
    F, f = X1A / nX[:, None], X1b / nX
    hW = np.max(Wv @ F.T, axis=0)
    Au = np.vstack([UA / nU[:, None], F @ B])
    b0 = np.concatenate([Ub / nU, f - hW])
    Gx = np.vstack([np.zeros((UA.shape[0], 2)), F @ A])
    return Au, b0, Gx, Wv


def _check_sound(d, state) -> float:
    """The decision's input has true slack > 0 and every vertex disturbance lands in X_1."""
    Au, b0, Gx, Wv = _true_rows()
    assert d.hold == 1
    slack = float(np.min(b0 - Gx @ state - Au @ d.u))
    assert slack > 0.0
    nxt = (A @ state + B @ d.u)[None, :] + Wv
    assert np.all(nxt @ X1A.T <= X1b)
    return slack


@pytest.fixture(scope="module")
def exact_tube():
    """The mathematically exact tube (margin 0): the reproducer's setting."""
    return compute_tube(_problem(), margin=0.0)


@pytest.fixture(scope="module")
def margin_tube():
    """The default tube (margin 1e-8)."""
    return compute_tube(_problem())


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("rule", INPUT_RULES)
def test_reproducer_state_is_decided_with_positive_true_slack(exact_tube, solver, rule):
    """The reproducer's x (inside X*_0 by 9.2e-9, margin-0 tube): a decision, true slack > 0."""
    S = exact_tube.sets[0]
    assert np.all(S.A @ x <= S.b)
    d = SelfTriggeredController(exact_tube, solver=solver, input_rule=rule).decide(0, x)
    _check_sound(d, x)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("rule", INPUT_RULES)
def test_reproducer_state_on_the_default_tube_is_recovered(margin_tube, solver, rule):
    """The reproducer's x is just outside the default (margin) tube; it still gets an input
    that keeps the true hold-1 rows, flagged ``outside_margin`` (as the shared script runs)."""
    S = margin_tube.sets[0]
    assert not np.all(S.A @ x <= S.b)  # outside the tightened tube by ~2e-8
    d = SelfTriggeredController(margin_tube, solver=solver, input_rule=rule).decide(0, x)
    assert d.info.get("outside_margin") is True
    _check_sound(d, x)


def _boundary_points(S: Polytope) -> list[np.ndarray]:
    """Vertices, edge midpoints and the reproducer's x pulled onto S (exact membership)."""
    V = S.vertices()
    c = V.mean(axis=0)
    V = V[np.argsort(np.arctan2(V[:, 1] - c[1], V[:, 0] - c[0]))]
    pts = [*V, *(0.5 * (V + np.roll(V, 1, axis=0))), x.copy()]
    out = []
    for p0 in pts:
        p = p0.copy()
        for _ in range(4):
            viol = S.A @ p - S.b
            i = int(np.argmax(viol))
            if viol[i] <= 0.0:
                break
            p = p - 2.0 * viol[i] * S.A[i]
        if np.all(S.A @ p <= S.b):
            out.append(p)
    return out


@pytest.mark.parametrize("solver", SOLVERS)
def test_boundary_of_the_margin_tube_is_decided(margin_tube, solver):
    """Default margin: every boundary point of X*_0, every rule, gets a sound hold-1 input."""
    pts = _boundary_points(margin_tube.sets[0])
    assert len(pts) >= 8
    eps = float(margin_tube.margin)
    assert eps > 0.0
    for rule in INPUT_RULES:
        ctrl = SelfTriggeredController(margin_tube, solver=solver, input_rule=rule)
        for p in pts:
            d = ctrl.decide(0, p)
            _check_sound(d, p)
            Al, bl = ctrl.hold_conditions(0, p, 1)
            w = ctrl.tables.tables[0].weight
            # accepted within the allowance of the tightened rows: true slack >= eps/2
            assert np.all(bl - Al @ d.u >= -0.5 * eps * w)
            assert d.certificate.margin == pytest.approx(float(np.min(bl - Al @ d.u)), abs=0)


def _decisions(tube, states, interleave: bool) -> list[tuple[int, bytes]]:
    """Exact-solver decisions in a fresh thread (own HiGHS session), optionally after MILPs."""
    out: list[tuple[int, bytes]] = []
    errors: list[BaseException] = []

    def work() -> None:
        try:
            ex = SelfTriggeredController(tube, solver="exact", small_kernel=False,
                                         input_rule="max-margin")
            milp = SelfTriggeredController(tube, solver="exact-milp")
            qp = SelfTriggeredController(tube, solver="exact", small_kernel=False,
                                         input_rule="least-cost")
            c = tube.sets[0].chebyshev_ball()[0]
            for s in states:
                if interleave:
                    milp.decide(0, c)
                    qp.decide(0, c)
                d = ex.decide(0, s)
                out.append((d.hold, d.u.tobytes()))
        except BaseException as exc:
            errors.append(exc)

    t = threading.Thread(target=work)
    t.start()
    t.join()
    if errors:
        raise errors[0]
    return out


def test_decisions_do_not_depend_on_earlier_milp_solves(exact_tube):
    """Interleaving MILP, QP and LP solves in one thread leaves every decision identical."""
    states = [x2, x, *_boundary_points(exact_tube.sets[0])[:6]]
    assert _decisions(exact_tube, states, False) == _decisions(exact_tube, states, True)
