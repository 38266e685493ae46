"""The backward reachable sets X*_0..X*_N of the target tube (eq. (2), Lemma 4.1)."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_points, as_vector
from selftrig.errors import EmptySetError, InfeasibleProblemError, InvalidInputError
from selftrig.reachability import _step
from selftrig.reachability.inner import InnerApproximation
from selftrig.sets import Polytope
from selftrig.systems import Problem
from selftrig.tolerance import Tolerance, resolve

__all__ = ["StepStats", "TargetTube", "check_initial_state", "compute_tube"]

logger = logging.getLogger(__name__)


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
        redundancy removal; for k = N only the redundancy removal of X_N).
    cell : int or None
        Index of the convex cell kept at step k by an inner approximation, else None.
    """

    k: int
    facets: int
    seconds: float
    cell: int | None = None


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
        (minimal): the set A_k x + B_k u must reach so that every disturbance lands in
        X*_{k+1}. Its rows are those of X*_{k+1} shifted by the support of W_k, which is
        what the online controller needs.
    inner : InnerApproximation or None
        The cell data when the sets are convex inner approximations (Remark 3.1).
    """

    problem: Problem
    sets: tuple[Polytope, ...]
    stats: tuple[StepStats, ...]
    Q: tuple[Polytope, ...]
    inner: InnerApproximation | None = None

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
        """Return Q_{k+1} = X*_{k+1} ⊖ W_k for k in 0..N-1."""
        if int(k) != k or not 0 <= k < self.N:
            raise InvalidInputError(f"`k` must be an integer in [0, {self.N - 1}]; got {k!r}")
        return self.Q[int(k)]

    def contains(self, k: int, x: ArrayLike,
                 tol: Tolerance | None = None) -> bool | NDArray[np.bool_]:
        """Return whether x (shape (nx,) or (m, nx)) lies in X*_k (lenient by ``tol.feas``)."""
        out: bool | NDArray[np.bool_] = self.sets[self._k(k)].contains(x, tol)
        return out

    def margin(self, k: int, x: ArrayLike) -> float | NDArray[np.float64]:
        """Return the signed margin ``min_i (b_i - a_i'x)`` of x in X*_k (unit rows).

        Positive inside (the distance to the nearest facet hyperplane), negative outside
        (then ``-margin`` is the largest constraint violation, a lower bound on the
        Euclidean distance to X*_k).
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


def compute_tube(problem: Problem, *, tol: Tolerance | None = None,
                 inner: InnerApproximation | None = None, progress: bool = False) -> TargetTube:
    """Compute the backward reachable sets X*_N..X*_0 (eq. (2); Lemma 4.1 with erratum 2).

    Parameters
    ----------
    problem : Problem
        The linear target-tube problem (system (5)).
    tol : Tolerance, optional
        Redundancy/emptiness tolerances (default :data:`selftrig.tolerance.DEFAULT_TOL`).
    inner : InnerApproximation, optional
        Per-step convex cells when the safe region is non-convex (Remark 3.1, Example 3).
        Then each X*_k is one convex piece P_k ∩ X_k ∩ C_k, an inner approximation.
    progress : bool
        Show a tqdm progress bar (stderr).

    Returns
    -------
    TargetTube

    Raises
    ------
    EmptySetError
        With ``step=k`` and a one-line reason at the first (backwards) step whose set is
        empty: the Pontryagin difference X*_{k+1} ⊖ W_k, the predecessor set P_k, or the
        intersection P_k ∩ X_k (or the chosen cell).

    Notes
    -----
    X*_N = X_N; Q_{k+1} = X*_{k+1} ⊖ W_k (6a, corrected); P_k = {z : ∃u ∈ U_k,
    A_k z + B_k u ∈ Q_{k+1}} (6b, computed by Fourier-Motzkin elimination of u from the
    lifted set, no inverse of A_k); X*_k = P_k ∩ X_k (6c). Exact up to floating point:
    redundancy removal can enlarge a set by at most ``tol.abs (1 + |b_i|)`` per row
    (1e-9), nothing is inflated on purpose. Cost per step: a support evaluation of W_k
    per facet, then per eliminated input p q combined rows and one LP per surviving row.
    """
    if not isinstance(problem, Problem):
        raise InvalidInputError(f"`problem` must be a Problem; got {type(problem).__name__}")
    t = resolve(tol)
    N = problem.N
    if inner is not None:
        if not isinstance(inner, InnerApproximation):
            raise InvalidInputError(
                f"`inner` must be an InnerApproximation; got {type(inner).__name__}")
        inner.check(N, problem.nx)
    from tqdm import tqdm

    t0 = time.perf_counter()
    sets: list[Polytope] = [Polytope.empty(problem.nx)] * (N + 1)
    Qs: list[Polytope] = [Polytope.empty(problem.nx)] * N
    stats: list[StepStats] = [StepStats(0, 0, 0.0)] * (N + 1)
    sets[N] = _minimal_terminal(problem.X[N], N, t)
    stats[N] = StepStats(N, sets[N].n_constraints, time.perf_counter() - t0)
    with tqdm(total=N, disable=not progress, desc="tube", unit="step") as bar:
        for k in range(N - 1, -1, -1):
            t0 = time.perf_counter()
            A, B, U, X = problem.A[k], problem.B[k], problem.U[k], problem.X[k]
            Q = _step.robust_target(sets[k + 1], problem.W[k], k=k, tol=t)
            cell: int | None = None
            if inner is None:
                S = _step.predecessor(Q, A, B, U, within=X, tol=t)
                if S.is_empty():
                    raise EmptySetError(_step.empty_cause(Q, A, B, U, X, k=k), step=k)
            else:
                P = _step.predecessor(Q, A, B, U, within=None, tol=t)
                if P.is_empty():
                    raise EmptySetError(_step.empty_cause(Q, A, B, U, X, k=k), step=k)
                S, cell = inner.select(k, P, X, t)
            sets[k], Qs[k] = S, Q
            stats[k] = StepStats(k, S.n_constraints, time.perf_counter() - t0, cell)
            logger.debug("X*_%d: %d facets, %.3f s", k, S.n_constraints, stats[k].seconds)
            bar.update(1)
    return TargetTube(problem=problem, sets=tuple(sets), stats=tuple(stats), Q=tuple(Qs),
                      inner=inner)


def check_initial_state(tube: TargetTube, x0: ArrayLike | None = None,
                        tol: Tolerance | None = None) -> float:
    """Check Proposition 3.1 / Algorithm 1 step 1: x0 must lie in X*_0.

    Parameters
    ----------
    tube : TargetTube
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
            f"robustly reachable from x0 (Proposition 3.1)", step=0, margin=violation)
    return -violation
