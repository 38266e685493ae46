"""The fused scalar pass: one scalar-input decision of Algorithm 1 as a pure kernel.

:func:`fused_scalar_decision` maps a named input record (:class:`FusedScalarInput`, all
x-independent, built offline) and the state to plain values: the hold, the input, the row
slacks of the hold and the binding row. The controller turns them into a Decision; the
reference it must equal bit for bit is the closed-form path of the controller
(:meth:`selftrig.control.SelfTriggeredController.decide` with ``fused_scalar=False``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from selftrig.control.input_rules import CostData, scalar_choice
from selftrig.control.precompute import FusedScalarRows, StepTable

__all__ = ["X_SCALE", "FusedScalarInput", "ScalarTarget", "fused_scalar_decision"]

#: The fused pass takes states with ``|x_i| < X_SCALE / (1 + max |row entry|)``: far from
#: any overflow in its products (``np.dot``, unlike ``@``, warns on one).
X_SCALE = 1e150


@dataclass(frozen=True, slots=True, eq=False)
class ScalarTarget:
    """The unconstrained point of a scalar input rule, ``target(M, x)``.

    ``kind`` ``"quadratic"``: ``-(L_M x) / P_M`` (least-cost, cost-to-go; None if
    ``P_M <= 0``); ``"feedback"``: ``K x``; ``"none"``: no target (the midpoint).
    The vectors are 1-D contiguous rows: ``row.dot(x)`` is the same BLAS dot in every
    path that uses them (a row of a matrix product may round differently).
    """

    kind: Literal["quadratic", "feedback", "none"]
    rows: tuple[NDArray[np.float64], ...] = ()
    P: tuple[float, ...] = ()

    @classmethod
    def build(cls, rule: str, cost: CostData | None,
              K: NDArray[np.float64] | None) -> ScalarTarget:
        """The target of ``rule`` from its cost data or gain (offline)."""
        if rule in ("least-cost", "cost-to-go") and cost is not None:
            return cls("quadratic", tuple(np.ascontiguousarray(r) for r in cost.L[:, 0, :]),
                       tuple(cost.P[:, 0, 0].tolist()))
        if rule == "closest-to-feedback" and K is not None:
            return cls("feedback", (np.ascontiguousarray(K[0]),))
        return cls("none")

    def at(self, M: int, x: NDArray[np.float64]) -> float | None:
        """The target for a hold of M steps at state x (None: use the midpoint)."""
        if self.kind == "quadratic":
            p = self.P[M - 1]
            return -float(self.rows[M - 1].dot(x)) / p if p > 0 else None
        if self.kind == "feedback":
            return float(self.rows[0].dot(x))
        return None


@dataclass(frozen=True, slots=True, eq=False)
class FusedScalarInput:
    """The x-independent input of :func:`fused_scalar_decision` for one StepTable.

    Attributes
    ----------
    rows : FusedScalarRows
        ``v = off - mat x``: the exact rows, the membership slacks of X*_k, the
        pre-divided interval bounds and the u-independent rows; ``seg_starts`` their
        segments for one ``minimum.reduceat``.
    member_threshold : float
        A membership slack below this sends the state to the general path (refusal).
    x_bound : float
        States with an entry of magnitude ``>= x_bound`` go to the general path.
    T : int
        The table's horizon (number of step segments of each bound kind).
    zero_segments : tuple of (int, int)
        ``(segment index, step)`` of every u-independent segment (ascending steps).
    rule : str
        The input rule (``scalar_choice``'s first argument).
    target : ScalarTarget
        The rule's unconstrained point.
    row_slices : tuple of slice
        ``slice(0, ends[M-1])``: the exact rows of a hold of M in ``v``.
    u_columns : tuple of ndarray
        ``A_u[:ends[M-1], :1]`` (contiguous): ``col.dot(u)`` is ``a u0`` row by row.
    """

    rows: FusedScalarRows
    member_threshold: float
    x_bound: float
    T: int
    zero_segments: tuple[tuple[int, int], ...]
    rule: str
    target: ScalarTarget
    row_slices: tuple[slice, ...]
    u_columns: tuple[NDArray[np.float64], ...]

    @classmethod
    def build(cls, tab: StepTable, member: tuple[NDArray[np.float64], NDArray[np.float64]], *,
              member_threshold: float, rule: str, target: ScalarTarget) -> FusedScalarInput:
        """Stack the rows and slice them per hold (offline, ``O(R nx)``).

        ``member = (A, b)`` are the rows of ``X*_k``.
        """
        fr = FusedScalarRows.build(tab, *member)
        T = fr.T
        ends = tab.ends.tolist()
        a = np.ascontiguousarray(tab.A_u[:, :1])
        return cls(rows=fr, member_threshold=float(member_threshold),
                   x_bound=X_SCALE / (1.0 + float(np.abs(fr.mat).max(initial=0.0))), T=T,
                   zero_segments=tuple((1 + 2 * T + j, t) for j, t in enumerate(fr.zero_steps)),
                   rule=rule, target=target, row_slices=tuple(slice(0, e) for e in ends),
                   u_columns=tuple(a[:e] for e in ends))


def fused_scalar_decision(
    p: FusedScalarInput, x: NDArray[np.float64],
) -> tuple[int, NDArray[np.float64], NDArray[np.float64], int] | None:
    """One scalar-input decision in one pass: ``(M, u, s, i)`` or None.

    Proposition 3.2 with the exact rows (erratum 3): one matrix-vector product and one
    ``minimum.reduceat`` give the membership slack, the per-step interval bounds and the
    u-independent rows; the running intersection of the intervals is a loop over the
    steps that stops at the first empty one (``O(M)``); the rule's point in the
    intersection shrunk inward (:func:`~selftrig.control.input_rules.scalar_choice`);
    then the exact check ``b(x) - a u >= 0`` of the rows of the hold, with no tolerance.

    Returns
    -------
    (M, u, s, i) or None
        The hold, the input (shape (1,)), the slacks ``s`` of the rows of the hold and
        the index of the first smallest one (``s[i] >= 0``). None, having decided
        nothing, when ``x`` is outside ``X*_k`` by more than the tolerance, not finite or
        huge, has no feasible step, or the input fails the exact check: the general path
        then refuses or shortens the hold.
    """
    xb = p.x_bound
    for xi in x.tolist():  # NaN, inf and huge entries go to the general path, where
        if not -xb < xi < xb:  # they raise without a RuntimeWarning from the dot
            return None
    rows = p.rows
    v = rows.off - rows.mat.dot(x)
    sl = np.minimum.reduceat(v, rows.seg_starts).tolist()
    if not sl[0] >= p.member_threshold:  # also NaN
        return None
    T = p.T
    M_zero = T
    for j, t in p.zero_segments:  # a violated u-independent row of step t ends the hold
        if sl[j] < 0.0:
            M_zero = t
            break
    # running intersection [-nl, hi] of the intervals of steps 1..M
    up = neg_low = hi = nl = math.inf
    M = 0
    for t in range(1, M_zero + 1):
        h = sl[t]
        if h < up:  # noqa: PLR1730 - a comparison, not a call of min(), per step
            up = h
        g = sl[t + T]
        if g < neg_low:  # noqa: PLR1730
            neg_low = g
        if not up + neg_low >= 0.0:
            break
        M, hi, nl = t, up, neg_low
    if M == 0:
        return None
    u = np.array((scalar_choice(p.rule, -nl, hi, p.target.at(M, x)),))
    s = v[p.row_slices[M - 1]] - p.u_columns[M - 1].dot(u)
    i = int(s.argmin())
    if not s.item(i) >= 0.0:
        return None
    return M, u, s, i
