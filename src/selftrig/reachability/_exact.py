"""Exact backward steps with a safety certificate (issue #11) and convergence detection.

One exact step of Lemma 4.1 (erratum 2) is :func:`selftrig.reachability._step.predecessor_info`
(Pontryagin difference, then the cheapest exact elimination of the inputs). This module
adds what makes it *provably* safe in floating point and cheap on long horizons:

* :func:`certify_set` -- the safety direction of X*_k ⊆ {z : ∃u ∈ U_k, A_k z + B_k u ∈
  Q_{k+1}} ∩ X_k, checked at every vertex of the computed set (a too-large set is a
  safety bug; a too-small one is only conservative, so only this direction is checked).
  By convexity of the lifted set, a certificate at the vertices covers the whole set.
* :func:`same_rows` / :func:`same_step_data` -- X*_k = X*_{k+1} on a time-invariant
  stretch, after which every earlier set of the stretch is the same object.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from selftrig.errors import EmptySetError, SelfTrigError, SolverError, UnboundedSetError
from selftrig.optim import LPModel, Status, solve_lp
from selftrig.sets import Polytope, ProjectionBudgetError, ProjectionTooLargeError
from selftrig.sets._hv import _facets_matched, _facets_on_rows, _well_rounded
from selftrig.sets._projection import (
    LP_SECONDS_MIN,
    LP_SECONDS_PER_ROW,
    _DeclineError,
    _elapsed,
    _vertices_full_dim,
    check_time,
    estimate_cdd_seconds,
    estimate_halfspace_seconds,
    estimate_hull_facets,
    estimate_qhull_seconds,
    guard_hull,
    guard_time,
    guard_vertex_hull,
    load_factor,
    max_vertices,
    remaining_time,
)
from selftrig.sets._redundancy import bounding_box
from selftrig.systems import Problem
from selftrig.tolerance import Tolerance

__all__ = [
    "CertificationError",
    "ExactCertificate",
    "certify_set",
    "certify_threshold",
    "completeness_seconds",
    "same_rows",
    "same_step_data",
]

logger = logging.getLogger(__name__)

#: relative tolerance of :func:`same_rows` (rows and right-hand sides of two minimal
#: H-forms); the equality is only a trigger, the certificate decides soundness
_SAME_ROWS_REL = 1e-9


class CertificationError(SelfTrigError, RuntimeError):
    """An exact backward set failed its safety certificate even after recomputation.

    Parameters
    ----------
    message : str
        Which step, which vertex, how much.
    step : int
        The step k of X*_k.
    slack : float
        The worst certified relative slack (negative: some vertex has no input that
        reaches the tightened target).
    """

    def __init__(self, message: str, *, step: int, slack: float) -> None:
        super().__init__(message)
        self.step = step
        self.slack = slack


@dataclass(frozen=True)
class ExactCertificate:
    """The vertex certificate of one exact set X*_k (k < N).

    Attributes
    ----------
    k : int
        The step.
    vertices : int
        Number of vertices of X*_k checked.
    worst_slack : float
        ``min`` over the vertices v of ``max_u min_i s_i(v, u)`` where ``s_i`` are the
        relative slacks ``(b_i - row_i) / (1 + |b_i|)`` of the tightened target rows
        (``A_k v + B_k u``), the tightened input rows (u) and the state rows X_k (v),
        evaluated in floating point at the input found (not the LP's value).
    threshold : float
        The certificate holds when ``worst_slack >= -threshold`` (see
        :func:`certify_threshold`).
    lp_solves : int
        Vertices that needed an LP (the others were certified by the witness input of
        the lifted vertex they came from).
    seconds : float
        Wall-clock time of the certificate.
    method : str
        The projection that produced the certified set.
    """

    k: int
    vertices: int
    worst_slack: float
    threshold: float
    lp_solves: int
    seconds: float
    method: str

    @property
    def ok(self) -> bool:
        """Whether the certificate holds."""
        return self.worst_slack >= -self.threshold


def certify_threshold(margin: float, tol: Tolerance) -> float:
    """Relative slack the certificate may lose: ``margin / 4`` (``tol.abs`` if margin = 0).

    With the tube margin ε the controller accepts a solver point whose slack on the
    tightened rows is ``>= -ε/2 (1 + |b|)`` (HELPERS.md "Tube margin"); certifying every
    vertex to ``-ε/4`` leaves the other quarter to the controller's solver. Without a
    margin the best float can certify is the redundancy tolerance ``tol.abs``.
    """
    return margin / 4.0 if margin > 0.0 else tol.abs


#: float64 elements of one block of a (points x rows) product (32 MB)
_BLOCK = 4_000_000


def _rel_slack(A: NDArray[np.float64], b: NDArray[np.float64], Y: NDArray[np.float64]
               ) -> NDArray[np.float64]:
    """Row-wise ``min_i (b_i - a_i'y) / (1 + |b_i|)`` for the rows y of Y (in blocks)."""
    if A.shape[0] == 0:
        return np.full(Y.shape[0], np.inf)
    out = np.empty(Y.shape[0])
    sc = (1.0 + np.abs(b))[None, :]
    step = max(1, _BLOCK // A.shape[0])
    for s0 in range(0, Y.shape[0], step):
        out[s0:s0 + step] = ((b[None, :] - Y[s0:s0 + step] @ A.T) / sc).min(axis=1)
    return out


def _max_dot(G: NDArray[np.float64], V: NDArray[np.float64]) -> NDArray[np.float64]:
    """``max_v g_j'v`` for each row g_j of G, in blocks of points (bounded memory)."""
    out = np.full(G.shape[0], -np.inf)
    step = max(1, _BLOCK // max(1, G.shape[0]))
    for s0 in range(0, V.shape[0], step):
        np.maximum(out, (G @ V[s0:s0 + step].T).max(axis=1), out=out)
    return out


def _slack(  # noqa: PLR0917 - the step's data in the order of Lemma 4.1
        V: NDArray[np.float64], Ut: NDArray[np.float64], A: NDArray[np.float64],
        B: NDArray[np.float64], Q: Polytope, U: Polytope, X: Polytope | None
) -> NDArray[np.float64]:
    s = np.minimum(_rel_slack(np.asarray(Q.A), np.asarray(Q.b), V @ A.T + Ut @ B.T),
                   _rel_slack(np.asarray(U.A), np.asarray(U.b), Ut))
    if X is not None:
        s = np.minimum(s, _rel_slack(np.asarray(X.A), np.asarray(X.b), V))
    return s


def _best_inputs(V: NDArray[np.float64], A: NDArray[np.float64], B: NDArray[np.float64],
                 Q: Polytope, U: Polytope) -> tuple[NDArray[np.float64], int]:
    """For each vertex v, the input maximising the smallest relative slack (one LP each).

    LP in (u, t): max t s.t. ``F B u + t (1 + |f|) <= f - F A v``, ``E u + t (1 + |e|) <= e``,
    ``t <= 1``; one warm-started model, only the target right-hand side changes per vertex.
    Every 64 LPs the active time budget is checked
    (:func:`selftrig.sets._projection.check_time`, ProjectionBudgetError once it has run out).
    """
    nu = B.shape[1]
    F, f = np.asarray(Q.A), np.asarray(Q.b)
    E, e = np.asarray(U.A), np.asarray(U.b)
    sf, se = 1.0 + np.abs(f), 1.0 + np.abs(e)
    G = np.vstack([np.hstack([F @ B, sf[:, None]]), np.hstack([E, se[:, None]])])
    ub = np.full(nu + 1, np.inf)
    ub[-1] = 1.0
    model = LPModel(G, np.concatenate([f, e]),
                    bounds=(np.full(nu + 1, -np.inf), ub))
    # tight tolerances: the slack sought is ~0 at a boundary vertex, the default 1e-7
    # would leave the point 1e-8 off (the polish below removes the rest)
    for opt in ("primal_feasibility_tolerance", "dual_feasibility_tolerance"):
        model._session.set(opt, 1e-10)
    c = np.zeros(nu + 1)
    c[-1] = 1.0
    out = np.full((V.shape[0], nu), np.nan)
    FA = F @ A  # (rows, nx): one product per vertex, not a (vertices x rows) array
    for i in range(V.shape[0]):
        if i % 64 == 63:
            # thousands of vertices without a witness (FM route): stoppable by the budget
            check_time("the certificate LPs")
        rhs = np.concatenate([f - FA @ V[i], e])
        model.set_rhs(rhs)
        res = model.maximize(c)
        if res.status is Status.OPTIMAL and res.x is not None:
            out[i] = _polish(G, rhs, res.x)[:nu]
        elif res.status is not Status.INFEASIBLE:
            raise SolverError(f"certificate LP failed at vertex {i}: {res.status.value} "
                              f"({res.message})", status=res.status, backend=res.backend)
    return out, V.shape[0]


def _polish(G: NDArray[np.float64], rhs: NDArray[np.float64], y: NDArray[np.float64]
            ) -> NDArray[np.float64]:
    """Return the better of y and the basic solution of the rows most active at y.

    The LP point carries the solver's feasibility tolerance, far coarser than the
    certificate threshold (2.5e-9): the boundary vertices of X*_k have a best slack of
    exactly 0, so a raw LP point can look infeasible by 1e-8. The optimum of
    ``max t s.t. G y <= rhs`` is a basic solution: the ``n_u + 1`` linearly independent
    rows of smallest scaled residual at y, solved as equalities, recover it to machine
    precision. The better point by the smallest scaled slack is returned (the caller
    re-evaluates it, so a wrong refinement is harmless).
    """
    n = G.shape[1]
    scale = 1.0 + np.abs(rhs)
    order = np.argsort((rhs - G @ y) / scale)
    basis: list[int] = []
    for i in order[: 8 * n + 8]:
        trial = [*basis, int(i)]
        if np.linalg.matrix_rank(G[trial], tol=1e-9) == len(trial):
            basis = trial
            if len(basis) == n:
                break
    if len(basis) < n:
        return y
    try:
        z = np.asarray(np.linalg.solve(G[basis], rhs[basis]), dtype=np.float64)
    except np.linalg.LinAlgError:
        return y

    def score(v: NDArray[np.float64]) -> float:
        return float(((rhs - G[:, :-1] @ v[:-1]) / scale).min())
    return z if np.all(np.isfinite(z)) and score(z) > score(y) else y


def completeness_seconds(count: int, m: int, d: int) -> float:
    """Worst-case CPU seconds of a backend's completeness check of ``count`` vertices.

    Parameters
    ----------
    count : int
        Vertices of the list (a raw count or an upper bound).
    m, d : int
        Rows and dimension of the set.

    Returns
    -------
    float
        One hull of the list (:func:`selftrig.sets._projection.estimate_qhull_seconds`)
        plus one support LP per estimated hull facet (``max(LP_SECONDS_MIN,
        LP_SECONDS_PER_ROW m)`` each): the bound the backends reach when no facet of the
        hull is proven by a parallel row (a degenerate list: chain6's X*_8, 1,169
        vertices, ran 149,306 LPs in about 100 s CPU).
    """
    facets = estimate_hull_facets(count, d)
    lp = max(LP_SECONDS_MIN, LP_SECONDS_PER_ROW * m)
    return estimate_qhull_seconds(count, d) + facets * lp


def _vertices(S: Polytope, tol: Tolerance, *, k: int, deadline: float | None = None
              ) -> NDArray[np.float64]:
    """Vertices of S, proven complete; guarded in memory; repaired when the backends fail.

    Raises
    ------
    ProjectionTooLargeError
        Before any hull, when the completeness check of the vertex list is estimated above
        the memory budget (:func:`selftrig.sets._projection.guard_vertex_hull`).
    ProjectionBudgetError
        Past ``deadline``, or before the enumeration when its completeness hull is
        estimated beyond the time left of an active time budget.
    SolverError
        When no vertex list can be proven complete, even by :func:`repair_vertices`.

    Notes
    -----
    Inside a time budget (:func:`selftrig.sets._projection.time_budget`) the backends'
    enumeration, whose completeness check (one hull, then one LP per hull facet not
    proven by a parallel row) cannot be stopped from here, runs only when its worst case
    (:func:`completeness_seconds`) fits the time left; otherwise the list is built and
    proven by :func:`repair_vertices` directly (the same completeness criterion, its
    hulls sized and its LPs checked against the deadline), so the step stays exact or
    stops within the budget.
    """
    A, b = np.asarray(S.A), np.asarray(S.b)
    m, d = A.shape
    what = f"the vertex certificate of X*_{k}"
    count = guard_vertex_hull(A, b, tol, what=what)
    _past(deadline, what)
    left = remaining_time()
    if left is not None and d >= 2:
        n_v = count if count is not None else max_vertices(m, d)
        worst = completeness_seconds(n_v, m, d) * load_factor()
        if worst > left and count is None:
            try:  # the upper bound is far above most sets: count them (one raw qhull call)
                n_v = _vertices_full_dim(A, b, tol).shape[0]
                worst = completeness_seconds(n_v, m, d) * load_factor()
            except (_DeclineError, EmptySetError, ProjectionBudgetError):
                # qhull cannot even count them (a degenerate set, the slow case), or the
                # count itself would not fit the time left: keep the bound's verdict,
                # i.e. the interruptible route
                pass
        if worst > left:
            logger.info("X*_%d: the completeness check of up to %d vertices could take up to "
                        "%.3g s > the %.3g s left of the time budget; proving the list by the "
                        "interruptible vertex repair instead", k, n_v, worst, left)
            return repair_vertices(A, b, tol, deadline=deadline, what=f"X*_{k}")
    try:
        V = np.asarray(S.vertices())
    except (ProjectionTooLargeError, ProjectionBudgetError):
        raise  # a guard's refusal (RuntimeErrors too), not a backend failure
    except (SolverError, RuntimeError) as exc:  # cdd raises RuntimeError ("GMP exact")
        logger.info("X*_%d: no backend gave a complete vertex list (%s); repairing it by "
                    "LP maximisers", k, exc)
        _past(deadline, what)
        return repair_vertices(A, b, tol, deadline=deadline, what=f"X*_{k}")
    if V.shape[0] == 0:
        return V
    gap = (b - _max_dot(A, V)) / (1.0 + np.abs(b))
    if np.any(gap > 1e-7):
        # some facet is touched by no vertex: the enumeration is incomplete; use cdd, if
        # its (uninterruptible) double description fits the time left, else the repair
        try:
            guard_time(estimate_cdd_seconds(m, V.shape[0]),
                       f"cdd's double description of X*_{k} ({m:,} rows)",
                       why="cdd cannot be interrupted, so it was not started")
        except ProjectionBudgetError as exc:
            logger.info("X*_%d: %s; completing the list by the interruptible vertex repair",
                        k, exc)
            return repair_vertices(A, b, tol, start=V, deadline=deadline, what=f"X*_{k}")
        try:
            V = np.asarray(S.vertices(backend="cdd"))
        except (ProjectionTooLargeError, ProjectionBudgetError):
            raise
        except (SolverError, RuntimeError):
            return repair_vertices(A, b, tol, start=V, deadline=deadline, what=f"X*_{k}")
    return V


def _past(deadline: float | None, what: str) -> None:
    """Raise ProjectionBudgetError when ``deadline`` (perf_counter) has passed."""
    if deadline is not None and time.perf_counter() > deadline:
        raise ProjectionBudgetError(f"{what} passed its time budget",
                                    seconds=_elapsed())


#: rounds of :func:`repair_vertices` (each adds every LP maximiser found beyond the hull)
REPAIR_ROUNDS = 40
#: support LPs of one :func:`repair_vertices` call before it gives up (a typed error in
#: minutes rather than an hour of LPs: the 4-D cart-pole's X*_14 needed 8,600 per round,
#: the 4-D random system's X*_6 14,300 in all)
REPAIR_MAX_LPS = 20_000
#: relative excess beyond the hull of the current list above which an LP maximiser is
#: added to it: below the completeness criterion ``tol.feas`` (1e-6) of the vertex
#: backends, above the clusters of near-duplicate vertices (1e-9..1e-8 apart) that a
#: numerically degenerate vertex produces, whose slivers would otherwise add points for
#: ever
_ADD_EXCESS = 1e-7


def _polish_vertex(A: NDArray[np.float64], b: NDArray[np.float64], x: NDArray[np.float64]
                   ) -> NDArray[np.float64]:
    """The basic solution of the rows most active at x when it is feasible, else x.

    An LP maximiser over ``{A x <= b}`` is a vertex up to the solver's tolerances; the n
    linearly independent rows of smallest scaled slack at x, solved as equalities, give it
    to machine precision (the result is kept only if it satisfies every row to 1e-12).
    """
    n = A.shape[1]
    scale = 1.0 + np.abs(b)
    order = np.argsort((b - A @ x) / scale)
    basis: list[int] = []
    for i in order[: 8 * n + 8]:
        trial = [*basis, int(i)]
        if np.linalg.matrix_rank(A[trial], tol=1e-9) == len(trial):
            basis = trial
            if len(basis) == n:
                break
    if len(basis) < n:
        return x
    try:
        z = np.asarray(np.linalg.solve(A[basis], b[basis]), dtype=np.float64)
    except np.linalg.LinAlgError:
        return x
    ok = np.all(np.isfinite(z)) and bool(np.all(A @ z - b <= 1e-12 * scale))
    return z if ok else x


def _hull_rows(V: NDArray[np.float64], what: str = "a hull of candidate vertices"
               ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Supporting half-spaces ``G x <= g`` of conv(V) (:func:`_hull_facets` without simplices)."""
    G, g, _ = _hull_facets(V, what)
    return G, g


def _hull_facets(V: NDArray[np.float64], what: str = "a hull of candidate vertices"
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """Supporting half-spaces ``G x <= g`` of conv(V), offsets ``g = max_v G v`` (exact rows),
    and each facet's simplex (indices into V; qhull's triangulation, merged or joggled).

    qhull on the centred points, joggled (``QJ``) when the exact hull fails; every offset
    is recomputed from V itself, so each row is a valid supporting half-space of conv(V)
    whatever qhull rounded. Raises SolverError when conv(V) is not full-dimensional or
    qhull fails even joggled. Each attempt is sized first (:func:`guard_hull` with its
    options: memory, and the time left of an active
    :func:`selftrig.sets._projection.time_budget`, where the wide-merge attempt counts
    :data:`selftrig.sets._projection.QHULL_MERGE_FACTOR` times), so a refused attempt
    raises ProjectionTooLargeError / ProjectionBudgetError before qhull starts.
    """
    c = V.mean(axis=0)
    hull = None
    # joggling (QJ) tilts facets of degenerate point sets by up to ~0.3 in cosine: every
    # such facet then needs an LP, so the merging options come first
    for opts in (None, "Qx Q12", "QJ"):
        guard_hull(V.shape[0], V.shape[1], what, options=opts)
        try:
            hull = ConvexHull(V - c, qhull_options=opts)
            break
        except (QhullError, ValueError):
            continue
    if hull is None:
        raise SolverError(f"qhull failed on {V.shape[0]} candidate vertices", backend="qhull")
    G = hull.equations[:, :-1]
    G = G / np.linalg.norm(G, axis=1, keepdims=True)
    return G, _max_dot(G, V), np.asarray(hull.simplices, dtype=np.int64)


def repair_vertices(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance, *,
                    start: NDArray[np.float64] | None = None,
                    rounds: int = REPAIR_ROUNDS, deadline: float | None = None,
                    what: str = "the set", max_lps: int = REPAIR_MAX_LPS
                    ) -> NDArray[np.float64]:
    """Complete a vertex list of the compact ``{A x <= b}`` by LP maximisers, with proof.

    Parameters
    ----------
    A, b : ndarray
        A compact, full-dimensional H-polytope (unit rows).
    tol : Tolerance
        ``tol.feas`` is the completeness criterion (as in the vertex backends' check).
    start : ndarray, optional
        Candidate vertices (e.g. a list a backend returned incomplete); default: the raw
        qhull halfspace intersection, or none.
    rounds : int
        Largest number of rounds.
    deadline : float, optional
        A ``time.perf_counter()`` value, checked between LPs: past it
        :class:`~selftrig.sets.ProjectionBudgetError` (the tube's ``budget_seconds``;
        unlike a qhull call, the repair can be stopped).
    what : str
        Name of the set in the progress log lines (one INFO line per round).
    max_lps : int
        Largest number of support LPs in total (default :data:`REPAIR_MAX_LPS`).

    Returns
    -------
    ndarray
        Points of the set (each satisfies every row to ``1e-9 (1 + |b|)``) whose hull
        contains the set: for every facet ``g'x <= γ`` of the hull, ``max_{A x <= b} g'x
        <= γ + feas (1 + |γ|)``, proven by a row of A parallel to g (no LP), by the
        facet's simplex lying on one row of A (no LP; well-rounded lists, the first-order
        bound of :func:`selftrig.sets._hv._facets_on_rows`) or by an LP.

    Raises
    ------
    SolverError
        When the list cannot be proven complete within ``rounds`` rounds or ``max_lps``
        LPs (or an LP fails).
    ProjectionBudgetError
        Past ``deadline``.
    ProjectionTooLargeError
        When a round's hull is estimated above the memory budget.
    ProjectionBudgetError
        Also before a round's hull (each qhull attempt, :func:`_hull_rows`) when its
        estimated run time exceeds the time left of an active
        :func:`selftrig.sets._projection.time_budget`.

    Notes
    -----
    The repair of issue #11 for sets on which qhull and cdd both fail (nearly degenerate
    vertices): each round takes the hull of the list, solves one LP ``max g'x`` per facet
    not proven by a parallel row, and adds every maximiser (polished to the basic
    solution of its active rows) that lies beyond the facet by more than ``1e-7 (1 +
    |γ|)`` (``_ADD_EXCESS``); a maximiser is a vertex of the set, so the list only
    grows by true vertices and the loop ends when no facet is beaten. Excess is
    evaluated at the point (not the LP's objective), offsets from the list itself, so
    solver tolerances can only add vertices. Soundness for the certificate: a complete
    list (in this sense) has every point of the set within ``feas (1 + |γ|)`` of its hull
    along each hull facet normal, the same criterion as the backends' own check
    (``selftrig.sets._hv._verify_complete``). Cost per round: one hull of the list in n
    dimensions (guarded by :func:`selftrig.sets._projection.guard_hull`), one
    (facets x rows) product, one warm-started LP per unproven facet.
    """
    n = A.shape[1]
    scale_b = 1.0 + np.abs(b)
    models: list[LPModel] = []

    def fresh() -> LPModel:
        mdl = LPModel(A, b)
        for opt in ("primal_feasibility_tolerance", "dual_feasibility_tolerance"):
            mdl._session.set(opt, 1e-10)
        models[:] = [mdl]
        return mdl

    fresh()
    n_lps = [0]

    def maximiser(g: NDArray[np.float64]) -> NDArray[np.float64]:
        n_lps[0] += 1
        if n_lps[0] > max_lps:
            raise SolverError(f"the vertex repair of {what} needed more than {max_lps} "
                              f"support LPs", backend="highspy")
        res = models[0].maximize(g)
        if res.status is Status.OPTIMAL and res.x is not None:
            z = _polish_vertex(A, b, res.x)
            if float(((A @ z - b) / scale_b).max()) <= 1e-9:
                return z
        # a numerical failure of the warm model, or an "optimal" point outside the set (seen:
        # 1.7e-6 relative on random4_seed2's X*_6): cold HiGHS, then SciPy, then a new model
        for backend in ("highspy", "scipy"):
            r2 = solve_lp(-g, A, b, backend=backend)
            if r2.status is Status.OPTIMAL and r2.x is not None:
                fresh()
                z = _polish_vertex(A, b, np.asarray(r2.x, dtype=np.float64))
                if float(((A @ z - b) / scale_b).max()) <= 1e-9:
                    return z
        raise SolverError(f"vertex repair: support LP failed ({res.status.value}; no point "
                          f"feasible to 1e-9 (1 + |b|), also cold and with SciPy)",
                          status=res.status, backend=res.backend)

    if start is None:
        start = _candidates(A, b, tol)
        _past(deadline, f"the vertex repair of {what}")
    V = np.asarray(start, dtype=np.float64).reshape(-1, n)
    if V.shape[0]:
        V = V[((V @ A.T - b) / scale_b).max(axis=1) <= 1e-9]
    # box and seeded random directions make the list full-dimensional for the first hull
    D = np.random.default_rng(0).normal(size=(2 * n, n))
    D = np.vstack([np.eye(n), -np.eye(n), D / np.linalg.norm(D, axis=1, keepdims=True)])
    V = _add_new(_unique_rows(V), np.asarray([maximiser(d) for d in D]))
    box = bounding_box(A, b)
    if box is None or not np.all(np.isfinite(box[0])) or not np.all(np.isfinite(box[1])):
        raise SolverError("vertex repair: the set is empty or unbounded", backend="highspy")
    # a bound on |x|_2 over the set (not over the list, which may be incomplete)
    radius = float(np.linalg.norm(np.maximum(np.abs(box[0]), np.abs(box[1])))) + 1e-9
    for r in range(rounds):
        _past(deadline, f"the vertex repair of {what}")
        G, g, simp = _hull_facets(V, f"the vertex repair's hull (round {r}) of {what}")
        todo = np.flatnonzero(~_matched(G, g, A, b, tol, radius=radius))
        if todo.size and _well_rounded(V):
            # sliver simplices whose points all lie on one row of the set need no LP (the
            # backends' criterion, _hv._facets_on_rows; a joggled hull tilts the normals
            # of nearly every facet, not its points)
            todo = todo[~_facets_on_rows(V, simp[todo], A, b)]
        new: list[NDArray[np.float64]] = []
        worst = -np.inf
        for i, j in enumerate(todo):
            if deadline is not None and i % 16 == 0 and time.perf_counter() > deadline:
                raise ProjectionBudgetError(f"the vertex repair of {what} passed its time "
                                            f"budget", seconds=_elapsed())
            x = maximiser(G[j])
            excess = (float(G[j] @ x) - g[j]) / (1.0 + abs(g[j]))
            worst = max(worst, excess)
            if excess > _ADD_EXCESS:
                new.append(x)
        logger.info("%s: vertex repair round %d: %d points, %d hull facets, %d LPs, %d "
                    "beyond the hull (largest excess %.3g)", what, r, V.shape[0], G.shape[0],
                    todo.size, len(new), worst)
        if not new:
            if worst <= tol.feas:
                return V
            raise SolverError(f"vertex repair: the set reaches {worst:.3g} beyond the hull "
                              f"but no new vertex was found", backend="highspy")
        V = _add_new(V, np.asarray(new))
    raise SolverError(f"vertex repair did not close in {rounds} rounds ({V.shape[0]} "
                      f"vertices so far)", backend="highspy")


def _candidates(A: NDArray[np.float64], b: NDArray[np.float64], tol: Tolerance
                ) -> NDArray[np.float64]:
    """Candidate vertices: qhull's halfspace intersection, joggled if it fails, polished.

    Joggled intersections (``QJ``) are vertices of slightly moved halfspaces; each is
    re-solved on its active rows (:func:`_polish_vertex`) and kept only if it then
    satisfies every row to ``1e-9 (1 + |b|)``. Only a start for :func:`repair_vertices`,
    which proves (or completes) the list; empty when qhull fails altogether, or inside a
    time budget when the intersection is estimated beyond the time left
    (:func:`selftrig.sets._projection.estimate_halfspace_seconds`; qhull cannot be
    interrupted, the repair's LPs can).
    """
    n = A.shape[1]
    try:
        return _vertices_full_dim(A, b, tol)
    except (_DeclineError, EmptySetError):
        pass
    except ProjectionBudgetError as exc:
        # no time for an intersection (the joggled one costs the same): the repair starts
        # from no candidate and finds the vertices by its (interruptible) LPs
        logger.info("vertex candidates skipped: %s", exc)
        return np.zeros((0, n))
    from scipy.spatial import HalfspaceIntersection

    from selftrig.sets._lp import lp_chebyshev

    try:
        c, r = lp_chebyshev(A, b)
        if not (np.isfinite(r) and r > 0.0):
            return np.zeros((0, n))
        # sized like the exact call (QJ is not a merging option): refused before it starts
        guard_time(estimate_halfspace_seconds(A.shape[0], n, options="QJ"),
                   f"the joggled halfspace intersection of {A.shape[0]:,} rows in {n}-D")
        hs = HalfspaceIntersection(np.hstack([A, -b[:, None]]), c, qhull_options="QJ")
    except ProjectionBudgetError as exc:
        logger.info("vertex candidates skipped: %s", exc)
        return np.zeros((0, n))
    except (QhullError, ValueError, EmptySetError):
        return np.zeros((0, n))
    P = np.asarray(hs.intersections, dtype=np.float64)
    P = _unique_rows(P[np.all(np.isfinite(P), axis=1)])
    if P.shape[0] == 0:
        return P
    # batched polish: the n rows of smallest scaled slack at each point, solved exactly
    sc = 1.0 + np.abs(b)
    out = []
    step = max(1, _BLOCK // A.shape[0])
    for s0 in range(0, P.shape[0], step):
        Pb = P[s0:s0 + step]
        idx = np.argpartition((b[None, :] - Pb @ A.T) / sc[None, :], n - 1, axis=1)[:, :n]
        M = A[idx]
        good = np.abs(np.linalg.det(M)) > 1e-9
        out.append(np.linalg.solve(M[good], b[idx[good]][:, :, None])[:, :, 0])
        # degenerate vertices: the n smallest slacks may be dependent rows; re-solve a few
        # with the rank-revealing polish (the repair finds whatever is still missing)
        for x in Pb[~good][:500]:
            out.append(_polish_vertex(A, b, x)[None, :])
    Z = np.vstack(out) if out else np.zeros((0, n))
    ok = ((Z @ A.T - b[None, :]) / sc[None, :]).max(axis=1) <= 1e-9 if Z.shape[0] else []
    return _unique_rows(Z[ok])


def _unique_rows(V: NDArray[np.float64]) -> NDArray[np.float64]:
    if V.shape[0] <= 1:
        return V
    key = np.round(V / (1e-11 * (1.0 + float(np.abs(V).max()))))
    _, idx = np.unique(key, axis=0, return_index=True)
    return V[np.sort(idx)]


def _add_new(V: NDArray[np.float64], new: NDArray[np.float64]) -> NDArray[np.float64]:
    """V with the points of ``new`` farther than 1e-9 (relative) from V and from each other.

    A point that close to a listed one is the same vertex found twice (LP maximisers carry
    ~1e-12 of rounding); keeping both would only break qhull ("dupridge"). Dropping it
    is harmless: a maximiser that mattered lies beyond the hull by more than
    ``_ADD_EXCESS``, hence farther than that from every listed point.
    """
    from scipy.spatial import cKDTree

    if new.shape[0] == 0:
        return V
    scale = 1.0 + float(np.abs(np.vstack([V, new]) if V.size else new).max())
    r = 1e-9 * scale
    keep: list[int] = []
    tree = cKDTree(V) if V.shape[0] else None
    for i in range(new.shape[0]):
        if tree is not None and tree.query(new[i])[0] <= r:
            continue
        if any(np.linalg.norm(new[i] - new[j]) <= r for j in keep):
            continue
        keep.append(i)
    return np.vstack([V, new[keep]]) if keep else V


def _matched(G: NDArray[np.float64], g: NDArray[np.float64], A: NDArray[np.float64],
             b: NDArray[np.float64], tol: Tolerance, *, radius: float) -> NDArray[np.bool_]:
    """Facets ``g_j'x <= γ_j`` proven by a nearly parallel row, without an LP.

    For x in the set, ``g_j'x = a_i'x + (g_j - a_i)'x <= b_i + |g_j - a_i| R`` with R a
    bound on ``|x|_2`` over the set (``radius``, from its bounding box: rigorous, not
    first order), so ``b_i + |g_j - a_i| R <= γ_j + feas (1 + |γ_j|)`` proves the facet
    to the same tolerance as its LP would (joggled hulls tilt normals by ~1e-9, so the
    redundancy tolerance ``abs`` would send most facets to an LP). The test is the
    vertex backends' own (:func:`selftrig.sets._hv._facets_matched`) with slack ``feas``.
    """
    return _facets_matched(G, g, A, b, tol, radius=radius, slack=tol.feas)


def certify_set(  # noqa: PLR0917 - the step's data in the order of Lemma 4.1
        S: Polytope, Q: Polytope, A: NDArray[np.float64], B: NDArray[np.float64],
                U: Polytope, X: Polytope | None, *, k: int, margin: float, tol: Tolerance,
                lifted_vertices: NDArray[np.float64] | None = None,
                witness: Callable[[NDArray[np.float64], NDArray[np.float64]],
                                  NDArray[np.float64]] | None = None,
                method: str = "", deadline: float | None = None) -> ExactCertificate:
    """Certify the safety direction of one backward step at the vertices of S.

    Parameters
    ----------
    S : Polytope
        The computed X*_k (compact).
    Q : Polytope
        The tightened robust target Q_{k+1} the step used.
    A, B : ndarray
        A_k, B_k.
    U : Polytope
        The tightened input set U_k the step used.
    X : Polytope or None
        X_k (checked at the vertices too), or None.
    lifted_vertices : ndarray, optional
        The lifted vertices (z, u) of the vertex route: a vertex of S is the z part of
        one of them, whose u part is tried first (no LP when it certifies).
    witness : callable, optional
        ``witness(V, A) -> inputs`` (nan rows where it has none), e.g. the
        :class:`~selftrig.reachability._step.SumWitness` of the Minkowski route; tried
        before the LPs.

    Returns
    -------
    ExactCertificate
        ``ok`` tells whether it holds; the caller decides what to do otherwise.

    Notes
    -----
    Claim certified: every vertex v of S has an input u with relative slack
    ``>= -threshold`` on the tightened target rows (of ``A v + B u``), the tightened
    input rows and the rows of X_k. The slack is evaluated in floating point at the u
    found (a witness, not a solver's claim), so the LP's tolerances do not enter the
    certificate; the vertices themselves come from qhull (or cdd when qhull's set misses
    a facet) with errors ~1e-13, well inside the threshold. Convexity extends the claim
    from the vertices to S. Cost: one vertex enumeration of S in dimension n_x, one
    nearest-neighbour query per vertex, one small LP (n_u + 1 variables) per vertex
    that the witness does not settle.
    """
    t0 = time.perf_counter()
    thr = certify_threshold(margin, tol)
    nx, nu = B.shape
    try:
        V = _vertices(S, tol, k=k, deadline=deadline)
    except UnboundedSetError as exc:
        raise CertificationError(f"X*_{k} cannot be certified: {exc}", step=k,
                                 slack=-np.inf) from exc
    except SolverError as exc:  # no vertex list could be proven complete
        raise CertificationError(
            f"X*_{k} cannot be certified: its vertices could not be enumerated completely "
            f"({exc}); use method='inner' or 'auto' (problem file: [tube] method = \"auto\", "
            f"CLI: --tube-method auto)", step=k, slack=-np.inf) from exc
    s = np.full(V.shape[0], -np.inf)
    Ut = np.zeros((V.shape[0], nu))
    if lifted_vertices is not None and lifted_vertices.shape[0] and V.shape[0]:
        from scipy.spatial import cKDTree

        _, idx = cKDTree(lifted_vertices[:, :nx]).query(V)
        Ut = lifted_vertices[idx, nx:]
        s = _slack(V, Ut, A, B, Q, U, X)
    if witness is not None and V.shape[0]:
        Uw = witness(V, A)
        okw = ~np.isnan(Uw).any(axis=1)
        if okw.any():
            sw = np.full(V.shape[0], -np.inf)
            sw[okw] = _slack(V[okw], Uw[okw], A, B, Q, U, X)
            s = np.maximum(s, sw)
    # a witness slack a little below 0 is often the witness's own rounding (barycentric
    # weights), not the set's: those vertices get the LP too, for an honest worst slack
    bad = np.flatnonzero(s < -0.1 * thr)
    lp = 0
    if bad.size:
        Ub, lp = _best_inputs(V[bad], A, B, Q, U)
        ok = ~np.isnan(Ub).any(axis=1)
        sb = np.full(bad.size, -np.inf)
        if ok.any():
            sb[ok] = _slack(V[bad][ok], Ub[ok], A, B, Q, U, X)
        better = sb > s[bad]
        s[bad[better]] = sb[better]
    worst = float(s.min()) if s.size else float("inf")
    cert = ExactCertificate(k=k, vertices=int(V.shape[0]), worst_slack=worst, threshold=thr,
                            lp_solves=lp, seconds=time.perf_counter() - t0, method=method)
    if not cert.ok:
        i = int(np.argmin(s))
        logger.warning("X*_%d failed its vertex certificate: vertex %s has relative slack "
                       "%.3g < -%.3g", k, np.array2string(V[i], precision=6), worst, thr)
    return cert


def same_rows(P: Polytope, R: Polytope) -> bool:
    """Whether two minimal H-forms have the same rows (any order), to ~1e-9 relative."""
    if P is R:
        return True
    if P.dim != R.dim or P.n_constraints != R.n_constraints:
        return False
    if P.n_constraints == 0:
        return True
    Mp = np.hstack([np.asarray(P.A), np.asarray(P.b)[:, None]])
    Mr = np.hstack([np.asarray(R.A), np.asarray(R.b)[:, None]])
    op = np.lexsort(np.round(Mp[:, ::-1], 6).T)
    orr = np.lexsort(np.round(Mr[:, ::-1], 6).T)
    Mp, Mr = Mp[op], Mr[orr]
    scale = 1.0 + np.abs(Mp[:, -1:])
    return bool(np.all(np.abs(Mp - Mr) <= _SAME_ROWS_REL * scale))


def _same_array(a: NDArray[np.float64], b: NDArray[np.float64]) -> bool:
    if a is b:
        return True
    if a.shape != b.shape:
        return False
    # equal bytes are equal values (the common case on a long time-invariant stretch, at
    # ~1 us instead of array_equal's ~50 us); differing bytes can still be equal (-0.0)
    return (a.dtype == b.dtype and a.tobytes() == b.tobytes()) or bool(np.array_equal(a, b))


def _same_set(P: Polytope, R: Polytope) -> bool:
    return P is R or (_same_array(np.asarray(P.A), np.asarray(R.A))
                      and _same_array(np.asarray(P.b), np.asarray(R.b)))


def same_step_data(problem: Problem, k: int, j: int) -> bool:
    """Whether steps k and j have identical data (A, B, U, W, X), exactly (no tolerance).

    Parameters
    ----------
    problem : Problem
        The problem whose steps are compared.
    k, j : int
        Two steps in 0..N-1.

    Returns
    -------
    bool
        True when A_k, B_k equal A_j, B_j element-wise and U, W, X of both steps are the
        same objects or have identical H-representations (so X*_k may reuse X*_j's work).
    """
    return (_same_array(problem.A[k], problem.A[j]) and _same_array(problem.B[k], problem.B[j])
            and _same_set(problem.U[k], problem.U[j]) and _same_set(problem.W[k], problem.W[j])
            and _same_set(problem.X[k], problem.X[j]))
