"""Exact projection (variable elimination) of H-polytopes, used by eq. (6b) / Lemma 4.1.

Two exact methods, both returning the projection of {x : A x <= b} onto the kept
coordinates:

* :func:`fm_eliminate` -- Fourier-Motzkin with redundancy removal after each eliminated
  variable (MPT's ``ifourier``). Works for unbounded sets. The pairwise product of one
  step is built in blocks with cheap exact pruning (bounding-box "strictly inactive" test,
  deduplication), never as one ``p q`` array, and a configurable row limit turns an
  explosion into :class:`ProjectionTooLargeError` instead of a ``MemoryError``.
* :func:`adjacency_eliminate` -- Fourier-Motzkin restricted to *adjacent* pairs (Chernikov's
  rule in its exact, combinatorial form): for a compact full-dimensional polytope in
  irredundant H-form, the facets of the projection along x_j are exactly the facets
  parallel to e_j and the combinations of the adjacent pairs (p, q) with opposite signs of
  x_j (facets sharing a ridge). Adjacency is decided from one vertex enumeration of the
  lifted polytope (qhull) and the incidence of the vertices with the facets; the vertex set
  and its incidences are carried through the successive eliminations (a projected vertex
  lies on a combined row iff it lay on both parents), so eliminating ``n_u`` inputs costs
  one enumeration. No LP per row: the output is already irredundant, except for the few
  pairs whose adjacency is numerically borderline, which get the usual LP test.
* :func:`vertex_eliminate` -- the image of the vertices of the compact lifted set and one
  convex hull in the kept dimensions (issue #14: FM built 3.3M rows for a 2,000-facet
  answer that this route gives in a fraction of a second).

:func:`eliminate_auto` picks one from cheap estimates (:func:`choose_elimination`: number
of eliminated coordinates, FM pairs ``p q``, dimension, compactness) and falls back
vertices -> adjacency -> FM. ``deadline`` arguments stop FM with
:class:`ProjectionBudgetError` (the tube's ``budget_seconds``).

Guards: qhull cannot be interrupted, so every large qhull call of the exact path is sized
before it starts from one size model (points, dimension, estimated facets
:func:`estimate_hull_facets`): in memory (:func:`guard_hull`, :func:`guard_vertex_hull`,
:class:`ProjectionTooLargeError` above :func:`memory_budget`) and, inside a
:func:`time_budget` scope (one per exact tube step), in time (:func:`guard_time`:
:func:`estimate_qhull_seconds` times the scope's :func:`load_factor` against
:func:`remaining_time`, :class:`ProjectionBudgetError` with the estimate).
"""

from __future__ import annotations

import contextlib
import contextvars
import logging
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import HalfspaceIntersection, QhullError

from selftrig.errors import EmptySetError, SelfTrigError, SolverError
from selftrig.optim import LPModel, Status
from selftrig.sets._lp import lp_chebyshev
from selftrig.sets._redundancy import (
    bounding_box,
    dedupe_rows,
    normalise_rows,
    remove_redundant,
    retry_max,
)
from selftrig.tolerance import Tolerance

__all__ = [
    "DEFAULT_MEMORY_BUDGET",
    "DEFAULT_ROW_LIMIT",
    "QHULL_MERGE_FACTOR",
    "QHULL_SECONDS_PER_FACET",
    "ProjectionBudgetError",
    "ProjectionTooLargeError",
    "adjacency_eliminate",
    "check_time",
    "choose_elimination",
    "eliminate_auto",
    "estimate_hull_facets",
    "estimate_qhull_seconds",
    "fm_eliminate",
    "fm_step",
    "guard_allocation",
    "guard_hull",
    "guard_time",
    "guard_vertex_hull",
    "load_factor",
    "memory_budget",
    "remaining_time",
    "set_memory_budget",
    "time_budget",
    "vertex_eliminate",
]

logger = logging.getLogger(__name__)

#: default bound on the rows of one Fourier-Motzkin intermediate system (after pruning);
#: 2e6 rows of a 10-D system are 160 MB, the redundancy LPs on them would take hours
DEFAULT_ROW_LIMIT = 2_000_000
#: float64 elements of one block of the pairwise product (64 MB)
_BLOCK_ELEMENTS = 8_000_000
#: vertices x facets above which the adjacency method declines (incidence bits = /8 bytes)
_MAX_INCIDENCE = 2_000_000_000
#: incidence thresholds on the slack ``b_i - a_i'v`` (relative to ``1 + |b_i|``): "strict"
#: is a few hundred ulps of qhull's vertex accuracy, "loose" is what the LP tests accept
_EPS_STRICT = 1e-9
_EPS_LOOSE = 1e-6
#: singular-value thresholds (relative to the face diameter) for the affine rank of a face
_RANK_SMALL = 1e-9
_RANK_BIG = 1e-6


class ProjectionTooLargeError(SelfTrigError, RuntimeError):
    """A projection would exceed its configured size limit.

    Parameters
    ----------
    message : str
        What exploded.
    rows : int
        The number of rows reached (or about to be built).
    limit : int
        The configured limit.
    nbytes : int, optional
        For a refusal by the memory guard (:func:`guard_allocation`): the estimated
        bytes of the refused array or qhull output.
    """

    def __init__(self, message: str, *, rows: int, limit: int,
                 nbytes: int | None = None) -> None:
        super().__init__(message)
        self.rows = rows
        self.limit = limit
        self.nbytes = nbytes


#: default memory budget (bytes) of one array or one qhull output of the exact path; an
#: estimate above it raises ProjectionTooLargeError *before* the allocation (issue #11:
#: the 6-state scaling system asked for 30.8 GiB in a vertex check)
DEFAULT_MEMORY_BUDGET = 2**30
_MEMORY_BUDGET = [DEFAULT_MEMORY_BUDGET]
#: simplicial facets of qhull's (always triangulated) hull per input point, by dimension;
#: measured on points in general position on a sphere (3,000 points: 2.0, 6.7, 29, 149 in
#: 3-6 D) and on vertex lists of backward sets (6-D, 4,981 vertices: 166 per point);
#: dimensions above 7 extrapolate by x5 per dimension
HULL_FACETS_PER_POINT = {1: 1.0, 2: 1.0, 3: 2.0, 4: 7.0, 5: 30.0, 6: 160.0, 7: 800.0}
#: bytes per stored float of a qhull facet (its equation plus the facet record, vertex
#: set and ridges qhull keeps alongside; measured ~ 100-150 bytes per 6-D facet)
QHULL_BYTES_PER_FACET_COORD = 16 * 8


def memory_budget() -> int:
    """Return the current memory budget (bytes) of the exact path's large allocations.

    Returns
    -------
    int
        The budget used by :func:`guard_allocation` (default
        :data:`DEFAULT_MEMORY_BUDGET` = 1 GiB; change it with :func:`set_memory_budget`).
    """
    return _MEMORY_BUDGET[0]


@contextlib.contextmanager
def set_memory_budget(nbytes: int) -> Iterator[int]:
    """Context manager: use ``nbytes`` as the memory budget inside the block, then restore.

    Parameters
    ----------
    nbytes : int
        The budget in bytes (>= 1); every guarded allocation of the exact path (vertex
        checks, Minkowski hulls, certificates) whose estimate exceeds it raises
        :class:`ProjectionTooLargeError` instead of allocating.

    Yields
    ------
    int
        The previous budget.

    Raises
    ------
    InvalidInputError
        When ``nbytes`` is not a positive integer.

    Notes
    -----
    Process-wide (a module-level setting, not thread-local): meant for tests (a planted
    small budget) and for a process that knows its address-space limit.
    """
    from selftrig.errors import InvalidInputError

    if isinstance(nbytes, bool) or not isinstance(nbytes, (int, np.integer)) or nbytes < 1:
        raise InvalidInputError(f"`nbytes` must be a positive integer; got {nbytes!r}")
    old = _MEMORY_BUDGET[0]
    _MEMORY_BUDGET[0] = int(nbytes)
    try:
        yield old
    finally:
        _MEMORY_BUDGET[0] = old


def _gib(nbytes: float) -> str:
    return f"{nbytes / 2**30:.3g} GiB"


def guard_allocation(rows: int, cols: int, what: str, *, bytes_per_item: int = 8) -> None:
    """Refuse an allocation of ``rows x cols`` items estimated above the memory budget.

    Parameters
    ----------
    rows, cols : int
        The estimated shape (e.g. facets x (dimension + 1) of a hull).
    what : str
        What would be allocated (part of the error message).
    bytes_per_item : int
        Bytes per item (8 for a float64 array; :data:`QHULL_BYTES_PER_FACET_COORD` for
        qhull's output, whose bookkeeping is far larger than the equations).

    Raises
    ------
    ProjectionTooLargeError
        When ``rows * cols * bytes_per_item`` exceeds :func:`memory_budget`; ``rows`` and
        ``nbytes`` carry the estimate, ``limit`` the largest ``rows`` that would fit.

    Notes
    -----
    An a-priori check: nothing is allocated. Cost O(1).
    """
    nbytes = int(rows) * int(cols) * int(bytes_per_item)
    budget = memory_budget()
    if nbytes > budget:
        raise ProjectionTooLargeError(
            f"{what} would need about {int(rows):,} x {int(cols)} items ({_gib(nbytes)}) > "
            f"the memory budget {_gib(budget)}", rows=int(rows),
            limit=budget // max(1, int(cols) * int(bytes_per_item)), nbytes=nbytes)


def estimate_hull_facets(points: int, dim: int) -> int:
    """Estimate the simplicial facets of qhull's hull of ``points`` points in ``dim`` D.

    Parameters
    ----------
    points : int
        Number of input points.
    dim : int
        Their dimension.

    Returns
    -------
    int
        ``points * HULL_FACETS_PER_POINT[dim]`` (x5 per dimension above 7), at least 1.

    Notes
    -----
    An empirical estimate, not a bound (the upper bound theorem allows
    ``O(points^(dim/2))``, far above what backward sets show); it decides before a qhull
    call, which cannot be interrupted, whether its output would fit the memory budget.
    """
    d = max(1, int(dim))
    per = HULL_FACETS_PER_POINT.get(d, HULL_FACETS_PER_POINT[7] * 5.0 ** max(0, d - 7))
    return max(1, int(points * per))


def guard_hull(points: int, dim: int, what: str, *, options: str | None = None) -> int:
    """Refuse a convex hull whose estimated output exceeds the memory or the time budget.

    Parameters
    ----------
    points, dim : int
        Input size of the hull.
    what : str
        What the hull is for (part of the error message).
    options : str, optional
        The ``qhull_options`` of the call (None: SciPy's defaults); wide-merge options
        raise the time estimate (:func:`estimate_qhull_seconds`).

    Returns
    -------
    int
        The estimated number of facets (:func:`estimate_hull_facets`).

    Raises
    ------
    ProjectionTooLargeError
        When ``facets x (dim + 1) x`` :data:`QHULL_BYTES_PER_FACET_COORD` exceeds
        :func:`memory_budget`.
    ProjectionBudgetError
        Inside a :func:`time_budget` scope, when the estimated run time exceeds the time
        left (:func:`guard_time`).
    """
    est = estimate_hull_facets(points, dim)
    desc = f"{what} (a hull of {int(points):,} points in {int(dim)}-D, about {est:,} facets)"
    guard_allocation(est, dim + 1, desc, bytes_per_item=QHULL_BYTES_PER_FACET_COORD)
    if dim >= 2:
        guard_time(estimate_qhull_seconds(points, dim, options=options),
                   desc if options is None else f"{desc} with qhull options {options!r}")
    return est


def max_vertices(m: int, d: int) -> int:
    """McMullen's upper bound on the vertices of a d-polytope with m facets.

    Parameters
    ----------
    m, d : int
        Facets and dimension.

    Returns
    -------
    int
        ``C(m - floor((d+1)/2), m - d) + C(m - floor((d+2)/2), m - d)`` (``m`` for d <= 2).
    """
    from math import comb

    if d <= 2 or m <= d:
        return max(int(m), 1)
    return comb(m - (d + 1) // 2, m - d) + comb(m - (d + 2) // 2, m - d)


def guard_vertex_hull(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance, *,
                      multiplier: int = 1, what: str) -> int | None:
    """Refuse, before it runs, a hull of (a multiple of) the vertices of ``{A x <= b}``.

    Parameters
    ----------
    A, b : ndarray
        A compact H-polytope (unit rows).
    tol : Tolerance
        Tolerances of the raw vertex enumeration.
    multiplier : int
        The hull is of ``multiplier`` points per vertex (``|V(U)|`` for a Minkowski sum
        with ``-B U``; 1 for a vertex-list completeness check).
    what : str
        What the hull is for (part of the error message).

    Returns
    -------
    int or None
        The vertex count found by the raw enumeration, or None when none was needed (the
        upper bound :func:`max_vertices` already fits the memory budget and, inside a
        :func:`time_budget`, the time left) or possible (a thin set: qhull declines; the
        caller proceeds as without the guard).

    Raises
    ------
    ProjectionTooLargeError
        When the estimated hull (:func:`guard_hull`) exceeds the memory budget.
    ProjectionBudgetError
        Inside a :func:`time_budget` scope, when the hull's estimated run time exceeds the
        time left (:func:`guard_time`).

    Notes
    -----
    Two stages, so that small sets pay nothing: the upper bound theorem (no work); when
    it does not fit, one raw qhull halfspace intersection (output-sensitive; no
    completeness check, the count only sizes the estimate) and :func:`guard_hull` on
    ``count x multiplier`` points. The qhull halfspace intersection of the raw count is
    itself output-sensitive (its size is about the vertex count times ``d``), far below
    the hull of the vertices (``HULL_FACETS_PER_POINT[d]`` facets per point); inside a
    time budget it is sized too (:func:`estimate_halfspace_seconds`, refused with
    ProjectionBudgetError). The estimate covers one hull of the vertices (a backend's
    completeness check); cdd's double description, the fallback of a failed qhull
    enumeration, is sized by the tube's certificate (:func:`estimate_cdd_seconds`).
    """
    m, d = A.shape
    ub = max_vertices(m, d)
    need = estimate_hull_facets(ub * multiplier, d) * (d + 1) * QHULL_BYTES_PER_FACET_COORD
    left = remaining_time()
    slow = left is not None and d >= 2 and (
        estimate_qhull_seconds(ub * multiplier, d) * load_factor() > left)
    if need <= memory_budget() and not slow:
        return None
    try:
        V = _vertices_full_dim(A, b, tol)
    except (_DeclineError, EmptySetError):
        return None
    guard_hull(V.shape[0] * multiplier, d, what)
    return int(V.shape[0])


#: advice appended to every ProjectionTooLargeError raised while building a tube; the
#: problem-file key and CLI flag are wired by ``selftrig.scenarios`` / ``selftrig.cli``
TOO_LARGE_ADVICE = (
    "the exact backward set is too large to compute; set `[tube] method = \"auto\"` (with "
    "`budget_facets`, e.g. 2000, and/or `budget_seconds`) in the problem file or pass "
    "`--tube-method auto --budget-facets 2000` on the command line to switch to certified "
    "inner sets from this step on, or `method = \"inner\"` for inner sets throughout")


class ProjectionBudgetError(SelfTrigError, RuntimeError):
    """A projection was stopped because it passed, or would pass, its time or facet budget.

    Parameters
    ----------
    message : str
        What was running (or was refused) and why.
    seconds : float
        The time spent in the budgeted scope (:func:`time_budget`) when it was stopped;
        ``nan`` when no scope was active (a bare ``deadline`` argument).
    estimate : float, optional
        For a refusal *before* an uninterruptible qhull call (:func:`guard_time`): its
        estimated wall-clock seconds; None when a deadline had already passed.
    remaining : float, optional
        The seconds left in the budget when the call was refused (with ``estimate``).
    step : int, optional
        The step k of X*_k (set by :func:`selftrig.reachability.compute_tube`).
    budget : float, optional
        The budget in seconds (``budget_seconds`` of the tube).
    facets : int, optional
        For a facet budget (``budget_facets`` of the tube with ``method="exact"``): the
        facet count of the exact set X*_k that passed it; None for a time budget.
    budget_facets : int, optional
        The facet budget that was passed (with ``facets``).
    """

    def __init__(self, message: str, *, seconds: float, estimate: float | None = None,
                 remaining: float | None = None, step: int | None = None,
                 budget: float | None = None, facets: int | None = None,
                 budget_facets: int | None = None) -> None:
        super().__init__(message)
        self.seconds = seconds
        self.estimate = estimate
        self.remaining = remaining
        self.step = step
        self.budget = budget
        self.facets = facets
        self.budget_facets = budget_facets

    def __reduce__(self) -> tuple[Any, ...]:
        # keyword-only fields: the default exception pickling (args only) would lose them
        # and fail to rebuild (dask / process pools send errors back pickled)
        return (_rebuild_budget_error, (str(self), self.seconds, self.estimate,
                                        self.remaining, self.step, self.budget,
                                        self.facets, self.budget_facets))


def _rebuild_budget_error(  # noqa: PLR0917 - the pickled fields, in order
        message: str, seconds: float, estimate: float | None, remaining: float | None,
        step: int | None, budget: float | None, facets: int | None = None,
        budget_facets: int | None = None) -> ProjectionBudgetError:
    """Unpickle a :class:`ProjectionBudgetError` with its fields."""
    return ProjectionBudgetError(message, seconds=seconds, estimate=estimate,
                                 remaining=remaining, step=step, budget=budget,
                                 facets=facets, budget_facets=budget_facets)


# ---------------------------------------------------------------------- time budget
#: CPU seconds per estimated simplicial facet (:func:`estimate_hull_facets`) of one qhull
#: hull or halfspace intersection. Measured on the project machine (2026-12-18, SciPy's
#: qhull, one thread): 5-22 us per facet on points in general position (3-7 D, 100-20,000
#: points, growing slowly with the output), 20 us on the 6-D vertex list of chain6's
#: X*_9 (194 points), 46 us on that of X*_8 (1,169 points, ``QJ``, 149,306 facets; the
#: estimate said 187,040); 50 us covers every measurement, with the facet estimate's own
#: margin on top
QHULL_SECONDS_PER_FACET = 50e-6
#: extra factor of the retries with qhull's wide-merge option ``Q12`` (after a failure on
#: a degenerate input, where qhull merges facets at length): chain6's X*_8 took 28 s CPU
#: with ``Qx Q12`` (and failed) against 6.9 s joggled (``QJ``); default options on
#: degenerate vertex lists that succeed stay at the base cost (19 us per facet, X*_9)
QHULL_MERGE_FACTOR = 4.0
#: bounds of the load factor (wall-clock / CPU time of this process in the budgeted
#: scope): qhull is single-threaded, so on a shared machine its wall time is its CPU time
#: times the contention (x2.3 measured with 6 jobs on 2 cores)
_LOAD_BOUNDS = (1.0, 4.0)
#: wall-clock seconds of a scope below which its CPU ratio is noise (load factor 1)
_LOAD_MIN_WALL = 0.25


class _TimeBudget:
    """The budgeted scope of :func:`time_budget` (start, deadline and clocks)."""

    __slots__ = ("budget", "clock", "cpu_clock", "deadline", "start", "start_cpu")

    def __init__(self, budget: float, start: float, clock: Callable[[], float],
                 cpu_clock: Callable[[], float]) -> None:
        self.budget = budget
        self.start = start
        self.deadline = start + budget
        self.clock = clock
        self.cpu_clock = cpu_clock
        self.start_cpu = cpu_clock()


_TIME_BUDGET: contextvars.ContextVar[_TimeBudget | None] = contextvars.ContextVar(
    "selftrig_time_budget", default=None)


@contextlib.contextmanager
def time_budget(seconds: float | None, *, start: float | None = None,
                clock: Callable[[], float] = time.perf_counter,
                cpu_clock: Callable[[], float] = time.process_time) -> Iterator[float | None]:
    """Context manager: a wall-clock budget for the uninterruptible qhull calls inside.

    Parameters
    ----------
    seconds : float or None
        The budget in seconds, counted from ``start``; None: no budget (the block runs
        as without this manager, and an enclosing budget is suspended).
    start : float, optional
        ``clock()`` value the budget counts from (default: now), e.g. the start of a
        tube step whose projection already ran.
    clock : callable
        Wall clock (default ``time.perf_counter``; tests pass a fake one).
    cpu_clock : callable
        CPU clock of the process (default ``time.process_time``), for the load factor.

    Yields
    ------
    float or None
        The deadline (``start + seconds`` on ``clock``), None without a budget.

    Notes
    -----
    Inside the block every guarded qhull call of the exact path (:func:`guard_hull`,
    :func:`guard_vertex_hull`, which every hull of the tube's exact steps passes first)
    is estimated before it runs (:func:`guard_time`) and refused with
    :class:`ProjectionBudgetError` when the estimate exceeds the time left, because qhull
    cannot be interrupted once it runs. Context-local (a :class:`contextvars.ContextVar`):
    threads and nested scopes do not see each other's budget.
    """
    if seconds is None:
        token = _TIME_BUDGET.set(None)
        try:
            yield None
        finally:
            _TIME_BUDGET.reset(token)
        return
    scope = _TimeBudget(float(seconds), clock() if start is None else float(start), clock,
                        cpu_clock)
    token = _TIME_BUDGET.set(scope)
    try:
        yield scope.deadline
    finally:
        _TIME_BUDGET.reset(token)


def remaining_time() -> float | None:
    """Return the seconds left in the active :func:`time_budget` (None without one).

    Returns
    -------
    float or None
        ``deadline - clock()`` (negative once the deadline has passed).
    """
    scope = _TIME_BUDGET.get()
    return None if scope is None else scope.deadline - scope.clock()


def load_factor() -> float:
    """Return the wall-clock / CPU ratio of this process in the active budget scope.

    Returns
    -------
    float
        ``(clock() - start) / (cpu_clock() - start_cpu)`` clipped to [1, 4]; 1 without a
        scope or in its first 0.25 s (too short to measure). It converts a qhull call's
        CPU estimate into wall-clock seconds on a shared machine (one thread: its wall
        time is its CPU time times the contention). Several busy threads of this process
        (BLAS, HiGHS) make the ratio < 1, clipped to 1: never below the CPU estimate.
    """
    scope = _TIME_BUDGET.get()
    if scope is None:
        return 1.0
    wall = scope.clock() - scope.start
    cpu = scope.cpu_clock() - scope.start_cpu
    if wall < _LOAD_MIN_WALL or cpu <= 0.0:
        return 1.0
    lo, hi = _LOAD_BOUNDS
    return float(min(hi, max(lo, wall / cpu)))


def check_time(what: str) -> None:
    """Raise :class:`ProjectionBudgetError` when the active :func:`time_budget` has run out.

    Parameters
    ----------
    what : str
        What is running (part of the error message).

    Raises
    ------
    ProjectionBudgetError
        When :func:`remaining_time` is negative (``seconds`` = the time spent, ``budget``
        = the scope's budget); nothing without a scope.

    Notes
    -----
    For loops of short uninterruptible calls (one LP each) anywhere in the exact path:
    the scope is context-local, so no ``deadline`` argument has to be threaded through.
    Cost: one clock read.
    """
    scope = _TIME_BUDGET.get()
    if scope is None:
        return
    now = scope.clock()
    if now > scope.deadline:
        raise ProjectionBudgetError(
            f"{what} passed its time budget ({scope.budget:g} s, {now - scope.start:.3g} s "
            f"spent)", seconds=now - scope.start, budget=scope.budget)


def _merging(options: str | None) -> bool:
    """Whether the qhull options allow wide merges (``Q12``: the slow retries)."""
    return options is not None and "Q12" in options.split()


def estimate_qhull_seconds(points: int, dim: int, *, options: str | None = None) -> float:
    """Estimate the CPU seconds of one qhull hull of ``points`` points in ``dim`` D.

    Parameters
    ----------
    points : int
        Input points (for a halfspace intersection: its halfspaces, the dual hull's points).
    dim : int
        Their dimension.
    options : str, optional
        The ``qhull_options`` of the call (None: SciPy's defaults).

    Returns
    -------
    float
        ``estimate_hull_facets(points, dim) * QHULL_SECONDS_PER_FACET``, times
        :data:`QHULL_MERGE_FACTOR` when the options allow wide merges (``Q12``).

    Notes
    -----
    The same size model as the memory guard (:func:`guard_hull`): qhull's work is about
    its (triangulated) output. An empirical, deliberately pessimistic estimate (see
    :data:`QHULL_SECONDS_PER_FACET` for the measurements), not a bound: an
    overestimate costs exactness (the tube switches to inner sets, or ``exact``
    fails), an underestimate lets one call overrun the budget.
    """
    sec = estimate_hull_facets(points, dim) * QHULL_SECONDS_PER_FACET
    if _merging(options):
        sec *= QHULL_MERGE_FACTOR
    return float(sec)


def guard_time(cpu_seconds: float, what: str, *,
               why: str = "qhull cannot be interrupted, so it was not started") -> None:
    """Refuse an uninterruptible call whose estimate exceeds the time left in the budget.

    Parameters
    ----------
    cpu_seconds : float
        The call's estimated CPU seconds (:func:`estimate_qhull_seconds`).
    what : str
        What the call is for (part of the error message).
    why : str
        The end of the message: why the call was refused rather than started.

    Raises
    ------
    ProjectionBudgetError
        Inside a :func:`time_budget` scope, when ``cpu_seconds *`` :func:`load_factor`
        exceeds :func:`remaining_time`; ``estimate`` (wall-clock seconds), ``remaining``,
        ``seconds`` (spent so far) and ``budget`` carry the numbers. Nothing without a
        scope.

    Notes
    -----
    An a-priori check (cost O(1)): nothing runs. Direction: a refusal only ever replaces
    an exact set by the caller's fallback (inner sets for ``method="auto"``), never
    makes an exact set less exact.
    """
    scope = _TIME_BUDGET.get()
    if scope is None:
        return
    now = scope.clock()
    left = scope.deadline - now
    load = load_factor()
    est = float(cpu_seconds) * load
    if est > left:
        spent = now - scope.start
        raise ProjectionBudgetError(
            f"{what} is estimated at {est:.3g} s ({cpu_seconds:.3g} s CPU x load "
            f"{load:.2f}) > the {max(left, 0.0):.3g} s left of the time budget "
            f"({scope.budget:g} s, {spent:.3g} s spent); {why}", seconds=spent, estimate=est,
            remaining=left, budget=scope.budget)


#: CPU seconds of one support or redundancy LP per row of the set (HiGHS, warm model):
#: measured 1.35 ms (162 rows, 6-D), 1.9 ms (356 rows, 4-D), 5.1 ms (1,000 rows, 6-D),
#: 2.7 ms (1,183 rows, 4-D, the 4x1x10 tube's redundancy LPs) on the project machine
LP_SECONDS_PER_ROW = 5e-6
#: the least CPU seconds of one such LP
LP_SECONDS_MIN = 1.5e-3
#: CPU seconds of cdd's floating-point double description per (vertex x row) of its
#: output: 0.54-1.0 us measured on the 4-D sets of the 4x1x10 tube (58-829 rows, 122-1,532
#: vertices); x5 for the intermediate lists, which grow with the dimension
CDD_SECONDS_PER_VERTEX_ROW = 5e-6


def estimate_halfspace_seconds(m: int, d: int, *, options: str | None = None) -> float:
    """Estimate the CPU seconds of one qhull halfspace intersection of m halfspaces in d-D.

    Parameters
    ----------
    m : int
        Halfspaces (rows).
    d : int
        Dimension.
    options : str, optional
        The ``qhull_options`` of the call (``"QJ"`` costs the base; ``Q12`` the merge factor).

    Returns
    -------
    float
        :func:`estimate_qhull_seconds` of ``m`` points in ``d``-D: qhull intersects
        halfspaces as the convex hull of their ``m`` dual points, whose facets are the
        (simplicial, with repeats) vertices of the set.

    Notes
    -----
    The same per-facet cost and size model as the hulls (:data:`QHULL_SECONDS_PER_FACET`,
    :func:`estimate_hull_facets`); on the 4x1x10 tube's X*_4 (1,183 rows, 3,165 vertices)
    the model says 8,281 facets, 0.41 s, for a call of 0.2 s.
    """
    return estimate_qhull_seconds(m, d, options=options)


def estimate_cdd_seconds(m: int, vertices: int) -> float:
    """Estimate the CPU seconds of cdd's double description of a set of m rows.

    Parameters
    ----------
    m : int
        Rows of the H-representation.
    vertices : int
        Vertices expected (a raw count, or a backend's list that failed its check).

    Returns
    -------
    float
        ``CDD_SECONDS_PER_VERTEX_ROW * vertices * m`` (each row added updates every
        vertex of the current list; the final list stands for the intermediate ones).

    Notes
    -----
    Empirical and pessimistic (see :data:`CDD_SECONDS_PER_VERTEX_ROW`), not a bound: the
    intermediate lists of a double description can exceed the final one.
    """
    return float(CDD_SECONDS_PER_VERTEX_ROW * max(1, int(vertices)) * max(1, int(m)))


def estimate_lp_seconds(count: int, m: int) -> float:
    """Estimate the CPU seconds of ``count`` warm-started LPs over a set of m rows.

    Parameters
    ----------
    count : int
        LPs to solve.
    m : int
        Rows of each LP.

    Returns
    -------
    float
        ``count * max(LP_SECONDS_MIN, LP_SECONDS_PER_ROW * m)``.
    """
    return float(max(0, int(count)) * max(LP_SECONDS_MIN, LP_SECONDS_PER_ROW * m))


def _elapsed() -> float:
    """Seconds spent in the active :func:`time_budget` scope (nan without one)."""
    scope = _TIME_BUDGET.get()
    return float("nan") if scope is None else scope.clock() - scope.start


def _check_deadline(deadline: float | None, what: str) -> None:
    if deadline is not None and time.perf_counter() > deadline:
        raise ProjectionBudgetError(f"{what} passed its time budget", seconds=_elapsed())


class _DeclineError(Exception):
    """Internal: the adjacency method cannot handle this input (caller falls back to FM)."""


def _split(A: NDArray[np.float64], j: int, tol: Tolerance
           ) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]]:
    col = A[:, j]
    return (np.flatnonzero(col > tol.zero), np.flatnonzero(col < -tol.zero),
            np.flatnonzero(np.abs(col) <= tol.zero))


def _combine(A: NDArray[np.float64], b: NDArray[np.float64], j: int,
             P: NDArray[np.intp], N: NDArray[np.intp]
             ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Rows ``a_p / a_pj + a_q / |a_qj|`` for the index pairs (P[k], N[k]), column j removed."""
    cp = A[P, j][:, None]
    cn = -A[N, j][:, None]
    Ac = A[P] / cp + A[N] / cn
    bc = b[P] / cp[:, 0] + b[N] / cn[:, 0]
    return np.delete(Ac, j, axis=1), bc


def _box_inactive(A: NDArray[np.float64], b: NDArray[np.float64],
                  lower: NDArray[np.float64], upper: NDArray[np.float64],
                  tol: Tolerance) -> NDArray[np.bool_]:
    """Mask of rows strictly inactive on the box (hence redundant for any subset of it)."""
    with np.errstate(invalid="ignore"):
        h = np.where(A > 0, A * upper, A * lower)
    h = np.where(A == 0, 0.0, h).sum(axis=1)
    return np.asarray(b >= h + tol.abs * (1.0 + np.abs(b)))


def fm_step(A: NDArray[np.float64], b: NDArray[np.float64], j: int, tol: Tolerance, *,
            box: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
            row_limit: int = DEFAULT_ROW_LIMIT, deadline: float | None = None
            ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """One Fourier-Motzkin step eliminating x_j, built in blocks with exact pruning.

    Parameters
    ----------
    A, b : the system (unit rows)
    j : the eliminated coordinate
    box : (lower, upper) of the *kept* coordinates, optional
        A box containing the projection (e.g. the bounding box of the lifted set without
        coordinate j). Combined rows strictly inactive on it are dropped.
    row_limit : int
        Largest number of surviving rows; above it :class:`ProjectionTooLargeError`.
    deadline : float, optional
        ``time.perf_counter()`` value after which :class:`ProjectionBudgetError` is raised
        (checked between blocks).

    Returns
    -------
    (A', b') : the projected system (normalised, deduplicated, not minimal).

    Notes
    -----
    Exact: FM (positive and negative rows combined pairwise) is the exact projection, and the
    only rows dropped are duplicates (the tighter copy kept) and rows that are strictly
    inactive on a box containing the projection, which are redundant even several at once.
    Memory: blocks of at most ``_BLOCK_ELEMENTS`` floats; peak about the surviving rows.
    """
    P, N, Z = _split(A, j, tol)
    n = A.shape[1]
    keep_A = [np.delete(A[Z], j, axis=1)]
    keep_b = [b[Z]]
    total = Z.size
    if P.size and N.size:
        per_block = max(1, _BLOCK_ELEMENTS // max(1, N.size * n))
        for s in range(0, P.size, per_block):
            _check_deadline(deadline, f"Fourier-Motzkin elimination of x_{j}")
            Pb = P[s:s + per_block]
            pi = np.repeat(Pb, N.size)
            ni = np.tile(N, Pb.size)
            Ac, bc = _combine(A, b, j, pi, ni)
            Ac, bc, empty = normalise_rows(Ac, bc, tol)
            if empty:
                # 0 <= negative: the projection (hence the set) is empty
                return np.zeros((1, n - 1)), np.array([-1.0])
            if box is not None and Ac.shape[0]:
                live = ~_box_inactive(Ac, bc, box[0], box[1], tol)
                Ac, bc = Ac[live], bc[live]
            Ac, bc = dedupe_rows(Ac, bc, tol)
            total += Ac.shape[0]
            if total > row_limit:
                raise ProjectionTooLargeError(
                    f"Fourier-Motzkin elimination of x_{j} exceeds the row limit: "
                    f"{total} rows after pruning (p = {P.size} positive x q = {N.size} "
                    f"negative rows), limit {row_limit}; use method='adjacency' or raise "
                    f"`row_limit`", rows=total, limit=row_limit)
            keep_A.append(Ac)
            keep_b.append(bc)
    A_out = np.vstack(keep_A)
    b_out = np.concatenate(keep_b)
    A_out[np.abs(A_out) <= tol.zero * 1e-2] = 0.0
    A_out, b_out, empty = normalise_rows(A_out, b_out, tol)
    if empty:
        return np.zeros((1, n - 1)), np.array([-1.0])
    return dedupe_rows(A_out, b_out, tol)


def fm_eliminate(A: NDArray[np.float64], b: NDArray[np.float64], drop: Sequence[int],
                 tol: Tolerance, *, row_limit: int = DEFAULT_ROW_LIMIT,
                 bounded: bool = False, deadline: float | None = None
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Eliminate the coordinates ``drop`` by Fourier-Motzkin + redundancy removal per step.

    Returns the minimal H-form of the projection, or ``None`` if it is empty. For bounded
    sets the bounding box (2n LPs) of the input prunes every intermediate product.
    Exact (see :func:`fm_step`); redundancy removal drops a row only if it is implied up
    to ``tol.abs (1 + |b_i|)``.
    """
    box = bounding_box(A, b) if bounded else None
    if bounded and box is None:
        return None
    cols = list(range(A.shape[1]))
    for j in sorted(drop, reverse=True):
        sub = None
        if box is not None:
            kept_cols = [c for c in range(len(cols)) if c != j]
            sub = (box[0][kept_cols], box[1][kept_cols])
        A, b = fm_step(A, b, j, tol, box=sub, row_limit=row_limit, deadline=deadline)
        if box is not None:
            kc = [c for c in range(len(cols)) if c != j]
            box = (box[0][kc], box[1][kc])
        del cols[j]
        _check_deadline(deadline, "Fourier-Motzkin redundancy removal")
        red = remove_redundant(A, b, tol)
        if red is None:
            return None
        A, b = red
    return A, b


# ---------------------------------------------------------------------------- adjacency
def _vertices_full_dim(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                       ) -> NDArray[np.float64]:
    """All vertices (with repeats for degenerate ones) of a compact, thick {A x <= b}.

    Raises :class:`_DeclineError` for unbounded or thin sets and qhull failures, and
    inside a :func:`time_budget` :class:`ProjectionBudgetError` before the intersection
    when :func:`estimate_halfspace_seconds` exceeds the time left.
    """
    center, radius = lp_chebyshev(A, b)
    if not (np.isfinite(radius) and radius > 1e-7 * (1.0 + float(np.abs(center).max()))):
        raise _DeclineError("set is unbounded or thin")
    m, d = A.shape
    # qhull cannot be interrupted: sized in time before it starts (inside a time budget)
    guard_time(estimate_halfspace_seconds(m, d),
               f"a raw halfspace intersection of {m:,} rows in {d}-D")
    try:
        hs = HalfspaceIntersection(np.hstack([A, -b[:, None]]), center)
    except (QhullError, ValueError) as exc:
        raise _DeclineError(f"qhull failed: {exc}") from exc
    V = np.asarray(hs.intersections, dtype=np.float64)
    if V.size == 0 or not np.all(np.isfinite(V)):
        raise _DeclineError("qhull returned no finite vertex")
    scale = 1.0 + np.abs(b)
    viol = float(((V @ A.T - b) / scale).max())
    if viol > _EPS_LOOSE:
        raise _DeclineError(f"qhull vertices violate the H-form by {viol:.3g}")
    key = np.round(V * 1e10)
    _, idx = np.unique(key, axis=0, return_index=True)
    return V[np.sort(idx)]


def _incidence(A: NDArray[np.float64], b: NDArray[np.float64], V: NDArray[np.float64],
               eps: float) -> NDArray[np.uint64]:
    """Packed bit matrix (m, ceil(k/64)): vertex v lies on facet i within eps (1 + |b_i|)."""
    m = A.shape[0]
    k = V.shape[0]
    words = (k + 63) // 64
    out = np.zeros((m, words * 8), dtype=np.uint8)
    step = max(1, 4_000_000 // max(1, m))
    thr = eps * (1.0 + np.abs(b))
    for s in range(0, k, step):
        S = b[:, None] - A @ V[s:s + step].T
        bits = np.packbits(thr[:, None] >= S, axis=1, bitorder="little")
        out[:, s // 8:s // 8 + bits.shape[1]] |= bits
    return out.view(np.uint64)


def _affine_rank(points: NDArray[np.float64], rel: float) -> int:
    if points.shape[0] <= 1:
        return 0
    X = points[1:] - points[0]
    s = np.linalg.svd(X, compute_uv=False)
    scale = max(float(s[0]) if s.size else 0.0, 1e-300)
    return int(np.sum(s > rel * scale))


def _bits_to_index(row: NDArray[np.uint64], k: int) -> NDArray[np.intp]:
    bits = np.unpackbits(row.view(np.uint8), bitorder="little")[:k]
    return np.flatnonzero(bits)


def adjacency_eliminate(A: NDArray[np.float64], b: NDArray[np.float64],
                        drop: Sequence[int], tol: Tolerance
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Exact projection of a compact full-dimensional polytope by adjacency-pruned FM.

    Parameters
    ----------
    A, b : an irredundant H-form (unit rows) of a compact set with non-empty interior
    drop : coordinates to eliminate

    Returns
    -------
    The minimal H-form of the projection, or ``None`` when the adjacency method declines
    (thin, unbounded, qhull failure, too many vertices): the caller then uses FM.

    Notes
    -----
    Theory (exact arithmetic): with an irredundant H-form of a full-dimensional polytope L
    and a generating point set V (all vertices, possibly more points), the face
    F_p ∩ F_q is a ridge iff the points of V on both facets have affine rank d - 2; the
    projection along x_j has exactly the facets parallel to e_j and one facet per ridge
    whose two facets have opposite signs in x_j (so the output is irredundant), and the
    projected points generate the projection, with incidences ``I(p, q) = I(p) ∩ I(q)``.

    Floating point, direction toward safety: a pair is dropped only if the points that are
    on both facets *loosely* (slack <= 1e-6 (1 + |b|)) have affine rank < d - 2 even with
    a tiny singular-value threshold, so an incidence rounding error can only keep a pair.
    Pairs whose verdict depends on the thresholds (rank >= d - 2 loosely but < d - 2 with
    strict incidences 1e-9 and threshold 1e-6) are kept and then tested by the exact LP
    redundancy test (one LP each on one :class:`LPModel`). Cost: one qhull halfspace
    intersection in dimension d, ``m k / 64`` words of incidence bits (k vertices), and one
    small SVD per candidate pair with >= d - 1 common vertices.
    """
    m, d = A.shape
    try:
        V = _vertices_full_dim(A, b, tol)
    except _DeclineError as exc:
        logger.debug("adjacency projection declined: %s", exc)
        return None
    k = V.shape[0]
    if k * m > _MAX_INCIDENCE:
        logger.debug("adjacency projection declined: %d vertices x %d facets", k, m)
        return None
    loose = _incidence(A, b, V, _EPS_LOOSE)
    strict = _incidence(A, b, V, _EPS_STRICT)
    # sanity: every facet of an irredundant H-form of a d-polytope has >= d vertices
    if np.any(np.bitwise_count(strict).sum(axis=1) < d):
        logger.debug("adjacency projection declined: a facet has < d strict vertices")
        return None
    uncertain_mask = np.zeros(m, dtype=bool)
    for j in sorted(drop, reverse=True):
        P, N, Z = _split(A, j, tol)
        dd = A.shape[1]  # current dimension
        pairs_p: list[NDArray[np.intp]] = []
        pairs_n: list[NDArray[np.intp]] = []
        unsure: list[NDArray[np.bool_]] = []
        if P.size and N.size:
            for p in P:
                C = loose[p] & loose[N]
                cnt = np.bitwise_count(C).sum(axis=1)
                cand = np.flatnonzero(cnt >= dd - 1)
                if cand.size == 0:
                    continue
                Cs = strict[p] & strict[N[cand]]
                kp, ku = [], []
                for ci, qi in enumerate(cand):
                    idx = _bits_to_index(C[qi], k)
                    pts = V[idx]
                    if _affine_rank(pts, _RANK_SMALL) < dd - 2:
                        continue  # certainly not a ridge: even loose incidences are too few
                    idx_s = _bits_to_index(Cs[ci], k)
                    sure = idx_s.size >= dd - 1 and _affine_rank(V[idx_s], _RANK_BIG) >= dd - 2
                    kp.append(int(qi))
                    ku.append(not sure)
                if kp:
                    pairs_p.append(np.full(len(kp), p, dtype=np.intp))
                    pairs_n.append(N[np.array(kp, dtype=np.intp)])
                    unsure.append(np.array(ku, dtype=bool))
        if pairs_p:
            pi = np.concatenate(pairs_p)
            ni = np.concatenate(pairs_n)
            un = np.concatenate(unsure)
        else:
            pi = ni = np.zeros(0, dtype=np.intp)
            un = np.zeros(0, dtype=bool)
        Ac, bc = _combine(A, b, j, pi, ni)
        A_new = np.vstack([np.delete(A[Z], j, axis=1), Ac])
        b_new = np.concatenate([b[Z], bc])
        loose = np.vstack([loose[Z], loose[pi] & loose[ni]])
        strict = np.vstack([strict[Z], strict[pi] & strict[ni]])
        uncertain_mask = np.concatenate(
            [uncertain_mask[Z], uncertain_mask[pi] | uncertain_mask[ni] | un])
        norms = np.linalg.norm(A_new, axis=1)
        if np.any(norms <= tol.zero):
            # a combined row 0 <= beta: only possible for degenerate input; let FM decide
            logger.debug("adjacency projection declined: zero combined row")
            return None
        A, b = A_new / norms[:, None], b_new / norms
        V = np.delete(V, j, axis=1)
    uncertain_rows = list(np.flatnonzero(uncertain_mask))
    # numerical duplicates (same facet reached twice): keep the tighter copy
    key_A, key_b = A, b
    A, b = dedupe_rows(key_A, key_b, tol)
    if uncertain_rows:
        keep = _lp_redundant_subset(A, b, _match_rows(A, key_A[uncertain_rows]), tol)
        if keep is None:
            return None
        A, b = A[keep], b[keep]
    return A, b


def _match_rows(A: NDArray[np.float64], rows: NDArray[np.float64]) -> NDArray[np.intp]:
    """Indices into A of rows equal to the given ones (on the dedupe grid); missing skipped."""
    if rows.shape[0] == 0:
        return np.zeros(0, dtype=np.intp)
    key = {tuple(r): i for i, r in enumerate(np.round(A * 1e12).astype(np.int64))}
    out = [key.get(tuple(r)) for r in np.round(rows * 1e12).astype(np.int64)]
    return np.array(sorted({i for i in out if i is not None}), dtype=np.intp)


def _lp_redundant_subset(A: NDArray[np.float64], b: NDArray[np.float64],
                         test: NDArray[np.intp], tol: Tolerance) -> NDArray[np.bool_] | None:
    """Keep-mask after testing only the rows ``test`` for redundancy (one LP each, one model).

    Same criterion as :func:`remove_redundant`: row i is dropped if ``max a_i'x`` over the
    other kept rows is ``<= b_i + tol.abs (1 + |b_i|)``. Returns ``None`` if infeasible.
    """
    kept = np.ones(A.shape[0], dtype=bool)
    if test.size == 0:
        return kept
    model = LPModel(A, b)
    rhs = b.copy()
    for i in test:
        rhs[i] = b[i] + 1.0 + abs(b[i])
        model.set_rhs(rhs)
        res = model.maximize(A[i])
        if res.status is Status.OPTIMAL and res.fun <= b[i] + tol.abs * (1.0 + abs(b[i])):
            kept[i] = False
            rhs[i] = 1e30
            continue
        if res.status is Status.INFEASIBLE:
            return None
        if res.status not in (Status.OPTIMAL, Status.UNBOUNDED):
            # numerical failure: re-solve cold / other backend, keep the row if unproven
            st2, val = retry_max(A[i], A, rhs)
            model = LPModel(A, b)
            if st2 is Status.OPTIMAL and val <= b[i] + tol.abs * (1.0 + abs(b[i])):
                kept[i] = False
                rhs[i] = 1e30
                continue
        rhs[i] = b[i]
    return kept


# ----------------------------------------------------------------------- vertex route
#: vertices of the lifted polytope above which the vertex route declines (memory of the
#: qhull output and of the projected hull; 2e6 x 10 floats = 160 MB)
MAX_LIFTED_VERTICES = 2_000_000
#: largest lifted dimension for the vertex route (qhull's halfspace intersection is a
#: convex hull in that dimension; beyond ~9 its output and run time explode)
VERTEX_MAX_DIM = 9
#: largest kept dimension for the hull of the projected vertices
VERTEX_MAX_KEPT_DIM = 7
#: one Fourier-Motzkin step is chosen when it creates at most this many combined rows
FM_PAIR_BUDGET = 20_000


def vertex_eliminate(A: NDArray[np.float64], b: NDArray[np.float64], drop: Sequence[int],
                     tol: Tolerance, *, max_vertices: int = MAX_LIFTED_VERTICES
                     ) -> tuple[tuple[NDArray[np.float64], NDArray[np.float64]] | None,
                                NDArray[np.float64]] | None:
    """Exact projection of a compact full-dimensional polytope through its vertices.

    Parameters
    ----------
    A, b : unit rows (redundant rows allowed) of a compact set with non-empty interior
    drop : coordinates to eliminate
    max_vertices : decline above this many lifted vertices

    Returns
    -------
    ``((A', b'), V)``: the minimal H-form of the projection and the lifted vertices it was
    built from (``V[:, keep]`` generate it; the dropped coordinates of a row of ``V`` are
    a witness, e.g. the input u of a vertex of P_k); ``(None, V)`` when the projection is
    empty (never for a non-empty input); ``None`` when the route declines (thin,
    unbounded, qhull failure, too many vertices): the caller then uses another method.

    Raises
    ------
    ProjectionTooLargeError
        When the hull of the projected vertices is estimated above the memory budget
        (:func:`guard_hull`), before it runs.
    ProjectionBudgetError
        When that hull is estimated beyond the time left of an active
        :func:`time_budget`, before it runs.

    Notes
    -----
    Theory: the projection of conv(V) is conv(V[:, keep]), so one halfspace intersection
    in dimension d (qhull, output-sensitive: about the number of lifted vertices) and one
    convex hull in the kept dimension replace the pairwise products of Fourier-Motzkin,
    whose intermediate systems can be orders of magnitude larger than the answer (issue
    #14: 3.3M rows for a 2,000-facet set). Floating point: each vertex is the solution
    of d of the facet equations (error ~1e-13) and is verified against the H-form
    (violation <= 1e-6 (1 + |b|), else the route declines); a missed vertex can only make
    the result smaller (toward safety); hull offsets are qhull's (maxoutside ~1e-13).
    The tube margin (1e-8) dominates these errors and the tube's vertex certificate
    (:mod:`selftrig.reachability._exact`) checks the result independently. Cost: one
    Chebyshev LP, one qhull call in d and one in ``d - len(drop)`` dimensions, then the
    redundancy removal of the hull facets (duplicates of a triangulated facet).
    """
    d = A.shape[1]
    dropset = {int(j) for j in drop}
    keep = [j for j in range(d) if j not in dropset]
    if d > VERTEX_MAX_DIM or len(keep) > VERTEX_MAX_KEPT_DIM or len(keep) < 1:
        return None
    try:
        V = _vertices_full_dim(A, b, tol)
    except EmptySetError:
        return None, np.zeros((0, d))
    except _DeclineError as exc:
        logger.debug("vertex projection declined: %s", exc)
        return None
    if V.shape[0] > max_vertices:
        logger.debug("vertex projection declined: %d lifted vertices", V.shape[0])
        return None
    if len(keep) >= 2:
        guard_hull(V.shape[0], len(keep), "the hull of the projected lifted vertices")
    from selftrig.sets._hv import hrep_of_points  # _hv imports _redundancy, not this

    Vp = V[:, keep]
    try:
        Ah, bh, _ = hrep_of_points(Vp, tol)
    except SolverError as exc:
        logger.debug("vertex projection declined: %s", exc)
        return None
    return remove_redundant(Ah, bh, tol), V


def choose_elimination(m: int, d: int, n_drop: int, pairs: int, bounded: bool) -> str:
    """Pick the elimination for one projection from cheap estimates.

    Parameters
    ----------
    m, d : rows and dimension of the (minimal) lifted system
    n_drop : number of eliminated coordinates
    pairs : ``p q`` of the first Fourier-Motzkin step (rows it would create)
    bounded : whether the lifted set is compact

    Returns
    -------
    ``"fourier-motzkin"`` or ``"vertices"``.

    Notes
    -----
    FM is exact and cheap when it eliminates one coordinate with few pairs (the
    p q rows, then one LP per row). Each further coordinate multiplies the rows again
    (the reproducer of issue #14: 3.3M rows at the second elimination), so two or more
    eliminations, or one with more than :data:`FM_PAIR_BUDGET` pairs, go through the
    vertices when the set is compact and the dimensions are ones qhull handles.
    """
    vertex_ok = bounded and d <= VERTEX_MAX_DIM and d - n_drop <= VERTEX_MAX_KEPT_DIM
    if not vertex_ok:
        return "fourier-motzkin"
    if n_drop == 1 and pairs <= FM_PAIR_BUDGET:
        return "fourier-motzkin"
    if d <= 3 and m <= 40:
        return "fourier-motzkin"  # tiny: FM's few LPs are cheaper than two qhull calls
    return "vertices"


def eliminate_auto(A: NDArray[np.float64], b: NDArray[np.float64], drop: Sequence[int],
                   tol: Tolerance, *, bounded: bool, row_limit: int = DEFAULT_ROW_LIMIT,
                   deadline: float | None = None, prefer: str | None = None
                   ) -> tuple[tuple[NDArray[np.float64], NDArray[np.float64]] | None, str,
                              NDArray[np.float64] | None]:
    """Project ``{A x <= b}`` (unit rows) with the cheapest exact method that works.

    Parameters
    ----------
    A : ndarray, shape (m, d)
        Constraint rows of the lifted set, normalised to unit 2-norm.
    b : ndarray, shape (m,)
        Right-hand sides.
    drop : sequence of int
        Coordinates to eliminate (e.g. the input coordinates of eq. (6b)).
    tol : Tolerance
        Tolerance policy of the duplicate-row and redundancy tests.
    bounded : bool
        Whether the lifted set is compact (the vertex and adjacency routes need it).
    row_limit : int, default DEFAULT_ROW_LIMIT
        Largest Fourier-Motzkin intermediate system before :class:`ProjectionTooLargeError`.
    deadline : float, optional
        ``time.perf_counter()`` value after which Fourier-Motzkin stops with
        :class:`ProjectionBudgetError`; no deadline when None.
    prefer : {"fourier-motzkin", "vertices"}, optional
        Overrides :func:`choose_elimination`.

    Returns
    -------
    red : (ndarray, ndarray) or None
        The minimal H-form ``(A, b)`` of the projection, ``None`` if it is empty.
    method : str
        The method that produced it (``"fourier-motzkin"``, ``"vertices"``, ``"adjacency"``,
        or ``"none"`` when nothing was eliminated or the set is empty).
    V : ndarray or None
        The lifted vertices for the vertex route, else ``None``.

    Notes
    -----
    Order: the choice of :func:`choose_elimination` (or ``prefer``), then the vertex
    route, then adjacency-pruned FM, then plain FM with ``row_limit`` (which raises
    :class:`ProjectionTooLargeError`). The input need not be minimal: the vertex route
    does not care (qhull skips redundant halfspaces), and the FM routes remove the
    redundant rows first (one LP per row, which is why the vertex route skips it). Every
    method is exact; see each for the rounding direction. ``deadline`` stops FM
    (:class:`ProjectionBudgetError`); qhull calls are not interruptible, so they are sized
    before they run: a vertex route whose hull is estimated above the memory budget
    (:func:`guard_hull`) passes to FM only when FM's estimated rows fit ``row_limit``,
    else :class:`ProjectionTooLargeError` is raised at once; one estimated beyond the
    time left of an active :func:`time_budget` raises :class:`ProjectionBudgetError`.
    """
    drop = sorted({int(j) for j in drop})
    A, b = dedupe_rows(A, b, tol)
    d = A.shape[1]
    if not drop:
        return remove_redundant(A, b, tol), "none", None
    j = drop[-1]
    col = A[:, j]
    pairs = int(np.count_nonzero(col > tol.zero)) * int(np.count_nonzero(col < -tol.zero))
    choice = prefer or choose_elimination(A.shape[0], d, len(drop), pairs, bounded)
    too_large: ProjectionTooLargeError | None = None
    if choice == "vertices" and bounded:
        try:
            out = vertex_eliminate(A, b, drop, tol)
        except ProjectionTooLargeError as exc:
            # adjacency enumerates the same lifted vertices; FM only if its rows fit
            too_large, out = exc, None
            est = float(pairs + A.shape[0])
            for _ in range(len(drop) - 1):
                est = (est / 2.0) ** 2
            if est > row_limit:
                raise ProjectionTooLargeError(
                    f"{exc}; Fourier-Motzkin would build about {est:.3g} rows > row limit "
                    f"{row_limit}", rows=exc.rows, limit=exc.limit, nbytes=exc.nbytes) from exc
        if out is not None:
            return out[0], "vertices", out[1]
        _check_deadline(deadline, "vertex projection")
    red0 = remove_redundant(A, b, tol)
    if red0 is None:
        return None, "none", None
    A, b = red0
    if choice == "vertices" and bounded and d <= 10 and too_large is None:
        red = adjacency_eliminate(A, b, drop, tol)
        if red is not None:
            return remove_redundant(*red, tol), "adjacency", None
        logger.debug("vertex and adjacency projections declined; using Fourier-Motzkin")
    _check_deadline(deadline, "projection")
    red = fm_eliminate(A, b, drop, tol, row_limit=row_limit, bounded=bounded,
                       deadline=deadline)
    return red, "fourier-motzkin", None
