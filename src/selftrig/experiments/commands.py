"""What each CLI command does (the CLI only parses arguments and calls these)."""

from __future__ import annotations

import json
import logging
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from selftrig.errors import EmptySetError, InfeasibleProblemError, ProblemFileError
from selftrig.experiments.common import compute_offline, write_json
from selftrig.experiments.comparison import ComparisonResult, run_comparison
from selftrig.scenarios import build_problem, load, scenario_path

__all__ = ["bench", "campaign", "check_problem", "reproduce", "run_problem", "state_space_map"]

log = logging.getLogger("selftrig")


def _emit(text: str) -> None:
    sys.stdout.write(text.rstrip("\n") + "\n")
    sys.stdout.flush()


def _report_comparison(res: ComparisonResult, title: str) -> None:
    _emit(f"\n== {title}")
    for note in res.scenario.notes:
        _emit(f"note: {note}")
    _emit(f"horizon N = {res.results['horizon']}, runs = {res.results['runs']}, "
          f"seed = {res.results['seed']}, disturbance = {res.results['disturbance'].get('name')}")
    _emit(res.table)
    _emit(f"results: {res.out_dir / 'results.json'}")


def reproduce(target: str, *, out: Path, runs: int | None, seed: int | None,
              as_printed: bool = False, progress: bool = False) -> int:
    """Reproduce one example or all of them (and the HTML report for ``all``)."""
    from selftrig.experiments import paper

    if as_printed:
        if target != "example2":
            raise ProblemFileError("--as-printed applies to example2 only")
        paper.example2_as_printed()  # raises the diagnosis (EmptySetError -> exit 1)
        return 1
    results: dict[str, Any] = {}
    ok = True
    t0 = time.perf_counter()
    if target in ("example1", "all"):
        r1 = paper.example1(out, runs=runs, seed=seed, progress=progress)
        _report_comparison(r1, "Example 1: Algorithm 1 vs RSTMPC (reconstructed baseline)")
        from selftrig.baselines import RECONSTRUCTION_NOTE

        _emit(f"note: {RECONSTRUCTION_NOTE}")
        results["example1"] = r1
        ok &= r1.ok
    if target in ("example2", "all"):
        r2 = paper.example2(out, runs=runs, seed=seed, progress=progress)
        _report_comparison(r2, "Example 2: time-varying system, singular A_k (runnable variant)")
        _emit(f"printed data: {r2.results['as_printed_diagnosis']}")
        dist = r2.results["control_updates_distribution"]
        _emit("control updates per run (count: runs): "
              + ", ".join(f"{k}: {v}" for k, v in dist.items()))
        results["example2"] = r2
        ok &= r2.ok
    if target in ("example3", "all"):
        from selftrig.experiments import example3

        r3 = example3.run(out, seed=seed, progress=progress)
        _emit("\n== Example 3: robot motion planning with temporal tasks")
        _emit(r3.summary_text())
        results["example3"] = r3
        ok &= r3.ok
    if target == "all":
        from selftrig.experiments.report import write_report

        path = write_report(results, out, seconds=time.perf_counter() - t0)
        _emit(f"\nreport: {path}")
    if not ok:
        log.error("some runs failed or violated constraints; see the tables above")
    return 0 if ok else 1


def _load(problem: str, variant: str | None) -> Any:
    path = scenario_path(problem)
    if not path.exists():
        raise ProblemFileError(f"problem file not found: {problem}")
    return load(problem, variant=variant)


def run_problem(problem: str, *, variant: str | None, out: Path, runs: int | None,
                seed: int | None, progress: bool = False) -> int:
    """Run the comparison of a problem file and print its table."""
    scenario = _load(problem, variant)
    res = run_comparison(scenario, out=out, runs=runs, seed=seed, progress=progress)
    _report_comparison(res, f"{scenario.name}: {scenario.description}")
    return 0 if res.ok else 1


def check_problem(problem: str, *, variant: str | None, as_json: bool = False) -> int:
    """Validate a problem file, compute the target tube and check x0 (exit 1 if infeasible)."""
    scenario = _load(problem, variant)
    report: dict[str, Any] = {"scenario": scenario.name, "valid": True}
    try:
        built = build_problem(scenario)
        off = compute_offline(built)
    except (EmptySetError, InfeasibleProblemError) as exc:
        report.update({"feasible": False, "reason": " ".join(str(exc).split())})
        if as_json:
            _emit(json.dumps(report, indent=2))
        else:
            _emit(f"{scenario.name}: valid problem file; NOT feasible: {report['reason']}")
        return 1
    report.update({"feasible": True, **off.summary()})
    x0 = built.problem.x0
    if x0 is not None:
        report["x0_margin"] = 0.0 - float(off.tube.sets[0].violation(x0))  # no "-0"
    if as_json:
        _emit(json.dumps(report, indent=2, default=float))
    else:
        _emit(f"{scenario.name}: valid problem file; horizon N = {built.problem.N}; "
              f"target tube computed in {off.seconds:.3f} s")
        _emit("facets per step: " + ", ".join(f"X*_{s['k']}={s['facets']}"
                                               for s in report["tube_steps"]))
        if x0 is not None:
            _emit(f"x0 = {np.array2string(x0, precision=4)} is in X*_0 "
                  f"(margin {report['x0_margin']:.4g})")
    return 0


def campaign(problem: str, *, variant: str | None, out: Path, runs: int, seed: int,
             methods: Sequence[str] | None, disturbances: Sequence[str] | None, workers: int,
             scheduler: str | None, resume: bool, progress: bool) -> int:
    """Run a Monte-Carlo campaign (one JSON-lines record per run; resumable)."""
    from selftrig.experiments.campaigns import run_problem_campaign

    summary = run_problem_campaign(problem, variant=variant, out=out, runs=runs, seed=seed,
                                   methods=methods, disturbances=disturbances, workers=workers,
                                   scheduler=scheduler, resume=resume, progress=progress)
    _emit(summary["table"])
    _emit(f"records: {summary['records_path']}")
    if summary["figures"]:
        _emit(f"figure: {summary['figures'][0]}")
    return 0 if summary["ok"] else 1


def state_space_map(problem: str, *, variant: str | None, grid: int, out: Path) -> int:
    """Heat map of the hold M(x) Algorithm 1 would pick at k = 0 over a grid of X*_0."""
    from selftrig.experiments.statemap import compute_map, figure_map

    scenario = _load(problem, variant)
    built = build_problem(scenario)
    if built.problem.nx != 2:
        raise ProblemFileError(f"{scenario.source}: the state-space map needs n_x = 2; "
                               f"got {built.problem.nx}")
    from selftrig.reachability import compute_tube

    tube = compute_tube(built.problem)  # the map does not need x0 to be feasible
    smap = compute_map(tube, grid)
    out_dir = out / scenario.name
    paths = figure_map(smap, tube, out_dir, title=scenario.name)
    write_json(out_dir / "state_space_map.json", smap.to_dict())
    if smap.n_points == 0:
        _emit(f"{scenario.name}: no grid point strictly inside X*_0; use a finer --grid")
        return 1
    _emit(f"{scenario.name}: {smap.describe()}; figure {paths[0]}")
    return 0


def bench(*, quick: bool, out: Path) -> int:
    """Run the benchmark suite (figures and ratios, not assertions)."""
    from selftrig.experiments.benchmarks import run_suite

    path = run_suite(quick=quick, out=out)
    _emit(f"benchmarks: {path}")
    return 0
