"""Executors of campaign jobs: in-process, local worker processes, a Dask cluster.

All three share one polling interface so that :func:`selftrig.campaign.run_campaign` keeps a
single loop in the calling process: ``submit`` a job while ``has_capacity()``, ``poll`` for
finished records with a short timeout (so a stop request is seen within that timeout), and
``shutdown`` when done or interrupted. Nothing here raises asynchronously: signals only set a
flag (see :mod:`selftrig.campaign._signals`) that the loop reads between polls, so records are
never half-written and no library lock is left held by an exception raised mid-call.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Mapping
from multiprocessing.connection import Connection
from multiprocessing.connection import wait as mp_wait
from typing import Any

from selftrig.campaign._jobs import execute_job, failed_record
from selftrig.errors import InvalidInputError

logger = logging.getLogger(__name__)

WorkerFn = Callable[[dict[str, Any]], Mapping[str, Any]]

#: Thread-count variables of the BLAS/OpenMP runtimes numpy and scipy may load. They are read
#: once, when the library loads, so they must be in a worker's environment when it starts.
BLAS_THREAD_VARS = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "BLIS_NUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)

_KILL_JOIN_S = 2.0


def available_cores() -> int:
    """CPU cores this process may run on (its affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - macOS, Windows
        return max(1, os.cpu_count() or 1)


def blas_threads_per_worker(workers: int, cores: int | None = None) -> int:
    """BLAS threads each of ``workers`` processes may use: ``max(1, cores // workers)``."""
    return max(1, (available_cores() if cores is None else cores) // max(1, workers))


def worker_environment(threads: int, environ: Mapping[str, str] | None = None) -> dict[str, str]:
    """The BLAS thread variables a worker gets: ``threads`` unless the user asked for fewer."""
    env = os.environ if environ is None else environ
    out: dict[str, str] = {}
    for var in BLAS_THREAD_VARS:
        current = env.get(var, "")
        keep = current.isdigit() and 0 < int(current) <= threads
        out[var] = current if keep else str(threads)
    return out


@contextlib.contextmanager
def _child_environment(extra: Mapping[str, str]) -> Iterator[None]:
    """Put ``extra`` in the environment while a child process is spawned, then restore it.

    ``spawn`` gives the child a copy of the parent's environment at ``Process.start()``; the
    BLAS variables must be there before the child imports numpy, so there is no later point to
    set them. The parent's own libraries are already loaded and never re-read them, and the
    previous values are restored at once, so the caller's process is not limited.
    """
    saved = {k: os.environ.get(k) for k in extra}
    os.environ.update(extra)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    """Block SIGINT/SIGTERM in this thread so a child starts with them blocked (POSIX).

    A Ctrl-C reaches the whole foreground process group; a worker that has not yet installed
    its ``SIG_IGN`` would die with a traceback. The mask is inherited across ``exec``; the
    parent's pending signals are delivered when the mask is restored.
    """
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - Windows
        yield
        return
    sigs = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _watch_parent(parent_pid: int) -> None:
    # A worker whose campaign process died (kill -9) has no one to report to; exit instead of
    # lingering as an orphan. Reparenting changes getppid() on POSIX.
    while True:
        time.sleep(0.5)
        if os.getppid() != parent_pid:
            os._exit(3)


def _thread_local_tqdm_lock() -> None:
    # tqdm creates a multiprocessing RLock on first use; under `spawn` it is a named semaphore
    # registered with the resource tracker, and a worker killed mid-job leaks it (a warning at
    # exit). A worker draws no bar shared with other processes, so a thread lock suffices.
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return
    tqdm.set_lock(threading.RLock())


def _worker_main(conn: Connection, worker_fn: WorkerFn, parent_pid: int) -> None:
    """Loop of one worker process: receive a job, send its record, until told to stop.

    The campaign process decides when to stop: SIGINT (a Ctrl-C sent to the process group)
    and SIGTERM (``kill`` of the group) are ignored here, and the parent ends the worker with
    SIGKILL when it stops, so a worker never records anything on its own.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "SIGTERM"):
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True).start()
    _thread_local_tqdm_lock()
    try:
        conn.send(("ready", os.getpid()))
        while True:
            job = conn.recv()
            if job is None:
                return
            conn.send(("record", execute_job(worker_fn, job)))
    except (EOFError, OSError):
        return  # the campaign process is gone or closed the pipe: nothing left to do


class SerialExecutor:
    """Run jobs in the calling process, one per :meth:`poll`.

    ``interruptible`` is a context manager under which a stop request raises at once (a job
    running in-process can only be stopped by raising inside it).
    """

    slots = 1

    def __init__(self, worker_fn: WorkerFn,
                 interruptible: Callable[[], contextlib.AbstractContextManager[None]]) -> None:
        self._fn = worker_fn
        self._interruptible = interruptible
        self._job: dict[str, Any] | None = None

    @property
    def busy(self) -> int:
        """Jobs submitted and not yet returned by :meth:`poll`."""
        return int(self._job is not None)

    def has_capacity(self) -> bool:
        """True when :meth:`submit` may be called."""
        return self._job is None

    def submit(self, job: dict[str, Any]) -> None:
        """Queue one job."""
        self._job = job

    def poll(self, timeout: float, *, final: bool = False) -> list[dict[str, Any]]:
        """Run the queued job (``timeout`` is unused: the job runs to completion)."""
        del timeout
        if self._job is None or final:
            return []
        with self._interruptible():
            record = execute_job(self._fn, self._job)
        self._job = None  # kept while running, so an interrupted job counts as dropped
        return [record]

    def shutdown(self) -> int:
        """Nothing to stop; returns the number of unfinished jobs dropped."""
        dropped, self._job = self.busy, None
        return dropped


class _Slot:
    __slots__ = ("conn", "job", "proc", "ready", "t0")

    def __init__(self, proc: Any, conn: Connection) -> None:
        self.proc = proc
        self.conn = conn
        self.job: dict[str, Any] | None = None
        self.ready = False
        self.t0 = 0.0


class ProcessExecutor:
    """A fixed set of ``spawn`` worker processes, one job at a time each.

    Parameters
    ----------
    worker_fn : callable
        Picklable top-level function.
    workers : int
        Number of processes.
    blas_threads : int
        Value of the BLAS/OpenMP thread variables in the workers' environment.

    Notes
    -----
    Unlike :class:`concurrent.futures.ProcessPoolExecutor`, the executor knows which job each
    process runs, so a worker that dies (segfault, OOM kill) yields a failed record for its own
    job and is replaced, and :meth:`shutdown` can SIGKILL the processes without waiting for
    their jobs. At most ``workers`` jobs are in flight, so an interruption loses at most that
    many running jobs (a resume reruns them).
    """

    def __init__(self, worker_fn: WorkerFn, workers: int, *, blas_threads: int) -> None:
        self._fn = worker_fn
        self._ctx = multiprocessing.get_context("spawn")
        self._env = worker_environment(blas_threads)
        self._slots: list[_Slot] = []
        try:
            for _ in range(workers):
                self._slots.append(self._start())
        except BaseException:
            self.shutdown()
            raise

    @property
    def slots(self) -> int:
        """Number of worker processes."""
        return len(self._slots)

    def pids(self) -> list[int]:
        """Process ids of the workers (for tests and diagnostics)."""
        return [s.proc.pid for s in self._slots if s.proc.pid is not None]

    def _start(self) -> _Slot:
        parent_conn, child_conn = self._ctx.Pipe(duplex=True)
        proc = self._ctx.Process(target=_worker_main, args=(child_conn, self._fn, os.getpid()),
                                 name="selftrig-campaign-worker")
        with _signals_blocked(), _child_environment(self._env):
            proc.start()
        child_conn.close()
        return _Slot(proc, parent_conn)

    @property
    def busy(self) -> int:
        """Jobs sent to a worker and not yet returned by :meth:`poll`."""
        return sum(s.job is not None for s in self._slots)

    def has_capacity(self) -> bool:
        """True when a worker is idle."""
        return any(s.job is None for s in self._slots)

    def submit(self, job: dict[str, Any]) -> None:
        """Send ``job`` to an idle worker."""
        slot = next(s for s in self._slots if s.job is None)
        slot.job, slot.t0 = job, time.perf_counter()
        # if the worker died, poll() sees its sentinel and records the job as failed
        with contextlib.suppress(OSError):
            slot.conn.send(job)

    def poll(self, timeout: float, *, final: bool = False) -> list[dict[str, Any]]:
        """Wait up to ``timeout`` s for records; return those that arrived.

        ``final=True`` (the last collection before :meth:`shutdown`) only reads records that
        already arrived: dead workers are neither reported nor replaced.
        """
        waitables: list[Any] = [s.conn for s in self._slots]
        waitables += [s.proc.sentinel for s in self._slots]
        ready = set(mp_wait(waitables, timeout))
        out: list[dict[str, Any]] = []
        for i, slot in enumerate(self._slots):
            if slot.conn in ready:
                try:
                    while slot.conn.poll():
                        kind, payload = slot.conn.recv()
                        if kind == "ready":
                            slot.ready = True
                        else:
                            out.append(payload)
                            slot.job = None
                except (EOFError, OSError):
                    pass  # closed pipe: the sentinel below tells why
            if final:
                continue
            if slot.proc.sentinel in ready or not slot.proc.is_alive():
                slot.proc.join(0)
                if slot.proc.exitcode is None:
                    continue
                self._slots[i] = self._replace(slot, out)
        return out

    def _replace(self, slot: _Slot, out: list[dict[str, Any]]) -> _Slot:
        code = slot.proc.exitcode
        slot.conn.close()
        if not slot.ready:
            self.shutdown()
            raise InvalidInputError(
                f"a campaign worker process exited with code {code} before it could load "
                "`worker_fn` (see its traceback above); the worker function must be "
                "importable by a fresh Python process"
            )
        if slot.job is not None:
            cause = (f"the worker process died while running this job (exit code {code}; "
                     "a negative code is the signal that killed it)")
            logger.warning("job %s: %s", slot.job["job_id"], cause)
            out.append(failed_record(slot.job, RuntimeError(cause),
                                     time.perf_counter() - slot.t0, cause_type="WorkerDied"))
        return self._start()

    def shutdown(self) -> int:
        """Stop every worker now, without waiting for running jobs.

        Idle workers are told to exit (so their interpreter cleans up); busy ones get SIGKILL
        at once, and so does any worker still alive after 2 s. Returns the number of running
        jobs dropped (they have no record; a resume reruns them). Idempotent.
        """
        dropped = self.busy
        for slot in self._slots:
            if slot.proc.exitcode is not None:
                continue
            if slot.job is None:
                with contextlib.suppress(OSError):
                    slot.conn.send(None)
            else:
                with contextlib.suppress(OSError, ValueError):
                    slot.proc.kill()
            slot.job = None
        deadline = time.monotonic() + _KILL_JOIN_S
        for slot in self._slots:
            slot.proc.join(max(0.0, deadline - time.monotonic()))
            if slot.proc.exitcode is None:
                with contextlib.suppress(OSError, ValueError):
                    slot.proc.kill()
                slot.proc.join(_KILL_JOIN_S)
            if slot.proc.exitcode is None:  # pragma: no cover - a kill that did not land
                logger.warning("campaign worker %s did not exit after SIGKILL", slot.proc.pid)
            with contextlib.suppress(OSError):
                slot.conn.close()
            with contextlib.suppress(ValueError):
                slot.proc.close()
        self._slots = []
        return dropped


class DaskExecutor:
    """Jobs as tasks of a Dask ``distributed`` cluster.

    Parameters
    ----------
    worker_fn : callable
        Picklable top-level function.
    scheduler : str or distributed.Client
        A scheduler address (a client is opened here and closed by :meth:`shutdown`) or a
        client (left open).

    Notes
    -----
    At most ``2 * nthreads`` tasks are in flight. :meth:`shutdown` cancels the in-flight tasks;
    a task already running finishes in its worker thread (Dask cannot stop a thread) but its
    result is discarded. Dask's nanny already starts workers with one BLAS thread each.
    """

    def __init__(self, worker_fn: WorkerFn, scheduler: Any) -> None:
        import distributed

        self._fn = worker_fn
        if isinstance(scheduler, distributed.Client):
            self._client, self._own = scheduler, False
        else:
            self._client, self._own = distributed.Client(scheduler), True
        self.slots = max(1, sum(self._client.nthreads().values()))
        self._capacity = 2 * self.slots
        self._futures: dict[Any, tuple[Any, dict[str, Any], float]] = {}

    @property
    def busy(self) -> int:
        """Tasks submitted and not yet returned by :meth:`poll`."""
        return len(self._futures)

    def has_capacity(self) -> bool:
        """True while fewer than ``2 * nthreads`` tasks are in flight."""
        return len(self._futures) < self._capacity

    def submit(self, job: dict[str, Any]) -> None:
        """Submit ``job`` as one task."""
        fut = self._client.submit(execute_job, self._fn, job, pure=False)
        self._futures[fut.key] = (fut, job, time.perf_counter())

    def poll(self, timeout: float, *, final: bool = False) -> list[dict[str, Any]]:
        """Wait up to ``timeout`` s (in 50 ms steps) for finished tasks; return their records.

        ``final=True`` returns only the tasks that finished successfully already.
        """
        deadline = time.monotonic() + timeout
        while True:
            done = [key for key, (fut, _, _) in self._futures.items() if fut.done()]
            if done or time.monotonic() >= deadline:
                break
            time.sleep(min(0.05, max(0.0, deadline - time.monotonic())))
        out = []
        for key in done:
            if final and self._futures[key][0].status != "finished":
                continue
            fut, job, t0 = self._futures.pop(key)
            try:
                record = fut.result()
            except Exception as exc:
                # Dask isolates the task that killed its workers (KilledWorker after its
                # allowed retries), so the failure can be attributed to this job.
                record = failed_record(job, exc, time.perf_counter() - t0)
            fut.release()
            out.append(record)
        return out

    def shutdown(self) -> int:
        """Cancel the in-flight tasks and close an owned client; returns the tasks dropped."""
        dropped = len(self._futures)
        futures = [fut for fut, _, _ in self._futures.values()]
        self._futures.clear()
        try:
            if futures:
                self._client.cancel(futures, force=True)
        except Exception as exc:  # a lost scheduler must not hide the original outcome
            logger.warning("could not cancel %d Dask tasks: %s", len(futures), exc)
        finally:
            if self._own:
                try:
                    self._client.close(timeout=5)
                except Exception as exc:
                    logger.warning("closing the Dask client failed: %s", exc)
        return dropped
