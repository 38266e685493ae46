"""One job -> one record: the function that runs inside every executor."""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable, Mapping
from typing import Any

from selftrig.campaign.spec import to_jsonable
from selftrig.errors import InvalidInputError

__all__ = ["execute_job", "failed_record"]

_TRACEBACK_CHARS = 4000


def execute_job(worker_fn: Callable[[dict[str, Any]], Mapping[str, Any]], job: dict[str, Any]
                ) -> dict[str, Any]:
    """Run ``worker_fn(job)`` and wrap its output (or its exception) as a record.

    Runs inside the worker process. Any :class:`Exception` (not ``KeyboardInterrupt``) becomes
    a failed record, so one bad job never stops a campaign; the result is converted to JSON
    types here, so an unserialisable result is that job's failure too.

    Parameters
    ----------
    worker_fn : callable
        ``worker_fn(job) -> dict`` of JSON-serialisable results (it receives a copy of
        ``job``).
    job : dict
        One job of :func:`~selftrig.campaign.expand_grid`, with its ``"job_id"``.

    Returns
    -------
    dict
        The record: ``job_id``, ``params`` (the job without its id), ``failed``, ``cause``
        (``"Type: message"`` of the exception, or None), ``result`` (``{}`` on failure),
        ``traceback`` (failures only, its last 4000 characters) and ``elapsed_s``
        (wall-clock seconds).
    """
    params = {k: v for k, v in job.items() if k != "job_id"}
    t0 = time.perf_counter()
    record: dict[str, Any] = {"job_id": job["job_id"], "params": params}
    try:
        result = worker_fn(dict(job))
        if not isinstance(result, Mapping):
            raise InvalidInputError(
                f"`worker_fn` must return a dict; got {type(result).__name__}"
            )
        record.update(failed=False, cause=None, result=to_jsonable(dict(result), "result"))
    except Exception as exc:
        tb = traceback.format_exc()
        record.update(
            failed=True,
            cause=f"{type(exc).__name__}: {exc}",
            traceback=tb[-_TRACEBACK_CHARS:],
            result={},
        )
    record["elapsed_s"] = time.perf_counter() - t0
    return record


def failed_record(job: dict[str, Any], exc: BaseException, elapsed: float, *,
                  cause_type: str | None = None) -> dict[str, Any]:
    """Record for a job whose execution machinery (not the worker function) failed."""
    return {
        "job_id": job["job_id"],
        "params": {k: v for k, v in job.items() if k != "job_id"},
        "failed": True,
        "cause": f"{cause_type or type(exc).__name__}: {exc}",
        "result": {},
        "elapsed_s": elapsed,
    }
