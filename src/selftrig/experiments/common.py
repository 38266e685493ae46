"""The one engine behind every scenario: offline work, controllers, Monte Carlo, outputs."""

from __future__ import annotations

import contextlib
import json
import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from selftrig.control.base import Controller
from selftrig.scenarios.build import BuiltProblem, check_x0
from selftrig.scenarios.methods import MethodSpec, parse_method
from selftrig.simulation import RunRecord, aggregate, common_disturbances, simulate
from selftrig.simulation.disturbances import DisturbanceModel, disturbance_from_name

__all__ = ["Offline", "compute_offline", "make_controller", "monte_carlo", "save_figure",
           "write_json"]

log = logging.getLogger("selftrig")


@dataclass
class Offline:
    """The offline results shared by every method of a scenario."""

    built: BuiltProblem
    tube: Any
    seconds: float

    def summary(self) -> dict[str, Any]:
        """Return a JSON-safe summary (horizon, facets and time per step, terminal set)."""
        stats = [{"k": int(s.k), "facets": int(s.facets), "seconds": float(s.seconds)}
                 for s in self.tube.stats]
        info = dict(self.built.info)
        search = info.pop("horizon", {})
        return {**info, "horizon": self.built.problem.N, "horizon_search": search,
                "tube_seconds": self.seconds, "tube_steps": stats}


def compute_offline(built: BuiltProblem, *, progress: bool = False) -> Offline:
    """Compute the target tube (Lemma 4.1), check x0 and log what was computed."""
    from selftrig.reachability import compute_tube

    t0 = time.perf_counter()
    tube = compute_tube(built.problem, progress=progress)
    seconds = time.perf_counter() - t0
    check_x0(built, tube.sets)
    off = Offline(built, tube, seconds)
    info = built.info
    if "terminal" in info:
        t = info["terminal"]
        log.info("offline: terminal set %s with %d facets (%.3f s)", t.get("kind", ""),
                 t.get("facets", 0), t.get("seconds", 0.0))
    h = info.get("horizon", {})
    log.info("offline: horizon N = %d (%s)", built.problem.N, h.get("search", "given"))
    facets = ", ".join(f"X*_{s.k}:{s.facets}" for s in tube.stats)
    log.info("offline: target tube in %.3f s; facets %s", seconds, facets)
    return off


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
    if spec.family == "algorithm1":
        from selftrig.control import SelfTriggeredController

        ctrl: Any = SelfTriggeredController(
            offline.tube, solver=spec.solver, input_rule=overrides.pop("input_rule",
                                                                        spec.input_rule),
            reference_gain=built.K, Q=built.scenario.Q, R=built.scenario.R, **overrides)
    else:
        from selftrig.baselines import PeriodicRobustMPC, RobustSelfTriggeredMPC

        if not pb.is_time_invariant or built.scenario.Q is None or built.scenario.R is None:
            raise ValueError(f"method {spec.name!r} needs a time-invariant system with cost.Q, "
                             "cost.R")
        common: dict[str, Any] = {"X": pb.X[1], "U": pb.U[0], "W": pb.W[0],
                                  "terminal": built.terminal,
                  "Q": built.scenario.Q, "R": built.scenario.R, "K": built.K, "P": built.P}
        opts = _rstmpc_options(built, spec)
        opts.update(overrides)
        if spec.family == "periodic":
            opts = {k: v for k, v in opts.items() if k in ("horizon",)}
            ctrl = PeriodicRobustMPC(pb.A[0], pb.B[0], **common, **opts, name=spec.name)
        else:
            ctrl = RobustSelfTriggeredMPC(pb.A[0], pb.B[0], **common, **opts,
                                          name=spec.name)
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
    """Algorithm 1 runs on its horizon; MPC baselines get 4 N steps to enter the terminal set."""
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
    iterator: Any = enumerate(sequences)
    if progress:
        from tqdm import tqdm

        iterator = tqdm(iterator, total=len(sequences), desc=f"{built.scenario.name}:{spec.name}",
                        unit="run", leave=False)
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
    """Write ``obj`` as indented JSON (creating the directory)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(obj, indent=2, default=_json_default) + "\n")
    return path


def _json_default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    return str(o)


def write_records(path: Path, records: Sequence[RunRecord], method: str) -> None:
    """Append per-run records (JSON lines) for ``method``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("a") as fh:
        for r in records:
            d = r.to_dict()
            d["method"] = method
            fh.write(json.dumps(d, default=_json_default) + "\n")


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
