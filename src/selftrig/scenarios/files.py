"""Problem files: TOML descriptions of a user's problem, parsed into a :class:`Scenario`.

Layout (every table but ``[system]`` and ``[sets]`` is optional)::

    name = "my-problem"
    description = "..."
    notes = ["anything the output should say about the data"]

    [problem]
    horizon = 10              # or "minimal" (Remark 3.2) with max_horizon
    max_horizon = 100

    [system]                  # time-invariant shorthand ...
    A = [[1, 1], [0, 1]]
    B = [[0.5], [1]]
    # ... or per-interval data (steps are inclusive, cover 0..N-1):
    # [[system.segments]]
    # steps = [0, 5]
    # A = ...; B = ...; input = {...}; disturbance = {...}; state = {...}

    [sets]                    # a set is one of
    state = { box = { lower = [-20, -8], upper = [20, 8] } }   # box
    input = { hrep = { A = [[1], [-1]], b = [4.5, 4.5] } }      # H-representation
    disturbance = { vertices = [[...], ...] }                  # convex hull of points
    terminal = { mrpi = { epsilon = 1e-3 } }                   # or max_rpi = {}, or a set
    initial = { point = [10, 6] }                               # optional X_0; zero = true is {0}

    [initial]
    x0 = [10, 6]              # or states = [[...], [...]]

    [cost]                    Q = ..., R = ...
    [controller]              solver = "exact", input_rule = "least-cost"
    [tube]                    method = "exact" | "inner" | "auto", complexity, budget_seconds,
                              budget_facets, margin (options of compute_tube)
    [simulation]              runs, seed, disturbance, stop, figure_trajectories
    [comparison]              methods = ["algorithm1-exact", "rstmpc", ...]
    [rstmpc]                  options of the reconstructed baseline
    [planning]                workspace/obstacles/stages (Example 3), validated by the planner
"""

from __future__ import annotations

import dataclasses
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from selftrig.control.vocabulary import HOLD_RULES as _HOLD_RULES
from selftrig.control.vocabulary import INPUT_RULES as _INPUT_RULES
from selftrig.control.vocabulary import SOLVERS as _SOLVERS
from selftrig.errors import ProblemFileError
from selftrig.scenarios.schema import Field, check_table, matrix, number, vector
from selftrig.sets import Polytope

__all__ = ["TUBE_METHODS", "Scenario", "SetSpec", "check_tube_options", "load_file",
           "parse_scenario"]

# the controller's vocabulary, declared once in selftrig.control.vocabulary
SOLVERS, INPUT_RULES, HOLD_RULES = _SOLVERS, _INPUT_RULES, _HOLD_RULES
DISTURBANCES = ("uniform", "vertices", "worst-case", "gaussian")
STOPS = ("terminal", "horizon")

_ROOT: dict[str, Field] = {
    "name": Field("str", required=True), "description": Field("str"), "notes": Field("any"),
    "problem": Field("table"), "system": Field("table", required=True),
    "sets": Field("table", required=True), "initial": Field("table"), "cost": Field("table"),
    "controller": Field("table"), "simulation": Field("table"), "comparison": Field("table"),
    "rstmpc": Field("table"), "planning": Field("table"), "variants": Field("table"),
    "tube": Field("table"),
}
_PROBLEM = {"horizon": Field("any", required=True), "max_horizon": Field("int")}
_SYSTEM = {"A": Field("matrix"), "B": Field("matrix"), "segments": Field("list-of-tables")}
_SEGMENT = {"steps": Field("any", required=True), "A": Field("matrix", required=True),
            "B": Field("matrix", required=True), "input": Field("table"),
            "disturbance": Field("table"), "state": Field("table")}
_SETS = {"state": Field("table"), "input": Field("table"), "disturbance": Field("table"),
         "terminal": Field("table"), "initial": Field("table")}
_SET = {"box": Field("table"), "hrep": Field("table"), "vertices": Field("any"),
        "point": Field("any"), "zero": Field("bool"), "mrpi": Field("table"),
        "max_rpi": Field("table")}
_INITIAL = {"x0": Field("any"), "states": Field("any")}
_COST = {"Q": Field("matrix"), "R": Field("matrix")}
_CONTROLLER = {"solver": Field("str", choices=SOLVERS),
               "input_rule": Field("str", choices=INPUT_RULES),
               "hold_rule": Field("str", choices=HOLD_RULES), "beta": Field("float"),
               "max_hold": Field("int"),
               "tail": Field("str", choices=("terminal-rpi", "max-rpi", "converged"))}
_SIMULATION = {"runs": Field("int"), "seed": Field("int"),
               "disturbance": Field("str", choices=DISTURBANCES),
               "stop": Field("str"), "figure_trajectories": Field("int"),
               "sigma": Field("float"), "steps": Field("int")}
_COMPARISON = {"methods": Field("any", required=True)}
TUBE_METHODS = ("exact", "inner", "auto")
_TUBE = {"method": Field("str", choices=TUBE_METHODS), "complexity": Field("int"),
         "budget_seconds": Field("float"), "budget_facets": Field("int"),
         "margin": Field("float")}
_RSTMPC = {"horizon": Field("int"), "M_max": Field("int"),
           "input_mode": Field("str", choices=("zoh", "sequence")),
           "rule": Field("str", choices=("A", "B")), "beta": Field("float"),
           "tradeoff_betas": Field("any")}
_VARIANT = {"description": Field("str"), "sets": Field("table"), "notes": Field("any"),
            "expect_infeasible": Field("bool"), "controller": Field("table"),
            "simulation": Field("table")}


@dataclass(frozen=True)
class SetSpec:
    """A set as written in a problem file; ``build`` turns it into a Polytope.

    ``kind`` is one of box, hrep, vertices, point, zero, mrpi, max_rpi. The last two are
    computed from the closed loop of the LQR gain (terminal sets only).
    """

    kind: str
    params: Mapping[str, Any]
    where: str
    source: str

    @property
    def is_invariant_kind(self) -> bool:
        """Whether the set must be computed as an invariant set (mrpi, max_rpi)."""
        return self.kind in ("mrpi", "max_rpi")

    def build(self, dim: int) -> Polytope:
        """Return the Polytope (box, hrep, vertices, point, zero); it must be compact.

        Raises
        ------
        ProblemFileError
            Malformed data, or a set that is empty or unbounded (every set of the problem
            must be compact, Assumption 2.2).
        """
        P = self._build(dim)
        if P.is_empty():
            raise ProblemFileError(f"{self.source}: `{self.where}` is empty")
        if not P.is_bounded():
            raise ProblemFileError(f"{self.source}: `{self.where}` is unbounded; every set of "
                                   "the problem must be compact (Assumption 2.2)")
        return P

    def _build(self, dim: int) -> Polytope:
        p, w, s = self.params, self.where, self.source
        if self.kind == "box":
            check_table(p, {"lower": Field("any", True), "upper": Field("any", True)}, w, s)
            lo = vector(p["lower"], f"{w}.lower", s, size=dim)
            hi = vector(p["upper"], f"{w}.upper", s, size=dim)
            if np.any(lo > hi):
                raise ProblemFileError(f"{s}: `{w}` is empty: lower > upper in some coordinate")
            return Polytope.box(lo, hi)
        if self.kind == "hrep":
            check_table(p, {"A": Field("any", True), "b": Field("any", True)}, w, s)
            A = matrix(p["A"], f"{w}.A", s, cols=dim)
            b = vector(p["b"], f"{w}.b", s, size=A.shape[0])
            return Polytope(A, b)
        if self.kind == "vertices":
            V = matrix(p["value"], w, s, cols=dim)
            return Polytope.from_vertices(V)
        if self.kind == "point":
            return Polytope.point(vector(p["value"], w, s, size=dim))
        if self.kind == "zero":
            return Polytope.point(np.zeros(dim))
        raise ProblemFileError(f"{s}: `{w}` of kind {self.kind!r} must be computed by the "
                               "problem builder (terminal sets only)")


def _set_spec(data: Any, where: str, source: str) -> SetSpec:
    check_table(data, _SET, where, source)
    keys = [k for k in data if k in _SET]
    if len(keys) != 1:
        raise ProblemFileError(f"{source}: `{where}` must have exactly one of "
                               f"{', '.join(_SET)}; got {keys or 'none'}")
    kind = keys[0]
    value = data[kind]
    if kind == "zero" and value is not True:
        raise ProblemFileError(f"{source}: `{where}.zero` must be true")
    params = value if isinstance(value, Mapping) else {"value": value}
    return SetSpec(kind, params, f"{where}.{kind}", source)


@dataclass(frozen=True)
class Segment:
    """Data that holds on the steps ``first..last`` (inclusive)."""

    first: int
    last: int
    A: NDArray[np.float64]
    B: NDArray[np.float64]
    input: SetSpec | None = None
    disturbance: SetSpec | None = None
    state: SetSpec | None = None


@dataclass(frozen=True)
class Scenario:
    """A parsed, validated problem file (plain data; the builder makes the Problem).

    Parameters
    ----------
    name : str
        The file's ``name``.
    source : str
        Where the data came from (a path, or a label for in-memory data); error messages
        start with it.
    description : str
        The file's ``description`` ("" if absent).
    notes : tuple of str
        The file's ``notes`` (errata, reconstruction notes) shown in reports.
    horizon : int or "minimal"
        ``problem.horizon``: N, or ``"minimal"`` for the search of Remark 3.2.
    max_horizon : int
        ``problem.max_horizon``: the largest N the minimal-horizon search tries (default 200).
    segments : tuple of Segment
        The system ``[system]`` (one segment) or ``[[segments]]`` (time-varying), each with
        its steps ``first..last``, ``A``, ``B`` and optional per-segment sets.
    sets : mapping of str to SetSpec
        ``[sets]``: ``state``, ``input``, ``disturbance``, ``terminal`` and optionally
        ``initial`` (X_0), as specifications built on demand.
    x0 : tuple of ndarray
        The initial states (``initial.x0`` or the rows of ``initial.states``; may be empty).
    Q, R : ndarray or None
        ``[cost]`` weights of ``||x||_Q^2 + ||u||_R^2`` (None when absent).
    controller : mapping
        ``[controller]`` options (``solver``, ``input_rule``, ``hold_rule``, ``beta``,
        ``max_hold``, ``tail``).
    simulation : mapping
        ``[simulation]`` options (``runs``, ``seed``, ``disturbance``, ``stop``, ...).
    methods : tuple of str
        ``comparison.methods`` (default: Algorithm 1 with the file's solver and input rule).
    rstmpc : mapping
        ``[rstmpc]`` options of the RSTMPC baseline (e.g. ``M_max``).
    planning : mapping or None
        ``[planning]`` (the motion-planning example), None when absent.
    variants : mapping, optional
        ``[variants.NAME]`` overrides, applied by :meth:`with_variant`.
    raw : mapping, optional
        The parsed TOML document itself.
    tube : mapping, optional
        ``[tube]`` options of :func:`~selftrig.reachability.compute_tube` (``method``,
        ``complexity``, budgets).
    """

    name: str
    source: str
    description: str
    notes: tuple[str, ...]
    horizon: int | str
    max_horizon: int
    segments: tuple[Segment, ...]
    sets: Mapping[str, SetSpec]
    x0: tuple[NDArray[np.float64], ...]
    Q: NDArray[np.float64] | None
    R: NDArray[np.float64] | None
    controller: Mapping[str, Any]
    simulation: Mapping[str, Any]
    methods: tuple[str, ...]
    rstmpc: Mapping[str, Any]
    planning: Mapping[str, Any] | None
    variants: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    raw: Mapping[str, Any] = field(default_factory=dict, repr=False)
    tube: Mapping[str, Any] = field(default_factory=dict)
    # the built problem and its tube, computed once on first use (not copied by replace())
    _cache: dict[str, Any] = field(default_factory=dict, init=False, repr=False,
                                   compare=False)

    def __repr__(self) -> str:
        kind = "time-invariant" if self.is_time_invariant else f"{len(self.segments)} segments"
        return (f"Scenario({self.name!r}, source={self.source!r}, nx={self.nx}, nu={self.nu}, "
                f"horizon={self.horizon!r}, {kind}, methods={list(self.methods)})")

    @property
    def built(self) -> Any:
        """The :class:`~selftrig.scenarios.BuiltProblem` of the first initial state (cached).

        Building computes the LQR gain, an invariant terminal set and a minimal horizon when
        the file asks for them; see :func:`selftrig.scenarios.build_problem`.
        """
        if "built" not in self._cache:
            from selftrig.scenarios.build import build_problem

            self._cache["built"] = build_problem(self)
        return self._cache["built"]

    @property
    def problem(self) -> Any:
        """The :class:`~selftrig.systems.Problem` of the file (built on first use)."""
        return self.built.problem

    def target_tube(self, *, progress: bool = False) -> Any:
        """The target tube with the file's ``[tube]`` options (computed once, cached).

        Parameters
        ----------
        progress : bool, default False
            Show the per-step progress of :func:`~selftrig.reachability.compute_tube`.

        Returns
        -------
        TargetTube
            The tube of :attr:`problem` (built on first use).
        """
        return self.built.target_tube(progress=progress)

    def controller_options(self) -> dict[str, Any]:
        """The file's ``[controller]`` and ``[cost]`` as SelfTriggeredController arguments."""
        out: dict[str, Any] = dict(self.built.controller_options())
        return out

    @property
    def nx(self) -> int:
        """State dimension."""
        return int(self.segments[0].A.shape[0])

    @property
    def nu(self) -> int:
        """Input dimension."""
        return int(self.segments[0].B.shape[1])

    @property
    def is_time_invariant(self) -> bool:
        """Whether one segment covers every step."""
        return len(self.segments) == 1

    def with_tube(self, **options: Any) -> Scenario:
        """Return the scenario with ``[tube]`` options replaced (None values are ignored).

        The CLI flags ``--tube-method``, ``--complexity``, ``--budget-seconds`` and
        ``--budget-facets`` go through here; they override the file's keys.

        Parameters
        ----------
        **options
            ``[tube]`` keys (``method``, ``complexity``, ``budget_seconds``,
            ``budget_facets``, ...) and their values; None means "not given".

        Returns
        -------
        Scenario
            ``self`` when nothing is given, else a copy with the merged ``[tube]`` table.

        Raises
        ------
        ProblemFileError
            An unknown key or an invalid value.
        """
        given = {k: v for k, v in options.items() if v is not None}
        if not given:
            return self
        check_table(given, _TUBE, "tube", self.source)
        tube = {**self.tube, **given}
        check_tube_options(tube, self.source)
        raw = {**self.raw, "tube": tube}
        return dataclasses.replace(self, tube=tube, raw=raw)

    def with_variant(self, variant: str) -> Scenario:
        """Return the scenario with the ``[variants.NAME]`` set overrides applied.

        Parameters
        ----------
        variant : str
            The name of a ``[variants.NAME]`` table of the file.

        Returns
        -------
        Scenario
            A new scenario with the variant's ``sets``, ``controller`` and ``simulation``
            overrides (and its notes) applied, re-validated, named ``"{name}-{variant}"``.

        Raises
        ------
        ProblemFileError
            If the file has no such variant.
        """
        if variant not in self.variants:
            raise ProblemFileError(f"{self.source}: unknown variant {variant!r}; available: "
                                   f"{', '.join(self.variants) or 'none'}")
        raw = {k: v for k, v in self.raw.items() if k != "variants"}
        over = self.variants[variant]
        sets = dict(raw.get("sets", {}))
        sets.update(over.get("sets", {}))
        raw["sets"] = sets
        for key in ("controller", "simulation"):  # e.g. a run-for-ever variant (issue #12)
            if key in over:
                raw[key] = {**raw.get(key, {}), **over[key]}
        # a variant's notes replace the base notes (they describe different data)
        if "notes" in over:
            raw["notes"] = list(_notes(over["notes"], f"variants.{variant}.notes", self.source))
        if "description" in over:
            raw["description"] = over["description"]
        raw["name"] = f"{self.name}-{variant}"
        return parse_scenario(raw, self.source)


def _notes(value: Any, where: str, source: str) -> tuple[str, ...]:
    if value is None:
        return ()
    if isinstance(value, str):
        return (value,)
    if isinstance(value, list) and all(isinstance(v, str) for v in value):
        return tuple(value)
    raise ProblemFileError(f"{source}: `{where}` must be a string or a list of strings")


def _steps(value: Any, where: str, source: str) -> tuple[int, int]:
    if (not isinstance(value, list) or len(value) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in value)
            or value[0] < 0 or value[1] < value[0]):
        raise ProblemFileError(f"{source}: `{where}` must be [first, last] with "
                               f"0 <= first <= last; got {value!r}")
    return int(value[0]), int(value[1])


def _segments(system: Mapping[str, Any], source: str) -> tuple[Segment, ...]:
    check_table(system, _SYSTEM, "system", source)
    has_ti = "A" in system or "B" in system
    if has_ti == ("segments" in system):
        raise ProblemFileError(f"{source}: `system` needs either A and B (time-invariant) or "
                               "segments (time-varying), not both")
    if has_ti:
        if "A" not in system or "B" not in system:
            raise ProblemFileError(f"{source}: `system` needs both A and B")
        A = matrix(system["A"], "system.A", source)
        if A.shape[0] != A.shape[1]:
            raise ProblemFileError(f"{source}: `system.A` must be square; got {A.shape}")
        B = matrix(system["B"], "system.B", source, rows=A.shape[0])
        return (Segment(0, -1, A, B),)
    segs = []
    nx = nu = None
    expected = 0
    for i, seg in enumerate(system["segments"]):
        where = f"system.segments[{i}]"
        check_table(seg, _SEGMENT, where, source)
        first, last = _steps(seg["steps"], f"{where}.steps", source)
        if first != expected:
            raise ProblemFileError(f"{source}: `{where}.steps` must start at {expected} "
                                   f"(segments must cover 0..N-1 in order); got {first}")
        expected = last + 1
        A = matrix(seg["A"], f"{where}.A", source, rows=nx, cols=nx)
        if A.shape[0] != A.shape[1]:
            raise ProblemFileError(f"{source}: `{where}.A` must be square; got {A.shape}")
        nx = A.shape[0]
        B = matrix(seg["B"], f"{where}.B", source, rows=nx, cols=nu)
        nu = B.shape[1]
        segs.append(Segment(
            first, last, A, B,
            *(_set_spec(seg[k], f"{where}.{k}", source) if k in seg else None
              for k in ("input", "disturbance", "state"))))
    return tuple(segs)


def parse_scenario(data: Mapping[str, Any], source: str) -> Scenario:
    """Validate a parsed TOML document and return the Scenario (no set is computed).

    Parameters
    ----------
    data : mapping
        The parsed document (e.g. ``tomllib.load``), with the problem-file schema.
    source : str
        Where it came from; every error message starts with it.

    Returns
    -------
    Scenario
        The validated scenario (explicit sets are built once to check them).

    Raises
    ------
    ProblemFileError
        Unknown keys, wrong types, missing required keys or inconsistent data.
    """
    check_table(data, _ROOT, "", source)
    segments = _segments(data["system"], source)
    nx = int(segments[0].A.shape[0])
    check_table(data["sets"], _SETS, "sets", source)
    sets = {k: _set_spec(v, f"sets.{k}", source) for k, v in data["sets"].items()}
    nu0 = int(segments[0].B.shape[1])
    for key, spec in sets.items():  # validate the contents now, not only when built
        if not spec.is_invariant_kind:
            spec.build(nu0 if key == "input" else nx)
    for seg in segments:
        for key in ("input", "disturbance", "state"):
            spec = getattr(seg, key)
            if spec is not None:
                spec.build(nu0 if key == "input" else nx)
    for key in ("state", "input", "disturbance", "terminal"):
        covered = all(getattr(s, key, None) is not None for s in segments) if key in (
            "state", "input", "disturbance") else False
        if key not in sets and not covered:
            raise ProblemFileError(f"{source}: missing required key `sets.{key}`")
    problem = data.get("problem", {"horizon": None})
    check_table(problem, _PROBLEM, "problem", source) if "problem" in data else None
    horizon = problem.get("horizon")
    if len(segments) > 1:
        n_steps = segments[-1].last + 1
        if horizon is None:
            horizon = n_steps
        if horizon != n_steps:
            raise ProblemFileError(f"{source}: `problem.horizon` = {horizon!r} but the system "
                                   f"segments cover {n_steps} step{'s' if n_steps != 1 else ''}")
    if horizon is None:
        raise ProblemFileError(f"{source}: missing required key `problem.horizon` "
                               "(an integer >= 1 or \"minimal\")")
    if not ((isinstance(horizon, int) and not isinstance(horizon, bool) and horizon >= 1)
            or horizon == "minimal"):
        raise ProblemFileError(f"{source}: `problem.horizon` must be an integer >= 1 or "
                               f"\"minimal\"; got {horizon!r}")
    max_horizon = int(problem.get("max_horizon", 200))
    initial = data.get("initial", {})
    check_table(initial, _INITIAL, "initial", source)
    if "x0" in initial and "states" in initial:
        raise ProblemFileError(f"{source}: `initial` takes x0 or states, not both")
    if "x0" in initial:
        x0s: tuple[NDArray[np.float64], ...] = (vector(initial["x0"], "initial.x0", source,
                                                       size=nx),)
    elif "states" in initial:
        S = matrix(initial["states"], "initial.states", source, cols=nx)
        x0s = tuple(S)
    else:
        x0s = ()
    cost = data.get("cost", {})
    check_table(cost, _COST, "cost", source)
    nu = int(segments[0].B.shape[1])
    Q = matrix(cost["Q"], "cost.Q", source, rows=nx, cols=nx) if "Q" in cost else None
    R = matrix(cost["R"], "cost.R", source, rows=nu, cols=nu) if "R" in cost else None
    controller = dict(data.get("controller", {}))
    check_table(controller, _CONTROLLER, "controller", source)
    simulation = dict(data.get("simulation", {}))
    check_table(simulation, _SIMULATION, "simulation", source)
    stop = simulation.get("stop", "horizon")
    if stop not in (*STOPS, "never"):  # "never" (issue #12): run past N with a tail
        raise ProblemFileError(
            f"{source}: `simulation.stop` must be one of {', '.join(map(repr, STOPS))}; got "
            f"{stop!r} (or 'never': run simulation.steps steps past N, with controller.tail)")
    if "sigma" in simulation:
        number(simulation["sigma"], "simulation.sigma", source)
    # no [comparison]: Algorithm 1 with the file's [controller] solver and input rule
    default_method = f"algorithm1-{controller.get('solver', 'exact')}"
    if "input_rule" in controller:
        default_method += f"/{controller['input_rule']}"
    comparison = data.get("comparison", {"methods": [default_method]})
    check_table(comparison, _COMPARISON, "comparison", source)
    methods = comparison["methods"]
    if not isinstance(methods, list) or not all(isinstance(m, str) for m in methods) or not methods:
        raise ProblemFileError(f"{source}: `comparison.methods` must be a non-empty list of names")
    from selftrig.scenarios.methods import check_method_name

    for m in methods:
        check_method_name(m, source)
    rstmpc = dict(data.get("rstmpc", {}))
    check_table(rstmpc, _RSTMPC, "rstmpc", source)
    _check_ranges(simulation, rstmpc, source)
    tube = dict(data.get("tube", {}))
    check_table(tube, _TUBE, "tube", source)
    check_tube_options(tube, source)
    variants_raw = data.get("variants", {})
    variants: dict[str, Mapping[str, Any]] = {}
    for name, var in variants_raw.items():
        check_table(var, _VARIANT, f"variants.{name}", source)
        for k, v in var.get("sets", {}).items():
            if k not in _SETS:
                check_table({k: v}, _SETS, f"variants.{name}.sets", source)
            vspec = _set_spec(v, f"variants.{name}.sets.{k}", source)
            if not vspec.is_invariant_kind:
                vspec.build(int(segments[0].B.shape[1]) if k == "input" else nx)
        variants[name] = var
    planning = data.get("planning")
    return Scenario(
        name=data["name"], source=source, description=data.get("description", ""),
        notes=_notes(data.get("notes"), "notes", source), horizon=horizon,
        max_horizon=max_horizon, segments=segments, sets=sets, x0=x0s, Q=Q, R=R,
        controller=controller, simulation=simulation, methods=tuple(methods), rstmpc=rstmpc,
        planning=planning, variants=variants, raw=dict(data), tube=tube)


def _check_ranges(simulation: Mapping[str, Any], rstmpc: Mapping[str, Any], source: str) -> None:
    """Values the commands need in range (the kinds were checked by the schema)."""
    for key, low in (("runs", 1), ("figure_trajectories", 0)):
        if key in simulation and simulation[key] < low:
            raise ProblemFileError(f"{source}: `simulation.{key}` must be >= {low}; "
                                   f"got {simulation[key]!r}")
    if "sigma" in simulation and not number(simulation["sigma"], "simulation.sigma",
                                            source) > 0:
        raise ProblemFileError(f"{source}: `simulation.sigma` must be > 0; "
                               f"got {simulation['sigma']!r}")
    for key in ("horizon", "M_max"):
        if key in rstmpc and rstmpc[key] < 1:
            raise ProblemFileError(f"{source}: `rstmpc.{key}` must be >= 1; got {rstmpc[key]!r}")
    if "beta" in rstmpc and not number(rstmpc["beta"], "rstmpc.beta", source) >= 1:
        raise ProblemFileError(f"{source}: `rstmpc.beta` must be >= 1; got {rstmpc['beta']!r}")


def check_tube_options(tube: Mapping[str, Any], source: str, *, prefix: str = "tube.") -> None:
    """Raise ProblemFileError for out-of-range ``[tube]`` values (kinds already checked).

    ``prefix`` names the keys in the message (``"tube."`` for a file, ``"--"`` for flags).
    """
    def name(key: str) -> str:
        return f"--{key.replace('_', '-')}" if prefix == "--" else f"`{prefix}{key}`"

    where = f"{source}: " if source else ""
    for key in ("complexity", "budget_facets"):
        if key in tube and not tube[key] >= 1:
            raise ProblemFileError(f"{where}{name(key)} must be an integer >= 1; "
                                   f"got {tube[key]!r}")
    if "budget_seconds" in tube and not float(tube["budget_seconds"]) > 0:
        raise ProblemFileError(f"{where}{name('budget_seconds')} must be > 0 (seconds); "
                               f"got {tube['budget_seconds']!r}")
    if "margin" in tube and not float(tube["margin"]) >= 0:
        raise ProblemFileError(f"{where}{name('margin')} must be >= 0 (relative tightening "
                               f"of every row, see the guide); got {tube['margin']!r}")
    if tube.get("method") == "exact" and "complexity" in tube:
        raise ProblemFileError(f"{where}{name('complexity')} applies to the inner and auto "
                               "tube methods only; the exact tube has no complexity bound")


def load_file(path: str | Path) -> Scenario:
    """Read and validate a TOML problem file (pure data: nothing in it is executed)."""
    p = Path(path)
    if not p.is_file():
        raise ProblemFileError(f"problem file not found: {p}")
    try:
        with p.open("rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ProblemFileError(f"{p}: not valid TOML: {exc}") from exc
    return parse_scenario(data, str(p))
