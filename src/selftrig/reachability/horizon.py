"""The minimal horizon N for which x0 can reach the terminal set (Remark 3.2)."""

from __future__ import annotations

import logging
import time

import numpy as np
from numpy.typing import ArrayLike

from selftrig._validate import as_vector
from selftrig.errors import EmptySetError, InfeasibleProblemError, InvalidInputError
from selftrig.reachability import _step
from selftrig.reachability.tube import StepStats, TargetTube, resolve_margin
from selftrig.sets import Polytope
from selftrig.systems import Problem
from selftrig.tolerance import Tolerance, resolve

__all__ = ["BackwardSetsConvergedError", "minimal_horizon", "minimal_horizon_tube"]

logger = logging.getLogger(__name__)


class BackwardSetsConvergedError(InfeasibleProblemError):
    """The backward sets stopped changing without containing x0: no horizon works."""


def _search(A: ArrayLike, B: ArrayLike, *, U: Polytope, W: Polytope, X: Polytope,
            terminal: Polytope, x0: ArrayLike, max_horizon: int, tol: Tolerance | None,
            eps: float) -> tuple[Problem, list[Polytope], list[Polytope], list[float]]:
    if int(max_horizon) != max_horizon or max_horizon < 1:
        raise InvalidInputError(f"`max_horizon` must be an integer >= 1; got {max_horizon!r}")
    t = resolve(tol)
    # horizon 1 problem: validates shapes, compactness and x0 once
    base = Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=terminal, horizon=1, x0=x0)
    Am, Bm = base.A[0], base.B[0]
    x = as_vector(x0, "x0", size=base.nx)
    # S[j] = states that can be steered robustly into `terminal` in j steps inside X,
    # i.e. X*_0 of the horizon-j problem (and X*_{N-j} of any longer one)
    S = [terminal.minimal(t)]
    Qs: list[Polytope] = []
    secs = [0.0]
    best = -np.inf
    for j in range(1, int(max_horizon) + 1):
        t0 = time.perf_counter()
        try:
            Q = _step.robust_target(S[-1], W, k=0, tol=t,
                                    target_name=f"S_{j - 1} (the {j - 1}-step set)",
                                    margin=eps)
            Sj = _step.predecessor(Q, Am, Bm, U, within=X, tol=t, margin=eps)
            if Sj.is_empty():
                raise EmptySetError(_step.empty_cause(Q, Am, Bm, _step.tighten(U, eps), X,
                                                      k=0, x_name="X"), step=0)
        except EmptySetError as exc:
            raise InfeasibleProblemError(
                f"no horizon works: the set of states that reach the terminal set robustly "
                f"in {j} steps is empty ({exc})", step=j,
                margin=None if not np.isfinite(best) else -best) from exc
        S.append(Sj)
        Qs.append(Q)
        secs.append(time.perf_counter() - t0)
        margin = -float(Sj.violation(x))
        best = max(best, margin)
        logger.debug("horizon %d: %d facets, margin of x0 %.4g", j, Sj.n_constraints, margin)
        if margin >= 0.0:  # exact membership: the horizon must be one Algorithm 1 can act on
            return base, S, Qs, secs
        if Sj.is_equivalent(S[-2], t):
            raise BackwardSetsConvergedError(
                f"no horizon works: the backward sets converged after {j} steps (S_{j} equals "
                f"S_{j - 1}) without containing x0 = {_step._fmt(x)}; best margin "
                f"{best:.6g} (largest constraint violation {-best:.6g})",
                step=j, margin=-best)
    raise InfeasibleProblemError(
        f"x0 = {_step._fmt(x)} cannot reach the terminal set robustly within "
        f"`max_horizon` = {max_horizon} steps; best margin {best:.6g} (largest constraint "
        f"violation {-best:.6g}) of x0 in the backward sets", step=int(max_horizon),
        margin=-best)


def minimal_horizon(A: ArrayLike, B: ArrayLike, *, U: Polytope, W: Polytope, X: Polytope,
                    terminal: Polytope, x0: ArrayLike, max_horizon: int = 200,
                    tol: Tolerance | None = None, margin: float | None = None) -> int:
    """Return the smallest N >= 1 with x0 in X*_0 of the time-invariant problem (Remark 3.2).

    Parameters
    ----------
    A, B : array_like
        The time-invariant dynamics x+ = A x + B u + w.
    U, W, X, terminal : Polytope
        Input set, disturbance set, state constraint (X_0..X_{N-1}) and X_N.
    x0 : array_like
        The initial state.
    max_horizon : int
        Largest horizon tried.
    margin : float, optional
        The tube margin ε (default :data:`selftrig.reachability.DEFAULT_MARGIN`), as in
        :func:`selftrig.reachability.compute_tube`: the search runs on the tightened
        problem, so the horizon found is one whose tube the controller can act on.

    Raises
    ------
    BackwardSetsConvergedError
        (an InfeasibleProblemError) when S_j = S_{j-1} (up to ``tol.feas``) without x0
        inside: then S_i = S_j for all i > j and no horizon works.
    InfeasibleProblemError
        Past ``max_horizon`` (``.margin`` = the smallest largest-violation reached), or
        when a backward set is empty (chained to the EmptySetError).

    Notes
    -----
    Incremental: for a time-invariant system X*_0 of horizon N is S_N, the set "N steps
    before the terminal set" (S_0 = terminal, S_{j+1} = Pre(S_j ⊖ W) ∩ X), so horizon
    N + 1 costs one more backward step of Lemma 4.1, never a recomputation. Convergence
    is declared with the tolerant equivalence test, so a sequence that still grows by
    less than ``tol.feas`` per step is treated as converged.
    """
    _, S, _, _ = _search(A, B, U=U, W=W, X=X, terminal=terminal, x0=x0,
                         max_horizon=max_horizon, tol=tol, eps=resolve_margin(margin))
    return len(S) - 1


def minimal_horizon_tube(A: ArrayLike, B: ArrayLike, *, U: Polytope, W: Polytope,
                         X: Polytope, terminal: Polytope, x0: ArrayLike,
                         max_horizon: int = 200, tol: Tolerance | None = None,
                         margin: float | None = None) -> TargetTube:
    """Return the TargetTube of the minimal horizon (same search as :func:`minimal_horizon`).

    The sets are reused from the search: X*_k of horizon N is S_{N-k}; ``margin`` as in
    :func:`minimal_horizon` (recorded in ``TargetTube.margin``).
    """
    eps = resolve_margin(margin)
    _, S, Qs, secs = _search(A, B, U=U, W=W, X=X, terminal=terminal, x0=x0,
                             max_horizon=max_horizon, tol=tol, eps=eps)
    N = len(S) - 1
    problem = Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=terminal, horizon=N, x0=x0)
    sets = tuple(S[N - k] for k in range(N + 1))
    Q = tuple(Qs[N - 1 - k] for k in range(N))
    stats = tuple(StepStats(k, sets[k].n_constraints, secs[N - k]) for k in range(N + 1))
    return TargetTube(problem=problem, sets=sets, stats=stats, Q=Q, margin=eps)
