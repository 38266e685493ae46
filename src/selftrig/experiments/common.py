"""The one engine behind every scenario: offline work, controllers, Monte Carlo, outputs."""

from __future__ import annotations

import contextlib
import functools
import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from selftrig import _json
from selftrig.control.base import Controller
from selftrig.errors import InvalidInputError, ProblemFileError
from selftrig.experiments.progress import (
    heartbeat,
    is_terminal,
    iterate,
    plural,
    status_lines,
)
from selftrig.scenarios.build import BuiltProblem, check_x0
from selftrig.scenarios.methods import MethodSpec, parse_method
from selftrig.simulation import RunRecord, aggregate, common_disturbances, simulate
from selftrig.simulation.disturbances import DisturbanceModel, disturbance_from_name

__all__ = ["Offline", "compute_offline", "make_controller", "method_problem", "monte_carlo",
           "save_figure", "write_json"]

log = logging.getLogger("selftrig")


@dataclass
class Offline:
    """The offline results shared by every method of a scenario."""

    built: BuiltProblem
    tube: Any
    seconds: float

    def summary(self) -> dict[str, Any]:
        """Return a JSON-safe summary (horizon, facets and time per step, terminal set)."""
        stats = []
        for s in self.tube.stats:
            row: dict[str, Any] = {"k": int(s.k), "facets": int(s.facets),
                                   "seconds": float(s.seconds)}
            if getattr(s, "method", None) is not None:  # which construction built X*_k
                row["method"] = str(s.method)
            stats.append(row)
        info = dict(self.built.info)
        search = info.pop("horizon", {})
        out = {**info, "horizon": self.built.problem.N, "horizon_search": search,
               "tube_seconds": self.seconds, "tube_steps": stats}
        if getattr(self.tube, "method", None) is not None:
            out["tube_method"] = str(self.tube.method)
        if self.built.scenario.tube:
            out["tube_options"] = dict(self.built.scenario.tube)
        return out


def compute_offline(built: BuiltProblem, *, progress: bool = False,
                    check_initial: bool = True) -> Offline:
    """Compute the target tube (Lemma 4.1) with the file's ``[tube]`` options, check x0.

    Progress: the tube logs one line per step (facets, seconds, construction; the CLI
    shows them, throttled); with ``progress`` a heartbeat line also marks a long step, and
    on a terminal the step lines become one status line updated in place
    (:func:`~selftrig.experiments.progress.status_lines`: step k/N, facets, s/step).

    Parameters
    ----------
    built : BuiltProblem
        The problem built from its file.
    progress : bool, default False
        Show progress (a status line on a terminal, heartbeat lines for a long step).
    check_initial : bool, default True
        Raise when an initial state of the file is outside X*_0.

    Returns
    -------
    Offline
        The tube, the built problem and the seconds the tube took.

    Raises
    ------
    InfeasibleProblemError
        If ``check_initial`` and an initial state is outside X*_0.
    EmptySetError
        If the tube is empty at some step.
    """
    info = built.info
    if "terminal" in info:
        t = info["terminal"]
        log.info("offline: terminal set %s with %s (%.3f s)", t.get("kind", ""),
                 plural(int(t.get("facets", 0)), "facet"), t.get("seconds", 0.0))
    h = info.get("horizon", {})
    log.info("offline: horizon N = %d (%s); computing the target tube X*_%d..X*_0",
             built.problem.N, h.get("search", "given"), built.problem.N)
    t0 = time.perf_counter()
    N = built.problem.N
    with heartbeat("target tube", enabled=progress), status_lines(
            TUBE_LOGGER, match=functools.partial(_tube_step, N), desc="target tube",
            enabled=progress and is_terminal()):  # off a terminal: the CLI's lines
        tube = built.target_tube()
    seconds = time.perf_counter() - t0
    if check_initial:
        check_x0(built, tube.sets)
    off = Offline(built, tube, seconds)
    facets = ", ".join(f"X*_{s.k}:{s.facets}" for s in tube.stats)
    log.info("offline: target tube in %.3f s; facets %s", seconds, facets)
    return off


#: The logger of compute_tube's per-step records (``X*_k: F facets, s, method``).
TUBE_LOGGER = "selftrig.reachability.tube"
#: The logger of the paper-milp set-up's per-step-pair records (LP (10)).
PRECOMPUTE_LOGGER = "selftrig.control.precompute"
#: Seconds between the plain progress lines of a controller set-up off a terminal.
SETUP_EVERY = 5.0


def _tube_step(N: int, record: logging.LogRecord) -> tuple[int, int, str] | None:
    """``(steps done, N, "X*_k: F facets")`` for a tube step record, else None."""
    if record.msg != "X*_%d: %d facets, %.3f s, %s%s" or not isinstance(record.args, tuple):
        return None
    k, facets = int(record.args[0]), int(record.args[1])  # type: ignore[call-overload]
    return N - k, N, f"X*_{k}: {plural(facets, 'facet')}"


def _paper_pair(record: logging.LogRecord) -> tuple[int, int, str] | None:
    """``(pairs done, pairs in total, "k=.., j=..")`` for an LP (10) record, else None."""
    from selftrig.control.precompute import PAPER_PAIR_MSG

    if record.msg != PAPER_PAIR_MSG or not isinstance(record.args, tuple):
        return None
    done, total, k, j = (int(a) for a in record.args)  # type: ignore[call-overload]
    return done, total, f"k={k}, j={j}"


def method_problem(spec: MethodSpec, built: BuiltProblem) -> str | None:
    """Why ``spec`` cannot run on ``built`` (one line naming the key), or None if it can."""
    if spec.family == "algorithm1":
        return None
    pb, sc = built.problem, built.scenario
    if not pb.is_time_invariant:
        return (f"method {spec.name!r} in `comparison.methods` needs a time-invariant system "
                "(the MPC baselines use one A, B, U, W); this file's system is time-varying: "
                "use algorithm1-<solver> methods only")
    if sc.Q is None or sc.R is None:
        return (f"method {spec.name!r} in `comparison.methods` needs `cost.Q` and `cost.R` "
                "(the MPC cost and the LQR gain of its error feedback)")
    if built.K is None:
        return f"method {spec.name!r} needs the LQR gain of `cost.Q`, `cost.R`"
    return None


def _input_rule(spec: MethodSpec, built: BuiltProblem) -> str:
    """The rule of the method name, else the file's ``controller.input_rule``."""
    if "/" in spec.name:
        return spec.input_rule
    return str(built.scenario.controller.get("input_rule", spec.input_rule))


def _rstmpc_options(built: BuiltProblem, spec: MethodSpec) -> dict[str, Any]:
    opts = dict(built.scenario.rstmpc)
    opts.pop("tradeoff_betas", None)
    if spec.input_mode is not None:
        opts["input_mode"] = spec.input_mode
    if spec.rule is not None:
        opts["rule"] = spec.rule
    return opts


def make_controller(method: str | MethodSpec, offline: Offline, **overrides: Any) -> Controller:
    """Return the controller that a method name denotes, built on the offline results."""
    spec = parse_method(method) if isinstance(method, str) else method
    built = offline.built
    pb = built.problem
    why = method_problem(spec, built)
    if why is not None:
        raise ProblemFileError(f"{built.scenario.source}: {why}")
    if spec.family == "algorithm1":
        from selftrig.control import SelfTriggeredController

        rule = overrides.pop("input_rule", _input_rule(spec, built))
        pairs = pb.N * (pb.N + 1) // 2
        if spec.solver == "paper-milp":  # LP (10) for every pair of steps: can take a while
            log.info("%s: setting up (LP (10) for the %s of the paper's rows)", spec.name,
                     plural(pairs, "step pair"))
        # the file's hold rule, beta and max_hold apply to every algorithm1 method
        extra = {key: value for key, value in built.controller_options().items()
                 if key in ("hold_rule", "beta", "max_hold", "tail")}
        extra.update(overrides)
        t0 = time.perf_counter()
        paper = spec.solver == "paper-milp"
        # paper-milp: per step pair (a status line on a terminal, a line every 5 s otherwise);
        # the other set-ups report nothing themselves: a heartbeat marks a long one
        with heartbeat(f"{spec.name} set-up", enabled=not paper), status_lines(
                PRECOMPUTE_LOGGER, match=_paper_pair, desc=f"{spec.name} set-up",
                unit="step pair", enabled=paper, every=SETUP_EVERY):
            ctrl: Any = SelfTriggeredController(
                offline.tube, solver=spec.solver, input_rule=rule,
                reference_gain=built.K, Q=built.scenario.Q, R=built.scenario.R, **extra)
        if time.perf_counter() - t0 > 1.0:
            log.info("%s: set up in %.1f s", spec.name, time.perf_counter() - t0)
    else:
        from selftrig.baselines import PeriodicRobustMPC, RobustSelfTriggeredMPC

        common: dict[str, Any] = {"X": pb.X[1], "U": pb.U[0], "W": pb.W[0],
                                  "terminal": built.terminal,
                  "Q": built.scenario.Q, "R": built.scenario.R, "K": built.K, "P": built.P}
        opts = _rstmpc_options(built, spec)
        opts.update(overrides)
        try:
            if spec.family == "periodic":
                opts = {k: v for k, v in opts.items() if k in ("horizon",)}
                ctrl = PeriodicRobustMPC(pb.A[0], pb.B[0], **common, **opts, name=spec.name)
            else:
                ctrl = RobustSelfTriggeredMPC(pb.A[0], pb.B[0], **common, **opts,
                                              name=spec.name)
        except InvalidInputError as exc:  # e.g. a terminal set that is not RPI or not in X
            why = str(exc).split(" (pass an RPI set")[0]  # (the library's keyword hint)
            raise ProblemFileError(
                f"{built.scenario.source}: method {spec.name!r} in `comparison.methods` "
                f"cannot be set up: {why}; the MPC baselines need an RPI terminal set "
                "inside X: `sets.terminal = { mrpi = { epsilon = 1e-3 } }` or "
                "`{ max_rpi = {} }`") from exc
    with contextlib.suppress(AttributeError):  # a read-only name keeps its own
        ctrl.name = spec.name
    result: Controller = ctrl
    return result


def disturbance_model(built: BuiltProblem, name: str | None = None) -> DisturbanceModel:
    """Return the scenario's disturbance model (or the named one)."""
    sim = built.scenario.simulation
    name = name or sim.get("disturbance", "uniform")
    if name == "gaussian":
        return disturbance_from_name(name, sigma=float(sim.get("sigma", 0.1)))
    return disturbance_from_name(name)


def max_steps_for(spec: MethodSpec, built: BuiltProblem) -> int:
    """Algorithm 1 runs on its horizon; MPC baselines get 4 N steps to enter the terminal set.

    With ``simulation.stop = "never"`` (a problem with a tail after N) every method runs
    ``simulation.steps`` steps.
    """
    sim = built.scenario.simulation
    if sim.get("stop") == "never":
        return int(sim["steps"])
    N = built.problem.N
    return N if spec.family == "algorithm1" else 4 * N


def monte_carlo(controller: Controller, spec: MethodSpec, built: BuiltProblem,
                sequences: Sequence[DisturbanceModel], *, seed: int, progress: bool = False,
                ) -> list[RunRecord]:
    """Run ``controller`` once per disturbance model in ``sequences`` (common random numbers).

    Every run's record carries the run's seed (``seed + i`` identifies the stream; the
    sequences were drawn from ``SeedSequence(seed).spawn``).
    """
    sim = built.scenario.simulation
    stop = sim.get("stop", "horizon")
    pb = built.problem
    max_steps = max_steps_for(spec, built)
    records = []
    iterator: Any = iterate(enumerate(sequences), total=len(sequences),
                            desc=f"{built.scenario.name}: {spec.name}", unit="run",
                            enabled=progress)
    for i, model in iterator:
        rec = simulate(controller, pb, model, np.random.default_rng([seed, i]),
                       stop=stop, terminal=built.terminal if stop == "terminal" else None,
                       max_steps=max_steps, Q=built.scenario.Q, R=built.scenario.R)
        rec.seed = seed + i
        records.append(rec)
    return records


def draw_sequences(built: BuiltProblem, runs: int, seed: int, methods: Sequence[MethodSpec],
                   model: DisturbanceModel) -> list[Any]:
    """Pre-draw the common disturbance sequences (long enough for every method)."""
    length = max(max_steps_for(m, built) for m in methods)
    if not built.problem.is_time_invariant:
        length = built.problem.N
    return common_disturbances(built.problem, model, runs, seed, length)


def summarise(records: Sequence[RunRecord]) -> dict[str, Any]:
    """Aggregate metrics plus the count of runs that ended before the terminal set."""
    out = aggregate(records)
    out["not_terminated"] = sum(1 for r in records
                                if r.stop_rule == "terminal" and r.stop_reason != "terminal")
    return out


def write_json(path: Path, obj: Any) -> Path:
    """Write ``obj`` as indented strict JSON (creating the directory).

    Parameters
    ----------
    path : Path
        The file to write (its parent directories are created).
    obj : object
        The value, converted by the package's JSON policy (:mod:`selftrig._json`: numpy
        values to Python ones, dataclasses to objects, non-finite floats to ``"inf"``,
        ``"-inf"``, ``"nan"``).

    Returns
    -------
    Path
        ``path``.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(_json.dumps(obj, indent=2) + "\n")
    return path


def write_records(path: Path, records: Sequence[RunRecord], method: str) -> None:
    """Append per-run records (JSON lines) for ``method``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("a") as fh:
        for r in records:
            d = r.to_dict()
            d["method"] = method
            fh.write(_json.dumps(d) + "\n")


def save_figure(fig: Any, out_dir: Path, name: str) -> list[Path]:
    """Save a figure as PNG and SVG; return the paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in ("png", "svg"):
        p = out_dir / f"{name}.{ext}"
        fig.savefig(p, dpi=130 if ext == "png" else None, bbox_inches="tight")
        paths.append(p)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return paths


def format_table(rows: Sequence[dict[str, Any]], columns: Sequence[tuple[str, str, str]]) -> str:
    """Return a fixed-width text table; columns are (key, header, format)."""
    head = [h for _, h, _ in columns]
    body = []
    for r in rows:
        cells = []
        for key, _, fmt in columns:
            v = r.get(key)
            cells.append("-" if v is None else format(v, fmt) if fmt else str(v))
        body.append(cells)
    widths = [max(len(head[i]), *(len(b[i]) for b in body)) if body else len(head[i])
              for i in range(len(head))]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(b, widths, strict=True)) for b in body]
    return "\n".join(lines)


METRIC_COLUMNS = (
    ("method", "method", ""),
    ("mean_inter_sampling_time", "inter-sampling", ".3f"),
    ("mean_samplings", "samplings/run", ".2f"),
    ("mean_cost", "cost J", ".2f"),
    ("solve_time_median_us", "solve med [us]", ".1f"),
    ("solve_time_p95_us", "solve p95 [us]", ".1f"),
    ("violations", "violations", "d"),
    ("failures", "failed runs", "d"),
)


def table_rows(methods: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows for :data:`METRIC_COLUMNS` (solve times in microseconds)."""
    rows = []
    for name, m in methods.items():
        r = dict(m)
        r["method"] = name
        for key in ("median", "p95"):
            v = m.get(f"solve_time_{key}_s")
            r[f"solve_time_{key}_us"] = None if v is None else 1e6 * v
        rows.append(r)
    return rows
