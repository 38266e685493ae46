"""The input rules: which u of ``U_M(x) = {u : A_u u <= b(x)}`` is sent for a hold of M.

Rules (:data:`selftrig.control.vocabulary.INPUT_RULES`):

``"least-cost"``
    Minimise the nominal cost of the hold ``sum_{s=1}^{M} ||x_{k+s}||_Q^2 + M ||u||_R^2``.
``"cost-to-go"``
    Minimise the nominal stage cost over the hold plus the terminal cost at the next
    sampling instant, ``sum_{s=0}^{M-1} (||x_{k+s}||_Q^2 + ||u||_R^2) + ||x_{k+M}||_P^2``
    (P: the LQR's DARE solution by default): an estimate of the infinite-horizon cost
    when the LQR takes over at ``k + M``.
``"closest-to-feedback"``
    Euclidean projection of ``K x`` onto ``U_M(x)``.
``"max-margin"``
    Chebyshev centre of ``U_M(x)`` (the midpoint for scalar u).
``"solver"``
    The hold backend's own point (with the same inward margin as the other rules).

Both quadratic rules are ``min u'P_M u + 2 u'L_M x`` over ``U_M(x)`` (:class:`CostData`):
the closed form ``clip(-L_M x / P_M)`` on the interval for scalar u, a QP otherwise
(DAQP for ``nu <= 3``, HiGHS beyond).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from selftrig.control._smalllp import chebyshev_point, qp_point
from selftrig.control.backends.scalar import interval_at
from selftrig.control.numerics import RADIUS_CAP, SHRINK, SMALL_NU, TIGHTEN
from selftrig.control.precompute import SmallRows, StepTable
from selftrig.optim import Status, feasible_point, solve_lp, solve_qp

__all__ = ["CostData", "choose_input", "choose_input_small", "hold_costs", "scalar_choice"]


@dataclass(frozen=True)
class CostData:
    """Quadratic cost of holding ``u`` for ``t`` steps: ``u'P_t u + 2 u'L_t x + x'C_t x``.

    With the nominal prediction ``x_{k+s} = G_[k,k+s] x + H_[k,k+s] u`` (Lemma 4.2, w = 0):

    * :meth:`build` (``"least-cost"``): ``P_t = sum_{s=1}^t H_s'Q H_s + t R``,
      ``L_t = sum_{s=1}^t H_s'Q G_s``, ``C_t = sum_{s=1}^t G_s'Q G_s``;
    * :meth:`cost_to_go` (``"cost-to-go"``): the sums over ``s = 0..t-1`` (``G_0 = I``,
      ``H_0 = 0``) plus the terminal terms ``H_t'P_f H_t``, ``H_t'P_f G_t``, ``G_t'P_f G_t``.

    Attributes
    ----------
    P : ndarray, shape (T, nu, nu)
    L : ndarray, shape (T, nu, nx)
    C : ndarray, shape (T, nx, nx), optional
        The u-independent part (needed for the cost values of the hold rule only).
    """

    P: NDArray[np.float64]  # (T, nu, nu)
    L: NDArray[np.float64]  # (T, nu, nx)
    C: NDArray[np.float64] | None = None  # (T, nx, nx)

    @classmethod
    def build(cls, tab: StepTable, Q: NDArray[np.float64], R: NDArray[np.float64]) -> CostData:
        """``"least-cost"``: precompute ``P_t, L_t, C_t`` for t = 1..horizon (offline)."""
        Hs, Gs = tab.H[1:], tab.G[1:]
        P = np.cumsum(np.einsum("sia,ij,sjb->sab", Hs, Q, Hs), axis=0)
        P = P + np.arange(1, Hs.shape[0] + 1)[:, None, None] * R[None]
        L = np.cumsum(np.einsum("sia,ij,sjb->sab", Hs, Q, Gs), axis=0)
        C = np.cumsum(np.einsum("sia,ij,sjb->sab", Gs, Q, Gs), axis=0)
        return cls(P=P, L=L, C=C)

    @classmethod
    def cost_to_go(cls, tab: StepTable, Q: NDArray[np.float64], R: NDArray[np.float64],
                   P_f: NDArray[np.float64]) -> CostData:
        """``"cost-to-go"``: stage costs at ``k..k+t-1`` plus ``x_{k+t}'P_f x_{k+t}``.

        Cost ``O(T (nx + nu)^2 nx)`` offline.
        """
        Hs, Gs = tab.H, tab.G  # index s = 0..T
        T = Hs.shape[0] - 1
        stage_P = np.cumsum(np.einsum("sia,ij,sjb->sab", Hs[:-1], Q, Hs[:-1]), axis=0)
        stage_P = stage_P + np.arange(1, T + 1)[:, None, None] * R[None]
        stage_L = np.cumsum(np.einsum("sia,ij,sjb->sab", Hs[:-1], Q, Gs[:-1]), axis=0)
        stage_C = np.cumsum(np.einsum("sia,ij,sjb->sab", Gs[:-1], Q, Gs[:-1]), axis=0)
        Ht, Gt = Hs[1:], Gs[1:]
        P = stage_P + np.einsum("sia,ij,sjb->sab", Ht, P_f, Ht)
        L = stage_L + np.einsum("sia,ij,sjb->sab", Ht, P_f, Gt)
        C = stage_C + np.einsum("sia,ij,sjb->sab", Gt, P_f, Gt)
        return cls(P=0.5 * (P + P.transpose(0, 2, 1)), L=L, C=0.5 * (C + C.transpose(0, 2, 1)))

    def value(self, M: int, x: NDArray[np.float64], u: NDArray[np.float64]) -> float:
        """The cost ``u'P_M u + 2 u'L_M x + x'C_M x`` of holding ``u`` for M steps."""
        C = self.C
        const = 0.0 if C is None else float(x @ C[M - 1] @ x)
        return float(u @ self.P[M - 1] @ u + 2.0 * (u @ (self.L[M - 1] @ x))) + const


def scalar_choice(rule: str, lo: float, hi: float, target: float | None) -> float:
    """The rule's point in ``[lo, hi]`` shrunk inward by ``SHRINK (1 + max(|lo|, |hi|))``.

    ``target`` (the rule's unconstrained point) is clipped to the shrunk interval; without
    one (or for ``"max-margin"``) the midpoint. The shrink rounds toward safety: the point
    has a strictly positive slack on every row despite the rounding of ``b / a``.
    """
    t = min(SHRINK * (1.0 + max(abs(lo), abs(hi))), 0.5 * (hi - lo))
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
    ub = np.concatenate([np.full(nu, np.inf), [RADIUS_CAP]])
    res = solve_lp(c, np.hstack([A, norms[:, None]]), b, bounds=(lb, ub))
    if res.status is not Status.OPTIMAL or res.x is None or res.x[-1] < 0:
        return None
    return res.x[:nu].copy()


def _qp(H: NDArray[np.float64], c: NDArray[np.float64], A: NDArray[np.float64],
        b: NDArray[np.float64]) -> NDArray[np.float64] | None:
    res = solve_qp(H, c, A, b)
    if res.status is Status.OPTIMAL and res.x is not None:
        return res.x
    return None


def _is_quadratic(rule: str) -> bool:
    return rule in ("least-cost", "cost-to-go")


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

    Returns
    -------
    (u, used)
        ``u`` (``None`` if the set is empty for every fallback) and the rule actually used
        (``"max-margin"`` when the requested rule's point was not strictly feasible).

    Notes
    -----
    Rounding toward safety: the scalar interval is shrunk inward by ``1e-9 (1 + |ends|)``;
    the LP/QP choices use right-hand sides tightened by ``1e-6 (1 + |b|)`` (above HiGHS's
    feasibility tolerance). The caller still applies its acceptance test. ``"solver"``:
    the backend's point (a vertex of ``U_M(x)``, zero slack on some row) is accepted only
    with the same inward margin, else replaced by a feasibility LP on the tightened rows.
    """
    e = int(tab.ends[M - 1])
    A, bb = tab.A_u[:e], b[:e]
    if scalar:
        lo, hi = interval_at(tab, b, M)
        if not lo <= hi:
            return None, rule
        target: float | None = None
        if _is_quadratic(rule) and cost is not None:
            P = float(cost.P[M - 1, 0, 0])
            target = -float(cost.L[M - 1, 0] @ x) / P if P > 0 else None
        elif rule == "closest-to-feedback" and K is not None:
            target = float(K[0] @ x)
        elif rule == "solver" and u_solver is not None:
            target = float(u_solver[0])
        return np.array([scalar_choice(rule, lo, hi, target)]), rule
    live = np.any(A != 0.0, axis=1)
    A_l, b_l = A[live], bb[live]
    if np.any(bb[~live] < 0.0):
        return None, rule
    b_t = b_l - TIGHTEN * (1.0 + np.abs(b_l))
    nu = A.shape[1]
    u: NDArray[np.float64] | None = None
    if _is_quadratic(rule) and cost is not None:
        u = _qp(2.0 * cost.P[M - 1], 2.0 * cost.L[M - 1] @ x, A_l, b_t)
    elif rule == "closest-to-feedback" and K is not None:
        u = _qp(2.0 * np.eye(nu), -2.0 * (K @ x), A_l, b_t)
    elif rule == "solver":
        if u_solver is not None and np.all(A_l @ u_solver <= b_t):
            return u_solver, rule
        u = (feasible_point(A_l, b_t, what="feasibility LP of the hold") if A_l.shape[0]
             else np.zeros(nu))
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
        applies its acceptance test and, on failure, falls back to :func:`choose_input`.

    Notes
    -----
    Cost: one or two DAQP solves (tens of microseconds for a few hundred rows).
    """
    e = int(tab.ends[M - 1])
    A, bb = tab.A_u[:e], b[:e]
    # the offline count of u-independent rows spares the row filter of a prefix without one
    if sr.dead_rows is None or sr.dead_rows[e]:
        live = np.any(A != 0.0, axis=1)
        if not live.all():
            if np.any(bb[~live] < 0.0):
                return None, rule
            A, bb = A[live], bb[live]
    nu = A.shape[1]
    b_t = bb - TIGHTEN * (1.0 + np.abs(bb))
    u: NDArray[np.float64] | None = None
    if _is_quadratic(rule) and cost is not None:
        u = qp_point(2.0 * cost.P[M - 1], 2.0 * (cost.L[M - 1] @ x), A, b_t)
    elif rule == "closest-to-feedback" and K is not None:
        u = qp_point(2.0 * np.eye(nu), -2.0 * (K @ x), A, b_t)
    elif rule == "solver":
        if u_kernel is not None and np.all(A @ u_kernel <= b_t):  # inward margin, as above
            return u_kernel, rule
        u = qp_point(2.0 * np.eye(nu), -2.0 * sr.u_center, A, b_t)
    if u is not None and np.all(A @ u <= bb):
        return u, rule
    c = chebyshev_point(A, bb, radius_cap=RADIUS_CAP)
    return (None if c is None else c[0]), "max-margin"


def _min_quadratic(cost: CostData, tab: StepTable, b: NDArray[np.float64], M: int,
                   x: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """``argmin u'P_M u + 2u'L_M x`` over ``U_M(x)`` (exact rows), None if empty/unsolved."""
    e = int(tab.ends[M - 1])
    A, bb = tab.A_u[:e], b[:e]
    nu = A.shape[1]
    if nu == 1:
        lo, hi = interval_at(tab, b, M)
        if not lo <= hi:
            return None
        p = float(cost.P[M - 1, 0, 0])
        t = -float(cost.L[M - 1, 0] @ x) / p if p > 0 else 0.5 * (lo + hi)
        return np.array([min(max(t, lo), hi)])
    live = np.any(A != 0.0, axis=1)
    if np.any(bb[~live] < 0.0):
        return None
    A, bb = A[live], bb[live]
    H, f = 2.0 * cost.P[M - 1], 2.0 * (cost.L[M - 1] @ x)
    return qp_point(H, f, A, bb) if nu <= SMALL_NU else _qp(H, f, A, bb)


def hold_costs(cost: CostData, tab: StepTable, b: NDArray[np.float64], M_max: int,
               x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``J_M(x)`` for ``M = 1..M_max``: the optimal value of the quadratic rule at hold M.

    ``J_M(x) = min_{u in U_M(x)} u'P_M u + 2 u'L_M x + x'C_M x`` over the rows ``b``
    (``inf`` where the set is empty or the QP is not solved). Used by the hold rule
    ``"cost-bounded"``, which only compares the values: their accuracy (the QP's, 1e-9)
    does not enter any guarantee (the chosen hold is verified by the acceptance test).

    Notes
    -----
    Cost: ``M_max`` closed forms (scalar u) or QPs (DAQP for ``nu <= 3``).
    """
    out = np.full(M_max, np.inf)
    for M in range(1, M_max + 1):
        u = _min_quadratic(cost, tab, b, M, x)
        if u is not None:
            out[M - 1] = cost.value(M, x, u)
    return out
