"""The problem-file campaign on a Dask LocalCluster and locally give the same records."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import pytest

from selftrig.experiments.campaigns import run_problem_campaign

PROBLEM = str(Path(__file__).resolve().parents[2] / "examples" / "own_problem.toml")


def _results(path: Path) -> dict[str, dict]:
    out = {}
    for line in path.read_text().splitlines():
        rec = json.loads(line)
        out[rec["job_id"]] = rec["result"]
    return out


def test_campaign_on_dask_matches_local_processes(tmp_path: Path) -> None:
    """Same jobs on a LocalCluster (scheduler address) and in-process: identical metrics."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                       dashboard_address=None, silence_logs=logging.ERROR,
                                       worker_dashboard_address=None)
    try:
        dask_sum = run_problem_campaign(
            PROBLEM, variant=None, out=tmp_path / "dask", runs=3, seed=5,
            methods=["algorithm1-exact"], disturbances=["uniform", "vertices"],
            scheduler=cluster.scheduler_address, progress=False)
    finally:
        cluster.close()
    local_sum = run_problem_campaign(
        PROBLEM, variant=None, out=tmp_path / "local", runs=3, seed=5,
        methods=["algorithm1-exact"], disturbances=["uniform", "vertices"], workers=1,
        progress=False)
    assert dask_sum["ok"] and local_sum["ok"]
    a, b = _results(dask_sum["records_path"]), _results(local_sum["records_path"])
    assert set(a) == set(b) and len(a) == 6
    for job_id in a:
        for key in ("samplings", "steps", "cost", "sampling_instants", "violations"):
            assert a[job_id][key] == b[job_id][key], (job_id, key)
