"""Control with the minimum number of samplings (Proposition 3.3, Theorem 4.2, erratum 4).

Only for deterministic systems (``W_k = {0}``). The MILP is derived from (4a)-(4e):

* inputs ``u_0..u_{N-1}`` with ``u_j = u_{j-1} + Δ_{j-1}`` (4c), i.e. ``Δ_j = u_{j+1} - u_j``
  for ``j = 0..N-2``, eliminated: only the u's are variables;
* binaries ``δ_j`` (j = 0..N-2) mark an input change at ``j+1``:
  ``-γ δ_j 1 <= u_{j+1} - u_j <= Γ δ_j 1`` (the corrected big-M of erratum 4; the auxiliary
  ``c_j`` of the printed proof is not needed because ``u_j in U_j`` already bounds Δ);
* states eliminated with Lemma 4.2 (w = 0): ``x_j = G_[0,j] x_0 + sum_m Φ_{m,j} B_m u_m``;
  (4d) ``F_j x_j <= f_j`` with ``X*_j`` (default) or the plain ``X_j``; (4e) ``E_j u_j <= e_j``;
* objective (4a): ``min sum δ_j``; the number of samplings is ``T* + 1 = 1 + sum δ_j``.

``γ, Γ`` satisfy (13): the largest component-wise difference ``|u - v|`` with ``u in U_j``,
``v in U_{j+1}``, from support functions (the LPs of Remark 4.6), times a safety factor.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_vector
from selftrig.errors import InfeasibleProblemError, InvalidInputError, SolverError
from selftrig.optim import Status, solve_lp, solve_milp
from selftrig.sets import Polytope
from selftrig.systems import Problem

__all__ = ["SamplingPlan", "min_sampling_control", "schedule_inputs"]

_LOG = logging.getLogger(__name__)

_BIGM_FACTOR = 1.5
_BIGM_OFFSET = 1.0
_MARGIN_CAP = 1e3


@dataclass(frozen=True)
class SamplingPlan:
    """An open-loop plan with the minimum number of samplings.

    Attributes
    ----------
    samplings : int
        ``T* + 1``, the number of sampling instants (input updates, counting k = 0).
    sampling_instants : tuple of int
        ``k_0 = 0 < k_1 < ... < k_T``, the steps at which a new input is sent.
    inputs : ndarray, shape (N, nu)
        ``u_0..u_{N-1}`` (piecewise constant; chosen with the largest uniform margin).
    states : ndarray, shape (N+1, nx)
        ``x_0..x_N`` of the nominal (w = 0) system.
    margin : float
        Smallest slack of the plan's constraints (>= 0: every constraint holds).
    solve_time : float
        Seconds of the MILP plus the polishing LP.
    backoff : float
        Relative back-off of the state/input rows used by the MILP that produced the
        schedule: 0 when the MILP's own optimum could be realised with slack >= 0; larger
        when the optimum was feasible only within the MILP solver's tolerance and the MILP
        was re-solved on rows tightened by ``backoff (1 + |b|)`` (then ``samplings`` may
        exceed ``milp_optimum``).
    milp_optimum : int
        Samplings of the un-tightened MILP (the optimum of P^4 up to solver tolerance).
    """

    samplings: int
    sampling_instants: tuple[int, ...]
    inputs: NDArray[np.float64]
    states: NDArray[np.float64]
    margin: float
    solve_time: float
    backoff: float = 0.0
    milp_optimum: int = 0


log = logging.getLogger(__name__)

#: relative back-offs tried when the MILP optimum is feasible only within tolerance
_BACKOFFS = (0.0, 1e-7, 1e-6, 1e-5)


def _resolve(tube_or_problem: Any, use_tube_sets: bool) -> tuple[Problem, tuple[Polytope, ...]]:
    if isinstance(tube_or_problem, Problem):
        problem = tube_or_problem
        if not use_tube_sets:
            return problem, problem.X
    from selftrig.control.self_triggered import resolve_tube

    problem, sets, _ = resolve_tube(tube_or_problem)
    return problem, (sets if use_tube_sets else problem.X)


def _rows(problem: Problem, sets: tuple[Polytope, ...], x0: NDArray[np.float64]
          ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Rows ``A u <= b`` over the stacked ``u = (u_0..u_{N-1})`` of (4b), (4d), (4e)."""
    N, nx, nu = problem.N, problem.nx, problem.nu
    blocks, rhs = [], []
    T = np.zeros((nx, N * nu))  # x_j = Gx0 + T u
    g = x0.copy()
    for j in range(N):
        U = problem.U[j]
        E = np.zeros((U.n_constraints, N * nu))
        E[:, j * nu:(j + 1) * nu] = U.A
        blocks.append(E)
        rhs.append(U.b)
        T = problem.A[j] @ T
        T[:, j * nu:(j + 1) * nu] += problem.B[j]
        g = problem.A[j] @ g
        F, f = sets[j + 1].A, sets[j + 1].b
        blocks.append(F @ T)
        rhs.append(f - F @ g)
    return np.vstack(blocks), np.concatenate(rhs)


def _big_m(problem: Problem) -> tuple[float, float]:
    """``(γ, Γ)`` of (13) from supports: bounds of ``u_{j+1} - u_j`` over U_j x U_{j+1}."""
    nu = problem.nu
    eye = np.eye(nu)
    up, down = 0.0, 0.0
    for j in range(problem.N - 1):
        hi_j, lo_j = problem.U[j].support(eye), -problem.U[j].support(-eye)
        hi_n, lo_n = problem.U[j + 1].support(eye), -problem.U[j + 1].support(-eye)
        up = max(up, float(np.max(hi_n - lo_j)))
        down = max(down, float(np.max(hi_j - lo_n)))
    return (_BIGM_FACTOR * max(down, 0.0) + _BIGM_OFFSET,
            _BIGM_FACTOR * max(up, 0.0) + _BIGM_OFFSET)


def schedule_inputs(
    A: NDArray[np.float64], b: NDArray[np.float64], N: int, nu: int, instants: tuple[int, ...]
) -> tuple[float, NDArray[np.float64]] | None:
    """Largest-margin inputs that are constant between the given sampling instants.

    One LP: variables one input per segment and a margin ``r``; maximise ``r`` subject to
    ``A_l u + ||A_l|| r <= b_l`` (``r`` capped). Returns ``(r, inputs (N, nu))`` or ``None``
    when infeasible (``r < 0`` at the optimum or LP infeasible).

    Parameters
    ----------
    A : ndarray, shape (L, N nu)
        The plan's constraint rows on the stacked inputs ``(u_0, ..., u_{N-1})``.
    b : ndarray, shape (L,)
        Their right-hand sides (x0 already substituted).
    N : int
        The horizon (number of inputs).
    nu : int
        The input dimension.
    instants : tuple of int
        The sampling instants ``0 = k_0 < k_1 < ...``; the input is held between them.

    Returns
    -------
    (float, ndarray of shape (N, nu)) or None
        The margin ``r`` (capped at ``1e3``) and the inputs, or None when infeasible.

    Raises
    ------
    SolverError
        If the LP ends neither optimal nor infeasible.
    """
    seg = np.searchsorted(np.asarray(instants), np.arange(N), side="right") - 1
    S = len(instants)
    Pm = np.zeros((N * nu, S * nu))  # stacked u = Pm v
    for j in range(N):
        Pm[j * nu:(j + 1) * nu, seg[j] * nu:(seg[j] + 1) * nu] = np.eye(nu)
    Av = A @ Pm
    norms = np.linalg.norm(A, axis=1)
    c = np.zeros(S * nu + 1)
    c[-1] = -1.0
    lb = np.full(S * nu + 1, -np.inf)
    ub = np.full(S * nu + 1, np.inf)
    ub[-1] = _MARGIN_CAP
    res = solve_lp(c, np.hstack([Av, norms[:, None]]), b, bounds=(lb, ub))
    if res.status is Status.INFEASIBLE or res.x is None:
        return None
    if res.status is not Status.OPTIMAL:
        raise SolverError(f"schedule LP failed: {res.status.value}", status=res.status,
                          backend=res.backend)
    v = res.x[:-1]
    u = Pm @ v
    margin = float(np.min(b - A @ u)) if b.size else np.inf
    if margin < 0.0:
        return None
    return margin, u.reshape(N, nu)


def min_sampling_control(
    tube_or_problem: Any,
    x0: ArrayLike,
    *,
    use_tube_sets: bool = True,
    time_limit: float | None = None,
) -> SamplingPlan:
    """Solve P^4 (Theorem 4.2): the fewest input updates that keep ``x_j`` in the tube.

    Parameters
    ----------
    tube_or_problem : TargetTube or Problem
        A deterministic problem (every ``W_k = {0}``) or its tube.
    x0 : array_like, shape (nx,)
        Initial state.
    use_tube_sets : bool
        Constraint (4d) with ``X*_j`` (default) or with the plain ``X_j``. For deterministic
        systems both give the same optimum (a trajectory in ``X_1..X_N`` lies in the tube).
    time_limit : float, optional
        Time limit of the MILP (a limit raises SolverError).

    Returns
    -------
    SamplingPlan

    Raises
    ------
    InvalidInputError
        If the problem is not deterministic.
    InfeasibleProblemError
        If ``x0`` is outside ``X*_0`` (resp. ``X_0``) or the MILP is infeasible.

    Notes
    -----
    Exact (the MILP is equivalent to P^2). Cost: one MILP with ``N nu`` continuous and
    ``N - 1`` binary variables, plus one LP that picks the largest-margin inputs for the
    optimal schedule; the returned inputs satisfy every row with slack >= 0 (no tolerance).
    """
    problem, sets = _resolve(tube_or_problem, use_tube_sets)
    if not problem.is_deterministic:
        raise InvalidInputError(
            "min_sampling_control needs a deterministic problem (every W_k = {0}, "
            "Section 3.2); `tube_or_problem` has a non-trivial disturbance set")
    N, nx, nu = problem.N, problem.nx, problem.nu
    x = as_vector(x0, "x0", size=nx)
    t0 = time.perf_counter()
    viol = float(np.max(sets[0].A @ x - sets[0].b, initial=-np.inf))
    if viol > 1e-6 * (1.0 + float(np.abs(sets[0].b).max(initial=0.0))):
        raise InfeasibleProblemError(
            f"`x0` = {x.tolist()} is outside {'X*_0' if use_tube_sets else 'X_0'} "
            f"(violation {viol:.3g})", step=0, margin=-viol)
    A, b = _rows(problem, sets, x)
    nb = N - 1
    gam_lo, gam_hi = _big_m(problem)
    D = np.zeros((2 * nb * nu, N * nu + nb))
    for j in range(nb):
        for i in range(nu):
            r = 2 * (j * nu + i)
            D[r, (j + 1) * nu + i], D[r, j * nu + i], D[r, N * nu + j] = 1.0, -1.0, -gam_hi
            D[r + 1, (j + 1) * nu + i], D[r + 1, j * nu + i] = -1.0, 1.0
            D[r + 1, N * nu + j] = -gam_lo
    A_full = np.vstack([np.hstack([A, np.zeros((A.shape[0], nb))]), D])
    b_full = np.concatenate([b, np.zeros(D.shape[0])])
    c = np.concatenate([np.zeros(N * nu), np.ones(nb)])
    lb = np.concatenate([np.full(N * nu, -np.inf), np.zeros(nb)])
    ub = np.concatenate([np.full(N * nu, np.inf), np.ones(nb)])
    integ = np.concatenate([np.zeros(N * nu, bool), np.ones(nb, bool)])
    polished = None
    milp_optimum = 0
    used_backoff = 0.0
    # HiGHS accepts a schedule that misses rows by up to its feasibility tolerance (1e-7);
    # such a schedule has no input sequence with slack >= 0. Re-solve on rows tightened
    # toward safety until the schedule can be realised exactly.
    for backoff in _BACKOFFS:
        b_tight = b_full.copy()
        b_tight[:b.size] -= backoff * (1.0 + np.abs(b))
        res = solve_milp(c, A_full, b_tight, bounds=(lb, ub), integrality=integ,
                         time_limit=time_limit)
        if res.status is Status.INFEASIBLE:
            if backoff == 0.0:
                raise InfeasibleProblemError(
                    f"P^4: no input sequence keeps x_j in the "
                    f"{'tube' if use_tube_sets else 'X_j'} from x0 = {x.tolist()}",
                    status=res.status, backend=res.backend, step=0)
            break
        if res.status is not Status.OPTIMAL or res.x is None:
            raise SolverError(f"P^4 MILP failed: {res.status.value} ({res.message})",
                              status=res.status, backend=res.backend)
        delta = res.x[N * nu:]
        instants = (0, *(j + 1 for j in range(nb) if delta[j] > 0.5))
        if backoff == 0.0:
            milp_optimum = len(instants)
        polished = schedule_inputs(A, b, N, nu, instants)
        if polished is not None:
            used_backoff = backoff
            break
    if polished is None:
        raise SolverError(
            "P^4: no schedule of the MILP has an input sequence with slack >= 0, even on "
            f"rows tightened by {_BACKOFFS[-1]:g}; refusing to return one", backend=res.backend)
    margin, inputs = polished
    states = np.empty((N + 1, nx))
    states[0] = x
    for j in range(N):
        states[j + 1] = problem.A[j] @ states[j] + problem.B[j] @ inputs[j]
    if used_backoff > 0.0:
        log.warning("P^4: the MILP optimum (%d samplings) was feasible only within the solver "
                    "tolerance; the plan uses rows tightened by %g (%d samplings)",
                    milp_optimum, used_backoff, len(instants))
    return SamplingPlan(samplings=len(instants), sampling_instants=instants, inputs=inputs,
                        states=states, margin=margin, solve_time=time.perf_counter() - t0,
                        backoff=used_backoff, milp_optimum=milp_optimum)
