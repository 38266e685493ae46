"""The per-instant plan: everything of a decision at instant k that does not depend on x."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from selftrig.control.certify import CertificateRows
from selftrig.control.fused import FusedScalarInput, ScalarTarget
from selftrig.control.input_rules import CostData
from selftrig.control.numerics import MEMBER_FEAS
from selftrig.control.precompute import SmallRows, StepTable
from selftrig.sets import Polytope

__all__ = ["InstantPlan", "PlanOptions", "build_plans"]


@dataclass(frozen=True, eq=False)
class InstantPlan:
    """The offline data of the decision at one sampling instant (shared between instants
    whose StepTable is shared: nothing here depends on the instant itself).

    Attributes
    ----------
    table : StepTable
        The stacked conditions of the hold (rows of steps k+1..k+horizon).
    member_A, member_b : ndarray
        ``X*_k = {x : member_A x <= member_b}``.
    member_threshold : float
        ``-MEMBER_FEAS (1 + max |member_b|)``: a state with a smaller membership slack is
        refused.
    certificates : CertificateRows
        The certificate fields of every row.
    cost : CostData or None
        The quadratic cost of the input rule (``"least-cost"``, ``"cost-to-go"``).
    hold_cost : CostData or None
        The cost-to-go of the hold rule ``"cost-bounded"`` (the same object as ``cost``
        for the rule ``"cost-to-go"``).
    small : SmallRows or None
        The small kernel's scales (``2 <= nu <= 3``, solver ``"exact"``).
    small_AT : ndarray or None
        ``table.A_u.T`` C-contiguous, shape ``(nu, R)`` (with ``small``): the fused hold
        kernel scales it per call instead of transposing the rows
        (:func:`selftrig.control._smalllp.hold_search_fast`).
    scalar_u : ndarray or None
        ``A_u[:, 0]`` contiguous (scalar input): the reference path's exact check.
    target : ScalarTarget or None
        The scalar input rule's unconstrained point.
    fused : FusedScalarInput or None
        The input of the fused scalar kernel (None where it does not apply).
    """

    table: StepTable
    member_A: NDArray[np.float64]  # noqa: N815 - the matrix A of X*_k
    member_b: NDArray[np.float64]
    member_threshold: float
    certificates: CertificateRows
    cost: CostData | None = None
    hold_cost: CostData | None = None
    small: SmallRows | None = None
    small_AT: NDArray[np.float64] | None = None  # noqa: N815 - the matrix A_u transposed
    scalar_u: NDArray[np.float64] | None = None
    target: ScalarTarget | None = None
    fused: FusedScalarInput | None = None


@dataclass(frozen=True)
class PlanOptions:
    """What the controller asks of its plans (the choices of the constructor).

    Attributes
    ----------
    N : int
        The horizon.
    input_rule : str
    K : ndarray or None
        Gain of ``"closest-to-feedback"``.
    input_cost : callable or None
        ``table -> CostData`` of the input rule's cost (None for the other rules).
    hold_cost : callable or None
        ``table -> CostData`` of the hold rule's cost-to-go (None for ``"max"``).
    small : bool
        Build the small kernel's scales.
    scalar : bool
        Build the closed-form data (scalar input).
    fused : bool
        Build the fused kernel's input where the closed form applies.
    """

    N: int
    input_rule: str
    K: NDArray[np.float64] | None
    input_cost: Callable[[StepTable], CostData] | None
    hold_cost: Callable[[StepTable], CostData] | None
    small: bool
    scalar: bool
    fused: bool


def _plan(tab: StepTable, X: Polytope, opt: PlanOptions) -> InstantPlan:
    A, b = X.A, X.b
    thr = -MEMBER_FEAS * (1.0 + float(np.abs(b).max(initial=0.0)))
    cost = opt.input_cost(tab) if opt.input_cost is not None else None
    if opt.hold_cost is None:
        hold_cost = None
    elif opt.input_rule == "cost-to-go" and cost is not None:
        hold_cost = cost
    else:
        hold_cost = opt.hold_cost(tab)
    target = ScalarTarget.build(opt.input_rule, cost, opt.K) if opt.scalar else None
    fused = None
    if opt.fused and target is not None and tab.scalar is not None and A.shape[0]:
        fused = FusedScalarInput.build(tab, (A, b), member_threshold=thr,
                                       rule=opt.input_rule, target=target)
    return InstantPlan(
        table=tab, member_A=A, member_b=b, member_threshold=thr,
        certificates=CertificateRows.build(tab, opt.N), cost=cost, hold_cost=hold_cost,
        small=SmallRows.build(tab) if opt.small else None,
        small_AT=np.ascontiguousarray(tab.A_u.T) if opt.small else None,
        scalar_u=np.ascontiguousarray(tab.A_u[:, 0]) if opt.scalar else None,
        target=target, fused=fused)


def build_plans(tables: tuple[StepTable, ...], sets: tuple[Polytope, ...],
                opt: PlanOptions) -> tuple[InstantPlan, ...]:
    """One plan per distinct table, indexed by instant (``O(R nx)`` per distinct table).

    Instants share a table only when their windows -- X*_k included -- are identical
    (:class:`~selftrig.control.precompute.TriggerTables`), so one plan serves them all.
    """
    built: dict[int, InstantPlan] = {}
    out = []
    for k, tab in enumerate(tables):
        p = built.get(id(tab))
        if p is None:
            p = built[id(tab)] = _plan(tab, sets[k], opt)
        out.append(p)
    return tuple(out)
