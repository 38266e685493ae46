"""Algorithm 1: robust self-triggered control via reachability (Section 3.1, Theorem 4.1)."""

from __future__ import annotations

import dataclasses
import logging
import math
import time
import types
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_matrix, as_vector
from selftrig.control._smalllp import HOLD_UNSURE
from selftrig.control.base import Certificate, Decision
from selftrig.control.precompute import (
    KIND_INPUT,
    FusedScalarRows,
    SmallRows,
    StepTable,
    TriggerTables,
)
from selftrig.control.solvers import (
    _SHRINK,
    INPUT_RULES,
    SMALL_NU,
    CostData,
    _scalar_choice,
    _scalar_interval_at,
    choose_input,
    choose_input_small,
    exact_slack,
    lp_hold,
    milp_hold,
    scalar_hold,
    scalar_hold_x,
    small_hold,
)
from selftrig.errors import InfeasibleProblemError, InvalidInputError
from selftrig.optim import Status, solve_lp
from selftrig.sets import Polytope
from selftrig.systems import Problem

__all__ = ["SOLVERS", "SelfTriggeredController", "resolve_tube"]

_LOG = logging.getLogger(__name__)

SOLVERS = ("exact", "exact-milp", "paper-milp")
# Membership slack of the initial check x in X*_k (the policy of selftrig.tolerance): a state
# outside by more than this is refused; a state outside by less is accepted only if an input
# satisfying the exact rows (no tolerance) exists.
_MEMBER_FEAS = 1e-6
_F64 = np.dtype(np.float64)
_perf = time.perf_counter
_min_reduceat = np.minimum.reduceat
_array = np.array
_ndarray = np.ndarray
_isfinite = math.isfinite
_INF = math.inf
# input rule of the fused scalar path: the target is the midpoint, -(L_M x) / P_M, or K x
_RULE_MID, _RULE_COST, _RULE_FEEDBACK = 0, 1, 2
# The fused path takes states with |x_i| < _X_SCALE / (1 + max |row entry|): far from any
# overflow in its products (np.dot, unlike `@`, warns on one).
_X_SCALE = 1e150


def _slot_builder(cls: type, names: tuple[str, ...]) -> list[Any] | None:
    """The slot setters of a frozen slotted dataclass with exactly these fields, else None.

    A frozen dataclass's ``__init__`` stores each field through ``object.__setattr__``
    (about 0.15 us per field). Setting the slots through their descriptors builds the same
    object (same fields, equality, hash, repr, pickling) for a third of that; it is used
    only when the class is still a plain slotted dataclass without ``__post_init__``, so a
    change of control/base.py falls back to the ordinary constructor instead of breaking.
    """
    fields = tuple(f.name for f in dataclasses.fields(cls))
    slots = getattr(cls, "__slots__", ())
    if fields != names or tuple(slots) != names or hasattr(cls, "__post_init__"):
        return None
    descr = [cls.__dict__.get(n) for n in names]
    setters = [d.__set__ for d in descr if isinstance(d, types.MemberDescriptorType)]
    return setters if len(setters) == len(names) else None


_CERT_FIELDS = ("binding_step", "binding_row", "binding_kind", "margin", "limiting_step")
_DEC_FIELDS = ("u", "inputs", "hold", "next_sample", "certificate", "solve_time", "info")
_cert_set = _slot_builder(Certificate, _CERT_FIELDS)
_dec_set = _slot_builder(Decision, _DEC_FIELDS)
_new_certificate: Callable[[int, int, str, float, int | None], Certificate]
_new_decision: Callable[..., Decision]
if _cert_set is not None and _dec_set is not None:
    _c0, _c1, _c2, _c3, _c4 = _cert_set
    _d0, _d1, _d2, _d3, _d4, _d5, _d6 = _dec_set

    def _new_certificate(bs: int, br: int, bk: str, m: float, lim: int | None,
                         _new: Any = object.__new__, _cls: type = Certificate) -> Certificate:
        c: Certificate = _new(_cls)
        _c0(c, bs)
        _c1(c, br)
        _c2(c, bk)
        _c3(c, m)
        _c4(c, lim)
        return c

    def _new_decision(  # noqa: PLR0917 - the field order of Decision
        u: NDArray[np.float64], inputs: NDArray[np.float64], hold: int, nxt: int,
        cert: Certificate, st: float, info: dict[str, Any],
        _new: Any = object.__new__, _cls: type = Decision,
    ) -> Decision:
        d: Decision = _new(_cls)
        _d0(d, u)
        _d1(d, inputs)
        _d2(d, hold)
        _d3(d, nxt)
        _d4(d, cert)
        _d5(d, st)
        _d6(d, info)
        return d
else:  # pragma: no cover - base.py changed: use the dataclass constructors
    _new_certificate = Certificate
    _new_decision = Decision


def resolve_tube(tube_or_problem: Any) -> tuple[Problem, tuple[Polytope, ...], Any]:
    """Return ``(problem, sets, tube)`` from a TargetTube-like object or a Problem.

    A Problem triggers :func:`selftrig.reachability.compute_tube` (imported lazily).
    """
    if isinstance(tube_or_problem, Problem):
        from selftrig.reachability import compute_tube

        tube = compute_tube(tube_or_problem)
        return tube.problem, tuple(tube.sets), tube
    problem = getattr(tube_or_problem, "problem", None)
    sets = getattr(tube_or_problem, "sets", None)
    if not isinstance(problem, Problem) or sets is None:
        raise InvalidInputError(
            "`tube_or_problem` must be a Problem or have `.problem` (a Problem) and `.sets` "
            f"(X*_0..X*_N); got {type(tube_or_problem).__name__}")
    return problem, tuple(sets), tube_or_problem


#: relative slack accepted at states on the boundary of X*_k (see _boundary_decision)
BOUNDARY_SLACK = 1e-9


def _max_slack_input(A: NDArray[np.float64], b: NDArray[np.float64],
                     u_box: tuple[NDArray[np.float64], NDArray[np.float64]]
                     ) -> NDArray[np.float64] | None:
    """Return the u in the box of U_k maximising min_i (b_i - a_i u) / ||a_i|| (one LP)."""
    norms = np.linalg.norm(A, axis=1)
    live = norms > 0.0
    nu = A.shape[1]
    c = np.zeros(nu + 1)
    c[-1] = -1.0
    lb = np.concatenate([u_box[0], [-np.inf]])
    ub = np.concatenate([u_box[1], [1.0]])
    res = solve_lp(c, np.hstack([A[live], norms[live, None]]), b[live], bounds=(lb, ub))
    if res.status is not Status.OPTIMAL or res.x is None:
        return None
    return np.asarray(res.x[:nu], dtype=np.float64)


class SelfTriggeredController:
    """Robust self-triggered controller of Algorithm 1.

    At a sampling instant ``k_i`` with state ``x``, returns the largest hold ``M_i`` of
    P^1 (Proposition 3.2) and an input ``u`` that keeps every ``j``-step tube
    ``(G x + H u) ⊕ Z_[k_i,j]`` inside ``X*_j`` and ``u`` in ``U_{j-1}`` for
    ``j = k_i+1..k_i+M_i`` (Lemma 4.2, erratum 3).

    Parameters
    ----------
    tube_or_problem : TargetTube or Problem
        ``X*_0..X*_N`` with their problem, or a Problem (then the tube is computed).
    solver : {"exact", "exact-milp", "paper-milp"}
        ``"exact"``: closed form for scalar input; for ``2 <= nu <= 3`` one pass of a dense
        dual active-set kernel over the steps (:func:`selftrig.control.solvers.small_hold`,
        HiGHS only when the kernel is unsure) and DAQP for the input rule; binary search
        over M with one HiGHS feasibility LP per probe otherwise (exact containment,
        erratum 3). ``"exact-milp"``:
        the MILP (11) with the exact rows. ``"paper-milp"``: the MILP (11) with the paper's
        conservative rows ``f - S v`` of LP (10) (never a longer hold than the exact ones).
    input_rule : {"least-cost", "closest-to-feedback", "max-margin", "solver"}
        How u is chosen among the inputs achieving ``M_i`` (see
        :func:`selftrig.control.solvers.choose_input`).
    reference_gain : array_like, shape (nu, nx), optional
        ``K`` of ``"closest-to-feedback"`` (``u_ref = K x``); default the LQR gain of
        ``(A_0, B_0, Q, R)``.
    Q, R : array_like, optional
        Weights of ``"least-cost"`` and of the default LQR gain (identities by default).
    scalar_closed_form : bool
        For ``nu = 1``, use the closed form (default). ``False`` forces the LP path (tests).
    small_kernel : bool
        For ``2 <= nu <= 3`` and ``solver="exact"``, use the small dense kernel (default).
        ``False`` forces the HiGHS binary search (tests, benchmarks).
    gamma_factor : float
        Safety factor of the big-M (12) (``Γ = factor * bound + 1``).
    milp_time_limit : float, optional
        Time limit per MILP (a limit raises SolverError instead of a made-up hold).

    Notes
    -----
    Offline: :class:`TriggerTables` (``O(N^2)`` support evaluations; LP (10) only for
    ``"paper-milp"``). Online per decision: one matrix-vector product plus the solver.
    Every returned input is checked against the exact rows with no tolerance; if a
    solver's tolerance admitted a hold that the exact rows do not, the hold is reduced.
    """

    def __init__(  # noqa: PLR0917 - the positional order is the documented API
        self,
        tube_or_problem: Any,
        solver: str = "exact",
        input_rule: str = "least-cost",
        reference_gain: ArrayLike | None = None,
        Q: ArrayLike | None = None,
        R: ArrayLike | None = None,
        *,
        scalar_closed_form: bool = True,
        small_kernel: bool = True,
        gamma_factor: float = 1.5,
        milp_time_limit: float | None = None,
    ) -> None:
        if solver not in SOLVERS:
            raise InvalidInputError(f"`solver` must be one of {SOLVERS}; got {solver!r}")
        if input_rule not in INPUT_RULES:
            raise InvalidInputError(
                f"`input_rule` must be one of {INPUT_RULES}; got {input_rule!r}")
        if not (np.isfinite(gamma_factor) and gamma_factor >= 1.0):
            raise InvalidInputError(f"`gamma_factor` must be >= 1; got {gamma_factor!r}")
        problem, sets, tube = resolve_tube(tube_or_problem)
        self.problem, self.tube = problem, tube
        self.sets: tuple[Polytope, ...] = sets
        self.solver, self.input_rule = solver, input_rule
        self.name = f"self-triggered[{solver}]"
        nx, nu = problem.nx, problem.nu
        self.Q = np.eye(nx) if Q is None else as_matrix(Q, "Q", rows=nx, cols=nx)
        self.R = np.eye(nu) if R is None else as_matrix(R, "R", rows=nu, cols=nu)
        self.scalar = bool(scalar_closed_form) and nu == 1
        self.small = bool(small_kernel) and solver == "exact" and 2 <= nu <= SMALL_NU
        self.gamma_factor = float(gamma_factor)
        self.milp_time_limit = milp_time_limit
        self.K: NDArray[np.float64] | None = None
        if reference_gain is not None:
            self.K = as_matrix(reference_gain, "reference_gain", rows=nu, cols=nx)
        elif input_rule == "closest-to-feedback":
            from selftrig.systems.lqr import lqr

            self.K = lqr(problem.A[0], problem.B[0], self.Q, self.R).K
        self.tables = TriggerTables(problem, sets)
        if solver == "paper-milp":
            self.tables.ensure_paper()
        self._variant = "paper" if solver == "paper-milp" else "exact"
        self._cost = (tuple(CostData.build(t, self.Q, self.R) for t in self.tables.tables)
                      if input_rule == "least-cost" else None)
        if solver != "exact":
            for k in range(problem.N):
                self.tables.gamma(k, self._variant, factor=self.gamma_factor)
        self._Xk = [(P.A, P.b, -_MEMBER_FEAS * (1.0 + float(np.abs(P.b).max(initial=0.0))))
                    for P in sets]
        # least-cost closed form for scalar u: target(M) = -(L_M x) / P_M
        self._lc = (tuple((c.L[:, 0, :].copy(), c.P[:, 0, 0].tolist()) for c in self._cost)
                    if self._cost is not None and self.scalar else None)
        self._small: tuple[SmallRows, ...] = (
            tuple(SmallRows.build(t) for t in self.tables.tables) if self.small else ())
        # python lists for the certificate lookups of the scalar hot path
        self._fast = tuple((np.ascontiguousarray(t.A_u[:, 0]), t.kind.tolist(), t.step.tolist(),
                            t.row.tolist()) for t in self.tables.tables)
        self._N, self._xshape = problem.N, (nx,)
        self._plans: tuple[tuple[Any, ...] | None, ...] = tuple(
            self._fused_plan(k) for k in range(problem.N))

    def _fused_plan(self, k: int) -> tuple[Any, ...] | None:
        """Offline data of the fused scalar path at ``k`` (None where it does not apply).

        Everything of a decision that does not depend on x: the stacked rows
        (:class:`FusedScalarRows`), the per-hold views of the u-coefficients and slices of
        the exact rows, and the certificate fields of every row as Python objects.
        """
        tab = self.tables.tables[k]
        Ak, bk, thr = self._Xk[k]
        if not (self.solver == "exact" and self.scalar and tab.scalar is not None
                and Ak.shape[0]):
            return None
        N = self.problem.N
        # the target's vectors as 1-D rows: `row.dot(x)` is the same BLAS dot as the
        # reference's `L[M-1] @ x` (a row of a matrix product may round differently)
        mode: int = _RULE_MID
        rows: list[NDArray[np.float64]] = []
        P: list[float] = []
        if self.input_rule == "least-cost" and self._lc is not None:
            mode, (L, P) = _RULE_COST, self._lc[k]
            rows = [np.ascontiguousarray(r) for r in L]
        elif self.input_rule == "closest-to-feedback" and self.K is not None:
            mode, rows = _RULE_FEEDBACK, [np.ascontiguousarray(self.K[0])]
        fr = FusedScalarRows.build(tab, Ak, bk)
        T = fr.T
        ends = tab.ends.tolist()
        # u-coefficients as columns: `col.dot(u)` is a u0 row by row (one product per row,
        # so the same value; only a zero's sign may differ, which no comparison sees)
        a = np.ascontiguousarray(tab.A_u[:, :1])
        kind_in = tab.kind == KIND_INPUT
        return (
            fr.mat, fr.off, fr.seg_starts, float(thr),
            _X_SCALE / (1.0 + float(np.abs(fr.mat).max(initial=0.0))), T,
            tuple((1 + 2 * T + j, t) for j, t in enumerate(fr.zero_steps)),
            mode, P, rows, [slice(0, e) for e in ends], [a[:e] for e in ends],
            (tab.step - kind_in).tolist(), tab.row.tolist(),
            ["input" if f else "state" for f in kind_in.tolist()],
            [k + M + 1 if k + M < N else None for M in range(T + 1)],
        )

    # ------------------------------------------------------------------ online
    def decide(self, k: int, x: ArrayLike) -> Decision:
        """Solve P^1 at sampling instant ``k`` for the measured state ``x``.

        Raises
        ------
        InvalidInputError
            If ``k`` is not an integer in ``[0, N-1]`` or ``x`` has NaN/inf.
        InfeasibleProblemError
            If ``x`` is not in ``X*_k`` (``.margin`` = the most violated row's slack) or no
            input satisfies the exact conditions of even one step.
        SolverError
            If an LP/MILP backend fails.
        """
        if type(k) is int and 0 <= k < self._N:
            plan = self._plans[k]
            if (plan is not None and type(x) is _ndarray and x.dtype is _F64
                    and x.shape == self._xshape):
                d = self._decide_fused(k, x, plan)
                if d is not None:
                    return d
        return self._decide_general(k, x)

    def _decide_fused(self, k: int, x: NDArray[np.float64],
                      plan: tuple[Any, ...]) -> Decision | None:
        """The scalar-input decision in one pass (the hot path of ``solver="exact"``).

        Same hold, input and certificate as :meth:`_decide_scalar` (the reference; the
        tests compare both): one matrix-vector product and one ``minimum.reduceat`` give
        the membership slack, the per-step interval bounds and the input rule's target
        (:class:`FusedScalarRows`); the running intersection of the intervals is a Python
        loop over the steps that stops at the first empty one (``O(M_i)``); then the exact
        check ``b(x) - a u >= 0`` of the rows of the hold, with no tolerance.

        Returns None, having decided nothing, in the uncommon cases: ``x`` outside
        ``X*_k`` (by more than the tolerance), not finite or huge, no feasible step, or an input
        that fails the exact check (then the hold must be shortened). The caller then runs
        the general path, which raises or shortens exactly as before.
        """
        t0 = _perf()
        (mat, off, starts, thr, xb, T, zsegs, mode, P, rows, bsl, acol, bstep, brow, bkind,
         lim) = plan
        for xi in x.tolist():  # NaN, inf and huge entries go to the general path, where
            if not -xb < xi < xb:  # they raise without a RuntimeWarning from the dot
                return None
        v = off - mat.dot(x)
        sl = _min_reduceat(v, starts).tolist()
        if not sl[0] >= thr:  # also NaN (a non-finite x): the general path raises
            return None
        Mz = T
        for j, t in zsegs:  # a violated u-independent row of step t ends the hold there
            if sl[j] < 0.0:
                Mz = t
                break
        # running intersection of the intervals [lo, hi] of steps 1..M (Proposition 3.2)
        ub = nlb = _INF
        hi = nl = _INF
        M = 0
        for t in range(1, Mz + 1):
            h = sl[t]
            if h < ub:  # noqa: PLR1730 - a comparison, not a call of min(), per step
                ub = h
            g = sl[t + T]
            if g < nlb:  # noqa: PLR1730
                nlb = g
            if not ub + nlb >= 0.0:
                break
            M, hi, nl = t, ub, nlb
        if M == 0:
            return None
        lo = -nl
        target: float | None = None
        if mode == _RULE_COST:
            p = P[M - 1]
            target = -float(rows[M - 1].dot(x)) / p if p > 0 else None
        elif mode == _RULE_FEEDBACK:
            target = float(rows[0].dot(x))
        # the input rule inside the interval shrunk inward (as solvers._scalar_choice)
        w = _SHRINK * (1.0 + max(abs(lo), abs(hi)))
        w = min(w, 0.5 * (hi - lo))
        a0, z0 = lo + w, hi - w
        if target is None or not _isfinite(target):
            u0 = 0.5 * (a0 + z0)
        else:
            u0 = min(max(target, a0), z0)
        u = _array((u0,))
        s = v[bsl[M - 1]] - acol[M - 1].dot(u)  # exact rows of the hold: the soundness check
        i = s.argmin()
        margin = s.item(i)
        if not margin >= 0.0:
            return None
        inputs = np.empty((M, 1))
        inputs.fill(u0)
        cert = _new_certificate(bstep[i], brow[i], bkind[i], margin, lim[M])
        return _new_decision(u, inputs, M, k + M, cert, _perf() - t0, {})

    def _decide_general(self, k: int, x: ArrayLike) -> Decision:
        """:meth:`decide` with full validation, every solver and the uncommon cases."""
        N = self.problem.N
        if not isinstance(k, (int, np.integer)) or not 0 <= int(k) < N:
            raise InvalidInputError(f"`k` must be an integer in [0, {N - 1}]; got {k!r}")
        k = int(k)
        t0 = time.perf_counter()
        if isinstance(x, np.ndarray) and x.dtype == np.float64 and x.shape == (self.problem.nx,):
            xv = x
            if not np.isfinite(xv).all():  # before the product: inf * 0 would warn there
                raise InvalidInputError(f"`x` must be finite; got {xv.tolist()}")
        else:
            xv = as_vector(x, "x", size=self.problem.nx)
        Ak, bk, thr = self._Xk[k]
        slack = bk - Ak @ xv
        worst = float(slack.min()) if slack.size else 0.0
        if not worst >= thr:  # also catches NaN (a NaN/inf state gives a NaN or -inf slack)
            if not np.isfinite(xv).all():
                raise InvalidInputError(f"`x` must be finite; got {xv.tolist()}")
            raise InfeasibleProblemError(
                f"`x` = {xv.tolist()} is not in X*_{k} (largest violation {-worst:.3g})",
                step=k, margin=worst)
        tab = self.tables.tables[k]
        if self.solver == "exact" and self.scalar and tab.scalar is not None:
            return self._decide_scalar(tab, xv, t0, worst)
        b_exact = tab.rhs(xv)
        b_var = b_exact if self._variant == "exact" else tab.rhs(xv, "paper")
        info: dict[str, Any] = {}
        u_solver: NDArray[np.float64] | None = None
        u: NDArray[np.float64] | None = None
        if self.small:
            u, M0, M, used = self._decide_small(tab, xv, b_exact, info)
        elif self.solver == "exact":
            if self.scalar:
                M0, _, _ = scalar_hold(tab, b_var)
            else:
                M0, u_solver = lp_hold(tab, b_var)
        else:
            gamma = self.tables.gamma(k, self._variant, factor=self.gamma_factor)
            M0, u_solver = milp_hold(tab, b_var, gamma, time_limit=self.milp_time_limit)
        if not self.small and M0 == 0 and self._variant == "paper":
            # The paper's S-rows are conservative: they may refuse a state of X*_k that the
            # exact rows accept. Fall back to the exact one-step condition (logged).
            _LOG.warning("paper-milp: no hold at k=%d under the S-rows; exact one-step fallback",
                         k)
            info["fallback"] = "exact-one-step"
            b_var, M0, u_solver = b_exact, 1, None
        if not self.small:
            u, M, used = self._select(tab, xv, b_var, b_exact, M0=M0, u_solver=u_solver)
        if u is None:
            return self._boundary_decision(tab, xv, t0, worst)
        s = exact_slack(tab, b_exact, M, u)
        i = int(np.argmin(s))
        kind_in = bool(tab.kind[i] == KIND_INPUT)
        cert = Certificate(
            binding_step=int(tab.step[i]) - (1 if kind_in else 0),
            binding_row=int(tab.row[i]),
            binding_kind="input" if kind_in else "state",
            margin=float(s[i]),
            limiting_step=k + M + 1 if k + M < N else None,
        )
        inputs = np.tile(u, (M, 1))
        solve_time = time.perf_counter() - t0
        if used != self.input_rule:
            info["input_rule_used"] = used
        if M != M0:
            info["hold_reduced_from"] = M0
        return Decision(u=u, inputs=inputs, hold=M, next_sample=k + M, certificate=cert,
                        solve_time=solve_time, info=info)

    def _decide_scalar(self, tab: StepTable, x: NDArray[np.float64], t0: float,
                       worst: float) -> Decision:
        """Closed-form path for scalar input (no LP): interval, rule, exact check, certificate.

        Same semantics as the generic path, fused so that each array is traversed once.
        """
        k, N = tab.k, self.problem.N
        M, lo, hi = scalar_hold_x(tab, x)
        e = int(tab.ends[M - 1]) if M else 0
        b = tab.b_exact[:e] - tab.G_x[:e] @ x  # exact rows of the hold, for the check
        M0 = M
        rule = self.input_rule
        a, kinds, steps, rows = self._fast[k]
        while M >= 1:
            target: float | None = None
            if rule == "least-cost" and self._lc is not None:
                Lx, P = self._lc[k]
                p = P[M - 1]
                target = -float(Lx[M - 1] @ x) / p if p > 0 else None
            elif rule == "closest-to-feedback" and self.K is not None:
                target = float(self.K[0] @ x)
            u0 = _scalar_choice(rule, lo, hi, target=target)
            e = int(tab.ends[M - 1])
            s = b[:e] - a[:e] * u0
            i = int(s.argmin())
            if s[i] >= 0.0:
                break
            M -= 1  # rounding admitted a hold the exact rows do not: shorten it (sound)
            if M:
                _, lo, hi = _scalar_interval_at(tab, b, M)
        if M == 0:
            return self._boundary_decision(tab, x, t0, worst)
        kind_in = kinds[i] == KIND_INPUT
        cert = Certificate(
            binding_step=steps[i] - (1 if kind_in else 0),
            binding_row=rows[i],
            binding_kind="input" if kind_in else "state",
            margin=float(s[i]),
            limiting_step=k + M + 1 if k + M < N else None,
        )
        u = np.array([u0])
        info: dict[str, Any] = {} if M == M0 else {"hold_reduced_from": M0}
        return Decision(u=u, inputs=np.repeat(u, M)[:, None], hold=M, next_sample=k + M,
                        certificate=cert, solve_time=time.perf_counter() - t0, info=info)

    def _boundary_decision(self, tab: StepTable, x: NDArray[np.float64], t0: float,
                           worst: float) -> Decision:
        """Decide at a state on the boundary of X*_k, where rounding leaves no slack.

        On the boundary the admissible inputs of the first step may form a single point, so
        no floating-point input passes the exact check with slack >= 0. Take the input that
        maximises the smallest slack of the first step's rows (one LP) and accept it, with
        hold 1, when that slack is >= ``-BOUNDARY_SLACK (1 + |b|)`` row by row: the
        predicted tube then exceeds X*_{k+1} by at most 1e-9 (1 + |b|), a thousand times
        below the membership tolerance. The slack is reported in
        ``Decision.info["boundary_slack"]``. Otherwise raise InfeasibleProblemError.
        """
        k, N = tab.k, self.problem.N
        e = int(tab.ends[0])
        A = tab.A_u[:e]
        b = tab.b_exact[:e] - tab.G_x[:e] @ x
        allow = BOUNDARY_SLACK * (1.0 + np.abs(b))
        u = _max_slack_input(A, b, tab.u_box)
        s = None if u is None else b - A @ u
        if u is None or s is None or not bool(np.all(s >= -allow)):
            raise InfeasibleProblemError(
                f"no input keeps the tube of step {k + 1} inside X*_{k + 1} from x = "
                f"{x.tolist()} (membership margin {worst:.3g})", step=k, margin=worst)
        i = int(np.argmin(s))
        kind_in = bool(tab.kind[i] == KIND_INPUT)
        cert = Certificate(binding_step=int(tab.step[i]) - (1 if kind_in else 0),
                           binding_row=int(tab.row[i]),
                           binding_kind="input" if kind_in else "state",
                           margin=float(s[i]), limiting_step=k + 2 if k + 1 < N else None)
        _LOG.info("k=%d: state on the boundary of X*_%d; max-slack input with slack %.3g",
                  k, k, float(s[i]))
        return Decision(u=u, inputs=u[None, :].copy(), hold=1, next_sample=k + 1,
                        certificate=cert, solve_time=time.perf_counter() - t0,
                        info={"boundary_slack": float(s[i])})

    def _decide_small(
        self, tab: StepTable, x: NDArray[np.float64], b_exact: NDArray[np.float64],
        info: dict[str, Any],
    ) -> tuple[NDArray[np.float64] | None, int, int, str]:
        """Hold and input for ``2 <= nu <= 3`` without HiGHS in the common case.

        Returns ``(u, M0, M, rule_used)``. The kernel's hold ``M0`` is final unless the
        input rule finds no input passing the exact check at ``M0``; then the generic
        HiGHS selection (:meth:`_select`) runs from ``M0`` down, exactly as the LP path.
        HiGHS is also used, for the whole decision, when the kernel is unsure
        (``info["small_kernel"] = "unsure"``).
        """
        sr = self._small[tab.k]
        rule = self.input_rule
        u_ref = self.K @ x if (rule == "closest-to-feedback" and self.K is not None) else None
        M0, u_k, status = small_hold(tab, sr, b_exact, u_ref=u_ref)
        if status == HOLD_UNSURE:
            info["small_kernel"] = "unsure"
            M0, u_solver = lp_hold(tab, b_exact)
            u, M, used = self._select(tab, x, b_exact, b_exact, M0=M0, u_solver=u_solver)
            return u, M0, M, used
        if M0 == 0:
            return None, 0, 0, rule
        cost = self._cost[tab.k] if self._cost is not None else None
        u, used = choose_input_small(rule, tab, sr, b_exact, M0, x=x, cost=cost, K=self.K,
                                     u_kernel=u_k)
        if u is not None and bool(np.all(exact_slack(tab, b_exact, M0, u) >= 0.0)):
            return u, M0, M0, used
        info["small_kernel"] = "input-fallback"
        u, M, used = self._select(tab, x, b_exact, b_exact, M0=M0, u_solver=u_k)
        return u, M0, M, used

    def _select(
        self, tab: StepTable, x: NDArray[np.float64], b_var: NDArray[np.float64],
        b_exact: NDArray[np.float64], *, M0: int, u_solver: NDArray[np.float64] | None,
    ) -> tuple[NDArray[np.float64] | None, int, str]:
        """Choose u for the largest verified hold <= M0 (exact rows checked, no tolerance)."""
        cost = self._cost[tab.k] if self._cost is not None else None
        for M in range(M0, 0, -1):
            u, used = choose_input(self.input_rule, tab, b_var, M, scalar=self.scalar, x=x,
                                   cost=cost, K=self.K, u_solver=u_solver if M == M0 else None)
            if u is not None and bool(np.all(exact_slack(tab, b_exact, M, u) >= 0.0)):
                if M != M0:
                    _LOG.warning("k=%d: hold reduced from %d to %d by the exact check",
                                 tab.k, M0, M)
                return u, M, used
        return None, 0, self.input_rule

    def hold_conditions(self, k: int, x: ArrayLike, M: int,
                        variant: str = "exact") -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return ``(A, b)`` with ``U_M(x) = {u : A u <= b}`` (rows of steps k+1..k+M)."""
        tab = self.tables.tables[int(k)]
        if not 1 <= M <= tab.horizon:
            raise InvalidInputError(f"`M` must be in [1, {tab.horizon}]; got {M!r}")
        xv = as_vector(x, "x", size=self.problem.nx)
        e = int(tab.ends[M - 1])
        return tab.A_u[:e].copy(), tab.rhs(xv, variant)[:e].copy()

