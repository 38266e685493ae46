"""Monte-Carlo campaigns over seeds, initial states, disturbance models and methods.

Each job is one closed-loop run; records are appended to ``out/runs.jsonl`` as they finish
(see :mod:`selftrig.campaign`), so an interrupted campaign loses nothing and ``resume``
continues where it stopped. The worker rebuilds (and caches per process) the offline data
of the problem from the problem file: only the file path travels with the job.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from selftrig.errors import ProblemFileError
from selftrig.experiments.common import (
    METRIC_COLUMNS,
    Offline,
    compute_offline,
    format_table,
    make_controller,
    max_steps_for,
    table_rows,
)
from selftrig.scenarios import build_problem, load, scenario_path
from selftrig.scenarios.methods import parse_method
from selftrig.simulation import common_disturbances, run_metrics, simulate
from selftrig.simulation.disturbances import disturbance_from_name

__all__ = ["CLI_FLAGS", "campaign_manifest", "problem_worker", "run_problem_campaign"]

#: How the campaign options and manifest entries are named in messages (the CLI's flags).
CLI_FLAGS = {
    "resume": "`--resume`",
    "out_path": "another `--out` directory",
    "problem": "problem file",
    "problem_sha256": "problem file content (sha256)",
    "variant": "`--variant`",
    "methods": "`--method`",
    "disturbances": "`--disturbance`",
    "seeds": "`--seed`/`--runs`",
    "initial_states": "initial states of the problem file",
    "selftrig_version": "selftrig version",
}

_OFFLINE: dict[tuple[str, str | None, int], Offline] = {}
_CONTROLLERS: dict[tuple[str, str | None, int, str], Any] = {}


def _offline(path: str, variant: str | None, x0_index: int) -> Offline:
    key = (path, variant, x0_index)
    if key not in _OFFLINE:
        built = build_problem(load(path, variant=variant), x0_index=x0_index)
        _OFFLINE[key] = compute_offline(built)
    return _OFFLINE[key]


def problem_worker(job: dict[str, Any]) -> dict[str, Any]:
    """Run one closed-loop simulation described by ``job`` and return its metrics.

    ``job`` keys: problem (path), variant, x0 (index into the file's initial states),
    method, disturbance (model name), seed. Non-worst-case disturbances are pre-drawn from
    the seed, so every method with the same seed sees the same sequence.
    """
    path, variant, idx = job["problem"], job.get("variant"), int(job.get("x0_index", 0))
    off = _offline(path, variant, idx)
    spec = parse_method(job["method"])
    ckey = (path, variant, idx, spec.name)
    if ckey not in _CONTROLLERS:
        _CONTROLLERS[ckey] = make_controller(spec, off)
    ctrl = _CONTROLLERS[ckey]
    built = off.built
    sim = built.scenario.simulation
    name = job.get("dist") or sim.get("disturbance", "uniform")
    params = {"sigma": float(sim.get("sigma", 0.1))} if name == "gaussian" else {}
    model = disturbance_from_name(name, **params)
    seed = int(job["seed"])
    if name != "worst-case":
        length = max(max_steps_for(parse_method(m), built) for m in built.scenario.methods)
        if not built.problem.is_time_invariant:
            length = built.problem.N
        model = common_disturbances(built.problem, model, 1, seed, length)[0]
    stop = sim.get("stop", "horizon")
    rec = simulate(ctrl, built.problem, model, np.random.default_rng(seed), stop=stop,
                   terminal=built.terminal if stop == "terminal" else None,
                   max_steps=max_steps_for(spec, built), Q=built.scenario.Q, R=built.scenario.R)
    out = run_metrics(rec)
    out.update({"sampling_instants": rec.sampling_instants, "stop_reason": rec.stop_reason,
                "cause": rec.cause, "solve_times": rec.solve_times,
                "x0": rec.states[0].tolist()})
    return out


def campaign_manifest(path: str, *, variant: str | None, methods: Sequence[str],
                      disturbances: Sequence[str], seed: int, runs: int,
                      initial_states: Sequence[Any]) -> dict[str, Any]:
    """What defines a problem campaign; a resume with a different manifest is refused.

    The problem file is identified by the SHA-256 of its bytes (an edited file is another
    problem even at the same path) and by its resolved path.
    """
    from selftrig import __version__

    digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    return {"problem": path, "problem_sha256": digest, "variant": variant,
            "methods": list(methods), "disturbances": list(disturbances),
            "seeds": {"first": int(seed), "count": int(runs)},
            "initial_states": [[float(v) for v in x] for x in initial_states],
            "selftrig_version": __version__}


def run_problem_campaign(problem: str, *, variant: str | None, out: Path, runs: int, seed: int,
                         methods: Sequence[str] | None, disturbances: Sequence[str] | None,
                         workers: int = 1, scheduler: str | None = None, resume: bool = False,
                         progress: bool = True) -> dict[str, Any]:
    """Run the campaign grid and aggregate it; return the table and the records path.

    Raises
    ------
    CampaignMismatchError
        With ``resume``, if ``out`` holds a campaign of another problem file (content),
        variant, method list, disturbance list, seed range or selftrig version.
    CampaignInterrupted
        On SIGINT/SIGTERM, after the finished records are written (exit code 130/143).
    """
    from selftrig.campaign import CampaignSpec, expand_grid, read_records, run_campaign

    path = str(scenario_path(problem).resolve())
    scenario = load(path, variant=variant)
    methods = list(methods or scenario.methods)
    for m in methods:
        parse_method(m)
    dists = list(disturbances or [scenario.simulation.get("disturbance", "uniform")])
    if not scenario.x0:
        raise ProblemFileError(f"{scenario.source}: a campaign needs `initial.x0` or "
                               "`initial.states`")
    jobs = expand_grid(seeds=range(seed, seed + runs), initial_states=list(scenario.x0),
                       disturbance_models=dists, axes={"method": methods},
                       constants={"problem": path, "variant": variant})
    out.mkdir(parents=True, exist_ok=True)
    records_path = out / "runs.jsonl"
    manifest = campaign_manifest(path, variant=variant, methods=methods, disturbances=dists,
                                 seed=seed, runs=runs, initial_states=scenario.x0)
    summary = run_campaign(CampaignSpec(jobs=tuple(jobs), name=scenario.name), problem_worker,
                           records_path, workers=workers, scheduler=scheduler, resume=resume,
                           progress=progress, manifest=manifest, flags=CLI_FLAGS)
    records = read_records(records_path)
    table = aggregate_campaign(records)
    from selftrig.experiments.common import write_json

    write_json(out / "summary.json", {"scenario": scenario.name, "methods": table,
                                      "n_jobs": summary.n_jobs,
                                      "resumed_skipped": summary.n_skipped})
    ok = all(m["violations"] == 0 and m["failures"] == 0 for m in table.values())
    figures = campaign_figures(records, out)
    return {"table": format_table(table_rows(table), METRIC_COLUMNS),
            "records_path": records_path, "ok": ok, "methods": table, "figures": figures}


def campaign_figures(records: Sequence[dict[str, Any]], out: Path) -> list[Path]:
    """Box plots per method of the samplings per run, the mean hold and the cost J."""
    import matplotlib.pyplot as plt

    from selftrig.experiments.common import save_figure

    groups: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        if not r.get("failed") and not r.get("result", {}).get("failed"):
            groups.setdefault(r.get("params", {}).get("method", "?"), []).append(r["result"])
    if not groups:
        return []
    names = sorted(groups)
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8))
    for ax, key, label in zip(axes, ("samplings", "mean_inter_sampling_time", "cost"),
                              ("samplings per run", "mean inter-sampling time", "cost J"),
                              strict=True):
        data = [[float(r[key]) for r in groups[n] if r.get(key) is not None] for n in names]
        ax.boxplot(data, tick_labels=names)
        ax.set_title(label, fontsize=9)
        ax.tick_params(axis="x", labelrotation=20, labelsize=7)
    fig.tight_layout()
    return save_figure(fig, out, "campaign")


def aggregate_campaign(records: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Metrics per method from campaign records (a crashed job counts as a failure)."""
    groups: dict[str, list[dict[str, Any]]] = {}
    dists = {r.get("params", {}).get("dist") for r in records}
    for r in records:
        params = r.get("params", {})
        key = params.get("method", "?")
        if len(dists) > 1:  # one row per method and disturbance model
            key = f"{key} [{params.get('dist')}]"
        groups.setdefault(key, []).append(r)
    table: dict[str, dict[str, Any]] = {}
    for method, recs in sorted(groups.items()):
        ok = [r["result"] for r in recs if not r.get("failed") and not r["result"].get("failed")]
        steps = sum(r["steps"] for r in ok)
        samplings = sum(r["samplings"] for r in ok)
        times = [t for r in ok for t in r.get("solve_times", [])]
        table[method] = {
            "runs": len(recs),
            "failures": sum(1 for r in recs if r.get("failed") or r["result"].get("failed")),
            "violations": sum(int(r["result"].get("violations", 0)) for r in recs
                              if not r.get("failed")),
            "mean_inter_sampling_time": steps / samplings if samplings else None,
            "mean_samplings": samplings / len(ok) if ok else None,
            "mean_cost": float(np.mean([r["cost"] for r in ok])) if ok else None,
            "solve_time_median_s": float(np.median(times)) if times else None,
            "solve_time_p95_s": float(np.percentile(times, 95)) if times else None,
        }
    return table
