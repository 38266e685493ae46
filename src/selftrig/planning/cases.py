"""Example 3 as data: the ``[planning]`` table of a problem file, and the two runs.

``[planning]`` layout (validated here; the common parser passes it through)::

    [planning]
    workspace = { lower = [0.0, 0.0], upper = [3.0, 3.0] }
    margin = 0.1                       # infinity-norm safe distance (walls and obstacles)
    obstacles = [ { name = "O1", lower = [0.9, 1.7], upper = [1.3, 3.0] }, ... ]
    regions = { target-1 = { box = { lower = [...], upper = [...] } }, ... }
    stages = [ { reach = "target-1", deadline = 60 },
               { stay = "target-1", steps = 10 }, ... ]
    [[planning.cases]]
    name = "case1"
    method = "algorithm1"              # or "min-sampling"
    disturbance = { box = { lower = [...], upper = [...] } }   # or { zero = true }
    solver = "exact"                   # Algorithm 1 only
    seed = 0                           # Algorithm 1 only (uniform disturbance)

The dynamics (``[system]``), the input set (``sets.input``) and ``initial.x0`` come from
the common tables. ``sets.state``, ``sets.disturbance`` and ``sets.terminal`` are required
by the common parser; the planner does not use them (the safe region, each case's W and
the stage regions replace them).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from selftrig.control.base import Decision
from selftrig.control.vocabulary import SOLVERS
from selftrig.errors import InvalidInputError, ProblemFileError
from selftrig.planning.tasks import CompiledTasks, Reach, Stage, Stay, compile_tasks
from selftrig.planning.workspace import Workspace
from selftrig.scenarios.files import Scenario, SetSpec
from selftrig.scenarios.schema import Field, check_table, number, vector
from selftrig.sets import Polytope
from selftrig.simulation.closed_loop import RunRecord

__all__ = ["CaseResult", "PlanningCase", "PlanningProblem", "StageCheck", "check_stages",
           "load_example", "run_case"]

logger = logging.getLogger(__name__)

METHODS = ("algorithm1", "min-sampling")
_SOLVERS = SOLVERS
_PLANNING = {"workspace": Field("table", required=True), "margin": Field("float"),
             "obstacles": Field("list-of-tables"), "regions": Field("table", required=True),
             "stages": Field("list-of-tables", required=True),
             "cases": Field("list-of-tables", required=True),
             "switch_radius": Field("float"), "max_plans": Field("int")}
_BOX = {"lower": Field("any", required=True), "upper": Field("any", required=True)}
_OBSTACLE = {"name": Field("str"), "lower": Field("any", required=True),
             "upper": Field("any", required=True)}
_REGION = {"box": Field("table"), "hrep": Field("table")}
_STAGE = {"reach": Field("str"), "stay": Field("str"), "deadline": Field("int"),
          "steps": Field("int")}
_CASE = {"name": Field("str", required=True), "description": Field("str"),
         "method": Field("str", required=True, choices=METHODS),
         "disturbance": Field("table", required=True),
         "solver": Field("str", choices=_SOLVERS), "seed": Field("int")}
_DIST = {"box": Field("table"), "zero": Field("bool"), "hrep": Field("table")}


@dataclass(frozen=True)
class PlanningCase:
    """One run of Example 3: the disturbance set and the controller.

    Parameters
    ----------
    name : str
        The case's name (unique within the problem, e.g. ``"case1"``).
    method : {"algorithm1", "min-sampling"}
        Algorithm 1 in closed loop, or the P^4 MILP plan (needs W = {0}).
    W : Polytope
        The disturbance set of the case (dimension 2).
    solver : str, default "exact"
        The solver of :class:`~selftrig.control.SelfTriggeredController` (Algorithm 1 only).
    seed : int, default 0
        Seed of the uniform disturbance (Algorithm 1 only).
    description : str, default ""
        A label for reports.
    """

    name: str
    method: str
    W: Polytope
    solver: str = "exact"
    seed: int = 0
    description: str = ""


@dataclass(frozen=True)
class PlanningProblem:
    """Everything Example 3 needs, built from a scenario's ``[planning]`` table.

    Parameters
    ----------
    name : str
        The scenario's name.
    workspace : Workspace
        The planar workspace with its obstacles and safety margin (the safe region).
    stages : tuple of Stage
        The task: :class:`~selftrig.planning.Reach` and :class:`~selftrig.planning.Stay`
        stages in order.
    regions : mapping of str to Polytope
        The named regions the stages refer to.
    x0 : ndarray, shape (2,)
        The initial state.
    A, B : ndarray
        The time-invariant dynamics ``x+ = A x + B u + w`` (2 states).
    U : Polytope
        The input set.
    cases : tuple of PlanningCase
        The runs of the example.
    switch_radius : float, optional
        Ball radius that must fit in the next cell before the cell rule moves on, passed to
        :func:`~selftrig.planning.compile_tasks` (None: its default).
    max_plans : int, default 500
        Cap on the candidate tubes :func:`~selftrig.planning.compile_tasks` evaluates.
    """

    name: str
    workspace: Workspace
    stages: tuple[Stage, ...]
    regions: Mapping[str, Polytope]
    x0: NDArray[np.float64]
    A: NDArray[np.float64]
    B: NDArray[np.float64]
    U: Polytope
    cases: tuple[PlanningCase, ...]
    switch_radius: float | None = None
    max_plans: int = 500

    def case(self, name: str) -> PlanningCase:
        """Return the case called ``name``.

        Parameters
        ----------
        name : str
            A case name of :attr:`cases`.

        Returns
        -------
        PlanningCase
            The case.

        Raises
        ------
        InvalidInputError
            If there is no such case (the message lists the available ones).
        """
        for c in self.cases:
            if c.name == name:
                return c
        raise InvalidInputError(f"unknown case {name!r}; available: "
                                f"{', '.join(c.name for c in self.cases)}")

    def compile(self, W: Polytope) -> CompiledTasks:
        """Compile the stages with disturbance set W (see :func:`compile_tasks`).

        Parameters
        ----------
        W : Polytope
            The disturbance set (a case's ``W``).

        Returns
        -------
        CompiledTasks
            The time-varying problem, its tube and the stage schedule.
        """
        return compile_tasks(self.workspace, self.stages, self.x0, A=self.A, B=self.B,
                             U=self.U, W=W, switch_radius=self.switch_radius,
                             max_plans=self.max_plans, name=self.name)


def _box(data: Any, where: str, source: str, dim: int) -> tuple[NDArray[np.float64],
                                                                 NDArray[np.float64]]:
    check_table(data, _BOX, where, source)
    lo = vector(data["lower"], f"{where}.lower", source, size=dim)
    hi = vector(data["upper"], f"{where}.upper", source, size=dim)
    if np.any(lo >= hi):
        raise ProblemFileError(f"{source}: `{where}` is empty or degenerate: lower >= upper "
                               "in some coordinate")
    return lo, hi


def _set(data: Any, where: str, source: str, dim: int, schema: Mapping[str, Field]) -> Polytope:
    check_table(data, schema, where, source)
    keys = list(data)
    if len(keys) != 1:
        raise ProblemFileError(f"{source}: `{where}` must have exactly one of "
                               f"{', '.join(schema)}; got {keys or 'none'}")
    kind = keys[0]
    if kind == "zero":
        if data[kind] is not True:
            raise ProblemFileError(f"{source}: `{where}.zero` must be true")
        return Polytope.point(np.zeros(dim))
    return SetSpec(kind, data[kind], f"{where}.{kind}", source).build(dim)


def load_example(scenario: Scenario) -> PlanningProblem:
    """Turn a Scenario's ``[planning]`` table into a :class:`PlanningProblem`.

    Parameters
    ----------
    scenario : Scenario
        A scenario with a ``[planning]`` table, a time-invariant 2-state ``[system]``,
        ``sets.input`` and one ``initial.x0`` (e.g. ``load("example3")``).

    Returns
    -------
    PlanningProblem
        The validated planning data.

    Raises
    ------
    ProblemFileError
        Naming the file and key for every unknown, missing or malformed entry (unknown
        region names in stages, a stage with both or neither of reach/stay, ...).
    """
    src = scenario.source
    pl = scenario.planning
    if pl is None:
        raise ProblemFileError(f"{src}: the scenario has no `[planning]` table")
    check_table(pl, _PLANNING, "planning", src)
    if not scenario.is_time_invariant:
        raise ProblemFileError(f"{src}: `[planning]` needs a time-invariant `[system]` (A, B)")
    seg = scenario.segments[0]
    nx, nu = scenario.nx, scenario.nu
    if nx != 2:
        raise ProblemFileError(f"{src}: `[planning]` is planar: `system.A` must be 2 x 2; "
                               f"got {nx} x {nx}")
    if "input" not in scenario.sets:
        raise ProblemFileError(f"{src}: `[planning]` needs `sets.input`")
    U = scenario.sets["input"].build(nu)
    if not scenario.x0:
        raise ProblemFileError(f"{src}: `[planning]` needs `initial.x0`")
    if len(scenario.x0) != 1:
        raise ProblemFileError(f"{src}: `[planning]` takes one initial state (`initial.x0`)")
    lo, hi = _box(pl["workspace"], "planning.workspace", src, nx)
    margin = number(pl.get("margin", 0.0), "planning.margin", src)
    if margin < 0:
        raise ProblemFileError(f"{src}: `planning.margin` must be >= 0; got {margin}")
    obstacles, names = [], []
    for i, ob in enumerate(pl.get("obstacles", [])):
        where = f"planning.obstacles[{i}]"
        check_table(ob, _OBSTACLE, where, src)
        olo, ohi = _box({"lower": ob["lower"], "upper": ob["upper"]}, where, src, nx)
        obstacles.append(np.column_stack([olo, ohi]))
        names.append(ob.get("name", f"O{i + 1}"))
    ws = Workspace(np.column_stack([lo, hi]), obstacles, margin, names=names)
    regions_raw = pl["regions"]
    regions = {str(k): _set(v, f"planning.regions.{k}", src, nx, _REGION)
               for k, v in regions_raw.items()}
    if not regions:
        raise ProblemFileError(f"{src}: `planning.regions` must define at least one region")
    stages: list[Stage] = []
    for i, st in enumerate(pl["stages"]):
        where = f"planning.stages[{i}]"
        check_table(st, _STAGE, where, src)
        kinds = [k for k in ("reach", "stay") if k in st]
        if len(kinds) != 1:
            raise ProblemFileError(f"{src}: `{where}` must have exactly one of reach, stay; "
                                   f"got {kinds or 'none'}")
        kind = kinds[0]
        region = st[kind]
        if region not in regions:
            raise ProblemFileError(f"{src}: `{where}.{kind}` = {region!r} is not a region of "
                                   f"`planning.regions` ({', '.join(regions)})")
        need, other = ("deadline", "steps") if kind == "reach" else ("steps", "deadline")
        if need not in st:
            raise ProblemFileError(f"{src}: missing required key `{where}.{need}`")
        if other in st:
            raise ProblemFileError(f"{src}: `{where}.{other}` is not allowed in a {kind} stage")
        if st[need] < 1:
            raise ProblemFileError(f"{src}: `{where}.{need}` must be >= 1; got {st[need]}")
        stages.append(Reach(regions[region], int(st[need]), region) if kind == "reach"
                      else Stay(regions[region], int(st[need]), region))
    cases: list[PlanningCase] = []
    for i, cs in enumerate(pl["cases"]):
        where = f"planning.cases[{i}]"
        check_table(cs, _CASE, where, src)
        W = _set(cs["disturbance"], f"{where}.disturbance", src, nx, _DIST)
        if cs["method"] == "algorithm1":
            extra = {"solver": cs.get("solver", "exact"), "seed": int(cs.get("seed", 0))}
        else:
            for key in ("solver", "seed"):
                if key in cs:
                    raise ProblemFileError(f"{src}: `{where}.{key}` is only used by method "
                                           "'algorithm1'")
            extra = {}
        if any(c.name == cs["name"] for c in cases):
            raise ProblemFileError(f"{src}: `{where}.name` = {cs['name']!r} is used twice")
        cases.append(PlanningCase(cs["name"], cs["method"], W,
                                  description=cs.get("description", ""), **extra))
    sr = pl.get("switch_radius")
    return PlanningProblem(
        name=scenario.name, workspace=ws, stages=tuple(stages), regions=regions,
        x0=np.asarray(scenario.x0[0], dtype=np.float64), A=seg.A, B=seg.B, U=U,
        cases=tuple(cases),
        switch_radius=None if sr is None else number(sr, "planning.switch_radius", src),
        max_plans=int(pl.get("max_plans", 500)))


# ---------------------------------------------------------------------------- checks
@dataclass(frozen=True)
class StageCheck:
    """Whether a trajectory met one stage, and when.

    Parameters
    ----------
    stage : int
        Index of the stage in the task.
    description : str
        The stage's :meth:`describe` text.
    satisfied : bool
        Whether the trajectory met it.
    first, last : int or None
        First and last instant of the stage's window in the trajectory (None if unmet).
    """

    stage: int
    description: str
    satisfied: bool
    first: int | None  # first instant of the stage's window in the trajectory
    last: int | None


def check_stages(states: NDArray[np.float64], stages: Sequence[Stage]) -> list[StageCheck]:
    """Monitor the stages on a trajectory ``x_0..x_K`` (exact membership, no tolerance).

    Each Reach with its following Stays is matched at the *earliest* instant ``k``
    (after the previous block ended, ``k <= deadline``) from which the reach and every
    following stay hold; the earliest end is optimal for the later blocks, so greedy
    matching decides satisfiability exactly. A stage after a failed one is unsatisfied.

    Parameters
    ----------
    states : ndarray, shape (K + 1, nx)
        The trajectory.
    stages : sequence of Stage
        The task; it must start with a Reach (a Stay follows a Reach or a Stay).

    Returns
    -------
    list of StageCheck
        One check per stage, in order.

    Raises
    ------
    InvalidInputError
        If a Stay does not follow a Reach or a Stay.
    """
    X = np.asarray(states, dtype=np.float64)
    K = X.shape[0] - 1
    out: list[StageCheck] = []
    e, ok = 0, True
    i = 0
    st = list(stages)

    def inside(R: Polytope, k: int) -> bool:
        return bool(np.all(R.A @ X[k] <= R.b))

    while i < len(st):
        s = st[i]
        if not isinstance(s, Reach):
            raise InvalidInputError(f"`stages[{i}]` (a Stay) must follow a Reach or a Stay")
        j = i + 1
        stays: list[Stay] = []
        while j < len(st) and isinstance(st[j], Stay):
            stays.append(st[j])  # type: ignore[arg-type]
            j += 1
        found: int | None = None
        if ok:
            for k in range(e, min(s.deadline, K) + 1):
                if not inside(s.region, k):
                    continue
                t, good = k, True
                for y in stays:
                    if t + y.steps > K or not all(inside(y.region, q)
                                                  for q in range(t, t + y.steps + 1)):
                        good = False
                        break
                    t += y.steps
                if good:
                    found = k
                    break
        if found is None:
            ok = False
            out.append(StageCheck(i, s.describe(), False, None, None))
            out.extend(StageCheck(i + 1 + m, y.describe(), False, None, None)
                       for m, y in enumerate(stays))
        else:
            out.append(StageCheck(i, s.describe(), True, found, found))
            t = found
            for m, y in enumerate(stays):
                out.append(StageCheck(i + 1 + m, y.describe(), True, t, t + y.steps))
                t += y.steps
            e = t
        i = j
    return out


# ---------------------------------------------------------------------------- runs
class _PlanReplay:
    """Replays an open-loop piecewise-constant plan as a sampled controller."""

    def __init__(self, inputs: NDArray[np.float64], instants: Sequence[int]) -> None:
        self.inputs = inputs
        self.instants = sorted(int(t) for t in instants)
        self.name = "min-sampling-plan"

    def decide(self, k: int, x: NDArray[np.float64]) -> Decision:
        if k not in self.instants:
            raise InvalidInputError(f"the plan has no sampling instant at k = {k}")
        i = self.instants.index(k)
        nxt = self.instants[i + 1] if i + 1 < len(self.instants) else self.inputs.shape[0]
        seg = self.inputs[k:nxt]
        return Decision(u=seg[0].copy(), inputs=seg.copy(), hold=nxt - k, next_sample=nxt)


@dataclass
class CaseResult:
    """The outcome of one Example 3 case (see :func:`run_case`).

    ``n_updates`` is the number of sampling instants (control updates, counting k = 0).
    ``safe[k]`` is the exact membership of ``x_k`` in the non-convex safe region,
    ``in_tube[k]`` that of ``x_k`` in X*_k (up to 1e-9), ``max_penetration``
    the deepest unsafe excursion (<= 0 when every step is safe).

    Parameters
    ----------
    name : str
        The case's name.
    method : str
        ``"algorithm1"`` or ``"min-sampling"``.
    compiled : CompiledTasks
        The compiled task the run used.
    record : RunRecord
        The simulator's record of the run.
    n_updates : int
        Number of sampling instants (control updates, counting k = 0).
    sampling_instants : list of int
        The sampling instants.
    states : ndarray, shape (K + 1, 2)
        The trajectory.
    inputs : ndarray, shape (K, nu)
        The applied inputs.
    safe : ndarray of bool, shape (K + 1,)
        Exact membership of each state in the safe region.
    in_tube : ndarray of bool, shape (K + 1,)
        Membership of each state in X*_k (up to 1e-9).
    max_penetration : float
        The deepest unsafe excursion (<= 0 when every step is safe).
    stage_checks : list of StageCheck
        The result of :func:`check_stages`.
    timings : dict, optional
        Seconds of ``compile``, ``precompute``, ``online`` and ``offline``.
    info : dict, optional
        Extras (``plan_margin`` of the min-sampling plan).
    """

    name: str
    method: str
    compiled: CompiledTasks
    record: RunRecord
    n_updates: int
    sampling_instants: list[int]
    states: NDArray[np.float64]
    inputs: NDArray[np.float64]
    safe: NDArray[np.bool_]
    in_tube: NDArray[np.bool_]
    max_penetration: float
    stage_checks: list[StageCheck]
    timings: dict[str, float] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def violations(self) -> int:
        """Unsafe steps + simulator violations + failed stages (0 for a correct run)."""
        return (int(np.count_nonzero(~self.safe)) + len(self.record.violations)
                + sum(not c.satisfied for c in self.stage_checks))

    @property
    def ok(self) -> bool:
        """True iff the run finished, every step was safe and every stage was met."""
        return (not self.record.failed and self.violations == 0
                and self.states.shape[0] == self.compiled.N + 1)


def run_case(problem: PlanningProblem, case: PlanningCase | str, *,
             compiled: CompiledTasks | None = None) -> CaseResult:
    """Run one case of Example 3 and check it against the true safe region and the stages.

    ``"algorithm1"``: :class:`~selftrig.control.SelfTriggeredController` (the case's
    solver) in closed loop with a uniform disturbance in W seeded by the case's seed.
    ``"min-sampling"``: the P^4 MILP (:func:`~selftrig.control.min_sampling.min_sampling_control`,
    W must be {0}), then the plan is replayed open loop through the simulator.

    Timings (seconds): ``compile`` (task compilation: tube), ``precompute`` (controller
    tables, Algorithm 1 only), ``online`` (all decisions / the MILP), ``offline`` =
    compile + precompute.

    Parameters
    ----------
    problem : PlanningProblem
        The example (:func:`load_example`).
    case : PlanningCase or str
        The case, or its name.
    compiled : CompiledTasks, optional
        The case's compiled task when already computed (else ``problem.compile(case.W)``).

    Returns
    -------
    CaseResult
        The run and its checks.

    Raises
    ------
    InvalidInputError
        An unknown case name, or a min-sampling plan whose replay does not reproduce it.
    """
    from selftrig.control import SelfTriggeredController
    from selftrig.control.min_sampling import min_sampling_control
    from selftrig.simulation import Fixed, Uniform, simulate

    c = problem.case(case) if isinstance(case, str) else case
    if compiled is None:
        compiled = problem.compile(c.W)
    pb, tube = compiled.problem, compiled.tube
    timings = {"compile": compiled.seconds}
    info: dict[str, Any] = {}
    if c.method == "algorithm1":
        t0 = time.perf_counter()
        ctrl = SelfTriggeredController(tube, solver=c.solver)
        timings["precompute"] = time.perf_counter() - t0
        rec = simulate(ctrl, pb, Uniform(), rng=c.seed)
        timings["online"] = float(sum(rec.decide_wall_times))
    elif c.method == "min-sampling":
        timings["precompute"] = 0.0
        plan = min_sampling_control(tube, problem.x0)
        timings["online"] = plan.solve_time
        info["plan_margin"] = plan.margin
        replay = _PlanReplay(np.asarray(plan.inputs), plan.sampling_instants)
        rec = simulate(replay, pb, Fixed(np.zeros((pb.N, pb.nx))), rng=0)
        if not np.allclose(rec.states, plan.states, rtol=0.0, atol=1e-9):
            raise InvalidInputError("the replayed plan does not reproduce the plan's states")
    else:  # pragma: no cover - validated by PlanningCase producers
        raise InvalidInputError(f"unknown method {c.method!r}; expected one of {METHODS}")
    timings["offline"] = timings["compile"] + timings["precompute"]
    X = np.asarray(rec.states)
    safe = np.asarray(problem.workspace.is_safe(X), dtype=bool)
    pen = np.asarray(problem.workspace.penetration(X))
    # 1e-9: the inward offset `delta` of the compiled sets dominates float rounding of x_k
    in_tube = np.array([float(tube.state_margin(k, X[k])) >= -1e-9 for k in range(X.shape[0])])
    checks = check_stages(X, compiled.stages)
    res = CaseResult(
        name=c.name, method=c.method, compiled=compiled, record=rec,
        n_updates=rec.n_samplings, sampling_instants=list(rec.sampling_instants),
        states=X, inputs=np.asarray(rec.inputs), safe=safe, in_tube=in_tube,
        max_penetration=float(pen.max()), stage_checks=checks, timings=timings, info=info)
    logger.info("%s: %d updates, %d violations, arrivals %s", c.name, res.n_updates,
                res.violations, compiled.arrival_times)
    return res
