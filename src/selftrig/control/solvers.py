"""Online solvers of P^1 (Proposition 3.2) and the input rules.

Four ways to find the largest hold ``M_i``:

* :func:`scalar_hold` -- closed form for ``nu = 1``: every row ``a u <= b`` is an interval
  for ``u``; running intersections over the steps; ``M_i`` is the number of leading steps
  with a non-empty intersection (the feasible sets ``U_M(x)`` are nested in ``M``, so the
  test is monotone). ``O(R)`` numpy work, no LP.
* :func:`small_hold` -- ``2 <= nu <= 3``: one pass of a dense dual active-set kernel over
  the steps (:mod:`selftrig.control._smalllp`), no LP; infeasibility of step ``M + 1`` is
  a verified Farkas certificate; ``"unsure"`` (rare) sends the caller to :func:`lp_hold`.
* :func:`lp_hold` -- any ``nu``: binary search over ``M`` with one feasibility LP per probe
  (``nu`` variables), ``ceil(log2(N - k)) + 1`` LPs at most.
* :func:`milp_hold` -- the MILP P^3 of Theorem 4.1, (11a)-(11e), with the big-M Γ of (12);
  with the exact rows (erratum 3) or the paper's ``f - S v`` rows.

The input rules then pick ``u`` in the feasible input set of the found ``M`` (see
:func:`choose_input`); the caller verifies the exact conditions before returning it.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from selftrig.control._smalllp import chebyshev_point, hold_search, qp_point
from selftrig.control.precompute import SmallRows, StepTable
from selftrig.errors import SolverError
from selftrig.optim import Status, feasible_point, solve_lp, solve_milp, solve_qp

__all__ = [
    "INPUT_RULES",
    "SMALL_NU",
    "CostData",
    "choose_input",
    "choose_input_small",
    "exact_slack",
    "lp_hold",
    "milp_hold",
    "scalar_hold",
    "scalar_hold_x",
    "small_hold",
]

_LOG = logging.getLogger(__name__)

INPUT_RULES = ("least-cost", "closest-to-feedback", "max-margin", "solver")

# Inward shrink of the closed-form interval, relative to the magnitude of its end points:
# the chosen scalar input satisfies every row with a strictly positive slack despite the
# round-off of b / a (a few ulps), so the exact check afterwards needs no tolerance.
_SHRINK = 1e-9
# Tightening of the right-hand sides of the LP/QP input choices, relative to (1 + |b|):
# larger than HiGHS's absolute primal feasibility tolerance (1e-7), so a point HiGHS calls
# feasible for the tightened rows satisfies the exact rows with slack >= 0.
_TIGHTEN = 1e-6
_RADIUS_CAP = 1e6
# Largest input dimension of the small dense kernel (its algebra is O(nu^3) Python floats).
SMALL_NU = 3


@dataclass(frozen=True)
class CostData:
    """Quadratic cost of holding ``u`` for ``t`` steps: ``u'P_t u + 2 u'L_t x + const``.

    ``P_t = sum_{s=1}^t H_s'Q H_s + t R``, ``L_t = sum_{s=1}^t H_s'Q G_s`` with the nominal
    prediction ``x_{k+s} = G_[k,k+s] x + H_[k,k+s] u`` (Lemma 4.2, w = 0).
    """

    P: NDArray[np.float64]  # (T, nu, nu)
    L: NDArray[np.float64]  # (T, nu, nx)

    @classmethod
    def build(cls, tab: StepTable, Q: NDArray[np.float64], R: NDArray[np.float64]) -> CostData:
        """Precompute ``P_t, L_t`` for t = 1..N-k (offline)."""
        Hs, Gs = tab.H[1:], tab.G[1:]
        P = np.cumsum(np.einsum("sia,ij,sjb->sab", Hs, Q, Hs), axis=0)
        P = P + np.arange(1, Hs.shape[0] + 1)[:, None, None] * R[None]
        L = np.cumsum(np.einsum("sia,ij,sjb->sab", Hs, Q, Gs), axis=0)
        return cls(P=P, L=L)


# ---------------------------------------------------------------------- hold solvers
def scalar_hold(tab: StepTable, b: NDArray[np.float64]) -> tuple[int, float, float]:
    """Largest hold and its feasible interval ``[lo, hi]`` for scalar input (closed form).

    Parameters
    ----------
    tab : StepTable
        Offline rows of the sampling instant.
    b : ndarray
        Right-hand sides ``b(x)`` (exact or paper rows).

    Returns
    -------
    (M, lo, hi)
        ``M = 0`` if even the first step is infeasible (then ``lo > hi``).

    Notes
    -----
    Cost: five vectorised passes over the R rows. Exact in floating point up to the
    rounding of ``b / a``; the caller shrinks ``[lo, hi]`` inward before choosing u.
    """
    r = b * tab.inv_a
    ub = np.where(tab.pos, r, np.inf)
    lb = np.where(tab.neg, r, -np.inf)
    bad = tab.zero & (b < 0.0)
    if bad.any():
        ub[bad] = -np.inf
    cu = np.minimum.accumulate(ub)[tab.ends - 1]
    cl = np.maximum.accumulate(lb)[tab.ends - 1]
    M = int(np.count_nonzero(cl <= cu))
    if M == 0:
        return 0, float(cl[0]), float(cu[0])
    return M, float(cl[M - 1]), float(cu[M - 1])


def scalar_hold_x(tab: StepTable, x: NDArray[np.float64]) -> tuple[int, float, float]:
    """:func:`scalar_hold` for the exact rows from the state directly (the hot path).

    Uses the pre-divided rows of :class:`ScalarRows`: the upper and negated lower bounds of
    all rows are ``c - D x``; per-step minima by ``reduceat``, then running minima over the
    steps. Same result as :func:`scalar_hold` up to the rounding of the division
    (done offline here); the caller's exact check decides.
    """
    sr = tab.scalar
    assert sr is not None
    seg = np.minimum.reduceat(sr.c - sr.D @ x, sr.starts).reshape(2, sr.T)
    run = np.minimum.accumulate(seg, axis=1)  # row 0: min upper bound; row 1: -max lower
    M = int(np.count_nonzero(run[0] + run[1] >= 0.0))
    if sr.t_zero.size:
        bad = sr.b_zero - sr.G_zero @ x < 0.0
        if bad.any():
            M = min(M, int(sr.t_zero[bad].min()))
    t = max(M, 1) - 1
    return M, -float(run[1, t]), float(run[0, t])


def _feasible_lp(A: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64] | None:
    return feasible_point(A, b, what="feasibility LP of the hold")


def lp_hold(tab: StepTable, b: NDArray[np.float64]) -> tuple[int, NDArray[np.float64] | None]:
    """Largest hold by binary search with one feasibility LP per probe (any nu).

    Returns
    -------
    (M, u)
        ``u`` is the LP's point for the final M (``None`` if M = 0).

    Notes
    -----
    Valid because ``U_M(x)`` is nested in M (the conditions of a longer hold contain those
    of a shorter one). Cost: at most ``ceil(log2(N - k)) + 1`` LPs in ``nu`` variables.
    Feasibility is HiGHS's (tolerance 1e-7); the caller verifies the exact rows.
    """
    lo, hi = 0, tab.horizon
    u_best: NDArray[np.float64] | None = None
    while lo < hi:
        mid = (lo + hi + 1) // 2
        e = int(tab.ends[mid - 1])
        u = _feasible_lp(tab.A_u[:e], b[:e])
        if u is None:
            hi = mid - 1
        else:
            lo, u_best = mid, u
    return lo, u_best


def small_hold(tab: StepTable, sr: SmallRows, b: NDArray[np.float64], *,
               u_ref: NDArray[np.float64] | None = None,
               ) -> tuple[int, NDArray[np.float64] | None, str]:
    """Largest hold by the small dense kernel (``2 <= nu <= 3``), no LP.

    Parameters
    ----------
    tab, sr : StepTable, SmallRows
        Offline rows of the sampling instant and the kernel's scales.
    b : ndarray
        Right-hand sides ``b(x)``.
    u_ref : ndarray, optional
        Reference of the kernel's QP (default the centre of the box of ``U_k``); the point
        returned is the projection of ``u_ref`` onto ``U_M(x)`` (up to 1e-11 of the row
        scales).

    Returns
    -------
    (M, u, status)
        ``status`` is ``"feasible"`` (M = N - k), ``"infeasible"`` (step M + 1 certified
        empty: a Farkas certificate on <= nu + 1 rows whose verified margin exceeds the
        rounding of the exact check, so no input passes that check for a longer hold) or
        ``"unsure"`` (iteration cap, dependent active rows, weak certificate): then M and u
        are not to be used and the caller runs :func:`lp_hold`.

    Notes
    -----
    Same M as :func:`lp_hold` whenever HiGHS's verdicts are exact; it can be smaller by one
    where HiGHS's tolerance (1e-7) admits a step that is infeasible by less than that --
    a hold that no input passing the exact check can realise, so the controller's final
    hold is the same. Cost: ``O(R nu)`` per active-set change (see
    :func:`selftrig.control._smalllp.hold_search`).
    """
    ref = sr.u_center if u_ref is None else u_ref
    res = hold_search(tab.A_u, b, tab.ends, sr.step0, ref, u_bound=sr.u_bound,
                      row_scale=sr.row_scale)
    return res.M, res.u, res.status


def _milp_matrix(tab: StepTable, gamma: float) -> NDArray[np.float64]:
    cache = tab.milp  # x-independent: built once per (k, Γ)
    if gamma in cache:
        return cache[gamma]
    T, R, nu = tab.horizon, tab.A_u.shape[0], tab.A_u.shape[1]
    onehot = np.zeros((R, T))
    onehot[np.arange(R), tab.step - tab.k - 1] = 1.0
    mono = np.zeros((max(T - 1, 0), nu + T))
    for t in range(T - 1):  # (11d): delta_j <= delta_{j+1}
        mono[t, nu + t], mono[t, nu + t + 1] = 1.0, -1.0
    A = np.vstack([np.hstack([tab.A_u, -gamma * onehot]), mono])
    cache[gamma] = A
    return A


def milp_hold(tab: StepTable, b: NDArray[np.float64], gamma: float,
              *, time_limit: float | None = None) -> tuple[int, NDArray[np.float64] | None]:
    """Largest hold from the MILP P^3 of Theorem 4.1, (11a)-(11e).

    Variables ``(u, delta_{k+1..N})``; ``min sum delta`` (= max (11a)); every row of step j
    is relaxed by ``Γ delta_j`` ((11b), and (11c) with the index of (3d): the rows of
    ``U_{j-1}`` belong to step j); ``delta_j <= delta_{j+1}`` (11d); u bounded by the box of
    ``U_k`` (which makes Γ of :meth:`TriggerTables.gamma` valid).

    Returns
    -------
    (M, u)
        ``M = #{j : delta_j = 0}`` and the MILP's u (``None`` if M = 0).

    Notes
    -----
    Cost: a HiGHS branch and bound; by (11d) only N - k + 1 integer points are feasible,
    but the solver does not know that (Remark 4.3).
    """
    T, nu = tab.horizon, tab.A_u.shape[1]
    A = _milp_matrix(tab, gamma)
    rhs = np.concatenate([b, np.zeros(max(T - 1, 0))])
    c = np.concatenate([np.zeros(nu), np.ones(T)])
    lo, hi = tab.u_box
    bounds = (np.concatenate([lo, np.zeros(T)]), np.concatenate([hi, np.ones(T)]))
    integ = np.concatenate([np.zeros(nu, bool), np.ones(T, bool)])
    res = solve_milp(c, A, rhs, bounds=bounds, integrality=integ, time_limit=time_limit)
    if res.status is not Status.OPTIMAL or res.x is None:
        raise SolverError(f"MILP P^3 at k = {tab.k} failed: {res.status.value} ({res.message})",
                          status=res.status, backend=res.backend)
    delta = res.x[nu:]
    M = int(np.count_nonzero(delta < 0.5))
    return M, (res.x[:nu].copy() if M > 0 else None)


# ---------------------------------------------------------------------- input rules
def exact_slack(tab: StepTable, b_exact: NDArray[np.float64], M: int,
                u: NDArray[np.float64]) -> NDArray[np.float64]:
    """Slack ``b(x) - A_u u`` of every exact row of a hold of M steps (>= 0 iff sound)."""
    e = int(tab.ends[M - 1])
    return np.asarray(b_exact[:e] - tab.A_u[:e] @ u, dtype=np.float64)


def _scalar_choice(rule: str, lo: float, hi: float, *, target: float | None) -> float:
    t = min(_SHRINK * (1.0 + max(abs(lo), abs(hi))), 0.5 * (hi - lo))
    a, z = lo + t, hi - t
    if rule == "max-margin" or target is None or not math.isfinite(target):
        return 0.5 * (a + z)
    return float(min(max(target, a), z))


def _chebyshev(A: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64] | None:
    nu = A.shape[1]
    norms = np.linalg.norm(A, axis=1)
    c = np.zeros(nu + 1)
    c[-1] = -1.0
    lb = np.concatenate([np.full(nu, -np.inf), [-np.inf]])
    ub = np.concatenate([np.full(nu, np.inf), [_RADIUS_CAP]])
    res = solve_lp(c, np.hstack([A, norms[:, None]]), b, bounds=(lb, ub))
    if res.status is not Status.OPTIMAL or res.x is None or res.x[-1] < 0:
        return None
    return res.x[:nu].copy()


def choose_input(
    rule: str,
    tab: StepTable,
    b: NDArray[np.float64],
    M: int,
    *,
    scalar: bool,
    x: NDArray[np.float64],
    cost: CostData | None,
    K: NDArray[np.float64] | None,
    u_solver: NDArray[np.float64] | None,
) -> tuple[NDArray[np.float64] | None, str]:
    """Pick ``u`` in ``U_M(x) = {u : A_u u <= b}`` (rows of steps k+1..k+M) by ``rule``.

    Rules
    -----
    ``"least-cost"``
        Minimise the nominal cost of the hold ``sum_{s=1}^{M} ||x_{k+s}||_Q^2 + M ||u||_R^2``
        (a QP in u; closed form ``clip(-L x / P)`` for scalar u).
    ``"closest-to-feedback"``
        Euclidean projection of ``K x`` onto ``U_M(x)`` (QP; ``clip`` for scalar u).
    ``"max-margin"``
        Chebyshev centre of ``U_M(x)`` (LP; the midpoint for scalar u): the most robust
        input against errors in u.
    ``"solver"``
        The solver's own point: the MILP's u, the feasibility LP's u, or the midpoint of
        the interval of the closed form; a point without the inward margin below (a
        vertex of ``U_M(x)``) is replaced by a feasibility LP on the tightened rows.

    Returns
    -------
    (u, used)
        ``u`` (``None`` if the set is empty for every fallback) and the rule actually used
        (``"max-margin"`` when the requested rule's point was not strictly feasible).

    Notes
    -----
    Rounding toward safety: the scalar interval is shrunk inward by ``1e-9 (1 + |ends|)``;
    the LP/QP choices use right-hand sides tightened by ``1e-6 (1 + |b|)`` (above HiGHS's
    feasibility tolerance). The caller still checks the exact rows without tolerance.
    """
    e = int(tab.ends[M - 1])
    A, bb = tab.A_u[:e], b[:e]
    if scalar:
        _, lo, hi = _scalar_interval_at(tab, b, M)
        if not lo <= hi:
            return None, rule
        target: float | None = None
        if rule == "least-cost" and cost is not None:
            P = float(cost.P[M - 1, 0, 0])
            target = -float(cost.L[M - 1, 0] @ x) / P if P > 0 else None
        elif rule == "closest-to-feedback" and K is not None:
            target = float(K[0] @ x)
        elif rule == "solver" and u_solver is not None:
            target = float(u_solver[0])
        return np.array([_scalar_choice(rule, lo, hi, target=target)]), rule
    live = np.any(A != 0.0, axis=1)
    A_l, b_l = A[live], bb[live]
    if np.any(bb[~live] < 0.0):
        return None, rule
    b_t = b_l - _TIGHTEN * (1.0 + np.abs(b_l))
    nu = A.shape[1]
    u: NDArray[np.float64] | None = None
    if rule == "least-cost" and cost is not None:
        u = _qp(2.0 * cost.P[M - 1], 2.0 * cost.L[M - 1] @ x, A_l, b_t)
    elif rule == "closest-to-feedback" and K is not None:
        u = _qp(2.0 * np.eye(nu), -2.0 * (K @ x), A_l, b_t)
    elif rule == "solver":
        # the solver's point is a vertex of U_M(x) (zero slack on some tube row): accept it
        # only with the same inward margin as the other rules, else re-solve tightened
        if u_solver is not None and np.all(A_l @ u_solver <= b_t):
            return u_solver, rule
        u = _feasible_lp(A_l, b_t) if A_l.shape[0] else np.zeros(nu)
    if u is not None and np.all(A_l @ u <= b_l):
        return u, rule
    return _chebyshev(A_l, b_l) if A_l.shape[0] else np.zeros(nu), "max-margin"


def choose_input_small(
    rule: str,
    tab: StepTable,
    sr: SmallRows,
    b: NDArray[np.float64],
    M: int,
    *,
    x: NDArray[np.float64],
    cost: CostData | None,
    K: NDArray[np.float64] | None,
    u_kernel: NDArray[np.float64] | None,
) -> tuple[NDArray[np.float64] | None, str]:
    """:func:`choose_input` for ``2 <= nu <= 3`` with DAQP instead of HiGHS.

    Same rules, same tightening ``1e-6 (1 + |b|)`` of the QP rows and the same fallback to
    the Chebyshev centre (``"max-margin"``) as :func:`choose_input`; ``"solver"`` returns
    the kernel's point (the projection of the centre of the box of ``U_k`` onto
    ``U_M(x)``) when it passes the exact rows, else the tightened projection.

    Returns
    -------
    (u, used)
        ``u`` is ``None`` when DAQP reports no optimum for every fallback; the caller
        checks the exact rows and, on failure, falls back to :func:`choose_input` (HiGHS).

    Notes
    -----
    Cost: one or two DAQP solves (tens of microseconds for a few hundred rows).
    """
    e = int(tab.ends[M - 1])
    A, bb = tab.A_u[:e], b[:e]
    live = np.any(A != 0.0, axis=1)
    if not live.all():
        if np.any(bb[~live] < 0.0):
            return None, rule
        A, bb = A[live], bb[live]
    nu = A.shape[1]
    b_t = bb - _TIGHTEN * (1.0 + np.abs(bb))
    u: NDArray[np.float64] | None = None
    if rule == "least-cost" and cost is not None:
        u = qp_point(2.0 * cost.P[M - 1], 2.0 * (cost.L[M - 1] @ x), A, b_t)
    elif rule == "closest-to-feedback" and K is not None:
        u = qp_point(2.0 * np.eye(nu), -2.0 * (K @ x), A, b_t)
    elif rule == "solver":
        if u_kernel is not None and np.all(A @ u_kernel <= b_t):  # inward margin, as above
            return u_kernel, rule
        u = qp_point(2.0 * np.eye(nu), -2.0 * sr.u_center, A, b_t)
    if u is not None and np.all(A @ u <= bb):
        return u, rule
    c = chebyshev_point(A, bb, radius_cap=_RADIUS_CAP)
    return (None if c is None else c[0]), "max-margin"


def _qp(H: NDArray[np.float64], c: NDArray[np.float64], A: NDArray[np.float64],
        b: NDArray[np.float64]) -> NDArray[np.float64] | None:
    res = solve_qp(H, c, A, b)
    if res.status is Status.OPTIMAL and res.x is not None:
        return res.x
    return None


def _scalar_interval_at(tab: StepTable, b: NDArray[np.float64], M: int) -> tuple[int, float, float]:
    e = int(tab.ends[M - 1])
    a, bb = tab.A_u[:e, 0], b[:e]
    if np.any(tab.zero[:e] & (bb < 0.0)):
        return M, np.inf, -np.inf
    r = bb * tab.inv_a[:e]
    pos, neg = tab.pos[:e], tab.neg[:e]
    hi = float(r[pos].min()) if pos.any() else np.inf
    lo = float(r[neg].max()) if neg.any() else -np.inf
    del a
    return M, lo, hi
