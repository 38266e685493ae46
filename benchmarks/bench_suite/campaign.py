"""Campaign section: Monte-Carlo throughput of Example 1 with 1 and 2 workers."""

from __future__ import annotations

import logging
import shutil
import time
from pathlib import Path

from .records import CampaignRun, CampaignSection

log = logging.getLogger("selftrig.bench")  # shown by the CLI's logging set-up


def bench_campaign(*, quick: bool, workdir: Path) -> CampaignSection:
    """Runs per second of Example 1 (every method of its comparison), 1 and 2 workers.

    The per-process caches of the campaign worker are cleared first, so each measurement
    includes the offline phase every worker process redoes (cold start).

    Parameters
    ----------
    quick : bool
        5 and 10 runs per method (else 100 and 500).
    workdir : Path
        Scratch directory for the campaigns' records (each run's directory is replaced).

    Returns
    -------
    CampaignSection
        One row per number of workers.
    """
    from selftrig.experiments import campaigns
    from selftrig.scenarios import load

    methods = list(load("example1").methods)
    plan = [(1, 5), (2, 10)] if quick else [(1, 100), (2, 500)]
    out = CampaignSection(methods=methods, runs=[])
    for workers, runs in plan:
        campaigns._OFFLINE.clear()
        campaigns._CONTROLLERS.clear()
        d = workdir / f"campaign_w{workers}"
        if d.exists():
            shutil.rmtree(d)
        t0 = time.perf_counter()
        summary = campaigns.run_problem_campaign(
            "example1", variant=None, out=d, runs=runs, seed=0, methods=methods,
            disturbances=None, workers=workers, progress=False)
        sec = time.perf_counter() - t0
        jobs = runs * len(methods)
        out.runs.append(CampaignRun(
            workers=workers, runs_per_method=runs, jobs=jobs, seconds=sec,
            jobs_per_s=jobs / sec, runs_per_s=runs / sec, ok=bool(summary["ok"]),
            violations=sum(int(m["violations"]) for m in summary["methods"].values()),
            failures=sum(int(m["failures"]) for m in summary["methods"].values())))
        log.info("campaign: %d workers, %d jobs in %.1f s", workers, jobs, sec)
    return out

