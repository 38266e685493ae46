"""Algorithm 1: robust self-triggered control via reachability (Section 3.1, Theorem 4.1).

At a sampling instant k with state x (one pass of Algorithm 1):

1. refuse x outside ``X*_k`` (membership with the tolerance ``MEMBER_FEAS``);
2. the hold backend finds the largest hold ``M`` with ``U_M(x)`` non-empty
   (:mod:`selftrig.control.backends`); the hold rule may take a shorter one;
3. the input rule picks ``u`` in ``U_M(x)`` (:mod:`selftrig.control.input_rules`);
4. the acceptance test checks u on the tightened rows (:mod:`selftrig.control.certify`);
   a failing point is replaced by the polished max-slack point, then the hold shortened;
5. the certificate names the binding row; hold 1 ends in the max-slack input.

For scalar input with ``solver="exact"`` steps 1-4 are one pure kernel
(:func:`selftrig.control.fused.fused_scalar_decision`); the offline data of every
instant is one :class:`~selftrig.control.plan.InstantPlan`.
"""

from __future__ import annotations

import logging
import math
import sys
import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_matrix, as_vector
from selftrig.control.backends import HoldBackend, LPHold, MILPHold, ScalarHold, SmallHold
from selftrig.control.backends.scalar import interval_at, scalar_hold_x
from selftrig.control.base import Decision
from selftrig.control.certify import accepts, certify, exact_slack, max_slack_point
from selftrig.control.fused import fused_scalar_decision
from selftrig.control.input_rules import (
    CostData,
    choose_input,
    choose_input_small,
    hold_costs,
    scalar_choice,
)
from selftrig.control.numerics import BOUNDARY_SLACK, MEMBER_FEAS, SMALL_NU
from selftrig.control.plan import InstantPlan, PlanOptions, build_plans
from selftrig.control.precompute import StepTable, TriggerTables
from selftrig.control.tail import TAIL_KINDS, Tail, resolve_tail
from selftrig.control.vocabulary import HOLD_RULES, INPUT_RULES, SOLVERS, check_choice
from selftrig.errors import InfeasibleProblemError, InvalidInputError
from selftrig.sets import Polytope
from selftrig.systems import Problem

__all__ = ["BOUNDARY_SLACK", "SOLVERS", "SelfTriggeredController", "resolve_tube",
           "tube_margin"]

_LOG = logging.getLogger(__name__)

#: the membership tolerance under its former name (read by selftrig.export; use
#: selftrig.control.numerics.MEMBER_FEAS)
_MEMBER_FEAS = MEMBER_FEAS
_WARNED_NO_MARGIN = False
#: default cap of the holds of a controller with a tail: max(N, DEFAULT_TAIL_HOLD)
DEFAULT_TAIL_HOLD = 20
#: "no end" for the instants of a controller with a tail (a window never ends at N)
_NO_END = sys.maxsize // 4


class _SetsOnly:
    """A tube stand-in (problem and sets) for ``Tail.converged``."""

    def __init__(self, problem: Problem, sets: tuple[Polytope, ...]) -> None:
        self.problem, self.sets = problem, sets


def resolve_tube(tube_or_problem: Any) -> tuple[Problem, tuple[Polytope, ...], Any]:
    """Return ``(problem, sets, tube)`` from a TargetTube-like object or a Problem.

    A Problem triggers :func:`selftrig.reachability.compute_tube` (imported lazily). An
    object with a ``target_tube()`` method (a loaded scenario or a built problem of
    :mod:`selftrig.scenarios`, duck-typed: control does not import that higher layer)
    gives its tube, computed with the problem file's ``[tube]`` options.
    """
    make_tube = getattr(tube_or_problem, "target_tube", None)
    if callable(make_tube):
        tube_or_problem = make_tube()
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


def tube_margin(tube: Any) -> float:
    """The tube margin ε of a TargetTube-like object (``tube.margin``), else 0.0.

    Only a finite float >= 0 counts (an older TargetTube had a method of that name, a
    stand-in tube may have nothing): anything else means "no margin".
    """
    m = getattr(tube, "margin", 0.0)
    if isinstance(m, bool) or not isinstance(m, (int, float, np.floating)):
        return 0.0
    m = float(m)
    return m if math.isfinite(m) and m >= 0.0 else 0.0


def _terminal_weight(P: ArrayLike | None, problem: Problem, Q: NDArray[np.float64],
                     R: NDArray[np.float64]) -> NDArray[np.float64]:
    """The terminal weight of the cost-to-go: ``P`` or the DARE solution of (A_0, B_0, Q, R)."""
    nx = problem.nx
    if P is None:
        from selftrig.systems.lqr import lqr

        return np.asarray(lqr(problem.A[0], problem.B[0], Q, R).P, dtype=np.float64)
    Pm = as_matrix(P, "P", rows=nx, cols=nx)
    scale = max(1.0, float(np.abs(Pm).max()))
    if not np.allclose(Pm, Pm.T, rtol=0.0, atol=1e-9 * scale):
        raise InvalidInputError("`P` must be symmetric")
    Pm = 0.5 * (Pm + Pm.T)
    low = float(np.linalg.eigvalsh(Pm)[0])
    if low < -1e-9 * scale:
        raise InvalidInputError(f"`P` must be positive semidefinite; smallest eigenvalue {low:.3g}")
    return Pm


class SelfTriggeredController:
    """Robust self-triggered controller of Algorithm 1.

    At a sampling instant ``k_i`` with state ``x``, returns the largest hold ``M_i`` of
    P^1 (Proposition 3.2) and an input ``u`` that keeps every ``j``-step tube
    ``(G x + H u) ⊕ Z_[k_i,j]`` inside ``X*_j`` and ``u`` in ``U_{j-1}`` for
    ``j = k_i+1..k_i+M_i`` (Lemma 4.2, erratum 3).

    Parameters
    ----------
    tube_or_problem : TargetTube, Problem, or a loaded scenario / built problem
        ``X*_0..X*_N`` with their problem, or a Problem (then the tube is computed), or
        ``selftrig.scenarios.load("file.toml")`` / ``build_problem(...)``: then the tube
        uses the file's ``[tube]`` options and every argument left as None below takes the
        file's ``[controller]`` and ``[cost]`` value (the LQR gain as ``reference_gain``),
        as ``selftrig run`` does.
    solver : {"exact", "exact-milp", "paper-milp"}
        ``"exact"``: closed form for scalar input; for ``2 <= nu <= 3`` one pass of a dense
        dual active-set kernel over the steps (:mod:`selftrig.control.backends.small`,
        HiGHS only when the kernel is unsure) and DAQP for the input rule; binary search
        over M with one HiGHS feasibility LP per probe otherwise (exact containment,
        erratum 3). ``"exact-milp"``:
        the MILP (11) with the exact rows. ``"paper-milp"``: the MILP (11) with the paper's
        conservative rows ``f - S v`` of LP (10) (never a longer hold than the exact ones).
    input_rule : {"least-cost", "cost-to-go", "closest-to-feedback", "max-margin", "solver"}
        How u is chosen among the inputs achieving ``M_i`` (see
        :mod:`selftrig.control.input_rules`). ``"cost-to-go"``: the nominal stage cost
        over the hold plus ``x_{k+M}'P x_{k+M}`` at the next sampling instant.
    reference_gain : array_like, shape (nu, nx), optional
        ``K`` of ``"closest-to-feedback"`` (``u_ref = K x``); default the LQR gain of
        ``(A_0, B_0, Q, R)``.
    Q, R : array_like, optional
        Weights of ``"least-cost"``, ``"cost-to-go"`` and of the default LQR gain and
        terminal weight (identities by default).
    P : array_like, shape (nx, nx), optional
        Terminal weight of ``"cost-to-go"`` and of the hold rule ``"cost-bounded"``
        (symmetric positive semidefinite); default the LQR's DARE solution of
        ``(A_0, B_0, Q, R)`` (:func:`selftrig.systems.lqr.lqr`).
    hold_rule : {"max", "cost-bounded"}
        ``"max"`` (default): the largest feasible hold (Algorithm 1). ``"cost-bounded"``:
        the largest feasible ``M`` with ``J_M(x) <= beta J_1(x)``, ``J_M`` the optimal
        value of the cost-to-go rule at hold M (:func:`~selftrig.control.input_rules.hold_costs`).
        Any hold it picks is one of the feasible holds, so the guarantees are unchanged;
        a shorter hold than the maximal one reports it as ``Decision.info["hold_max"]``.
        Cost: one closed form (scalar u) or one QP per hold ``1..M_max`` per decision
        (no fused scalar kernel).
    beta : float, optional
        The bound of ``"cost-bounded"``, ``>= 1`` (required there; ``inf`` gives the
        maximal hold).
    scalar_closed_form : bool
        For ``nu = 1``, use the closed form (default). ``False`` forces the LP path (tests).
    fused_scalar : bool
        For the closed form, decide with the fused kernel when it applies (default).
        ``False`` runs the reference closed-form path, which the kernel equals bit for bit
        (tests, benchmarks).
    small_kernel : bool
        For ``2 <= nu <= 3`` and ``solver="exact"``, use the small dense kernel (default).
        ``False`` forces the HiGHS binary search (tests, benchmarks).
    gamma_factor : float
        Safety factor of the big-M (12) (``Γ = factor * bound + 1``).
    milp_time_limit : float, optional
        Time limit per MILP (a limit raises SolverError instead of a made-up hold).
    max_hold : int, optional
        The largest hold M_i allowed (default: none, up to ``N - k``). The tables then keep
        only the rows of steps ``k+1..min(N, k + max_hold)`` (memory ``O(N max_hold)``);
        a decision whose hold reaches the cap before N has ``certificate.limiting_step``
        None and ``info["hold_capped"] = max_hold``.
    margin : float, optional
        The tube margin ε (default ``tube.margin``, 0 for a tube without one). The hold
        rows are tightened by ``ε (1 + |b|)`` offline and a point is accepted when its
        slack on the tightened rows is ``>= -(ε/2) (1 + |b|)``: its slack on the true rows
        is then ``>= (ε/2) (1 + |b|) > 0``. Must not exceed the tube's margin (the
        recursive-feasibility guarantee needs the tube's recursion to have used at least
        this tightening).
    tail : Tail, {"terminal-rpi", "max-rpi", "converged"}, optional
        Run for ever (issue #12): a time-invariant model and an invariant set T for
        ``k >= N`` (:mod:`selftrig.control.tail`), checked at construction
        (:class:`~selftrig.control.tail.NotInvariantError` otherwise).
        ``"terminal-rpi"``: the last step's model, ``T = X_N``, RPI under ``u = K x``
        (``K`` = ``reference_gain`` or the LQR gain of ``(A_{N-1}, B_{N-1}, Q, R)``).
        ``"max-rpi"``: the same model, T the maximal RPI set of ``A + B K`` with room for
        the margin (:meth:`Tail.maximal_rpi`; must contain X*_N).
        ``"converged"``: T is the tube's converged set ``X*_k = X*_{k+1}``. Then
        :meth:`decide` accepts every ``k >= 0`` (for ``k >= N`` the state must lie in T),
        holds may cross N (predicted states after N stay in T, with the same margin and
        acceptance rules) and are capped by ``max_hold`` (default ``max(N, 20)``); the
        tail has one table for every ``k >= N``, so memory does not depend on the run's
        length. ``self.tail`` is the checked tail (T possibly inflated, ``tail.theta``).

    Notes
    -----
    Offline: :class:`TriggerTables` (``O(N H)`` support evaluations, ``H = min(N,
    max_hold)``; instants with identical windows share one table; LP (10) only for
    ``"paper-milp"``). Online per decision: one matrix-vector product plus the solver.
    Every returned input passes the acceptance test on the tightened exact rows (slack
    ``>= -(ε/2)(1 + |b_raw|)``, ``>= 0`` for the closed forms); if a solver's tolerance
    admitted a hold that the rows do not, the polished max-slack point of that hold is
    tried, then the hold is reduced; hold 1 ends in the max-slack input
    (:meth:`_boundary_decision`).

    Recursive feasibility in floating point (tube margin ε > 0): a state with
    ``A x <= b`` for X*_k always gets a decision, and every accepted input has slack
    ``>= (ε/2)(1 + |b_raw|) > 0`` on every true row of its hold, so every state of the
    hold (for every disturbance of W) is strictly inside X*_j and u strictly inside U.
    """

    def __init__(  # noqa: PLR0917 - the positional order is the documented API
        self,
        tube_or_problem: Any,
        solver: str | None = None,
        input_rule: str | None = None,
        reference_gain: ArrayLike | None = None,
        Q: ArrayLike | None = None,
        R: ArrayLike | None = None,
        *,
        P: ArrayLike | None = None,
        hold_rule: str | None = None,
        beta: float | None = None,
        scalar_closed_form: bool = True,
        small_kernel: bool = True,
        fused_scalar: bool = True,
        gamma_factor: float = 1.5,
        milp_time_limit: float | None = None,
        max_hold: int | None = None,
        margin: float | None = None,
        tail: Tail | str | None = None,
    ) -> None:
        # a loaded scenario or built problem brings its file's [controller] and [cost]
        # (duck-typed `controller_options()`); explicit arguments win, then the defaults
        options_of = getattr(tube_or_problem, "controller_options", None)
        file_opts: dict[str, Any] = dict(options_of()) if callable(options_of) else {}

        def pick(value: Any, key: str, default: Any = None) -> Any:
            return value if value is not None else file_opts.get(key, default)

        solver = check_choice("solver", pick(solver, "solver", "exact"), SOLVERS)
        input_rule = check_choice("input_rule", pick(input_rule, "input_rule", "least-cost"),
                                  INPUT_RULES)
        hold_rule = check_choice("hold_rule", pick(hold_rule, "hold_rule", "max"), HOLD_RULES)
        reference_gain, Q, R, P = (pick(reference_gain, "reference_gain"), pick(Q, "Q"),
                                   pick(R, "R"), pick(P, "P"))
        self.beta = self._check_beta(hold_rule, pick(beta, "beta"))
        if not (np.isfinite(gamma_factor) and gamma_factor >= 1.0):
            raise InvalidInputError(f"`gamma_factor` must be >= 1; got {gamma_factor!r}")
        problem, sets, tube = resolve_tube(tube_or_problem)
        self.problem, self.tube = problem, tube
        self.sets: tuple[Polytope, ...] = sets
        self.solver, self.input_rule, self.hold_rule = solver, input_rule, hold_rule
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
        needs_P = input_rule == "cost-to-go" or hold_rule == "cost-bounded"
        #: terminal weight of the cost-to-go (None when no rule uses it)
        self.P = _terminal_weight(P, problem, self.Q, self.R) if needs_P else None
        self.margin = self._resolve_margin(margin, tube_margin(tube))
        max_hold = pick(max_hold, "max_hold")
        #: the checked tail (None: decisions only for k < N)
        self.tail: Tail | None = self._resolve_tail(pick(tail, "tail"), tube)
        if self.tail is not None and max_hold is None:
            max_hold = max(problem.N, DEFAULT_TAIL_HOLD)
        self.tables = TriggerTables(problem, sets, margin=self.margin, max_hold=max_hold,
                                    tail=self.tail)
        self.max_hold = self.tables.max_hold
        self._variant = "paper" if solver == "paper-milp" else "exact"
        if solver == "paper-milp":
            self.tables.ensure_paper()
        self.backend: HoldBackend = self._backend()
        self._lp = LPHold()
        if solver != "exact":  # the big-M of every instant, offline
            for k in range(len(self.tables.tables)):
                self.tables.gamma(k, self._variant, factor=self.gamma_factor)
        self._closed_form = solver == "exact" and self.scalar
        Qm, Rm, Pf = self.Q, self.R, self.P

        def stage(t: StepTable) -> CostData:
            return CostData.build(t, Qm, Rm)

        def to_go(t: StepTable) -> CostData:
            assert Pf is not None
            return CostData.cost_to_go(t, Qm, Rm, Pf)

        #: ``plans[k]``: the offline data of the decision at instant k (shared between
        #: instants sharing a StepTable)
        member_sets = sets if self.tail is None else (*sets[:-1], self.tail.T)
        self.plans: tuple[InstantPlan, ...] = build_plans(self.tables.tables, member_sets,
                                                          PlanOptions(
            N=problem.N if self.tail is None else _NO_END, input_rule=input_rule, K=self.K,
            input_cost={"least-cost": stage, "cost-to-go": to_go}.get(input_rule),
            hold_cost=to_go if hold_rule == "cost-bounded" else None,
            small=self.small, scalar=self.scalar,
            fused=self._closed_form and hold_rule == "max" and bool(fused_scalar)))
        self._N, self._xshape = problem.N, (nx,)
        #: instants k > _k_max are refused (N - 1 without a tail; none with one)
        self._k_max = problem.N - 1 if self.tail is None else _NO_END

    def _resolve_tail(self, tail: Any, tube: Any) -> Tail | None:
        """The checked tail of ``tail`` (None, a Tail, "terminal-rpi" or "converged")."""
        if tail is None:
            return None
        p = self.problem
        if isinstance(tail, str):
            check_choice("tail", tail, TAIL_KINDS)
            if tail == "converged":
                tail = Tail.converged(tube if hasattr(tube, "sets") else
                                      _SetsOnly(p, self.sets))
            else:
                from selftrig.systems.lqr import lqr

                K = self.K if self.K is not None else lqr(p.A[p.N - 1], p.B[p.N - 1],
                                                          self.Q, self.R).K
                tail = (Tail.terminal_rpi(p, K) if tail == "terminal-rpi"
                        else Tail.maximal_rpi(p, K))
        if not isinstance(tail, Tail):
            raise InvalidInputError("`tail` must be None, 'terminal-rpi', 'converged' or a "
                                    f"selftrig.control.Tail; got {type(tail).__name__}")
        return resolve_tail(tail, self.sets[-1], nx=p.nx, nu=p.nu, margin=self.margin)

    @staticmethod
    def _check_beta(hold_rule: str, beta: Any) -> float:
        if hold_rule == "max":
            if beta is not None and beta != math.inf:
                raise InvalidInputError(
                    f"`beta` applies to hold_rule='cost-bounded' only; got beta={beta!r} with "
                    "hold_rule='max'")
            return math.inf
        if (beta is None or isinstance(beta, bool) or not isinstance(beta, (int, float))
                or not beta >= 1.0):
            raise InvalidInputError(
                f"`beta` must be a number >= 1 (inf: the maximal hold) for "
                f"hold_rule='cost-bounded'; got {beta!r}")
        return float(beta)

    def _resolve_margin(self, margin: float | None, eps: float) -> float:
        """The tube margin ε the rows are tightened by (``margin`` or the tube's)."""
        if margin is not None:
            if not (isinstance(margin, (int, float)) and math.isfinite(margin)
                    and margin >= 0.0):
                raise InvalidInputError(f"`margin` must be a finite number >= 0; got {margin!r}")
            if margin > eps:
                _LOG.warning("`margin` %.3g exceeds the tube's margin %.3g: holds stay sound "
                             "but the controller may refuse states of X*_k", margin, eps)
            eps = float(margin)
        global _WARNED_NO_MARGIN  # noqa: PLW0603 - once per process, then at debug level
        if eps == 0.0:
            (_LOG.debug if _WARNED_NO_MARGIN else _LOG.warning)(
                "%s: the tube has no margin (tube.margin == 0): inputs at states on the "
                "boundary of X*_k may be refused or exceed the tube by up to %.0e (1 + |b|); "
                "no floating-point recursive-feasibility guarantee (use compute_tube's "
                "default margin)", self.name, BOUNDARY_SLACK)
            _WARNED_NO_MARGIN = True
        return eps

    def _backend(self) -> HoldBackend:
        """The hold backend of the solver and the input dimension."""
        if self.solver != "exact":
            return MILPHold(self.tables, self._variant, gamma_factor=self.gamma_factor,
                            time_limit=self.milp_time_limit)
        if self.scalar:
            return ScalarHold()
        if self.small:
            return SmallHold(self.K if self.input_rule == "closest-to-feedback" else None)
        return LPHold()

    # ------------------------------------------------------------------ online
    def decide(self, k: int, x: ArrayLike) -> Decision:
        """Solve P^1 at sampling instant ``k`` for the measured state ``x``.

        Algorithm 1, steps 2-3: the largest hold M such that one input keeps x_{k+1..k+M}
        in X*_{k+1..k+M} for every disturbance (Theorem 4.1 with the exact rows of
        erratum 3 for ``solver="exact"``), and the input chosen by ``input_rule`` in
        ``U_M(x)``.

        Parameters
        ----------
        k : int
            The sampling instant, 0 <= k <= N - 1 (any k >= 0 with a tail).
        x : array_like, shape (nx,)
            The measured state x_k; it must lie in X*_k (T for k >= N with a tail), up to
            the membership slack ``MEMBER_FEAS (1 + max |b|)`` = 1e-6 (1 + max |b|) of
            :mod:`selftrig.control.numerics`.

        Returns
        -------
        Decision
            ``u``, ``hold`` = M, ``next_sample`` = k + M, the ``inputs`` to apply, the
            :class:`Certificate` (binding constraint and its slack) and ``solve_time``.

        Raises
        ------
        InvalidInputError
            If ``k`` is not an integer in ``[0, N-1]`` (``k >= 0`` with a tail) or ``x`` has
            NaN/inf.
        InfeasibleProblemError
            If ``x`` is not in ``X*_k`` (``.margin`` = the most violated row's slack) or no
            input satisfies the exact conditions of even one step.
        SolverError
            If an LP/MILP backend fails.

        Examples
        --------
        The scalar integrator of :func:`~selftrig.reachability.compute_tube`'s example
        (``|u| <= 1``, ``|w| <= 0.1``, target ``|x| <= 1`` at N = 3): from x = 2 one input
        held for all three steps reaches the target, any ``u`` in [-0.9, -0.433] does.

        >>> from selftrig import Polytope, Problem, SelfTriggeredController, compute_tube
        >>> box = Polytope.box
        >>> problem = Problem.time_invariant(
        ...     A=[[1.0]], B=[[1.0]], U=box([-1.0], [1.0]), W=box([-0.1], [0.1]),
        ...     X=box([-5.0], [5.0]), terminal=box([-1.0], [1.0]), horizon=3, x0=[2.0])
        >>> ctrl = SelfTriggeredController(compute_tube(problem))
        >>> d = ctrl.decide(0, [2.0])
        >>> d.hold, d.next_sample, d.inputs.shape
        (3, 3, (3, 1))
        >>> bool(-0.9 <= d.u[0] <= -0.433)
        True
        >>> ctrl.decide(0, [1.0]).hold  # already a robust 3-step reach from x = 1
        3
        """
        if type(k) is int and 0 <= k <= self._k_max and type(x) is np.ndarray:
            plan = self.plans[k if k < self._N else self._N]
            if plan.fused is not None and x.dtype == np.float64 and x.shape == self._xshape:
                t0 = time.perf_counter()
                found = fused_scalar_decision(plan.fused, x)
                if found is not None:
                    M, u, s, i = found
                    rows = plan.certificates
                    return Decision(u, u.repeat(M).reshape(M, 1), M, k + M,
                                    certify(rows, k, M, s, i), time.perf_counter() - t0,
                                    {"hold_capped": self.max_hold}
                                    if rows.capped_hold == M else {})
        return self._decide_general(k, x)

    def _state(self, k: Any, x: ArrayLike) -> tuple[int, NDArray[np.float64]]:
        """Validate ``k`` and ``x`` (typed errors)."""
        N = self._N
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) \
                or not 0 <= int(k) <= self._k_max:
            span = f"[0, {N - 1}]" if self.tail is None else ">= 0 (the controller has a tail)"
            raise InvalidInputError(f"`k` must be an integer in {span}; got {k!r}")
        if isinstance(x, np.ndarray) and x.dtype == np.float64 and x.shape == self._xshape:
            if not np.isfinite(x).all():  # before the product: inf * 0 would warn there
                raise InvalidInputError(f"`x` must be finite; got {x.tolist()}")
            return int(k), x
        return int(k), as_vector(x, "x", size=self.problem.nx)

    @staticmethod
    def _membership(k: int, plan: InstantPlan, x: NDArray[np.float64],
                    where: str = "") -> float:
        """Step 1: the smallest membership slack of x in X*_k; refuse a state outside."""
        slack = plan.member_b - plan.member_A @ x
        worst = float(slack.min()) if slack.size else 0.0
        if not worst >= plan.member_threshold:  # also NaN
            if not np.isfinite(x).all():
                raise InvalidInputError(f"`x` must be finite; got {x.tolist()}")
            raise InfeasibleProblemError(
                f"`x` = {x.tolist()} is not in {where or f'X*_{k}'} (largest violation "
                f"{-worst:.3g})",
                step=k, margin=worst)
        return worst

    def _decide_general(self, k: Any, x: ArrayLike) -> Decision:
        """:meth:`decide` with full validation, every backend and the uncommon cases."""
        t0 = time.perf_counter()
        k, xv = self._state(k, x)
        plan = self.plans[min(k, self._N)]
        worst = self._membership(k, plan, xv,
                                 "" if k < self._N else f"the tail set T (k = {k} >= N)")
        tab = plan.table
        if self._closed_form and tab.scalar is not None:
            return self._decide_closed_form(k, plan, xv, t0, worst)
        b_exact = tab.rhs(xv)
        b_var = b_exact if self._variant == "exact" else tab.rhs(xv, "paper")
        info: dict[str, Any] = {}
        found = self.backend.largest_hold(plan, xv, b_var)
        if not found.certain:
            info["small_kernel"] = "unsure"
            found = self._lp.largest_hold(plan, xv, b_var)
        M0, u_solver = found.M, found.u
        if M0 == 0 and self._variant == "paper":
            # The paper's S-rows are conservative: they may refuse a state of X*_k that the
            # exact rows accept. Fall back to the exact one-step condition (logged).
            _LOG.warning("paper-milp: no hold at k=%d under the S-rows; exact one-step fallback",
                         k)
            info["fallback"] = "exact-one-step"
            b_var, M0, u_solver = b_exact, 1, None
        M0 = self._hold_rule(plan, xv, b_var, M0, info)
        u: NDArray[np.float64] | None = None
        s: NDArray[np.float64] | None = None
        M, used = M0, self.input_rule
        if plan.small is not None and M0 and "small_kernel" not in info:
            u, used = choose_input_small(used, tab, plan.small, b_exact, M0, x=xv,
                                         cost=plan.cost, K=self.K, u_kernel=u_solver)
            # the acceptance test of `accepts`, keeping its slacks for the certificate
            s = None if u is None else exact_slack(tab, b_exact, M0, u)
            if s is None or not bool(np.all(s >= -tab.allowance(s.size))):
                info["small_kernel"] = "input-fallback"
                u = s = None
        if u is None:
            u, M, used = self._select(k, plan, xv, b_var, b_exact, M0=M0, u_solver=u_solver)
        if u is None:
            return self._boundary_decision(k, plan, xv, t0, worst)
        if s is None:
            s = exact_slack(tab, b_exact, M, u)
        if used != self.input_rule:
            info["input_rule_used"] = used
        if M != M0:
            info["hold_reduced_from"] = M0
        self._report(plan, M, s, info)
        return Decision(u=u, inputs=u[None, :].repeat(M, axis=0), hold=M,
                        next_sample=k + M,
                        certificate=certify(plan.certificates, k, M, s),
                        solve_time=time.perf_counter() - t0, info=info)

    def _hold_rule(self, plan: InstantPlan, x: NDArray[np.float64], b: NDArray[np.float64],
                   M_max: int, info: dict[str, Any]) -> int:
        """The hold rule: ``M_max`` (``"max"``) or the largest ``M <= M_max`` with
        ``J_M(x) <= beta J_1(x)`` (``"cost-bounded"``, J of the rows ``b``).

        A value that could not be computed (an unsolved QP) counts as ``inf``: then
        ``J_M <= beta J_1`` holds only if ``J_1`` is unknown too (the maximal hold).
        """
        if self.hold_rule == "max" or M_max <= 1 or self.beta == math.inf:
            return M_max
        assert plan.hold_cost is not None
        J = hold_costs(plan.hold_cost, plan.table, b, M_max, x)
        bound = self.beta * J[0]
        M = max(m for m in range(1, M_max + 1) if J[m - 1] <= bound or m == 1)
        if M_max > M:
            info["hold_max"] = M_max
        return M

    def _decide_closed_form(self, k: int, plan: InstantPlan, x: NDArray[np.float64],
                            t0: float, worst: float) -> Decision:
        """Closed-form path for scalar input (no LP): interval, rule, exact check, certificate.

        The reference of the fused kernel (same hold, input and certificate, bit for bit).
        """
        tab, target, a = plan.table, plan.target, plan.scalar_u
        assert target is not None and a is not None
        M, lo, hi = scalar_hold_x(tab, x)
        e = int(tab.ends[M - 1]) if M else 0
        b = tab.b_exact[:e] - tab.G_x[:e] @ x  # exact rows of the hold, for the check
        info: dict[str, Any] = {}
        M = M0 = self._hold_rule(plan, x, b, M, info)
        if "hold_max" in info:  # the hold rule took a shorter hold
            lo, hi = interval_at(tab, b, M)
        while M >= 1:
            u0 = scalar_choice(self.input_rule, lo, hi, target.at(M, x))
            e = int(tab.ends[M - 1])
            s = b[:e] - a[:e] * u0
            if s.min() >= 0.0:
                break
            M -= 1  # rounding admitted a hold the exact rows do not: shorten it (sound)
            if M:
                lo, hi = interval_at(tab, b, M)
        if M == 0:
            return self._boundary_decision(k, plan, x, t0, worst)
        u = np.array([u0])
        if M != M0:
            info["hold_reduced_from"] = M0
        if plan.certificates.capped_hold == M:
            info["hold_capped"] = self.max_hold
        return Decision(u=u, inputs=u.repeat(M).reshape(M, 1), hold=M, next_sample=k + M,
                        certificate=certify(plan.certificates, k, M, s),
                        solve_time=time.perf_counter() - t0, info=info)

    def _report(self, plan: InstantPlan, M: int, s: NDArray[np.float64],
                info: dict[str, Any]) -> None:
        """Add the true slack (margin) and the cap to ``info`` (general path)."""
        tab = plan.table
        if tab.weight is not None and self.margin > 0.0:
            info["true_slack"] = float(np.min(s + self.margin * tab.weight[:s.size]))
        if plan.certificates.capped_hold == M:
            info["hold_capped"] = self.max_hold

    @staticmethod
    def _max_slack(tab: StepTable, b: NDArray[np.float64],
                   M: int) -> tuple[NDArray[np.float64], float] | None:
        """The polished max-slack input of a hold of M steps (weights ``1 + |b_raw|``)."""
        e = int(tab.ends[M - 1])
        w = tab.weight[:e] if tab.weight is not None else 1.0 + np.abs(tab.b_exact[:e])
        return max_slack_point(tab.A_u[:e], b[:e], w)

    def _boundary_decision(self, k: int, plan: InstantPlan, x: NDArray[np.float64], t0: float,
                           worst: float) -> Decision:
        """Decide with hold 1 when no longer hold passed, e.g. on the boundary of X*_k.

        On the boundary the admissible inputs of the first step may form a single point
        (or, for the tightened rows of a tube with margin ε, a set of width ~0), so no
        rule's point passes the test. Take the input that maximises the smallest weighted
        slack ``min_i s_i / (1 + |b_raw_i|)`` of the first step's rows (one LP, polished on
        its active rows to ~1e-14, :func:`selftrig.control.certify.max_slack_point`).

        * Tube margin ε > 0: accept it when its slack on the tightened rows is
          ``>= -(ε/2) (1 + |b_raw|)`` row by row (the acceptance test of every decision):
          its true slack is then ``>= (ε/2) (1 + |b_raw|) > 0``. A state of X*_k always
          passes (the tube's recursion guarantees a point with slack >= 0 on the tightened
          rows, which the polished LP reaches up to round-off).
        * ε = 0 (no guarantee): accept when the slack on the exact rows is
          ``>= -BOUNDARY_SLACK (1 + |b(x)|)``: the predicted tube may then exceed X*_{k+1}
          by up to 1e-9 (1 + |b|).

        The slack on the tightened rows is ``Decision.info["boundary_slack"]`` (and the
        true one ``info["true_slack"]`` when ε > 0). Otherwise raise
        InfeasibleProblemError.
        """
        tab = plan.table
        e = int(tab.ends[0])
        A = tab.A_u[:e]
        b = tab.b_exact[:e] - tab.G_x[:e] @ x
        if self.margin > 0.0:
            allow: NDArray[np.float64] | float = tab.allowance(e)
        else:
            allow = BOUNDARY_SLACK * (1.0 + np.abs(b))
        found = self._max_slack(tab, b, 1)
        u = None if found is None else found[0]
        s = None if u is None else b - A @ u
        recovered = False
        if (u is not None and s is not None and not bool(np.all(s >= -allow))
                and self.margin > 0.0 and tab.weight is not None
                and bool(np.all(s + self.margin * tab.weight[:e] >= 0.0))):
            # x is outside the tightened tube (e.g. measured just outside it) but an input
            # still keeps the hold-1 tube inside X*_{k+1} for every disturbance (true slack
            # >= 0): use it rather than refuse; the margin's guarantee resumes once the
            # state is back inside the tube
            recovered = True
            _LOG.warning("k=%d: x is outside the tube's margin (membership margin %.3g); "
                         "the max-slack input keeps the true hold-1 rows (slack >= 0)",
                         k, worst)
        if u is None or s is None or not (recovered or bool(np.all(s >= -allow))):
            best = "n/a" if found is None else f"{found[1]:.3g}"
            raise InfeasibleProblemError(
                f"no input keeps the tube of step {k + 1} inside X*_{k + 1} from x = "
                f"{x.tolist()} (membership margin {worst:.3g}; best weighted slack {best}, "
                f"tube margin {self.margin:.3g})", step=k, margin=worst)
        cert = certify(plan.certificates, k, 1, s)
        _LOG.info("k=%d: hold-1 max-slack input (state near the boundary of X*_%d), slack "
                  "%.3g on the tightened rows", k, k, cert.margin)
        info: dict[str, Any] = {"boundary_slack": cert.margin}
        if recovered:
            info["outside_margin"] = True
        self._report(plan, 1, s, info)
        return Decision(u=u, inputs=u[None, :].copy(), hold=1, next_sample=k + 1,
                        certificate=cert, solve_time=time.perf_counter() - t0, info=info)

    def _select(
        self, k: int, plan: InstantPlan, x: NDArray[np.float64], b_var: NDArray[np.float64],
        b_exact: NDArray[np.float64], *, M0: int, u_solver: NDArray[np.float64] | None,
    ) -> tuple[NDArray[np.float64] | None, int, str]:
        """Choose u for the largest accepted hold <= M0 (steps 3-4 of Algorithm 1).

        Per hold M, from M0 down: the input rule's point; if it fails the acceptance test
        (:func:`~selftrig.control.certify.accepts`), the polished max-slack point of the
        rows of ``b_var`` (reported as rule ``"max-margin"``); then the next shorter hold.
        """
        tab = plan.table
        for M in range(M0, 0, -1):
            u, used = choose_input(self.input_rule, tab, b_var, M, scalar=self.scalar, x=x,
                                   cost=plan.cost, K=self.K,
                                   u_solver=u_solver if M == M0 else None)
            if not accepts(tab, b_exact, M, u):
                found = self._max_slack(tab, b_var, M)
                u, used = (None, used) if found is None else (found[0], "max-margin")
            if accepts(tab, b_exact, M, u):
                if M != M0:
                    _LOG.warning("k=%d: hold reduced from %d to %d by the exact check",
                                 k, M0, M)
                assert u is not None
                return u, M, used
        return None, 0, self.input_rule

    def hold_conditions(self, k: int, x: ArrayLike, M: int,
                        variant: str = "exact") -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return ``(A, b)`` with ``U_M(x) = {u : A u <= b}`` (rows of steps k+1..k+M).

        The rows are the controller's: tightened by the tube margin ε (``self.margin``).

        Parameters
        ----------
        k : int
            The sampling instant (as in :meth:`decide`).
        x : array_like, shape (nx,)
            The state at ``k``.
        M : int
            The hold, 1 <= M <= the table's horizon (``N - k``, or ``max_hold``).
        variant : {"exact", "paper"}
            The exact rows of erratum 3, or the paper's rows of Theorem 4.1.

        Returns
        -------
        A : ndarray, shape (R_M, nu)
            Coefficients of u.
        b : ndarray, shape (R_M,)
            Right-hand sides b(x).

        Raises
        ------
        InvalidInputError
            If ``k``, ``x`` or ``M`` is out of range.
        """
        k, _ = self._state(k, np.zeros(self.problem.nx))
        tab = self.tables.tables[min(k, self._N)]
        if not 1 <= M <= tab.horizon:
            raise InvalidInputError(f"`M` must be in [1, {tab.horizon}]; got {M!r}")
        xv = as_vector(x, "x", size=self.problem.nx)
        e = int(tab.ends[M - 1])
        return tab.A_u[:e].copy(), tab.rhs(xv, variant)[:e].copy()
