"""Run the comparison of a scenario: every method on the same disturbance sequences."""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from selftrig.experiments.common import (
    METRIC_COLUMNS,
    Offline,
    compute_offline,
    disturbance_model,
    draw_sequences,
    format_table,
    make_controller,
    monte_carlo,
    save_figure,
    summarise,
    table_rows,
    write_json,
    write_records,
)
from selftrig.experiments.progress import plural
from selftrig.scenarios import BuiltProblem, Scenario, build_problem
from selftrig.scenarios.methods import parse_method
from selftrig.simulation import RunRecord

__all__ = ["ComparisonResult", "run_comparison"]

log = logging.getLogger("selftrig")


@dataclass
class ComparisonResult:
    """Everything a comparison produced (kept in memory for the report)."""

    scenario: Scenario
    offline: Offline
    results: dict[str, Any]
    records: dict[str, list[RunRecord]]
    figures: list[Path] = field(default_factory=list)
    table: str = ""
    out_dir: Path = Path()

    @property
    def ok(self) -> bool:
        """Whether no method had a violation or a failed run.

        The Pareto sweep's points and the run-for-ever methods count too (Example 1): a
        point that raised (no metrics) is a failure.
        """
        groups = [self.results["methods"].values(),
                  self.results.get("pareto", []),
                  self.results.get("forever", {}).get("methods", {}).values()]
        return all(m.get("violations") == 0 and m.get("failures") == 0
                   for group in groups for m in group)


def run_comparison(scenario: Scenario, *, out: Path, runs: int | None = None,
                   seed: int | None = None, methods: Sequence[str] | None = None,
                   progress: bool = False, figures: bool = True,
                   built: BuiltProblem | None = None) -> ComparisonResult:
    """Run every method of the scenario on common disturbance sequences and write outputs.

    Writes ``out/<name>/results.json`` (metrics per method), ``runs.jsonl`` (one record per
    run and method) and the figures. Prints nothing; the caller logs the table. ``built``
    reuses a problem already built from ``scenario`` (and its cached tube).
    """
    sim = scenario.simulation
    runs = int(runs if runs is not None else sim.get("runs", 100))
    seed = int(seed if seed is not None else sim.get("seed", 0))
    out_dir = out / scenario.name
    out_dir.mkdir(parents=True, exist_ok=True)
    built = built if built is not None else build_problem(scenario)
    offline = compute_offline(built, progress=progress)
    specs = [parse_method(m) for m in (methods or scenario.methods)]
    model = disturbance_model(built)
    sequences = draw_sequences(built, runs, seed, specs, model)
    records_path = out_dir / "runs.jsonl"
    if records_path.exists():
        records_path.unlink()
    results: dict[str, Any] = {
        "scenario": scenario.name, "description": scenario.description,
        "notes": list(scenario.notes), "horizon": built.problem.N, "runs": runs, "seed": seed,
        "disturbance": model.to_dict(), "offline": offline.summary(), "methods": {},
    }
    all_records: dict[str, list[RunRecord]] = {}
    # every controller set up before any run: a method that cannot be set up (a terminal
    # set the MPC baselines reject) stops the command before minutes of other runs
    controllers, setup_s = [], []
    for spec in specs:
        t0 = time.perf_counter()
        controllers.append(make_controller(spec, offline))
        setup_s.append(time.perf_counter() - t0)
    for spec, ctrl, offline_s in zip(specs, controllers, setup_s, strict=True):
        t1 = time.perf_counter()
        recs = monte_carlo(ctrl, spec, built, sequences, seed=seed, progress=progress)
        metrics = summarise(recs)
        metrics["controller_offline_s"] = offline_s
        metrics["wall_time_s"] = time.perf_counter() - t1
        results["methods"][spec.name] = metrics
        all_records[spec.name] = recs
        write_records(records_path, recs, spec.name)
        log.info("%s: %s in %.1f s", spec.name, plural(runs, "run"), metrics["wall_time_s"])
        for r in recs:
            if r.failed:
                log.warning("%s run seed=%s failed: %s", spec.name, r.seed, r.cause)
                break
    write_json(out_dir / "results.json", results)
    res = ComparisonResult(scenario, offline, results, all_records, out_dir=out_dir)
    res.table = format_table(table_rows(results["methods"]), METRIC_COLUMNS)
    if figures and built.problem.nx == 2:
        res.figures += figure_trajectories(res, sim.get("figure_trajectories", 100))
        res.figures += figure_realisation(res)
    return res


def figure_trajectories(res: ComparisonResult, n_traj: int) -> list[Path]:
    """The analogue of Fig. 1: state trajectories per method with X and the terminal set."""
    import matplotlib.pyplot as plt

    from selftrig.plotting.sets import plot_polytope
    from selftrig.plotting.trajectories import plot_state_trajectories

    names = list(res.records)
    # at most two panels per row, so that each stays readable when the report scales the
    # figure to the page width (four panels in one row made every font tiny)
    ncols = min(2, len(names))
    nrows = -(-len(names) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(5.6 * ncols, 4.6 * nrows), squeeze=False)
    pb = res.offline.built.problem
    flat = list(axes.flat)
    for ax, name in zip(flat, names, strict=False):
        plot_polytope(pb.X[1], ax, facecolor="none", edgecolor="k", label="X")
        plot_polytope(res.offline.built.terminal, ax, facecolor="tab:red", alpha=0.6,
                      label="terminal set")
        recs = res.records[name][:n_traj]
        plot_state_trajectories([r.states for r in recs], ax, alpha=0.3)
        ax.set_title(f"{name} ({plural(len(recs), 'run')})", fontsize=12)
        ax.tick_params(labelsize=10)
        ax.xaxis.label.set_size(11)
        ax.yaxis.label.set_size(11)
    for ax in flat[len(names):]:
        ax.set_visible(False)
    flat[0].legend(fontsize=10, loc="lower left")
    fig.tight_layout()
    return save_figure(fig, res.out_dir, "trajectories")


def figure_realisation(res: ComparisonResult) -> list[Path]:
    """One realisation per method: input trajectory with its bounds and sampling instants."""
    import matplotlib.pyplot as plt

    from selftrig.plotting.trajectories import plot_input_with_samples

    names = list(res.records)
    pb = res.offline.built.problem
    fig, axes = plt.subplots(len(names), 1, figsize=(7, 1.9 * len(names) + 0.6), squeeze=False,
                             sharex=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (ax, name) in enumerate(zip(axes[:, 0], names, strict=True)):
        r = res.records[name][0]
        if r.inputs.shape[0] == 0:
            continue
        U = pb.U[0]
        hi = float(U.support(np.ones(1))) if U.dim == 1 else None
        lo = -float(U.support(-np.ones(1))) if U.dim == 1 else None
        plot_input_with_samples(r.inputs, r.sampling_instants, ax, lower=lo, upper=hi,
                                color=colors[i % len(colors)], label=name)
        ax.set_title(f"{name}: {plural(r.n_samplings, 'sampling')} in "
                     f"{plural(r.steps, 'step')}, J = {r.cost:.1f}", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, res.out_dir, "realisation")
