"""Run independent jobs in parallel and append their records durably.

Three execution paths share one record format and one writer (in the calling process, so
only one process ever appends to the file):

* ``workers=1``: in-process, in job order;
* ``workers>1``: :class:`concurrent.futures.ProcessPoolExecutor` with the ``spawn`` start
  method (the same on Linux, macOS and Windows, and safe with threaded BLAS libraries);
* ``scheduler=...``: a Dask ``distributed`` cluster (``pip install selftrig[dask]``).
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import pickle
import sys
import time
import traceback
from collections.abc import Callable, Generator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from itertools import islice
from pathlib import Path
from typing import Any

from selftrig.campaign._meta import host_info, meta_path_for, package_versions, update_meta, utc_now
from selftrig.campaign.records import RecordWriter, _scan
from selftrig.campaign.spec import CampaignSpec, to_jsonable
from selftrig.errors import InvalidInputError

__all__ = ["CampaignSummary", "WorkerFn", "execute_job", "run_campaign"]

logger = logging.getLogger(__name__)

WorkerFn = Callable[[dict[str, Any]], Mapping[str, Any]]

_TRACEBACK_CHARS = 4000


@dataclass(frozen=True)
class CampaignSummary:
    """What one :func:`run_campaign` call did.

    Attributes
    ----------
    out_path, meta_path : Path
        The records file and its metadata sidecar.
    n_jobs : int
        Jobs in the campaign.
    n_skipped : int
        Jobs already recorded before this call (resume).
    n_run : int
        Jobs run and recorded by this call.
    n_failed : int
        Of ``n_run``, jobs recorded as failed.
    elapsed_s : float
        Wall-clock seconds of this call.
    """

    out_path: Path
    meta_path: Path
    n_jobs: int
    n_skipped: int
    n_run: int
    n_failed: int
    elapsed_s: float

    @property
    def complete(self) -> bool:
        """True when every job of the campaign has a record."""
        return self.n_skipped + self.n_run == self.n_jobs


def execute_job(worker_fn: WorkerFn, job: dict[str, Any]) -> dict[str, Any]:
    """Run ``worker_fn(job)`` and wrap its output (or its exception) as a record.

    Runs inside the worker process. Any :class:`Exception` (not ``KeyboardInterrupt``) becomes
    a failed record, so one bad job never stops a campaign; the result is converted to JSON
    types here, so an unserialisable result is that job's failure too.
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


def _failed_record(job: dict[str, Any], exc: BaseException, elapsed: float) -> dict[str, Any]:
    """Record for a job whose execution machinery (not the worker function) failed."""
    return {
        "job_id": job["job_id"],
        "params": {k: v for k, v in job.items() if k != "job_id"},
        "failed": True,
        "cause": f"{type(exc).__name__}: {exc}",
        "result": {},
        "elapsed_s": elapsed,
    }


def _run_serial(worker_fn: WorkerFn, jobs: Sequence[dict[str, Any]]
                ) -> Generator[dict[str, Any], None, None]:
    for job in jobs:
        yield execute_job(worker_fn, job)


def _run_processes(worker_fn: WorkerFn, jobs: Sequence[dict[str, Any]], workers: int
                   ) -> Generator[dict[str, Any], None, None]:
    # A bounded window of in-flight jobs keeps memory flat for large campaigns and makes an
    # interruption lose at most `window` running jobs (which resume reruns).
    window = 2 * workers
    ctx = multiprocessing.get_context("spawn")
    executor = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
    try:
        todo = iter(jobs)
        running: set[Future[dict[str, Any]]] = set()
        for job in todo:
            running.add(executor.submit(execute_job, worker_fn, job))
            if len(running) >= window:
                break
        while running:
            done, running = wait(running, return_when=FIRST_COMPLETED)
            for fut in done:
                # BrokenProcessPool (a worker process died, e.g. a segfault) propagates: the
                # dead job cannot be identified, so nothing is recorded for the in-flight jobs
                # and a resume reruns them.
                yield fut.result()
                nxt = next(todo, None)
                if nxt is not None:
                    running.add(executor.submit(execute_job, worker_fn, nxt))
    finally:
        executor.shutdown(wait=True, cancel_futures=True)


def _run_dask(worker_fn: WorkerFn, jobs: Sequence[dict[str, Any]], scheduler: Any
              ) -> Generator[dict[str, Any], None, None]:
    try:
        import distributed
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise InvalidInputError(
            "`scheduler` needs dask.distributed; install it with `pip install selftrig[dask]`"
        ) from exc
    if isinstance(scheduler, distributed.Client):
        client, own = scheduler, False
    elif isinstance(scheduler, str):
        client, own = distributed.Client(scheduler), True
    else:
        raise InvalidInputError(
            "`scheduler` must be a scheduler address string or a distributed.Client; "
            f"got {type(scheduler).__name__}"
        )
    try:
        nthreads = sum(client.nthreads().values()) or 1
        window = 2 * nthreads
        todo = iter(jobs)
        by_key: dict[Any, tuple[dict[str, Any], float]] = {}

        def submit(job: dict[str, Any]) -> Any:
            fut = client.submit(execute_job, worker_fn, job, pure=False)
            by_key[fut.key] = (job, time.perf_counter())
            return fut

        first = [submit(job) for job in islice(todo, window)]
        pending = distributed.as_completed(first)
        for fut in pending:
            job, t0 = by_key.pop(fut.key)
            try:
                record = fut.result()
            except Exception as exc:
                # Dask isolates the task that killed its workers (KilledWorker after its
                # allowed retries), so here, unlike a broken process pool, the failure can be
                # attributed to this job.
                record = _failed_record(job, exc, time.perf_counter() - t0)
            fut.release()
            yield record
            nxt = next(todo, None)
            if nxt is not None:
                pending.add(submit(nxt))
    finally:
        if own:
            client.close()


def _scheduler_label(scheduler: Any) -> str | None:
    """Scheduler address for the metadata (a Client reports its scheduler's address)."""
    if scheduler is None or isinstance(scheduler, str):
        return scheduler
    address = getattr(getattr(scheduler, "scheduler", None), "address", None)
    return str(address) if address is not None else type(scheduler).__name__


def run_campaign(
    jobs: Sequence[dict[str, Any]] | CampaignSpec,
    worker_fn: WorkerFn,
    out_path: str | os.PathLike[str],
    *,
    workers: int = 1,
    scheduler: Any = None,
    resume: bool = False,
    progress: bool = True,
) -> CampaignSummary:
    """Run every job and append one JSON-lines record per completed job.

    Parameters
    ----------
    jobs : sequence of dict or CampaignSpec
        Jobs with unique ``"job_id"`` strings (see :func:`expand_grid`).
    worker_fn : callable
        ``fn(job: dict) -> dict``; a picklable, importable top-level function when
        ``workers > 1`` or with ``scheduler``. It must seed its own randomness from the job
        (see :func:`job_rng`).
    out_path : path-like
        Records file (JSON lines). The sidecar ``<out_path>.meta.json`` holds the spec,
        package versions, host, start/finish times and the seed policy.
    workers : int
        Local worker processes; 1 runs in-process. Ignored when ``scheduler`` is given.
    scheduler : str or distributed.Client, optional
        Run on a Dask cluster: a scheduler address (a client is opened and closed here) or
        an existing client (left open).
    resume : bool
        Continue an existing file: jobs already recorded (failed ones included) are skipped,
        and a truncated last line left by a kill is cut off and its job rerun.
    progress : bool
        Show a tqdm progress bar on stderr.

    Returns
    -------
    CampaignSummary
        Counts and timing of this call.

    Raises
    ------
    InvalidInputError
        On bad arguments, duplicate job ids, an unpicklable ``worker_fn`` for parallel runs,
        or an existing non-empty ``out_path`` without ``resume=True`` (never overwritten).
    concurrent.futures.process.BrokenProcessPool
        If a local worker process dies (not an exception: e.g. a segfault or an OOM kill).
        Records already written are kept; a resume reruns the unrecorded jobs.

    Notes
    -----
    Durability: each record is flushed and fsynced before the next is written, and only the
    calling process writes, so an interrupted campaign loses only the jobs that were running.
    Records appear in completion order; :func:`aggregate_records` sorts its groups, so
    tables do not depend on that order. Job-level failures (the worker raised) are records
    with ``"failed": true`` and ``"cause": "<Type>: <message>"``.
    """
    spec = jobs if isinstance(jobs, CampaignSpec) else CampaignSpec(jobs=tuple(jobs))
    if not callable(worker_fn):
        raise InvalidInputError(f"`worker_fn` must be callable; got {type(worker_fn).__name__}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidInputError(f"`workers` must be an int >= 1; got {workers!r}")
    if scheduler is not None and not isinstance(scheduler, str):
        try:
            import distributed
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise InvalidInputError(
                "`scheduler` needs dask.distributed; install it with "
                "`pip install selftrig[dask]`"
            ) from exc
        if not isinstance(scheduler, distributed.Client):
            raise InvalidInputError(
                "`scheduler` must be a scheduler address string or a distributed.Client; "
                f"got {type(scheduler).__name__}"
            )
    parallel = scheduler is not None or workers > 1
    if parallel:
        try:
            pickle.dumps(worker_fn)
        except (pickle.PicklingError, AttributeError, TypeError) as exc:
            raise InvalidInputError(
                "`worker_fn` must be a picklable top-level function for parallel runs "
                f"(workers > 1 or scheduler); pickling failed: {exc}"
            ) from exc

    out = Path(out_path)
    meta = meta_path_for(out)
    truncate_to: int | None = None
    done: set[str] = set()
    if out.exists() and out.stat().st_size > 0:
        if not resume:
            raise InvalidInputError(
                f"`out_path` {str(out)!r} already has records; pass resume=True to continue "
                "it or choose another path"
            )
        existing, good_bytes, truncated = _scan(out)
        done = {rec["job_id"] for rec in existing}
        if truncated:
            logger.warning("%s: dropping a truncated last line; its job will be rerun", out)
            truncate_to = good_bytes
        unknown = done.difference(spec.job_ids)
        if unknown:
            logger.warning("%s holds %d records of jobs not in this campaign (kept)",
                           out, len(unknown))
    else:
        out.parent.mkdir(parents=True, exist_ok=True)

    pending = [job for job in spec.jobs if job["job_id"] not in done]
    n_skipped = len(spec.jobs) - len(pending)
    started = utc_now()
    run_info: dict[str, Any] = {
        "started": started,
        "finished": None,
        "resumed": bool(done) or truncate_to is not None,
        "workers": workers if scheduler is None else None,
        "scheduler": _scheduler_label(scheduler),
        "n_jobs": len(spec.jobs),
        "versions": package_versions(),
        "host": host_info(),
        "n_pending": len(pending),
    }
    run_index = update_meta(meta, spec.to_dict(), run_info, run_index=None)

    from tqdm import tqdm

    t0 = time.perf_counter()
    n_run = n_failed = 0
    bar = tqdm(total=len(spec.jobs), initial=n_skipped, disable=not progress, file=sys.stderr,
               desc=spec.name or out.name, unit="job", dynamic_ncols=True)
    if not pending:
        stream: Generator[dict[str, Any], None, None] = _run_serial(worker_fn, [])
    elif scheduler is not None:
        stream = _run_dask(worker_fn, pending, scheduler)
    elif workers > 1:
        stream = _run_processes(worker_fn, pending, min(workers, len(pending)))
    else:
        stream = _run_serial(worker_fn, pending)
    try:
        with RecordWriter(out, truncate_to=truncate_to) as writer:
            for record in stream:
                writer.write(record)
                n_run += 1
                n_failed += bool(record["failed"])
                if record["failed"]:
                    logger.info("job %s failed: %s", record["job_id"], record["cause"])
                bar.update(1)
    finally:
        # closing the generator shuts its pool or client down now, even when writing failed
        stream.close()
        bar.close()
        elapsed = time.perf_counter() - t0
        run_info.update(finished=utc_now(), n_run=n_run, n_failed=n_failed,
                        elapsed_s=elapsed)
        update_meta(meta, spec.to_dict(), run_info, run_index=run_index)
    summary = CampaignSummary(out_path=out, meta_path=meta, n_jobs=len(spec.jobs),
                              n_skipped=n_skipped, n_run=n_run, n_failed=n_failed,
                              elapsed_s=elapsed)
    logger.info("campaign %s: %d run (%d failed), %d skipped, %.1f s", out, n_run, n_failed,
                n_skipped, elapsed)
    return summary
