"""Run independent jobs in parallel and append their records durably.

Three executors share one record format, one writer and one loop in the calling process (so
only one process ever appends to the file):

* ``workers=1``: in-process, in job order;
* ``workers>1``: ``spawn`` worker processes (the same on Linux, macOS and Windows, and safe
  with threaded BLAS libraries), each limited to ``cores // workers`` BLAS threads;
* ``scheduler=...``: a Dask ``distributed`` cluster (``pip install selftrig[dask]``).

SIGINT and SIGTERM stop a campaign cleanly: finished records are written, the workers are
killed, and :class:`CampaignInterrupted` is raised (see :mod:`selftrig.campaign._signals`).
"""

from __future__ import annotations

import json
import logging
import os
import pickle
import sys
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from selftrig.campaign._executors import (
    DaskExecutor,
    ProcessExecutor,
    SerialExecutor,
    blas_threads_per_worker,
)
from selftrig.campaign._jobs import execute_job, failed_record
from selftrig.campaign._meta import host_info, meta_path_for, package_versions, update_meta, utc_now
from selftrig.campaign._progress import CampaignProgress
from selftrig.campaign._signals import CampaignInterrupted, StopOnSignal
from selftrig.campaign.records import RecordWriter, _scan
from selftrig.campaign.spec import CampaignSpec, to_jsonable
from selftrig.errors import CampaignMismatchError, InvalidInputError

__all__ = ["CampaignInterrupted", "CampaignSummary", "WorkerFn", "execute_job", "run_campaign"]

logger = logging.getLogger(__name__)

WorkerFn = Callable[[dict[str, Any]], Mapping[str, Any]]

# How often the loop wakes up to look at the stop flag and redraw the progress line: it bounds
# the time from a signal to the start of the shutdown.
_POLL_S = 0.2

# kept for callers of the former private name
_failed_record = failed_record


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


def _flag(flags: Mapping[str, str] | None, name: str, default: str) -> str:
    return (flags or {}).get(name, default)


def _short(value: Any) -> str:
    text = json.dumps(value, sort_keys=True) if not isinstance(value, str) else repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _check_resume(out: Path, meta_doc: dict[str, Any] | None, manifest: Mapping[str, Any] | None,
                  existing: list[dict[str, Any]], spec: CampaignSpec, *,
                  flags: Mapping[str, str] | None) -> None:
    """Refuse to resume ``out`` when it was written by a different campaign.

    Two checks: the stored manifest (if both sides have one) must equal ``manifest`` entry by
    entry, and every stored record of a job id of ``spec`` must have that job's parameters.
    """
    resume = _flag(flags, "resume", "resume=True")
    other = _flag(flags, "out_path", "another `out_path`")
    diffs: dict[str, tuple[object, object]] = {}
    stored = (meta_doc or {}).get("manifest")
    if manifest is not None and isinstance(stored, Mapping):
        for key in sorted(set(stored) | set(manifest)):
            a, b = stored.get(key), to_jsonable(manifest.get(key), f"manifest[{key!r}]")
            if a != b:
                diffs[key] = (a, b)
    if not diffs:
        params = {job["job_id"]: {k: v for k, v in job.items() if k != "job_id"}
                  for job in spec.jobs}
        for rec in existing:
            want = params.get(rec["job_id"])
            if want is not None and rec.get("params") != want:
                got = rec.get("params") or {}
                keys = sorted(k for k in set(got) | set(want) if got.get(k) != want.get(k))
                for key in keys[:3]:
                    diffs[f"job {rec['job_id']!r} parameter {key!r}"] = (got.get(key),
                                                                        want.get(key))
                break
    if diffs:
        parts = "; ".join(
            f"{_flag(flags, key, key)}: stored {_short(a)}, now {_short(b)}"
            for key, (a, b) in diffs.items()
        )
        raise CampaignMismatchError(
            f"cannot {resume} into {out}: it holds records of a different campaign ({parts}); "
            f"repeat the options it was made with, or choose {other}",
            differences=diffs,
        )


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
    manifest: Mapping[str, Any] | None = None,
    flags: Mapping[str, str] | None = None,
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
        Records file (JSON lines). The sidecar ``<out_path>.meta.json`` holds the spec, the
        manifest, package versions, host, start/finish times and the seed policy.
    workers : int
        Local worker processes; 1 runs in-process. Ignored when ``scheduler`` is given. Each
        process gets ``max(1, cores // workers)`` BLAS/OpenMP threads (environment variables
        set for the workers only; smaller values already set by the user are kept).
    scheduler : str or distributed.Client, optional
        Run on a Dask cluster: a scheduler address (a client is opened and closed here) or
        an existing client (left open).
    resume : bool
        Continue an existing file: jobs already recorded (failed ones included) are skipped,
        and a truncated last line left by a kill is cut off and its job rerun.
    progress : bool
        Show progress on stderr: a line redrawn in place on a terminal, plain lines every
        10 s otherwise. The ETA ignores the set-up of the workers' first jobs.
    manifest : mapping, optional
        What makes this campaign itself (e.g. the problem file's hash, the methods, the seeds,
        the package version), JSON-serialisable. Stored on creation; a resume with a different
        manifest is refused.
    flags : mapping of str to str, optional
        How options are named in error messages, e.g. ``{"resume": "--resume",
        "out_path": "another --out", "methods": "--method"}`` for a command line; manifest
        keys not listed are named as they are.

    Returns
    -------
    CampaignSummary
        Counts and timing of this call.

    Raises
    ------
    InvalidInputError
        On bad arguments, duplicate job ids, an unpicklable ``worker_fn`` for parallel runs,
        or an existing non-empty ``out_path`` without ``resume=True`` (never overwritten).
    CampaignMismatchError
        With ``resume=True``, if ``out_path`` holds records of another campaign: a different
        stored manifest, or a record whose parameters differ from the job of the same id.
    CampaignInterrupted
        On SIGINT or SIGTERM (when the default handlers were in place): raised after the
        finished records are written and the workers are stopped; ``exit_code`` is 130 or
        143. It subclasses ``KeyboardInterrupt``.

    Notes
    -----
    Durability: each record is flushed and fsynced before the next is written, and only the
    calling process writes, so an interrupted or killed campaign loses only the jobs that were
    running (at most ``workers``, or ``2 * nthreads`` on Dask), which a resume reruns; a job
    is never recorded twice. Records appear in completion order; :func:`aggregate_records`
    sorts its groups, so tables do not depend on that order. Job-level failures (the worker
    raised, or its process died) are records with ``"failed": true`` and
    ``"cause": "<Type>: <message>"``.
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
    manifest_doc = None if manifest is None else to_jsonable(dict(manifest), "manifest")

    out = Path(out_path)
    meta = meta_path_for(out)
    truncate_to: int | None = None
    done: set[str] = set()
    meta_doc: dict[str, Any] | None = None
    if meta.exists():
        try:
            meta_doc = json.loads(meta.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise InvalidInputError(f"`{meta}` is not a readable campaign sidecar: {exc}") from exc
    if out.exists() and out.stat().st_size > 0:
        if not resume:
            raise InvalidInputError(
                f"`out_path` {str(out)!r} already has records; pass "
                f"{_flag(flags, 'resume', 'resume=True')} to continue it or choose "
                f"{_flag(flags, 'out_path', 'another path')}"
            )
        existing, good_bytes, truncated = _scan(out)
        _check_resume(out, meta_doc, manifest_doc, existing, spec, flags=flags)
        done = {rec["job_id"] for rec in existing}
        if truncated:
            logger.warning("%s: dropping a truncated last line; its job will be rerun", out)
            truncate_to = good_bytes
        unknown = done.difference(spec.job_ids)
        if unknown:
            logger.warning("%s holds %d records of jobs not in this campaign (kept)",
                           out, len(unknown))
    else:
        if resume and meta_doc is not None:
            _check_resume(out, meta_doc, manifest_doc, [], spec, flags=flags)
        elif meta_doc is not None:
            # a sidecar without records describes nothing that must be protected: start over
            meta.unlink()
            meta_doc = None
        out.parent.mkdir(parents=True, exist_ok=True)

    pending = [job for job in spec.jobs if job["job_id"] not in done]
    n_skipped = len(spec.jobs) - len(pending)
    blas = blas_threads_per_worker(workers) if scheduler is None and workers > 1 else None
    started = utc_now()
    run_info: dict[str, Any] = {
        "started": started,
        "finished": None,
        "resumed": bool(done) or truncate_to is not None,
        "workers": workers if scheduler is None else None,
        "scheduler": _scheduler_label(scheduler),
        "blas_threads_per_worker": blas,
        "n_jobs": len(spec.jobs),
        "versions": package_versions(),
        "host": host_info(),
        "n_pending": len(pending),
        "interrupted": None,
    }
    run_index = update_meta(meta, spec.to_dict(), run_info, run_index=None,
                            manifest=manifest_doc)

    t0 = time.perf_counter()
    n_run = n_failed = 0
    bar = CampaignProgress(len(spec.jobs), n_skipped, desc=spec.name or out.name,
                           stream=sys.stderr, enabled=progress)
    executor: SerialExecutor | ProcessExecutor | DaskExecutor | None = None
    n_dropped = 0
    # The handlers stay installed until the workers are stopped, so that a second Ctrl-C
    # cannot interrupt the shutdown itself.
    with StopOnSignal() as stop:
        try:
            with RecordWriter(out, truncate_to=truncate_to) as writer:

                def write(records: list[dict[str, Any]]) -> None:
                    nonlocal n_run, n_failed
                    for record in records:
                        writer.write(record)
                        n_run += 1
                        n_failed += bool(record["failed"])
                        if record["failed"]:
                            logger.info("job %s failed: %s", record["job_id"], record["cause"])
                        bar.update(1)

                try:
                    bar.refresh()
                    if not pending:
                        executor = None
                    elif scheduler is not None:
                        executor = DaskExecutor(worker_fn, scheduler)
                    elif workers > 1:
                        executor = ProcessExecutor(worker_fn, min(workers, len(pending)),
                                                   blas_threads=blas or 1)
                    else:
                        executor = SerialExecutor(worker_fn, stop.interruptible)
                    if executor is not None:
                        bar.set_slots(executor.slots)
                        todo = deque(pending)
                        while (todo or executor.busy) and not stop.requested:
                            while todo and executor.has_capacity():
                                executor.submit(todo.popleft())
                            write(executor.poll(_POLL_S))
                            bar.refresh()
                except KeyboardInterrupt:
                    if not stop.requested:
                        raise  # not our signal (a caller's own handler): just clean up
                if stop.requested and executor is not None:
                    write(executor.poll(0.0, final=True))
        finally:
            if executor is not None:
                n_dropped = executor.shutdown()
            bar.close()
            elapsed = time.perf_counter() - t0
            run_info.update(finished=utc_now(), n_run=n_run, n_failed=n_failed,
                            elapsed_s=elapsed)
            if stop.signum is not None:
                run_info["interrupted"] = {"signal": stop.signum, "n_dropped": n_dropped}
            update_meta(meta, spec.to_dict(), run_info, run_index=run_index,
                        manifest=manifest_doc)
    if stop.signum is not None:
        interrupted = CampaignInterrupted(
            stop.signum, out_path=out, n_recorded=n_skipped + n_run, n_jobs=len(spec.jobs),
            n_dropped=n_dropped, resume_flag=_flag(flags, "resume", "resume=True"))
        logger.debug("campaign %s: %s", out, interrupted)
        raise interrupted
    summary = CampaignSummary(out_path=out, meta_path=meta, n_jobs=len(spec.jobs),
                              n_skipped=n_skipped, n_run=n_run, n_failed=n_failed,
                              elapsed_s=elapsed)
    logger.info("campaign %s: %d run (%d failed), %d skipped, %.1f s", out, n_run, n_failed,
                n_skipped, elapsed)
    return summary
