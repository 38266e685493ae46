"""The paper's examples: Example 1 (comparison + trade-off) and Example 2 (time-varying)."""

from __future__ import annotations

import logging
import math
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from selftrig.errors import EmptySetError, InvalidInputError
from selftrig.experiments.common import (
    compute_offline,
    make_controller,
    monte_carlo,
    save_figure,
    summarise,
    write_json,
)
from selftrig.experiments.comparison import ComparisonResult, run_comparison
from selftrig.scenarios import build_problem, load
from selftrig.scenarios.methods import parse_method

__all__ = ["example1", "example2", "example2_as_printed"]

log = logging.getLogger("selftrig")

#: RSTMPC cost-ratio parameters swept for the trade-off plot (rule A; inf = rule B)
TRADEOFF_BETAS = (1.0, 1.05, 1.1, 1.25, 1.5, 2.0, math.inf)
#: Algorithm 1 input-selection rules swept for the trade-off plot
TRADEOFF_RULES = ("least-cost", "closest-to-feedback", "max-margin", "solver")


def example1(out: Path, *, runs: int | None = None, seed: int | None = None,
             progress: bool = False, tradeoff_runs: int | None = None,
             pareto_runs: int | None = None, pareto_grid: Any = None, workers: int = 1,
             forever_runs: int | None = None, forever_steps: int | None = None
             ) -> ComparisonResult:
    """Reproduce Example 1: the table, Fig. 1, one realisation, trade-off, Pareto, for ever.

    Parameters
    ----------
    out : Path
        Output directory (``out/example1/``).
    runs : int, optional
        Runs of the main table (default the file's, 500).
    seed : int, optional
        Root seed of the common disturbance sequences (default the file's, 0).
    progress : bool
        Report progress.
    tradeoff_runs : int, optional
        Runs per point of the trade-off sweep and of the horizon study (default
        ``min(runs, 100)``), on the table's disturbance sequences.
    pareto_runs : int, optional
        Runs per configuration of the Pareto sweep (default ``runs``: the table's sequences;
        :func:`selftrig.experiments.pareto.pareto_sweep`).
    pareto_grid : ParetoGrid, optional
        The sweep's configurations (default the issue's grid).
    workers : int
        Worker processes of the Pareto sweep (1: in this process).
    forever_runs, forever_steps : int, optional
        The run-for-ever variant (default
        :data:`~selftrig.experiments.pareto.DEFAULT_FOREVER_RUNS` runs of
        :data:`~selftrig.experiments.pareto.DEFAULT_FOREVER_STEPS` steps; the issue's
        figure is 100 x 10,000; ``0`` runs skip it).

    Raises
    ------
    InvalidInputError
        If ``pareto_runs``, ``workers`` or ``forever_steps`` is not an integer >= 1, or
        ``forever_runs`` is negative.

    Returns
    -------
    ComparisonResult
        The comparison, with ``results`` holding ``tradeoff``, ``horizon_study``,
        ``pareto`` (list of points), ``pareto_summary``, ``pareto_tables``, ``forever`` and
        ``state_space_map`` (also written to ``results.json``); its ``table`` text ends
        with the two ordering tables and the fronts.
    """
    from selftrig.experiments import pareto as pa

    scenario = load("example1")
    res = run_comparison(scenario, out=out, runs=runs, seed=seed, progress=progress)
    n_trade = tradeoff_runs or min(res.results["runs"], 100)
    points = tradeoff(res, n_trade, progress=progress)
    res.results["tradeoff"] = {"runs_per_point": n_trade, "points": points}
    res.results["horizon_study"] = horizon_study(res, n_trade, progress=progress)
    write_json(res.out_dir / "results.json", res.results)
    points = points + [{"group": "Algorithm 1 (exact), horizon N", "label": f"N={h['N']}",
                        "cost": h["mean_cost"],
                        "inter_sampling_time": h["mean_inter_sampling_time"]}
                       for h in res.results["horizon_study"]]
    res.figures += figure_tradeoff(res, points)
    n_pareto = res.results["runs"] if pareto_runs is None else pareto_runs
    pts = pa.pareto_sweep(res, n_pareto, grid=pareto_grid, workers=workers, progress=progress)
    res.results["pareto"] = pts
    res.results["pareto_runs"] = n_pareto
    res.results["pareto_summary"] = pa.front_summary(pts)
    res.results["pareto_tables"] = pa.ordering_tables(pts, base_horizon=res.results["horizon"])
    res.figures += pa.figure_pareto(pts, res.out_dir)
    n_ever = pa.DEFAULT_FOREVER_RUNS if forever_runs is None else forever_runs
    if isinstance(n_ever, bool) or not isinstance(n_ever, int) or n_ever < 0:
        raise InvalidInputError(f"`forever_runs` must be an integer >= 0 (0: skip the "
                                f"run-for-ever variant); got {forever_runs!r}")
    if n_ever > 0:
        t0 = time.perf_counter()
        fe = pa.forever_study(runs=n_ever, steps=(pa.DEFAULT_FOREVER_STEPS
                                                  if forever_steps is None else forever_steps),
                              seed=res.results["seed"], progress=progress)
        fe["wall_time_s"] = time.perf_counter() - t0
        res.results["forever"] = fe
        res.figures += pa.figure_forever(fe, res.out_dir)
    res.table = res.table + "\n" + pa.summary_text(res.results)
    write_json(res.out_dir / "results.json", res.results)
    from selftrig.experiments.statemap import compute_map, figure_map

    smap = compute_map(res.offline.tube, 61)
    res.results["state_space_map"] = {"summary": smap.describe(), **smap.to_dict()}
    write_json(res.out_dir / "results.json", res.results)
    res.figures += figure_map(smap, res.offline.tube, res.out_dir, title="Example 1")
    return res


#: horizons beyond the minimal one tried by the horizon study (N_min + offset)
HORIZON_OFFSETS = (0, 2, 4, 8, 12)


def horizon_study(res: ComparisonResult, runs: int, *, progress: bool = False
                  ) -> list[dict[str, Any]]:
    """Algorithm 1 for horizons longer than the minimal one (a study beyond the paper).

    Remark 3.2 picks the smallest N with x0 in X*_0; a longer horizon leaves the tube more
    slack, hence longer holds, at the price of a later arrival in the terminal set. Every
    point uses the same disturbance sequences as the main table.
    """
    from dataclasses import replace

    from selftrig.experiments.common import (
        Offline,
        compute_offline,
        disturbance_model,
        draw_sequences,
    )
    from selftrig.scenarios.build import BuiltProblem

    base = res.offline.built
    n_min = base.problem.N
    spec = parse_method("algorithm1-exact")
    out: list[dict[str, Any]] = []
    for offset in HORIZON_OFFSETS:
        N = n_min + offset
        if offset == 0:
            off: Offline = res.offline
        else:
            sc = replace(base.scenario, horizon=N)
            built = build_problem(sc)
            off = compute_offline(built)
        b: BuiltProblem = off.built
        seq = draw_sequences(b, runs, res.results["seed"], [spec], disturbance_model(b))
        ctrl = make_controller(spec, off)
        m = summarise(monte_carlo(ctrl, spec, b, seq, seed=res.results["seed"],
                                  progress=progress))
        out.append({"N": N, "offset": offset, "mean_inter_sampling_time":
                    m["mean_inter_sampling_time"], "mean_samplings": m["mean_samplings"],
                    "mean_cost": m["mean_cost"], "violations": m["violations"],
                    "failures": m["failures"], "tube_seconds": off.seconds})
        log.info("horizon study: N = %d: inter-sampling %.3f, cost %.1f", N,
                 m["mean_inter_sampling_time"] or float("nan"), m["mean_cost"] or float("nan"))
    return out


def tradeoff(res: ComparisonResult, runs: int, *, progress: bool = False) -> list[dict[str, Any]]:
    """Mean inter-sampling time and cost over RSTMPC's beta/modes and Algorithm 1's rules."""
    from selftrig.experiments.common import disturbance_model, draw_sequences

    built = res.offline.built
    specs = [parse_method("rstmpc"), parse_method("algorithm1-exact")]
    seq = draw_sequences(built, runs, res.results["seed"],
                         specs, disturbance_model(built))
    points: list[dict[str, Any]] = []
    for mode in ("zoh", "sequence"):
        for beta in TRADEOFF_BETAS:
            rule = "B" if math.isinf(beta) else "A"
            spec = parse_method(f"rstmpc/{mode}-{rule}")
            kwargs: dict[str, Any] = {} if math.isinf(beta) else {"beta": beta}
            ctrl = make_controller(spec, res.offline, **kwargs)
            m = summarise(monte_carlo(ctrl, spec, built, seq, seed=res.results["seed"],
                                      progress=progress))
            points.append(_point(m, f"RSTMPC {mode}", "inf" if math.isinf(beta) else f"{beta:g}",
                                 {"mode": mode, "rule": rule, "beta": None if math.isinf(beta)
                                  else beta}))
    for rule_name in TRADEOFF_RULES:
        spec = parse_method(f"algorithm1-exact/{rule_name}")
        ctrl = make_controller(spec, res.offline)
        m = summarise(monte_carlo(ctrl, spec, built, seq, seed=res.results["seed"],
                                  progress=progress))
        points.append(_point(m, "Algorithm 1 (exact)", rule_name, {"input_rule": rule_name}))
    return points


def _point(m: dict[str, Any], group: str, label: str, params: dict[str, Any]) -> dict[str, Any]:
    return {"group": group, "label": label, "params": params, "cost": m["mean_cost"],
            "inter_sampling_time": m["mean_inter_sampling_time"],
            "violations": m["violations"], "failures": m["failures"]}


def figure_tradeoff(res: ComparisonResult, points: list[dict[str, Any]]) -> list[Path]:
    """Communication/performance trade-off: inter-sampling time against cost."""
    import matplotlib.pyplot as plt

    from selftrig.plotting.trajectories import plot_tradeoff

    fig, ax = plt.subplots(figsize=(8.0, 5.6))
    artists = plot_tradeoff([p for p in points if p["cost"] is not None], ax)
    ax.set_title("Example 1: communication vs performance\n(RSTMPC beta sweep and modes; "
                 "Algorithm 1 input rules and horizons)", fontsize=10)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    declutter_labels(ax, [a for a in artists if hasattr(a, "xyann")])
    return save_figure(fig, res.out_dir, "tradeoff")


#: label offsets (points) tried in turn: beside, below, left, above the marker, then further
_OFFSETS = ((5, 4), (5, -11), (-5, 4), (-5, -11), (0, 11), (0, -17), (10, 16), (10, -22),
            (-10, 16), (-10, -22), (18, 0), (-18, 0), (0, 24), (0, -30))


def declutter_labels(ax: Any, labels: list[Any]) -> None:
    """Move point labels so that no two overlap (greedy, first free offset of _OFFSETS).

    A label that finds no free place keeps the offset with the least overlap; the points
    themselves never move.
    """
    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    placed: list[Any] = []
    for ann in labels:
        best, best_area = None, float("inf")
        for dx, dy in _OFFSETS:
            ann.xyann = (dx, dy)
            ann.set_horizontalalignment("right" if dx < 0 else "center" if dx == 0 else "left")
            box = ann.get_window_extent(renderer).padded(1.5)
            area = sum(_overlap(box, other) for other in placed)
            if area < best_area:
                best, best_area = (dx, dy), area
            if area == 0.0:
                break
        assert best is not None
        ann.xyann = best
        ann.set_horizontalalignment("right" if best[0] < 0 else
                                    "center" if best[0] == 0 else "left")
        ann.set_fontsize(8)
        placed.append(ann.get_window_extent(renderer).padded(1.5))


def _overlap(a: Any, b: Any) -> float:
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return float(w * h) if w > 0 and h > 0 else 0.0


def example2_as_printed() -> None:
    """Build the printed Example 2 data; raises the EmptySetError of erratum 5."""
    scenario = load("example2", variant="as-printed")
    built = build_problem(scenario)
    compute_offline(built)
    raise AssertionError("the printed Example 2 data unexpectedly gave a non-empty tube")


def example2(out: Path, *, runs: int | None = None, seed: int | None = None,
             progress: bool = False) -> ComparisonResult:
    """Reproduce Example 2 (runnable variant): one realisation, Monte Carlo, Fig. 2.

    Also records that the printed data are robustly infeasible (the diagnosis).
    """
    try:
        example2_as_printed()
    except EmptySetError as exc:
        diagnosis = str(exc)
    scenario = load("example2")
    res = run_comparison(scenario, out=out, runs=runs, seed=seed, progress=progress,
                         figures=False)
    tube = res.offline.tube
    records = res.records["algorithm1-exact"]
    updates = Counter(r.n_samplings for r in records)
    res.results["as_printed_diagnosis"] = diagnosis
    res.results["control_updates_distribution"] = {str(k): v for k, v in sorted(updates.items())}
    res.results["sets"] = [{"k": k, "A": S.A.tolist(), "b": S.b.tolist()}
                           for k, S in enumerate(tube.sets)]
    res.results["runs_detail"] = [{"seed": r.seed, "sampling_instants": r.sampling_instants,
                                   "inputs": r.inputs.tolist(), "states": r.states.tolist(),
                                   "samplings": r.n_samplings, "failed": r.failed}
                                  for r in records]
    res.results["runs"] = len(records)
    out_json = dict(res.results)
    out_json["runs"] = out_json.pop("runs_detail")
    out_json["n_runs"] = len(records)
    write_json(res.out_dir / "results.json", out_json)
    res.figures += figure_example2(res)
    return res


def figure_example2(res: ComparisonResult) -> list[Path]:
    """The analogue of Fig. 2: (a) X*_k, target, trajectory; (b) input and sampling instants."""
    import matplotlib.pyplot as plt

    from selftrig.plotting.sets import plot_polytope
    from selftrig.plotting.trajectories import plot_input_with_samples, plot_state_trajectories

    pb = res.offline.built.problem
    tube = res.offline.tube
    rec = res.records["algorithm1-exact"][0]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    cmap = plt.get_cmap("YlGn")
    for k in range(pb.N - 1, -1, -1):
        plot_polytope(tube.sets[k], ax1, facecolor=cmap(0.25 + 0.6 * k / max(1, pb.N - 1)),
                      edgecolor="0.4", alpha=0.55, label="X*_k" if k == 0 else None)
    plot_polytope(pb.X[pb.N], ax1, facecolor="tab:red", alpha=0.9, label="target X_N")
    plot_state_trajectories([rec.states], ax1, color="k", alpha=0.9, linewidth=1.2,
                            mark_samples=[rec.sampling_instants])
    ax1.set_title("(a) X*_k (k = 0..9), target set and one trajectory", fontsize=9)
    ax1.legend(fontsize=7)
    hi = np.array([float(U.support(np.ones(1))) for U in pb.U])
    lo = np.array([-float(U.support(-np.ones(1))) for U in pb.U])
    plot_input_with_samples(rec.inputs, rec.sampling_instants, ax2, lower=lo, upper=hi,
                            label="u_k")
    ax2.set_title(f"(b) input, bounds (dotted) and {rec.n_samplings} sampling instants",
                  fontsize=9)
    ax2.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, res.out_dir, "fig2")
