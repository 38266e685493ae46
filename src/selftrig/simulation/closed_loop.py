"""Closed-loop simulation of a sampled controller on the true system (5).

:func:`simulate` runs Algorithm 1's online loop (steps 2-5) -- or any :class:`Controller`
-- against disturbance realisations drawn by a :class:`DisturbanceModel`, checks every
constraint at every step, and returns a :class:`RunRecord` with everything needed to
reproduce and evaluate the run.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig import _json
from selftrig._validate import as_matrix, as_vector
from selftrig.errors import DimensionMismatchError, InvalidInputError
from selftrig.simulation.disturbances import DisturbanceContext, DisturbanceModel
from selftrig.tolerance import Tolerance, resolve

if TYPE_CHECKING:
    from selftrig.control.base import Controller, Decision
    from selftrig.sets import Polytope
    from selftrig.systems import Problem

__all__ = ["RunRecord", "Violation", "simulate"]

logger = logging.getLogger(__name__)

StopRule = Literal["horizon", "terminal", "never"]


class _TailSets(Sequence["Polytope"]):
    """``X*_0..X*_N`` followed by the tail set T for every ``j > N`` (O(1) memory)."""

    def __init__(self, sets: Sequence[Polytope], T: Polytope) -> None:
        self._sets, self._T = tuple(sets), T

    def __len__(self) -> int:
        return sys.maxsize

    def __getitem__(self, j: Any) -> Any:
        if not isinstance(j, int | np.integer):
            raise TypeError("tail sets are indexed by an integer step")
        return self._sets[j] if 0 <= j < len(self._sets) else self._T


def to_jsonable(value: Any) -> Any:
    """Return ``value`` as plain JSON types, by the package's one JSON policy.

    Non-finite floats become the strings ``"inf"``, ``"-inf"``, ``"nan"`` so that the output
    is strict JSON (``json.dumps(..., allow_nan=False)`` succeeds); unknown objects become
    their ``repr``. See :mod:`selftrig._json` for the whole mapping.

    Parameters
    ----------
    value : object
        The value to convert (numpy scalars and arrays, dicts, sequences, dataclasses).

    Returns
    -------
    object
        Nested ``dict``/``list``/``str``/``int``/``float``/``bool``/``None``.
    """
    return _json.to_jsonable(value)


@dataclass(frozen=True)
class Violation:
    """A constraint violation found by the per-step check.

    Attributes
    ----------
    step : int
        The time k of ``x_k`` (kind ``"state"``) or ``u_k`` (kind ``"input"``).
    kind : str
        ``"state"`` (``x_k`` not in ``X_k``) or ``"input"`` (``u_k`` not in ``U_k``).
    amount : float
        ``max_i (a_i' z - b_i)`` over the unit-norm rows: the distance beyond the worst
        facet hyperplane (> the tolerance slack).
    row : int
        The row of the set's H-representation attaining ``amount``.
    """

    step: int
    kind: str
    amount: float
    row: int


@dataclass
class RunRecord:
    """The full record of one closed-loop run.

    Attributes
    ----------
    seed : int or None
        The integer seed (None if a Generator was passed; then use ``rng_state``).
    rng_state : dict
        ``bit_generator.state`` of the disturbance generator at the start of the run;
        ``np.random.default_rng()`` with this state restored replays the run.
    controller : str
        ``controller.name``.
    problem : str
        ``problem.name``.
    disturbance : dict
        ``disturbance.to_dict()``.
    stop_rule : str
        ``"horizon"`` or ``"terminal"``.
    stop_reason : str
        ``"horizon"`` (k reached N), ``"max_steps"``, ``"terminal"`` (entered the terminal
        set), ``"exception"`` (decide raised), ``"invalid-decision"`` or ``"violation"``
        (only with ``stop_on_violation``).
    states : ndarray, shape (K+1, nx)
        ``x_0 .. x_K``; K is the stopping time.
    inputs : ndarray, shape (K, nu)
        ``u_0 .. u_{K-1}`` as applied.
    disturbances : ndarray, shape (K, nx)
        ``w_0 .. w_{K-1}`` as drawn.
    sampling_instants : list of int
        ``k_0, k_1, ...`` (instants at which ``decide`` returned a decision).
    holds : list of int
        ``M_i`` as returned by the controller (the last one may be cut by the stop rule).
    certificates : list of dict or None
        The decision certificates, as dicts.
    solve_times : list of float
        ``Decision.solve_time`` (controller-reported seconds) per sampling instant.
    decide_wall_times : list of float
        Wall-clock seconds of each ``decide`` call measured by the simulator.
    infos : list of dict
        ``Decision.info`` per sampling instant, made JSON-safe.
    violations : list of Violation
        Every constraint violation found.
    failed : bool
        True if any violation occurred, ``decide`` raised, or a decision was malformed.
    cause : dict or None
        The first failure: ``{"type", "message", "step", ...}`` (type
        ``"ConstraintViolation"`` for a violation, else the exception's class name).
    error : dict or None
        The exception that ended the run (decide raised or returned a malformed
        decision), even when an earlier violation is the ``cause``.
    cost : float
        ``J = sum_{k=0}^{K-1} x_k' Q x_k + u_k' R u_k``.
    Q, R : ndarray
        The weights used for ``cost``.
    """

    seed: int | None
    rng_state: dict[str, Any]
    controller: str
    problem: str
    disturbance: dict[str, Any]
    stop_rule: str
    stop_reason: str
    states: NDArray[np.float64]
    inputs: NDArray[np.float64]
    disturbances: NDArray[np.float64]
    sampling_instants: list[int] = field(default_factory=list)
    holds: list[int] = field(default_factory=list)
    certificates: list[dict[str, Any] | None] = field(default_factory=list)
    solve_times: list[float] = field(default_factory=list)
    decide_wall_times: list[float] = field(default_factory=list)
    infos: list[dict[str, Any]] = field(default_factory=list)
    violations: list[Violation] = field(default_factory=list)
    failed: bool = False
    cause: dict[str, Any] | None = None
    error: dict[str, Any] | None = None
    cost: float = 0.0
    Q: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))
    R: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def steps(self) -> int:
        """The stopping time K (number of applied inputs)."""
        return int(self.inputs.shape[0])

    @property
    def n_samplings(self) -> int:
        """The number of sampling instants (successful ``decide`` calls)."""
        return len(self.sampling_instants)

    def to_dict(self) -> dict[str, Any]:
        """Return the record as strict-JSON types (one campaign line)."""
        out: dict[str, Any] = to_jsonable(
            {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        )
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunRecord:
        """Rebuild a record from :meth:`to_dict` output (arrays restored).

        Parameters
        ----------
        data : dict
            A mapping as produced by :meth:`to_dict` (e.g. one parsed campaign line).

        Returns
        -------
        RunRecord
            The record, with ``states``, ``inputs``, ``disturbances``, ``Q`` and ``R`` as
            float arrays and ``violations`` as :class:`Violation` objects.
        """
        nx = len(data["states"][0]) if data["states"] else 0
        d = dict(data)
        d["states"] = np.array(data["states"], dtype=np.float64).reshape(-1, nx)
        nu = np.shape(data["R"])[0] if np.ndim(data["R"]) == 2 else 0
        d["inputs"] = np.array(data["inputs"], dtype=np.float64).reshape(-1, nu)
        d["disturbances"] = np.array(data["disturbances"], dtype=np.float64).reshape(-1, nx)
        d["Q"] = np.array(data["Q"], dtype=np.float64)
        d["R"] = np.array(data["R"], dtype=np.float64)
        d["violations"] = [Violation(**v) for v in data["violations"]]
        d["cost"] = float(data["cost"])
        d["solve_times"] = [float(t) for t in data["solve_times"]]
        d["decide_wall_times"] = [float(t) for t in data["decide_wall_times"]]
        return cls(**d)


def _make_rng(rng: int | np.random.SeedSequence | np.random.Generator
              ) -> tuple[np.random.Generator, int | None]:
    if isinstance(rng, np.random.Generator):
        return rng, None
    if isinstance(rng, np.random.SeedSequence):
        ent = rng.entropy
        return np.random.default_rng(rng), int(ent) if isinstance(ent, int) else None
    if isinstance(rng, bool) or not isinstance(rng, int | np.integer):
        raise InvalidInputError(
            f"`rng` must be an int seed, a numpy SeedSequence or a numpy Generator; got "
            f"{type(rng).__name__} (runs must be reproducible, so None is not accepted)"
        )
    if rng < 0:
        raise InvalidInputError(f"`rng` seed must be >= 0; got {rng}")
    return np.random.default_rng(int(rng)), int(rng)


def _worst_row(P: Polytope, z: NDArray[np.float64]) -> tuple[float, int]:
    excess = np.asarray(P.A, dtype=np.float64) @ z - np.asarray(P.b, dtype=np.float64)
    if excess.size == 0:
        return -math.inf, -1
    i = int(np.argmax(excess))
    return float(excess[i]), i


def _in_set_exact(P: Polytope, z: NDArray[np.float64]) -> bool:
    return bool(np.all(np.asarray(P.A) @ z <= np.asarray(P.b)))


def _failure(exc: BaseException, step: int) -> dict[str, Any]:
    """Describe an exception for the record (type, message, sampling step, typed extras)."""
    cause: dict[str, Any] = {"type": type(exc).__name__, "message": str(exc), "step": step}
    # Typed errors carry where/how much (InfeasibleProblemError.step is the tube step).
    for attr, key in (("step", "error_step"), ("margin", "margin"), ("status", "status"),
                      ("backend", "backend")):
        value = getattr(exc, attr, None)
        if value is not None and value != "":
            cause[key] = to_jsonable(value)
    return cause


def _check_decision(d: Any, k: int, nu: int) -> tuple[int, NDArray[np.float64]]:
    """Validate a Decision's shape and consistency; return (hold, inputs)."""
    hold = getattr(d, "hold", None)
    if isinstance(hold, bool) or not isinstance(hold, int | np.integer) or hold < 1:
        raise InvalidInputError(f"decision at k = {k}: `hold` must be an integer >= 1; "
                                f"got {hold!r}")
    inputs = np.array(getattr(d, "inputs", None), dtype=np.float64)
    if inputs.shape != (int(hold), nu):
        raise DimensionMismatchError(
            f"decision at k = {k}: `inputs` must have shape ({int(hold)}, {nu}); "
            f"got {inputs.shape}"
        )
    if not np.all(np.isfinite(inputs)):
        raise InvalidInputError(f"decision at k = {k}: `inputs` contains NaN or inf")
    if int(d.next_sample) != k + int(hold):
        raise InvalidInputError(
            f"decision at k = {k}: `next_sample` must equal k + hold = {k + int(hold)}; "
            f"got {d.next_sample}"
        )
    return int(hold), inputs


def simulate(
    controller: Controller,
    problem: Problem,
    disturbance: DisturbanceModel,
    rng: int | np.random.SeedSequence | np.random.Generator,
    *,
    x0: ArrayLike | None = None,
    stop: StopRule = "horizon",
    terminal: Polytope | None = None,
    max_steps: int | None = None,
    Q: ArrayLike | None = None,
    R: ArrayLike | None = None,
    tol: Tolerance | None = None,
    certificate_sets: Sequence[Polytope] | None = None,
    check_disturbance: bool = True,
    stop_on_violation: bool = False,
) -> RunRecord:
    """Simulate ``controller`` in closed loop with the true system (5).

    Parameters
    ----------
    controller : Controller
        Anything with ``decide(k, x) -> Decision`` and ``name``.
    problem : Problem
        Dynamics ``A_k, B_k`` and sets ``U_k, W_k, X_k``.
    disturbance : DisturbanceModel
        Draws ``w_k in W_k``.
    rng : int, SeedSequence or Generator
        Seed of the disturbance generator (recorded). ``None`` is refused on purpose.
    x0 : array_like, optional
        Initial state (default ``problem.x0``).
    stop : {"horizon", "terminal", "never"}
        ``"horizon"``: run until k = N (or ``max_steps``). ``"terminal"``: additionally stop
        at the first k at which ``x_k`` lies in ``terminal`` (Example 1's rule).
        ``"never"``: run ``max_steps`` steps (required), past N (a controller with a
        tail, or a time-invariant problem).
    terminal : Polytope, optional
        The terminal set for ``stop="terminal"`` (default ``problem.X[N]``).
    max_steps : int, optional
        Cap on the number of steps. For a time-invariant problem (``problem.is_time_invariant``)
        ``max_steps > N`` is allowed and runs the stationary system beyond N (MPC baselines):
        ``A, B, U, W`` are the last entries and the state constraint for ``k >= N`` is
        ``X_{N-1}`` -- ``X_N`` is then the prediction's terminal set, not a closed-loop
        constraint. For a time-varying problem ``max_steps > N`` raises, unless the
        controller has a tail (``controller.tail``, :class:`selftrig.control.Tail`): then
        for ``k >= N`` the model is the tail's (``A, B, U, W``) and the state constraint
        for ``k > N`` is ``tail.state_set`` (``X_N`` still at ``k = N``); certificates
        index ``X*_j = T`` after N.
    Q, R : array_like, optional
        Cost weights (default identities).
    tol : Tolerance, optional
        Membership tolerance of the per-step checks (default ``DEFAULT_TOL``).
    certificate_sets : sequence of Polytope, optional
        Sets whose rows ``Certificate.binding_row`` indexes, passed to the disturbance model
        (the worst-case rule). Default: ``controller.tube.sets`` if the controller exposes a
        tube, else ``problem.X``.
    check_disturbance : bool
        Raise :class:`InvalidInputError` if a model returns ``w_k`` outside ``W_k`` (a
        configuration error, not a controller failure).
    stop_on_violation : bool
        End the run at the first violation (default: record it and continue).

    Returns
    -------
    RunRecord

    Notes
    -----
    Implements the online part of Algorithm 1: at a sampling instant ``k_i`` the controller
    is asked for ``(inputs, M_i)``; ``inputs`` are applied at ``k_i .. k_i + M_i - 1`` (cut at
    the end of the run), with ``x_{k+1} = A_k x_k + B_k u_k + w_k``.

    Order of events at each time k: (1) ``x_k in X_k`` is checked; (2) with
    ``stop="terminal"``, the run stops if ``x_k`` is in the terminal set -- so the check runs
    at every step, between samples too, and *before* ``decide`` at a sampling instant (the
    controller is never asked at a state that already satisfies the stop rule; a run whose
    ``x_0`` is terminal has zero samplings); (3) the horizon / ``max_steps`` rule; (4) at a
    sampling instant, ``decide``; (5) ``u_k in U_k`` is checked and ``w_k`` drawn.

    Checks use ``tol`` (lenient by ``feas``): a violation is reported only beyond that slack.
    The terminal-set stop uses the exact test ``A x <= b`` (no slack): in doubt the run
    continues, which never hides a later violation. Inputs that violate ``U_k`` are applied
    as given (no clipping: clipping would hide the fault). An exception from ``decide``
    (e.g. :class:`~selftrig.errors.InfeasibleProblemError`) ends the run as failed with its
    type and message; it is never re-raised and never replaced by ``u = 0``.

    Cost: one ``decide`` per sampling instant plus O(K) small matrix products and
    membership tests.

    Examples
    --------
    Algorithm 1 on the scalar integrator of :func:`~selftrig.reachability.compute_tube`'s
    example, with uniform disturbances: one sampling at k = 0 suffices and no constraint
    is violated.

    >>> from selftrig import Polytope, Problem, SelfTriggeredController, simulate
    >>> from selftrig.simulation import Uniform
    >>> box = Polytope.box
    >>> problem = Problem.time_invariant(
    ...     A=[[1.0]], B=[[1.0]], U=box([-1.0], [1.0]), W=box([-0.1], [0.1]),
    ...     X=box([-5.0], [5.0]), terminal=box([-1.0], [1.0]), horizon=3, x0=[2.0])
    >>> record = simulate(SelfTriggeredController(problem), problem, Uniform(), rng=0)
    >>> record.steps, record.sampling_instants, len(record.violations), record.failed
    (3, [0], 0, False)
    >>> bool(problem.X[3].contains(record.states[-1]))
    True
    """
    N = problem.N
    nx, nu = problem.nx, problem.nu
    tol_ = resolve(tol)
    if stop not in ("horizon", "terminal", "never"):
        raise InvalidInputError(f"`stop` must be 'horizon', 'terminal' or 'never'; got {stop!r}")
    if max_steps is not None:
        if isinstance(max_steps, bool) or int(max_steps) != max_steps or max_steps < 0:
            raise InvalidInputError(f"`max_steps` must be an integer >= 0; got {max_steps!r}")
        max_steps = int(max_steps)
    if stop == "never" and max_steps is None:
        raise InvalidInputError("`max_steps` is required with stop='never'")
    tail = getattr(controller, "tail", None)
    if tail is not None and not all(hasattr(tail, a) for a in ("A", "B", "U", "W", "T")):
        tail = None  # not a selftrig Tail (duck-typed: simulation does not import control)
    extended = max_steps is not None and max_steps > N
    if extended and tail is None and not problem.is_time_invariant:
        raise InvalidInputError(
            f"`max_steps` = {max_steps} exceeds the horizon N = {N}, which is only allowed "
            "for a time-invariant problem"
        )
    end = N if max_steps is None else (max_steps if extended else min(N, max_steps))
    end_reason = "horizon" if (max_steps is None or (not extended and max_steps >= N)) \
        else "max_steps"
    term: Polytope | None = None
    if stop == "terminal":
        term = problem.X[N] if terminal is None else terminal
        if term.dim != nx:
            raise DimensionMismatchError(f"`terminal` must have dimension {nx}; got {term.dim}")
    x_init = problem.x0 if x0 is None else x0
    if x_init is None:
        raise InvalidInputError("`x0` is required when `problem.x0` is None")
    x = as_vector(x_init, "x0", size=nx)
    Qm = np.eye(nx) if Q is None else as_matrix(Q, "Q", rows=nx, cols=nx)
    Rm = np.eye(nu) if R is None else as_matrix(R, "R", rows=nu, cols=nu)
    gen, seed = _make_rng(rng)
    rng_state = to_jsonable(gen.bit_generator.state)
    if certificate_sets is None:
        tube = getattr(controller, "tube", None)
        certificate_sets = getattr(tube, "sets", None)
    sets: Sequence[Polytope] = (tuple(problem.X) if certificate_sets is None
                                else tuple(certificate_sets))
    if tail is not None:
        sets = _TailSets(sets, tail.T)

    def X_at(j: int) -> Polytope:
        if tail is not None:  # X_N at N (the tube's promise), the tail's constraint after
            return problem.X[j] if j <= N else tail.state_set
        return problem.X[j] if j < N or not extended else problem.X[N - 1]

    def model(j: int) -> tuple[Any, Any, Polytope, Polytope]:
        if j < N:
            return problem.A[j], problem.B[j], problem.U[j], problem.W[j]
        if tail is not None:
            return tail.A, tail.B, tail.U, tail.W
        return problem.A[N - 1], problem.B[N - 1], problem.U[N - 1], problem.W[N - 1]

    rec = RunRecord(
        seed=seed, rng_state=rng_state, controller=str(getattr(controller, "name", "?")),
        problem=problem.name, disturbance=disturbance.to_dict(), stop_rule=stop,
        stop_reason="", states=np.zeros((0, nx)), inputs=np.zeros((0, nu)),
        disturbances=np.zeros((0, nx)), Q=Qm, R=Rm,
    )
    states: list[NDArray[np.float64]] = [x.copy()]
    inputs: list[NDArray[np.float64]] = []
    ws: list[NDArray[np.float64]] = []

    def check(z: NDArray[np.float64], P: Polytope, step: int, kind: str) -> bool:
        if bool(P.contains(z, tol_)):
            return True
        amount, row = _worst_row(P, z)
        rec.violations.append(Violation(step=step, kind=kind, amount=amount, row=row))
        if not rec.failed:
            rec.failed = True
            rec.cause = {"type": "ConstraintViolation", "kind": kind, "step": step,
                         "amount": amount, "row": row,
                         "message": f"{'x' if kind == 'state' else 'u'}_{step} violates "
                                    f"{'X' if kind == 'state' else 'U'}_{step} by {amount:.3g}"}
        return False

    k = 0
    pending: NDArray[np.float64] = np.zeros((0, nu))
    decision: Decision | None = None
    stop_reason = ""
    halt = False  # set by an input violation under stop_on_violation
    while True:
        ok = check(x, X_at(k), k, "state")
        if (not ok or halt) and stop_on_violation:
            stop_reason = "violation"
            break
        if term is not None and _in_set_exact(term, x):
            stop_reason = "terminal"
            break
        if k >= end:
            stop_reason = end_reason
            break
        if pending.shape[0] == 0:
            t0 = time.perf_counter()
            try:
                decision = controller.decide(k, x.copy())
            except Exception as exc:  # a controller failure is a recorded outcome, not a crash
                logger.debug("decide(%d) raised %r; run recorded as failed", k, exc)
                rec.failed = True
                rec.error = _failure(exc, k)
                rec.cause = rec.cause or rec.error
                stop_reason = "exception"
                break
            wall = time.perf_counter() - t0
            try:
                hold, planned = _check_decision(decision, k, nu)
            except (InvalidInputError, DimensionMismatchError, TypeError, ValueError) as exc:
                rec.failed = True
                rec.error = _failure(exc, k)
                rec.cause = rec.cause or rec.error
                stop_reason = "invalid-decision"
                break
            rec.sampling_instants.append(k)
            rec.holds.append(hold)
            cert = decision.certificate
            rec.certificates.append(None if cert is None else to_jsonable(cert))
            rec.solve_times.append(float(decision.solve_time))
            rec.decide_wall_times.append(wall)
            rec.infos.append(to_jsonable(dict(decision.info)))
            pending = planned[: min(hold, end - k)]
        u = pending[0]
        pending = pending[1:]
        A_k, B_k, U_k, W = model(k)
        ok = check(u, U_k, k, "input")
        ctx = DisturbanceContext(k=k, x=x.copy(), decision=decision, problem=problem, sets=sets)
        w = np.asarray(disturbance.sample(k, W, gen, ctx), dtype=np.float64).reshape(-1)
        if w.shape != (nx,) or not np.all(np.isfinite(w)):
            raise InvalidInputError(
                f"disturbance model {disturbance.name!r} returned w_{k} of shape {w.shape} "
                f"(must be finite, shape ({nx},))"
            )
        if check_disturbance and not bool(W.contains(w, tol_)):
            raise InvalidInputError(
                f"disturbance model {disturbance.name!r} returned w_{k} = {w.tolist()} outside "
                f"W_{k}; pass check_disturbance=False to simulate out-of-model disturbances"
            )
        inputs.append(u.copy())
        ws.append(w)
        x = A_k @ x + B_k @ u + w
        states.append(x.copy())
        k += 1
        halt = not ok

    rec.stop_reason = stop_reason
    rec.states = np.array(states, dtype=np.float64).reshape(-1, nx)
    rec.inputs = np.array(inputs, dtype=np.float64).reshape(-1, nu)
    rec.disturbances = np.array(ws, dtype=np.float64).reshape(-1, nx)
    X_run, U_run = rec.states[:-1], rec.inputs
    rec.cost = float(np.einsum("ki,ij,kj->", X_run, Qm, X_run)
                     + np.einsum("ki,ij,kj->", U_run, Rm, U_run))
    return rec
