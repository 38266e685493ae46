"""The acceptance test, the max-slack fallback point and the certificate of a decision.

A point ``u`` is accepted for a hold of M steps when its slack on the (tightened) rows of
steps k+1..k+M is ``>= -(ε/2)(1 + |b_raw|)`` row by row (``>= 0`` without a tube margin):
its slack on the true rows is then ``>= (ε/2)(1 + |b_raw|) > 0`` (HELPERS.md "Tube
margin"). :func:`certify` reports the binding row of an accepted point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from selftrig.control.base import Certificate
from selftrig.control.numerics import SLACK_CAP
from selftrig.control.precompute import KIND_INPUT, StepTable
from selftrig.optim import Status, solve_lp

__all__ = ["CertificateRows", "accepts", "certify", "exact_slack", "max_slack_point"]


@dataclass(frozen=True, eq=False)
class CertificateRows:
    """The certificate fields of every row of a StepTable, as Python objects (offline).

    Attributes
    ----------
    step : list of int
        ``binding_step`` of each row relative to the instant: ``j - k`` for a state row of
        step j, ``j - 1 - k`` for a row of ``U_{j-1}`` (the step of the input).
    row : list of int
        Index of the row in the H-representation of X*_j or of U_{j-1}.
    kind : list of str
        ``"state"`` or ``"input"``.
    limiting : list of int
        ``limiting[M]``: the first failing step of a hold of M, relative to the instant
        (``M + 1``), or -1 when the hold reaches N or the table's horizon (no step failed:
        the rows of longer holds are not in the table).
    capped_hold : int
        The hold that reaches the cap ``max_hold`` before N (-1: none).
    """

    step: list[int]
    row: list[int]
    kind: list[str]
    limiting: list[int]
    capped_hold: int

    @classmethod
    def build(cls, tab: StepTable, N: int) -> CertificateRows:
        """From a table and the horizon N (``O(R)``). Valid for every instant sharing it.

        The window's end at N is part of the sharing key of TriggerTables, so the
        limiting steps relative to the instant are the same for all of them.
        """
        k0, T = tab.k, tab.horizon
        kind_in = tab.kind == KIND_INPUT
        return cls(step=(tab.step - k0 - kind_in).tolist(), row=tab.row.tolist(),
                   kind=["input" if f else "state" for f in kind_in.tolist()],
                   limiting=[M + 1 if (k0 + M < N and M < T) else -1 for M in range(T + 1)],
                   capped_hold=T if k0 + T < N else -1)


def certify(rows: CertificateRows, k: int, M: int, s: NDArray[np.float64],
            i: int | None = None) -> Certificate:
    """The certificate of a hold of M steps at instant k whose row slacks are ``s``.

    The binding row is the first row of smallest slack (``i``, when the caller has it);
    ``margin`` is that slack (on the tightened rows, see
    :class:`~selftrig.control.base.Certificate`).
    """
    if i is None:
        i = int(s.argmin())
    lim = rows.limiting[M]
    return Certificate(k + rows.step[i], rows.row[i], rows.kind[i], s.item(i),
                       None if lim < 0 else k + lim)


def exact_slack(tab: StepTable, b_exact: NDArray[np.float64], M: int,
                u: NDArray[np.float64]) -> NDArray[np.float64]:
    """Slack ``b(x) - A_u u`` of every row of a hold of M steps."""
    e = int(tab.ends[M - 1])
    return np.asarray(b_exact[:e] - tab.A_u[:e] @ u, dtype=np.float64)


def accepts(tab: StepTable, b: NDArray[np.float64], M: int,
            u: NDArray[np.float64] | None) -> bool:
    """The acceptance test: slack on the tightened rows ``>= -(ε/2) (1 + |b_raw|)``.

    With ε = 0 this is the exact test ``slack >= 0`` (no tolerance).
    """
    if u is None:
        return False
    e = int(tab.ends[M - 1])
    return bool(np.all(exact_slack(tab, b, M, u) >= -tab.allowance(e)))


def _polish(C: NDArray[np.float64], b: NDArray[np.float64], z: NDArray[np.float64],
            active: NDArray[np.intp]) -> NDArray[np.float64] | None:
    """Move ``z`` onto the hyperplanes ``C[active] z = b[active]`` (min-norm correction).

    A square non-singular active set is solved directly (``np.linalg.solve``, error a few
    ulps times its condition number); otherwise the least-squares minimum-norm correction
    (``lstsq``) of the residual. Returns None if the result is not finite.
    """
    Ca, ba = C[active], b[active]
    try:
        if Ca.shape[0] == Ca.shape[1]:
            z2 = np.linalg.solve(Ca, ba)
        else:
            dz = np.linalg.lstsq(Ca, ba - Ca @ z, rcond=None)[0]
            z2 = z + dz
    except np.linalg.LinAlgError:
        return None
    return np.asarray(z2, dtype=np.float64) if bool(np.all(np.isfinite(z2))) else None


def max_slack_point(A: NDArray[np.float64], b: NDArray[np.float64], w: NDArray[np.float64]
                    ) -> tuple[NDArray[np.float64], float] | None:
    """The input maximising the smallest weighted slack ``min_i (b_i - a_i u) / w_i``.

    One LP ``max t  s.t.  A u + t w <= b, t <= 1`` (HiGHS, tolerance 1e-7), then a polish
    of its point on the active rows by an exact small solve, so that the returned slack is
    accurate to about 1e-14 (times the conditioning of the active rows) instead of 1e-7.

    Parameters
    ----------
    A : ndarray, shape (m, nu)
        Rows of the hold (the rows of ``U_k`` must be among them: they bound u).
    b : ndarray, shape (m,)
        Right-hand sides ``b(x)``.
    w : ndarray, shape (m,)
        Positive row weights (``1 + |b_raw|``, the scale of the acceptance allowance).

    Returns
    -------
    (u, t) or None
        The best point found (the LP's or a polished one, whichever has the larger
        smallest weighted slack recomputed from the rows) and that slack ``t`` (the
        acceptance test of the caller). ``None`` if the LP fails.

    Notes
    -----
    Cost: one LP in ``nu + 1`` variables plus up to two ``(nu + 1)``-row dense solves and
    three ``O(m nu)`` slack evaluations. The polish does not change the set, only the
    accuracy: mathematically the optimum ``t*`` is >= 0 whenever the rows are feasible,
    and the polished point reaches ``t*`` up to round-off.
    """
    m, nu = A.shape
    C = np.hstack([A, w[:, None]])
    c = np.zeros(nu + 1)
    c[-1] = -1.0
    lb = np.full(nu + 1, -np.inf)
    ub = np.concatenate([np.full(nu, np.inf), [SLACK_CAP]])
    res = solve_lp(c, C, b, bounds=(lb, ub))
    if res.status is not Status.OPTIMAL or res.x is None:
        return None
    z = np.asarray(res.x, dtype=np.float64)

    def score(u: NDArray[np.float64]) -> float:
        return float(np.min((b - A @ u) / w)) if m else SLACK_CAP

    best_u = z[:nu].copy()
    best = score(best_u)
    if best >= SLACK_CAP or m == 0:
        return best_u, best
    r = (b - C @ z) / w  # >= -1e-7 / w at HiGHS's point; ~0 on the active rows
    order = np.argsort(r, kind="stable")
    thr = 1e-6
    candidates = [order[: nu + 1], np.flatnonzero(r <= thr)]
    for act in candidates:
        if act.size == 0:
            continue
        z2 = _polish(C, b, z, act)
        if z2 is None:
            continue
        u2 = z2[:nu]
        sc = score(u2)
        if sc > best:
            best_u, best = u2.copy(), sc
    return best_u, best
