"""Algorithm 1: robust self-triggered control via reachability (Section 3.1, Theorem 4.1)."""

from __future__ import annotations

import logging
import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_matrix, as_vector
from selftrig.control._smalllp import HOLD_UNSURE
from selftrig.control.base import Certificate, Decision
from selftrig.control.precompute import KIND_INPUT, SmallRows, StepTable, TriggerTables
from selftrig.control.solvers import (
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
from selftrig.sets import Polytope
from selftrig.systems import Problem

__all__ = ["SOLVERS", "SelfTriggeredController", "resolve_tube"]

_LOG = logging.getLogger(__name__)

SOLVERS = ("exact", "exact-milp", "paper-milp")
# Membership slack of the initial check x in X*_k (the policy of selftrig.tolerance): a state
# outside by more than this is refused; a state outside by less is accepted only if an input
# satisfying the exact rows (no tolerance) exists.
_MEMBER_FEAS = 1e-6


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
        N = self.problem.N
        if not isinstance(k, (int, np.integer)) or not 0 <= int(k) < N:
            raise InvalidInputError(f"`k` must be an integer in [0, {N - 1}]; got {k!r}")
        k = int(k)
        t0 = time.perf_counter()
        if isinstance(x, np.ndarray) and x.dtype == np.float64 and x.shape == (self.problem.nx,):
            xv = x  # finiteness is checked through the membership slack below (NaN-safe)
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
            raise InfeasibleProblemError(
                f"no input keeps the tube of step {k + 1} inside X*_{k + 1} from x = "
                f"{xv.tolist()} (membership margin {worst:.3g})", step=k, margin=worst)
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
            raise InfeasibleProblemError(
                f"no input keeps the tube of step {k + 1} inside X*_{k + 1} from x = "
                f"{x.tolist()} (membership margin {worst:.3g})", step=k, margin=worst)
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

