"""Top-level worker functions for the campaign tests (importable by spawned processes)."""

from __future__ import annotations

import os
import time
from typing import Any

from selftrig.campaign import job_rng


def square_worker(job: dict[str, Any]) -> dict[str, Any]:
    """Return a value derived from the job's own seeded Generator and its parameters."""
    rng = job_rng(job)
    x0 = job["x0"]
    return {
        "value": float(sum(v * v for v in x0)) + float(rng.uniform()),
        "draw": float(rng.uniform()),
        "pid": os.getpid(),
        "ok": True,
    }


def flaky_worker(job: dict[str, Any]) -> dict[str, Any]:
    """Raise for odd seeds, succeed otherwise."""
    if job["seed"] % 2 == 1:
        raise ValueError(f"odd seed {job['seed']}")
    return square_worker(job)


def bad_result_worker(job: dict[str, Any]) -> Any:
    """Return an unserialisable result for seed 0 and a non-dict for seed 1."""
    if job["seed"] == 0:
        return {"obj": object()}
    if job["seed"] == 1:
        return [1, 2]
    return {"value": 1.0}


def slow_worker(job: dict[str, Any]) -> dict[str, Any]:
    """Sleep a little so that a campaign can be killed midway."""
    time.sleep(float(job.get("sleep", 0.15)))
    return square_worker(job)


def signal_worker(job: dict[str, Any]) -> dict[str, Any]:
    """Send ``job['signal']`` to the campaign process when ``job['seed'] == job['at']``.

    In-process (workers=1) that is this process; in a worker process, its parent.
    """
    if job["seed"] == job["at"]:
        target = os.getpid() if job.get("inprocess") else os.getppid()
        os.kill(target, int(job["signal"]))
        time.sleep(float(job.get("after", 0.0)))
    time.sleep(float(job.get("sleep", 0.0)))
    return square_worker(job)


def crash_worker(job: dict[str, Any]) -> dict[str, Any]:
    """Kill the worker process itself (as a segfault would) for seed 2."""
    if job["seed"] == 2:
        os.kill(os.getpid(), 9)
    return square_worker(job)


def env_worker(job: dict[str, Any]) -> dict[str, Any]:
    """Report the BLAS thread variables the worker process sees."""
    from selftrig.campaign._executors import BLAS_THREAD_VARS

    return {var: os.environ.get(var) for var in BLAS_THREAD_VARS} | {"pid": os.getpid()}
