"""The backward reachable sets X*_0..X*_N of the target tube (eq. (2), Lemma 4.1)."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_points, as_vector
from selftrig.errors import EmptySetError, InfeasibleProblemError, InvalidInputError
from selftrig.reachability import _exact, _step
from selftrig.reachability._exact import CertificationError, ExactCertificate
from selftrig.reachability.inner import InnerApproximation
from selftrig.sets import (
    TOO_LARGE_ADVICE,
    Polytope,
    ProjectionBudgetError,
    ProjectionTooLargeError,
    single_blas,
)
from selftrig.sets._projection import time_budget
from selftrig.systems import Problem
from selftrig.tolerance import Tolerance, resolve

__all__ = ["DEFAULT_MARGIN", "CertificationError", "ExactCertificate", "StepStats", "TargetTube",
           "check_initial_state", "compute_tube", "resolve_margin"]

logger = logging.getLogger(__name__)


#: the default tube margin ε (HELPERS.md "Tube margin"): it must dominate the enlargement
#: ``tol.abs (1 + |b|)`` = 1e-9 that redundancy removal may cause, and stay far below the
#: membership tolerance ``tol.feas`` = 1e-6
DEFAULT_MARGIN = 1e-8

StepMethod = Literal["exact", "inner"]
TubeMethod = Literal["exact", "inner", "auto"]


@dataclass(frozen=True, slots=True)
class StepStats:
    """Cost of one backward step.

    Attributes
    ----------
    k : int
        The step (X*_k was computed).
    facets : int
        Rows of the minimal H-representation of X*_k.
    seconds : float
        Wall-clock time of the step (Pontryagin difference, projection, intersection,
        redundancy removal, certificate; for k = N only the redundancy removal of X_N).
    cell : int or None
        Index of the convex cell kept at step k by an inner approximation, else None.
    method : {"exact", "inner"}
        Which construction built X*_k.
    reused : bool
        X*_k is the same object as X*_{k+1} (a converged time-invariant stretch, no work).
    projection : str
        The elimination that produced P_k ("fourier-motzkin", "vertices", "adjacency",
        "" when none ran).
    certified_slack : float or None
        Worst certified slack of the vertices of X*_k (see :class:`ExactCertificate`),
        None when no certificate was computed.
    """

    k: int
    facets: int
    seconds: float
    cell: int | None = None
    method: StepMethod = "exact"
    reused: bool = False
    projection: str = ""
    certified_slack: float | None = None


class _TubeMargin(float):
    """The tube margin ε (a float) that is also callable as the old ``margin(k, x)``.

    ``TargetTube.margin`` is the float ε of the shared contract; before it existed
    ``TargetTube.margin(k, x)`` returned the signed margin of x in X*_k, which is now
    :meth:`TargetTube.state_margin`; calling the float keeps that spelling working.
    """

    _tube: TargetTube

    def __new__(cls, value: float, tube: TargetTube) -> _TubeMargin:
        obj = super().__new__(cls, value)
        obj._tube = tube
        return obj

    def __call__(self, k: int, x: ArrayLike) -> float | NDArray[np.float64]:
        return self._tube.state_margin(k, x)

    def __reduce__(self) -> tuple[type[float], tuple[float]]:
        return (float, (float(self),))

    def __repr__(self) -> str:
        return repr(float(self))


@dataclass(frozen=True)
class TargetTube:
    """The backward reachable sets of a :class:`~selftrig.systems.Problem`.

    Attributes
    ----------
    problem : Problem
        The problem the tube belongs to.
    sets : tuple of Polytope
        X*_0..X*_N (length N + 1), each non-empty and in minimal H-representation.
    stats : tuple of StepStats
        One entry per set, ``stats[k].k == k``.
    Q : tuple of Polytope
        The Pontryagin differences, ``Q[k]`` = Q_{k+1} = X*_{k+1} ⊖ W_k for k = 0..N-1
        (minimal), tightened by the tube margin: the set A_k x + B_k u must reach so that
        every disturbance lands in X*_{k+1} with slack ``margin (1 + |b|)``. Its rows are
        those of X*_{k+1} shifted by the support of W_k (then tightened).
    inner : InnerApproximation or None
        The cell data when the sets are convex inner approximations (Remark 3.1).
    margin : float
        The tube margin ε: ``Q[k]`` and the input sets the tube used are the problem's
        tightened by ``ε (1 + |b|)`` per row (:func:`compute_tube`). 0 for the
        mathematically exact tube. (Calling it, ``tube.margin(k, x)``, is the old
        spelling of :meth:`state_margin`.)
    method : {"exact", "inner", "auto"}
        The construction requested from :func:`compute_tube`; ``stats[k].method`` says
        which one built each step.
    certificates : tuple
        ``certificates[k]`` for k = 0..N: the certificate of step k
        (:class:`ExactCertificate` for a certified exact step, the inner method's
        certificate for an inner step) or None.
    inner_from : int or None
        The largest k built by the inner method (every X*_j with j <= inner_from is an
        inner set, every later one exact); None when every step is exact. For
        ``method="auto"`` the step where it switched.
    switch_reason : str
        Why ``method="auto"`` switched at ``inner_from`` (the budget that was hit, e.g.
        ``"X*_8 stopped after 3.4 s during its certificate by budget_seconds = 20: ..."``),
        ``"method='inner'"`` for the inner method, "" when nothing switched.
    """

    problem: Problem
    sets: tuple[Polytope, ...]
    stats: tuple[StepStats, ...]
    Q: tuple[Polytope, ...]
    inner: InnerApproximation | None = None
    margin: float = 0.0
    method: TubeMethod = "exact"
    certificates: tuple[Any, ...] = ()
    inner_from: int | None = None
    switch_reason: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "margin", _TubeMargin(float(self.margin), self))
        if len(self.certificates) != len(self.sets):
            object.__setattr__(self, "certificates", tuple(self.certificates)
                               + (None,) * (len(self.sets) - len(self.certificates)))

    def __reduce__(self) -> tuple[Any, ...]:
        return (TargetTube, (self.problem, self.sets, self.stats, self.Q, self.inner,
                             float(self.margin), self.method, self.certificates,
                             self.inner_from, self.switch_reason))

    def __repr__(self) -> str:
        # one line (the default dataclass repr dumps every set and the whole problem)
        facets = ", ".join(str(s.facets) for s in self.stats)
        seconds = sum(float(s.seconds) for s in self.stats)
        return (f"TargetTube({self.problem!r}, method={self.method!r}, "
                f"margin={float(self.margin):g}, facets X*_0..X*_{self.N}=[{facets}], "
                f"{seconds:.3g} s)")

    @property
    def N(self) -> int:
        """The horizon N."""
        return len(self.sets) - 1

    @property
    def is_exact(self) -> bool:
        """Whether the sets are the exact X*_k (False for an inner approximation)."""
        return self.inner is None

    def _k(self, k: int) -> int:
        if int(k) != k or not 0 <= k <= self.N:
            raise InvalidInputError(f"`k` must be an integer in [0, {self.N}]; got {k!r}")
        return int(k)

    def robust_target(self, k: int) -> Polytope:
        """Return Q_{k+1} = X*_{k+1} ⊖ W_k (tightened by the margin) for k in 0..N-1.

        Parameters
        ----------
        k : int
            The step, 0 <= k <= N - 1.

        Returns
        -------
        Polytope
            ``self.Q[k]``, the set A_k x + B_k u must reach (eq. (6a)).

        Raises
        ------
        InvalidInputError
            If ``k`` is not an integer in [0, N - 1].
        """
        if int(k) != k or not 0 <= k < self.N:
            raise InvalidInputError(f"`k` must be an integer in [0, {self.N - 1}]; got {k!r}")
        return self.Q[int(k)]

    def contains(self, k: int, x: ArrayLike,
                 tol: Tolerance | None = None) -> bool | NDArray[np.bool_]:
        """Return whether x (shape (nx,) or (m, nx)) lies in X*_k (lenient by ``tol.feas``).

        Parameters
        ----------
        k : int
            The step, 0 <= k <= N.
        x : array_like, shape (nx,) or (m, nx)
            One state, or one per row.
        tol : Tolerance, optional
            Its ``feas`` is the slack allowed per row; :data:`selftrig.tolerance.DEFAULT_TOL`
            when None. For the exact test ``A x <= b`` (as :func:`check_initial_state`) use
            :meth:`state_margin` >= 0.

        Returns
        -------
        bool or ndarray of bool, shape (m,)
            Membership of each state.

        Raises
        ------
        InvalidInputError
            If ``k`` is not an integer in [0, N].
        """
        out: bool | NDArray[np.bool_] = self.sets[self._k(k)].contains(x, tol)
        return out

    def input_set(self, k: int) -> Polytope:
        """Return U_k tightened by the tube margin (the input set the tube used at step k).

        Parameters
        ----------
        k : int
            The step, 0 <= k <= N - 1.

        Returns
        -------
        Polytope
            U_k with every row tightened by ``margin (1 + |b|)`` (U_k itself for margin 0).

        Raises
        ------
        InvalidInputError
            If ``k`` is not an integer in [0, N - 1].
        """
        if int(k) != k or not 0 <= k < self.N:
            raise InvalidInputError(f"`k` must be an integer in [0, {self.N - 1}]; got {k!r}")
        return _step.tighten(self.problem.U[int(k)], float(self.margin))

    def state_margin(self, k: int, x: ArrayLike) -> float | NDArray[np.float64]:
        """Return the signed margin ``min_i (b_i - a_i'x)`` of x in X*_k (unit rows).

        Positive inside (the distance to the nearest facet hyperplane), negative outside
        (then ``-margin`` is the largest constraint violation, a lower bound on the
        Euclidean distance to X*_k).

        Parameters
        ----------
        k : int
            The step, 0 <= k <= N.
        x : array_like, shape (nx,) or (m, nx)
            One state, or one per row.

        Returns
        -------
        float or ndarray of shape (m,)
            The margin of each state (exact: no tolerance slack).

        Raises
        ------
        InvalidInputError
            If ``k`` is not an integer in [0, N].
        """
        P = self.sets[self._k(k)]
        X, single = as_points(x, "x", P.dim)
        m = -np.asarray(P.violation(X), dtype=np.float64)
        return float(m[0]) if single else m


def _minimal_terminal(X_N: Polytope, N: int, tol: Tolerance) -> Polytope:
    S = X_N.minimal(tol)
    if S.is_empty():
        raise EmptySetError(f"the terminal set X_{N} is empty", step=N)
    return S


def resolve_margin(margin: float | None) -> float:
    """Return the tube margin ε (``None`` -> :data:`DEFAULT_MARGIN`), validated."""
    if margin is None:
        return DEFAULT_MARGIN
    try:
        eps = float(margin)
    except (TypeError, ValueError):
        raise InvalidInputError(f"`margin` must be a float >= 0; got {margin!r}") from None
    if not (np.isfinite(eps) and 0.0 <= eps < 1e-2):
        raise InvalidInputError(
            f"`margin` must be a finite float in [0, 1e-2) (it tightens every row by "
            f"margin (1 + |b|)); got {margin!r}")
    return eps


def compute_tube(problem: Problem, *, method: TubeMethod = "exact",
                 complexity: int | None = None, budget_seconds: float | None = None,
                 budget_facets: int | None = None, margin: float | None = None,
                 tol: Tolerance | None = None, inner: InnerApproximation | None = None,
                 progress: bool | Callable[[StepStats], None] = False,
                 certify: bool = True) -> TargetTube:
    """Compute the backward reachable sets X*_N..X*_0 (eq. (2); Lemma 4.1 with erratum 2).

    Parameters
    ----------
    problem : Problem
        The linear target-tube problem (system (5)).
    method : {"exact", "inner", "auto"}
        ``"exact"``: the exact sets (below). ``"inner"``: every step by the inner method of
        :mod:`selftrig.reachability.inner_tube` (``inner_terminal`` / ``inner_step``, sets
        of at most ``complexity`` facets, each certified inside the exact set). ``"auto"``:
        exact steps while each stays within ``budget_seconds`` and ``budget_facets``; from
        the first step that would not, inner steps for every earlier step, with the last
        exact set as their target (logged at WARNING; ``stats[k].method`` says which).
    complexity : int, optional
        Facet count of the inner sets (passed to the inner method; its default if None).
    budget_seconds : float, optional
        Largest wall-clock time of one exact step for ``method="auto"`` (no limit if None).
    budget_facets : int, optional
        Largest facet count of an exact X*_k (no limit if None): ``method="auto"``
        switches to inner sets at the first step over it (``switch_reason`` names the
        facet count); ``method="exact"`` raises :class:`ProjectionBudgetError` there
        (``step``, ``facets``, ``budget_facets``). Checked on the minimal H-form of each
        exact set, before its certificate; ``"inner"`` ignores it (its sets have
        ``complexity`` facets).
    margin : float, optional
        Tube margin ε (default :data:`DEFAULT_MARGIN` = 1e-8): every row of every robust
        target Q_{k+1} = X*_{k+1} ⊖ W_k and of every U_k is tightened by ``ε (1 + |b|)``,
        so the tube is the exact tube of a slightly tightened problem and every state of
        X*_k has an input with slack ``>= ε (1 + |b|)`` on the untightened rows (robust
        to floating point, see HELPERS.md "Tube margin"). ``0.0``: the mathematically
        exact sets.
    tol : Tolerance, optional
        Redundancy/emptiness tolerances (default :data:`selftrig.tolerance.DEFAULT_TOL`).
    inner : InnerApproximation, optional
        Per-step convex cells when the safe region is non-convex (Remark 3.1, Example 3).
        Then each X*_k is one convex piece P_k ∩ X_k ∩ C_k, an inner approximation.
    progress : bool or callable
        True: show a tqdm progress bar (stderr); a callable is called with the
        :class:`StepStats` of every step, in order k = N..0.
    certify : bool
        Certify every exact X*_k (default): each of its vertices must have an input in
        the tightened U_k that reaches the tightened Q_{k+1} (see
        :func:`selftrig.reachability._exact.certify_set`).

    Returns
    -------
    TargetTube

    Raises
    ------
    EmptySetError
        With ``step=k`` and a one-line reason at the first (backwards) step whose set is
        empty: the Pontryagin difference X*_{k+1} ⊖ W_k, the predecessor set P_k, or the
        intersection P_k ∩ X_k (or the chosen cell).

    ProjectionTooLargeError
        When an exact step's Fourier-Motzkin fallback passes its row limit, or the memory
        guard refuses a hull or a vertex check of the step before it runs (estimate above
        :func:`selftrig.sets._projection.memory_budget`, 1 GiB by default); one line
        ``"X*_k: <what> would need about <rows> x <cols> items (<GiB>) > ..."`` that says
        how to switch to ``method="auto"`` (``"auto"`` switches to inner sets instead).
    CertificationError
        When an exact set fails its vertex certificate with every exact method
        (``method="exact"``; ``"auto"`` switches to inner sets instead).
    ProjectionBudgetError
        ``method="exact"`` only (``"auto"`` switches to inner sets instead): with
        ``step=k`` when step k passed ``budget_seconds`` or refused an uninterruptible
        call estimated beyond it (``seconds``, ``estimate``, ``budget``), or when X*_k
        has more than ``budget_facets`` facets (``facets``, ``budget_facets``).

    Notes
    -----
    X*_N = X_N; Q_{k+1} = X*_{k+1} ⊖ W_k (6a, corrected); P_k = {z : ∃u ∈ U_k,
    A_k z + B_k u ∈ Q_{k+1}} (6b, no inverse of A_k); X*_k = P_k ∩ X_k (6c).
    P_k is computed by the cheapest exact method for the step's size
    (:func:`selftrig.reachability._step.predecessor_info`): Fourier-Motzkin elimination
    of u from the lifted set for one input with few pairs, otherwise the Minkowski sum
    Q_{k+1} ⊕ (-B_k U_k) from vertex sums and one hull in n_x dimensions, with the
    lifted vertices, adjacency-pruned FM and plain FM as fallbacks; ``stats[k].projection``
    names the one used.

    Certificate (``certify``): every vertex of X*_k must have an input in the tightened
    U_k whose successor lies in the tightened Q_{k+1} with relative slack
    ``>= -margin/4`` (evaluated in floating point at the input found); a failing step is
    recomputed by the other methods, then :class:`CertificationError`. Only this
    direction is checked: a set too large is unsafe, one too small is only conservative.

    Convergence: when X*_k has the same rows as X*_{k+1}, the step data (A, B, U, W, X)
    of k and k+1 are identical and X*_{k+1} passes step k's certificate (with
    ``certify=False``: on the row match alone, to 1e-9 relative), X*_k is the
    *same object* as X*_{k+1}, and every earlier step whose data equal the next step's
    reuses it without work (``stats[k].reused``; exact, since then X*_k = F(X*_{k+1})
    = F(X*_{k+2}) = X*_{k+1}). A horizon of 10^5 steps then costs the steps until
    convergence plus microseconds per step.

    Budgets and memory: ``budget_seconds`` is checked between Fourier-Motzkin blocks,
    before each vertex certificate and between the LPs of a vertex repair; qhull cannot
    be interrupted, so every qhull call of an exact step is sized before it starts, in
    memory (upper-bound theorem, then a raw vertex count;
    :func:`selftrig.sets._projection.guard_hull`) and in time (the same size model times
    :data:`selftrig.sets._projection.QHULL_SECONDS_PER_FACET`, measured, times the
    wall/CPU load factor of the step; :func:`selftrig.sets._projection.guard_time`),
    and refused, with :class:`ProjectionTooLargeError` / :class:`ProjectionBudgetError`
    (``"exact"``) or a switch to inner steps (``"auto"``, logged at WARNING and recorded
    in ``TargetTube.inner_from`` / ``switch_reason``), when it would exceed the memory
    budget or the time left. A refusal never changes an exact set: it only replaces it
    by the inner fallback. The raw qhull vertex counts and halfspace intersections
    (:func:`selftrig.sets._projection.estimate_halfspace_seconds`), cdd's double
    description in the certificate (:func:`selftrig.sets._projection.estimate_cdd_seconds`)
    and the redundancy LP loops (:func:`selftrig.sets._projection.estimate_lp_seconds`,
    also stopped between LPs) are sized the same way. A vertex list no
    backend can prove complete is completed by LP maximisers
    (:func:`selftrig.reachability._exact.repair_vertices`) before the certificate; a list
    that cannot be proven complete is never used (``CertificationError``).

    Direction: with the margin ε the sets are those of the tightened problem, subsets of
    the exact ones; redundancy removal can enlarge a set by at most ``tol.abs (1 +
    |b_i|)`` per row (1e-9), which the margin (1e-8) dominates, and the certificate
    bounds what the controller may lose. Progress: one INFO log line per computed step
    ("X*_k: F facets, s seconds, method"), a WARNING when the facet count grows more
    than x3 for 3 consecutive steps; ``progress`` may be a callable receiving each
    :class:`StepStats`.

    Examples
    --------
    A scalar integrator ``x+ = x + u + w`` with ``|u| <= 1``, ``|w| <= 0.1``, ``|x| <= 5``
    and the target ``|x| <= 1`` after N = 3 steps: each backward step shrinks the target
    by the disturbance (0.1) and grows it by the input (1), so X*_k = [-r_k, r_k] with
    r = 3.7, 2.8, 1.9, 1.

    >>> from selftrig import Polytope, Problem, compute_tube
    >>> box = Polytope.box
    >>> problem = Problem.time_invariant(
    ...     A=[[1.0]], B=[[1.0]], U=box([-1.0], [1.0]), W=box([-0.1], [0.1]),
    ...     X=box([-5.0], [5.0]), terminal=box([-1.0], [1.0]), horizon=3, x0=[2.0])
    >>> tube = compute_tube(problem)
    >>> len(tube.sets), tube.method, tube.is_exact
    (4, 'exact', True)
    >>> [round(float(S.support([1.0])), 3) for S in tube.sets]
    [3.7, 2.8, 1.9, 1.0]
    >>> tube.contains(0, [2.0]), tube.contains(0, [3.8])
    (True, False)
    """
    if not isinstance(problem, Problem):
        raise InvalidInputError(f"`problem` must be a Problem; got {type(problem).__name__}")
    t = resolve(tol)
    eps = resolve_margin(margin)
    _check_options(method, complexity, budget_seconds, budget_facets, inner, progress)
    if inner is not None:
        inner.check(problem.N, problem.nx)
    run = _TubeRun(problem, method=method, complexity=complexity,
                   budget_seconds=budget_seconds, budget_facets=budget_facets, eps=eps, tol=t,
                   cells=inner, progress=progress, certify=certify)
    # one BLAS thread for the whole recursion (restored on return): its products are tall
    # and thin, and per-kernel limits cost a get/set each (measured with one core busy:
    # default threads 1.19x one thread per kernel, 1.06x with this scope; bench_peers --threads)
    with single_blas():
        return run.run()


def _check_options(  # noqa: PLR0917 - compute_tube's keywords, checked in one place
        method: object, complexity: object, budget_seconds: object,
        budget_facets: object, inner: object, progress: object) -> None:
    if method not in ("exact", "inner", "auto"):
        raise InvalidInputError(
            f"`method` must be 'exact', 'inner' or 'auto'; got {method!r}")
    if complexity is not None and (isinstance(complexity, bool) or not isinstance(
            complexity, (int, np.integer)) or complexity < 1):
        raise InvalidInputError(f"`complexity` must be an integer >= 1; got {complexity!r}")
    if budget_seconds is not None and not (isinstance(budget_seconds, (int, float))
                                           and np.isfinite(budget_seconds)
                                           and budget_seconds > 0):
        raise InvalidInputError(
            f"`budget_seconds` must be a positive number of seconds; got {budget_seconds!r}")
    if budget_facets is not None and (isinstance(budget_facets, bool) or not isinstance(
            budget_facets, (int, np.integer)) or budget_facets < 1):
        raise InvalidInputError(
            f"`budget_facets` must be an integer >= 1; got {budget_facets!r}")
    if inner is not None:
        if not isinstance(inner, InnerApproximation):
            raise InvalidInputError(
                f"`inner` must be an InnerApproximation; got {type(inner).__name__}")
        if method != "exact":
            raise InvalidInputError(
                f"`inner` (convex cells of a non-convex safe region) works with "
                f"method='exact' only; got method={method!r}")
    if not (isinstance(progress, bool) or callable(progress)):
        raise InvalidInputError(
            f"`progress` must be a bool or a callable taking a StepStats; got {progress!r}")


def _inner_module() -> Any:
    """Import :mod:`selftrig.reachability.inner_tube` (the inner method), or explain."""
    try:
        from selftrig.reachability import inner_tube
    except ImportError as exc:  # pragma: no cover - the module ships with the package
        raise InvalidInputError(
            "method='inner'/'auto' needs selftrig.reachability.inner_tube, which could not "
            f"be imported ({exc}); use method='exact'") from exc
    return inner_tube


#: consecutive steps with facet growth above _GROWTH_RATIO that trigger the warning
_GROWTH_STEPS = 3
_GROWTH_RATIO = 3.0


#: a failed certificate (for the convergence checks whose vertex check was refused)
_NOT_CERTIFIED = ExactCertificate(k=-1, vertices=0, worst_slack=-np.inf, threshold=0.0,
                                  lp_solves=0, seconds=0.0, method="")


class _BudgetExceededError(Exception):
    """Internal: an exact step of method='auto' is over its budget (reason in args[0])."""


class _TubeRun:
    """The state of one :func:`compute_tube` call (the backward loop, k = N-1..0)."""

    def __init__(self, problem: Problem, *, method: TubeMethod, complexity: int | None,
                 budget_seconds: float | None, budget_facets: int | None, eps: float,
                 tol: Tolerance, cells: InnerApproximation | None,
                 progress: bool | Callable[[StepStats], None], certify: bool) -> None:
        self.p = problem
        self.method = method
        self.complexity = complexity
        self.budget_seconds = budget_seconds
        self.budget_facets = budget_facets
        self.eps = eps
        self.t = tol
        self.cells = cells
        self.callback = progress if callable(progress) else None
        self.bar_on = progress is True
        self.certify = certify
        N = problem.N
        self.sets: list[Polytope] = [Polytope.empty(problem.nx)] * (N + 1)
        self.Qs: list[Polytope] = [Polytope.empty(problem.nx)] * N
        self.stats: list[StepStats] = [StepStats(0, 0, 0.0)] * (N + 1)
        self.certs: list[Any] = [None] * (N + 1)
        self.inner_from: int | None = None  # first (largest) k built by the inner method
        self.switch_reason = ""  # why method='auto' switched to inner sets at inner_from
        self.converged = False  # X*_{k+1} is X*_{k+2} (same object) on a fixed stretch
        self.growth_run = 0
        self.growth_warned = False
        self._mod: Any = None

    # -------------------------------------------------------------------- helpers
    def _inner(self) -> Any:
        if self._mod is None:
            self._mod = _inner_module()
        return self._mod

    def _complexity(self) -> int:
        if self.complexity is not None:
            return int(self.complexity)
        return int(self._inner().default_complexity(self.p.nx))

    def _emit(self, st: StepStats) -> None:
        if not st.reused:
            logger.info("X*_%d: %d facets, %.3f s, %s%s", st.k, st.facets, st.seconds,
                        st.method, f" ({st.projection})" if st.projection else "")
        if self.callback is not None:
            self.callback(st)

    def _growth(self, k: int) -> None:
        """Warn once when the facet count grows geometrically (ratio > 3, 3 steps)."""
        f_new, f_old = self.stats[k].facets, self.stats[k + 1].facets
        if f_old > 0 and f_new > _GROWTH_RATIO * f_old:
            self.growth_run += 1
        else:
            self.growth_run = 0
        if self.growth_run >= _GROWTH_STEPS and not self.growth_warned:
            self.growth_warned = True
            logger.warning(
                "the exact backward sets grow geometrically (facets x%.1f per step for %d "
                "steps, %d at X*_%d): expect the next steps to be slow; consider "
                "method='auto' with budget_facets / budget_seconds (problem file: "
                "[tube] method = \"auto\"; CLI: --tube-method auto)",
                f_new / f_old, _GROWTH_STEPS, f_new, k)

    # -------------------------------------------------------------------- steps
    def terminal(self) -> None:
        N = self.p.N
        t0 = time.perf_counter()
        X_N = self.p.X[N]
        use_inner = self.method == "inner"
        if self.method == "auto" and self.budget_facets is not None:
            S = _minimal_terminal(X_N, N, self.t)
            use_inner = S.n_constraints > self.budget_facets
            if use_inner:
                self.switch_reason = (f"X_{N} has {S.n_constraints} facets > budget_facets "
                                      f"= {self.budget_facets}")
                logger.warning("method='auto': %s; inner sets from X*_%d on",
                               self.switch_reason, N)
        if self.method == "exact" and self.budget_facets is not None:
            S = _minimal_terminal(X_N, N, self.t)
            self._facet_budget(N, S, t0)
        if use_inner:
            # W_{N-1}: the terminal fit must leave room for the disturbance of step N-1
            res = self._inner().inner_terminal(
                X_N, complexity=self._complexity(), margin=self.eps, tol=self.t,
                next_W=self.p.W[N - 1] if N >= 1 else None)
            self.sets[N], self.certs[N] = res.set, res.certificate
            self.inner_from = N
            self.stats[N] = StepStats(N, res.set.n_constraints, time.perf_counter() - t0,
                                      method="inner")
        else:
            self.sets[N] = _minimal_terminal(X_N, N, self.t)
            self.stats[N] = StepStats(N, self.sets[N].n_constraints,
                                      time.perf_counter() - t0)
        self._emit(self.stats[N])

    def _reuse(self, k: int) -> bool:
        """X*_k = X*_{k+1} without work, when the stretch k, k+1 is fixed and converged."""
        if not (self.converged and k + 2 <= self.p.N
                and _exact.same_step_data(self.p, k, k + 1)):
            self.converged = False
            return False
        self.sets[k], self.Qs[k] = self.sets[k + 1], self.Qs[k + 1]
        self.certs[k] = self.certs[k + 1]
        prev = self.stats[k + 1]
        self.stats[k] = StepStats(k, prev.facets, 0.0, method=prev.method, reused=True,
                                  certified_slack=prev.certified_slack)
        return True

    def _exact_step(self, k: int, t0: float) -> None:
        """One exact step, its qhull calls sized against ``budget_seconds`` (if given)."""
        with time_budget(self.budget_seconds, start=t0):
            try:
                self._exact_body(k, t0)
            except ProjectionBudgetError as exc:
                if exc.step is not None:
                    raise  # method='exact': converted (step, spent) by _exact_body already
                raise self._over_budget(k, t0, exc, "") from exc

    def _over_budget(self, k: int, t0: float, exc: ProjectionBudgetError, phase: str
                     ) -> Exception:
        """The error of a step stopped by its time budget: a switch (auto) or typed (exact)."""
        spent = time.perf_counter() - t0
        where = f" during its {phase}" if phase else ""
        est = (f"; estimate {exc.estimate:.3g} s for a call that cannot be interrupted"
               if exc.estimate is not None else "")
        msg = (f"X*_{k} stopped after {spent:.2f} s{where} by budget_seconds = "
               f"{self.budget_seconds:g}{est}: {exc}")
        if self.method == "auto":
            return _BudgetExceededError(msg)
        return ProjectionBudgetError(
            f"{msg}; method='exact' does not fall back: set `[tube] method = \"auto\"` "
            f"(CLI: --tube-method auto) for certified inner sets from this step on, or "
            f"raise budget_seconds", seconds=spent, estimate=exc.estimate,
            remaining=exc.remaining, step=k, budget=self.budget_seconds)

    def _facet_budget(self, k: int, S: Polytope, t0: float) -> None:
        """Stop at an exact X*_k with more than ``budget_facets`` facets (auto: switch)."""
        if self.budget_facets is None or S.n_constraints <= self.budget_facets:
            return
        msg = f"X*_{k} has {S.n_constraints} facets > budget_facets = {self.budget_facets}"
        if self.method == "auto":
            raise _BudgetExceededError(msg)
        raise ProjectionBudgetError(
            f"{msg}; method='exact' does not fall back: set `[tube] method = \"auto\"` "
            f"(CLI: --tube-method auto) for certified inner sets from this step on, or "
            f"raise budget_facets", seconds=time.perf_counter() - t0, step=k,
            budget=self.budget_seconds, facets=S.n_constraints,
            budget_facets=self.budget_facets)

    def _exact_body(self, k: int, t0: float) -> None:
        p, t, eps = self.p, self.t, self.eps
        A, B, U, X = p.A[k], p.B[k], p.U[k], p.X[k]
        Q = _step.robust_target(self.sets[k + 1], p.W[k], k=k, tol=t, margin=eps)
        auto = self.method == "auto"
        # exact and auto alike: the step stops at its deadline (auto switches, exact fails)
        deadline = t0 + self.budget_seconds if self.budget_seconds is not None else None
        if auto:
            self._predict(k, Q)
        Ut = _step.tighten(U, eps)
        try:
            if self.cells is None:
                info = _step.predecessor_info(Q, A, B, U, within=X, tol=t, margin=eps,
                                              deadline=deadline)
                S = info.set
                if S.is_empty():
                    raise EmptySetError(_step.empty_cause(Q, A, B, Ut, X, k=k), step=k)
            else:
                info = _step.predecessor_info(Q, A, B, U, within=None, tol=t, margin=eps,
                                              deadline=deadline)
                if info.set.is_empty():
                    raise EmptySetError(_step.empty_cause(Q, A, B, Ut, X, k=k), step=k)
                S = info.set
        except ProjectionBudgetError as exc:
            raise self._over_budget(k, t0, exc, "projection") from exc
        except ProjectionTooLargeError as exc:
            if auto:
                raise _BudgetExceededError(f"X*_{k}: {exc}") from exc
            raise ProjectionTooLargeError(f"X*_{k}: {exc}; {TOO_LARGE_ADVICE}",
                                          rows=exc.rows, limit=exc.limit,
                                          nbytes=exc.nbytes) from exc
        cell: int | None = None
        if self.cells is not None:
            S, cell = self.cells.select(k, S, X, t)
        self._facet_budget(k, S, t0)
        if auto:
            secs = time.perf_counter() - t0
            if self.budget_seconds is not None and secs > self.budget_seconds:
                raise _BudgetExceededError(f"X*_{k} took {secs:.2f} s > budget_seconds = "
                                      f"{self.budget_seconds}")
        method = info.method
        cert = None
        if self.certify:
            try:
                cert = _exact.certify_set(S, Q, A, B, Ut, X, k=k, margin=eps, tol=t,
                                          lifted_vertices=info.lifted_vertices,
                                          witness=info.witness, method=method,
                                          deadline=deadline)
            except ProjectionBudgetError as exc:
                raise self._over_budget(k, t0, exc, "certificate") from exc
            except ProjectionTooLargeError as exc:
                # the memory guard refused the certificate's vertex check (before it ran)
                if auto:
                    raise _BudgetExceededError(f"X*_{k}: {exc}") from exc
                raise ProjectionTooLargeError(
                    f"X*_{k} ({S.n_constraints} facets, {method}) cannot be certified: "
                    f"{exc}; {TOO_LARGE_ADVICE}", rows=exc.rows, limit=exc.limit,
                    nbytes=exc.nbytes) from exc
            if not cert.ok:
                S, method, cert = self._recompute(k, Q, cert)
                self._facet_budget(k, S, t0)  # another method: another H-form
        if (self.cells is None and k + 1 < p.N and _exact.same_step_data(p, k, k + 1)
                and _exact.same_rows(S, self.sets[k + 1])):
            # X*_k equals X*_{k+1}: keep the *same* object (shared by every earlier step
            # of the stretch) if it passes this step's certificate itself
            prev = self.sets[k + 1]
            try:
                pcert = (_exact.certify_set(prev, Q, A, B, Ut, X, k=k, margin=eps, tol=t,
                                            method=method) if self.certify else None)
            except (ProjectionTooLargeError, ProjectionBudgetError,
                    CertificationError) as exc:
                # no reuse (the fresh set is certified already): only convergence is lost
                logger.info("X*_%d: X*_%d could not be certified for reuse (%s)", k, k + 1,
                            exc)
                pcert = _NOT_CERTIFIED
            if pcert is None or pcert.ok:
                S, cert = prev, pcert
                self.converged = True
                logger.info("X*_%d = X*_%d (%d facets): the backward sets converged on a "
                            "time-invariant stretch; earlier steps of the stretch reuse it",
                            k, k + 1, S.n_constraints)
        self.sets[k], self.Qs[k], self.certs[k] = S, Q, cert
        self.stats[k] = StepStats(
            k, S.n_constraints, time.perf_counter() - t0, cell, method="exact",
            reused=False, projection=method,
            certified_slack=None if cert is None else cert.worst_slack)

    def _recompute(self, k: int, Q: Polytope, cert: ExactCertificate
                   ) -> tuple[Polytope, str, ExactCertificate]:
        """Redo a step whose certificate failed with the other exact methods, or fail loudly.

        Tried in the order of :data:`selftrig.reachability._step.METHODS` without the one
        that failed, ending with plain Fourier-Motzkin; the first certified result wins.
        """
        p, t, eps = self.p, self.t, self.eps
        A, B, U, X = p.A[k], p.B[k], p.U[k], p.X[k]
        Ut = _step.tighten(U, eps)
        within = X if self.cells is None else None
        failed = [cert]
        # "adjacency" is the vertex route's own fallback: a failed one counts for both
        tried = {cert.method} | ({"vertices"} if cert.method == "adjacency" else set())
        for m in _step.METHODS:
            if m in tried:
                continue
            tried.add(m)
            logger.warning("X*_%d (%s) failed its certificate (slack %.3g); recomputing it by "
                           "%s", k, failed[-1].method, failed[-1].worst_slack, m)
            try:
                info = _step.predecessor_info(Q, A, B, U, within=within, tol=t, margin=eps,
                                              prefer=m, exclude=tuple(tried - {m}))
            except ProjectionTooLargeError as exc:
                logger.warning("X*_%d: recomputation by %s is too large (%s)", k, m, exc)
                continue
            except ValueError:
                continue
            S2 = info.set
            if self.cells is not None:
                S2, _ = self.cells.select(k, S2, X, t)
            tried.add(info.method)
            if info.method in ("adjacency", "vertices"):
                tried.add("vertices")
            try:
                c2 = _exact.certify_set(S2, Q, A, B, Ut, X, k=k, margin=eps, tol=t,
                                        lifted_vertices=info.lifted_vertices,
                                        witness=info.witness, method=info.method)
            except ProjectionTooLargeError as exc:
                logger.warning("X*_%d: the certificate of the %s recomputation is too large "
                               "(%s)", k, info.method, exc)
                continue
            if c2.ok:
                return S2, info.method, c2
            failed.append(c2)
        detail = "; ".join(f"{c.method}: {c.worst_slack:.3g}" for c in failed)
        raise CertificationError(
            f"X*_{k} failed its vertex certificate with every exact method that ran "
            f"(worst relative slack {detail}; required >= -{cert.threshold:.3g}): a vertex "
            f"of the computed set has no input in U_{k} reaching Q_{k + 1}, so the set "
            f"would be unsafe; the step is numerically too hard for the exact method (use "
            f"method='inner' or 'auto', or a larger `margin`; problem file: [tube] method = "
            f"\"auto\", CLI: --tube-method auto)", step=k,
            slack=min(c.worst_slack for c in failed))

    def _predict(self, k: int, Q: Polytope) -> None:
        """Switch before an exact step whose cost is predicted far over the budget."""
        if self.budget_facets is not None:
            f1 = self.stats[k + 1].facets
            f2 = self.stats[k + 2].facets if k + 2 <= self.p.N else 0
            ratio = f1 / f2 if f2 > 0 and self.stats[k + 2].method == "exact" else 1.0
            predicted = f1 * max(ratio, 1.0)
            if predicted > 4.0 * self.budget_facets:
                raise _BudgetExceededError(
                    f"X*_{k} is predicted to have about {predicted:.0f} facets (X*_{k + 1}: "
                    f"{f1}, growth x{ratio:.2f}) > budget_facets = {self.budget_facets}")
        if self.budget_seconds is not None and k + 2 < self.p.N:
            s1, s2 = self.stats[k + 1].seconds, self.stats[k + 2].seconds
            # only steps long enough for their ratio to mean something (not the terminal's
            # microseconds); growth capped at x10 per step
            if (s2 > 0.05 and self.stats[k + 2].method == "exact"
                    and not self.stats[k + 2].reused):
                predicted_s = s1 * min(10.0, max(1.0, s1 / s2))
                if predicted_s > 4.0 * self.budget_seconds:
                    raise _BudgetExceededError(
                        f"X*_{k} is predicted to take about {predicted_s:.1f} s (X*_{k + 1}: "
                        f"{s1:.2f} s) > budget_seconds = {self.budget_seconds}")
        del Q

    def _inner_step(self, k: int, t0: float) -> None:
        p, t, eps = self.p, self.t, self.eps
        target = self.sets[k + 1]
        Q = _step.robust_target(target, p.W[k], k=k, tol=t, margin=eps)
        warm = self.certs[k + 1]
        kw: dict[str, Any] = {}
        if warm is not None and type(warm).__name__ == "InnerCertificate":
            kw["warm"] = warm
        if k >= 1:  # Y_k must leave room for the disturbance of step k-1 (time-varying W)
            kw["next_W"] = p.W[k - 1]
        elif p.x0 is not None:  # best effort: keep the user's start inside Y_0 (not a guarantee)
            kw["contain"] = np.asarray(p.x0, dtype=float)[None, :]
        res = self._inner().inner_step(target, p.A[k], p.B[k], p.U[k], p.W[k], p.X[k], k=k,
                                       complexity=self._complexity(), margin=eps, tol=t,
                                       **kw)
        S = res.set
        if (k + 1 < p.N and _exact.same_step_data(p, k, k + 1)
                and _exact.same_rows(S, target)):
            # converged: the same object, if it passes this step's check itself
            Ut = _step.tighten(p.U[k], eps)
            try:
                pc = _exact.certify_set(target, Q, p.A[k], p.B[k], Ut, p.X[k], k=k,
                                        margin=eps, tol=t, method="inner")
            except (ProjectionTooLargeError, CertificationError) as exc:
                # the fresh inner set has its own certificate: only the reuse is lost
                logger.info("Y_%d: Y_%d could not be certified for reuse (%s)", k, k + 1, exc)
                pc = _NOT_CERTIFIED
            if pc.ok:
                S = target
                self.converged = True
        self.sets[k], self.Qs[k], self.certs[k] = S, Q, res.certificate
        self.stats[k] = StepStats(k, S.n_constraints, time.perf_counter() - t0,
                                  method="inner")

    # -------------------------------------------------------------------- loop
    def run(self) -> TargetTube:
        from tqdm import tqdm

        p = self.p
        N = p.N
        self.terminal()
        n_reused = 0
        with tqdm(total=N, disable=not self.bar_on, desc="tube", unit="step") as bar:
            for k in range(N - 1, -1, -1):
                t0 = time.perf_counter()
                if self._reuse(k):
                    n_reused += 1
                    if self.callback is not None:
                        self.callback(self.stats[k])
                    bar.update(1)
                    continue
                if n_reused:
                    logger.info("X*_%d..X*_%d: reused (the same set as X*_%d)", k + n_reused,
                                k + 1, k + n_reused + 1)
                    n_reused = 0
                if self.inner_from is None and self.method != "inner":
                    try:
                        self._exact_step(k, t0)
                    except (_BudgetExceededError, CertificationError) as exc:
                        if self.method != "auto":
                            raise
                        self.inner_from = k
                        self.switch_reason = str(exc.args[0])
                        self.converged = False
                        logger.warning("method='auto': %s; switching to inner sets for "
                                       "X*_%d..X*_0 (target: the exact X*_%d)", exc.args[0],
                                       k, k + 1)
                        self._inner_step(k, time.perf_counter())
                else:
                    if self.inner_from is None:
                        self.inner_from = k
                    self._inner_step(k, t0)
                self._emit(self.stats[k])
                if not self.stats[k].reused and self.stats[k].method == "exact":
                    self._growth(k)
                bar.update(1)
        if n_reused:
            logger.info("X*_%d..X*_0: reused (the same set as X*_%d)", n_reused - 1,
                        n_reused)
        reason = self.switch_reason
        if self.inner_from is not None and not reason:
            reason = f"method={self.method!r}"
        return TargetTube(problem=p, sets=tuple(self.sets), stats=tuple(self.stats),
                          Q=tuple(self.Qs), inner=self.cells, margin=self.eps,
                          method=self.method, certificates=tuple(self.certs),
                          inner_from=self.inner_from, switch_reason=reason)


def check_initial_state(tube: TargetTube, x0: ArrayLike | None = None,
                        tol: Tolerance | None = None) -> float:
    """Check Proposition 3.1 / Algorithm 1 step 1: x0 must lie in X*_0.

    Parameters
    ----------
    tube : TargetTube
        The tube from :func:`compute_tube`; X*_0 = ``tube.sets[0]`` is tested.
    x0 : array_like, optional
        Default: ``tube.problem.x0``.
    tol : Tolerance, optional
        Unused (kept for compatibility): the verdict is exact, ``A x0 <= b`` with no slack,
        so that every certified x0 is one Algorithm 1 can act on (a lenient verdict could
        certify a point just outside X*_0 that the controller's exact check then refuses).

    Returns
    -------
    float
        The margin of x0 in X*_0 (>= 0; see TargetTube.margin).

    Raises
    ------
    InfeasibleProblemError
        ``step=0`` and ``margin`` = the largest constraint violation max_i (a_i'x0 - b_i)
        (> 0; for unit rows a lower bound on the distance of x0 to X*_0).
    """
    if not isinstance(tube, TargetTube):
        raise InvalidInputError(f"`tube` must be a TargetTube; got {type(tube).__name__}")
    if x0 is None:
        if tube.problem.x0 is None:
            raise InvalidInputError("`x0` is required: the problem has no initial state")
        x0 = tube.problem.x0
    x = as_vector(x0, "x0", size=tube.problem.nx)
    violation = float(tube.sets[0].violation(x))
    if violation > 0.0:  # exact: toward safety (see `tol`)
        i = int(np.argmax(tube.sets[0].A @ x - tube.sets[0].b))
        raise InfeasibleProblemError(
            f"x0 = {_step._fmt(x)} is not in X*_0: it violates the constraint "
            f"{_step._fmt(tube.sets[0].A[i])}' x <= {tube.sets[0].b[i]:.6g} by "
            f"{violation:.6g} (largest violation, unit rows), so the target tube is not "
            f"robustly reachable from x0 (Proposition 3.1)", step=0, margin=-violation)
    return -violation
