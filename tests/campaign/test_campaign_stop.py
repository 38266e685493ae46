"""In-process tests of stopping, worker deaths, BLAS threads, manifests and progress."""

from __future__ import annotations

import io
import json
import os
import signal
from collections import Counter
from pathlib import Path

import campaign_workers as cw
import pytest

from selftrig.campaign import CampaignInterrupted, expand_grid, read_records, run_campaign
from selftrig.campaign._executors import BLAS_THREAD_VARS, worker_environment
from selftrig.campaign._progress import CampaignProgress, format_duration
from selftrig.errors import CampaignMismatchError, InvalidInputError

psutil = pytest.importorskip("psutil")


def _ids(path: Path) -> Counter[str]:
    return Counter(r["job_id"] for r in read_records(path))


def _children() -> set[int]:
    """Live child processes, except multiprocessing's resource tracker (one per process)."""
    out = set()
    for p in psutil.Process().children(recursive=True):
        try:
            if p.status() != psutil.STATUS_ZOMBIE and "resource_tracker" not in " ".join(
                    p.cmdline()):
                out.add(p.pid)
        except psutil.NoSuchProcess:
            pass
    return out


def test_sigint_in_process_job_stops_and_resumes(tmp_path):
    """workers=1: a SIGINT during job 3 stops at once (exit code 130); resume completes."""
    jobs = expand_grid(range(8), [[1.0]], ["uniform"],
                       constants={"at": 3, "signal": int(signal.SIGINT), "inprocess": True,
                                  "after": 5.0})
    out = tmp_path / "s.jsonl"
    with pytest.raises(CampaignInterrupted) as info:
        run_campaign(jobs, cw.signal_worker, out, progress=False)
    exc = info.value
    assert (exc.signum, exc.exit_code, exc.n_recorded, exc.n_dropped) == (signal.SIGINT, 130,
                                                                          3, 1)
    assert isinstance(exc, KeyboardInterrupt)
    assert "continue with resume=True" in str(exc)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert sorted(_ids(out)) == [j["job_id"] for j in jobs[:3]]
    summary = run_campaign(jobs, cw.square_worker, out, resume=True, progress=False)
    assert (summary.n_skipped, summary.n_run) == (3, 5)
    assert _ids(out) == Counter(j["job_id"] for j in jobs)


def test_sigterm_with_workers_kills_them_and_resumes(tmp_path):
    """workers=2: SIGTERM raises CampaignInterrupted (143), no worker survives, resume exact."""
    before = _children()
    jobs = expand_grid(range(12), [[1.0]], ["uniform"],
                       constants={"at": 4, "signal": int(signal.SIGTERM), "sleep": 0.05,
                                  "after": 30.0})
    out = tmp_path / "p.jsonl"
    with pytest.raises(CampaignInterrupted) as info:
        run_campaign(jobs, cw.signal_worker, out, workers=2, progress=False)
    assert info.value.exit_code == 143
    assert info.value.n_dropped >= 1  # the job that sent the signal sleeps 30 s: killed
    assert _children() - before <= set(), "a worker process survived"
    n = len(read_records(out))
    assert n == info.value.n_recorded
    meta = json.loads((tmp_path / "p.jsonl.meta.json").read_text())
    assert meta["runs"][0]["interrupted"] == {"signal": int(signal.SIGTERM),
                                              "n_dropped": info.value.n_dropped}
    summary = run_campaign(jobs, cw.square_worker, out, resume=True, workers=2, progress=False)
    assert summary.n_skipped == n
    assert _ids(out) == Counter(j["job_id"] for j in jobs)


def test_dead_worker_is_that_jobs_failure(tmp_path):
    """A worker process that dies gives a failed record for its job; the others succeed."""
    jobs = expand_grid(range(6), [[1.0]], ["uniform"])
    out = tmp_path / "c.jsonl"
    summary = run_campaign(jobs, cw.crash_worker, out, workers=2, progress=False)
    assert (summary.n_run, summary.n_failed) == (6, 1)
    recs = {r["params"]["seed"]: r for r in read_records(out)}
    assert recs[2]["failed"] and recs[2]["cause"].startswith("WorkerDied:")
    assert "exit code -9" in recs[2]["cause"]
    assert all(not recs[s]["failed"] for s in (0, 1, 3, 4, 5))


def test_unimportable_worker_is_reported(tmp_path, monkeypatch):
    """A worker function that a fresh process cannot import is an InvalidInputError."""
    import types

    mod = types.ModuleType("not_on_disk_module")
    exec("def fn(job):\n    return {}\n", mod.__dict__)
    monkeypatch.setitem(__import__("sys").modules, "not_on_disk_module", mod)
    jobs = expand_grid(range(2), [[1.0]], ["uniform"])
    with pytest.raises(InvalidInputError, match="before it could load `worker_fn`"):
        run_campaign(jobs, mod.fn, tmp_path / "u.jsonl", workers=2, progress=False)


def test_blas_threads_set_in_workers_only(tmp_path):
    """Workers see cores // workers BLAS threads; the calling process's environment is kept."""
    saved = {v: os.environ.get(v) for v in BLAS_THREAD_VARS}
    jobs = expand_grid(range(4), [[1.0]], ["uniform"])
    out = tmp_path / "e.jsonl"
    run_campaign(jobs, cw.env_worker, out, workers=2, progress=False)
    cores = len(os.sched_getaffinity(0))
    want = worker_environment(max(1, cores // 2))
    for rec in read_records(out):
        assert {v: rec["result"][v] for v in BLAS_THREAD_VARS} == want
    assert {v: os.environ.get(v) for v in BLAS_THREAD_VARS} == saved
    assert worker_environment(4, {"OMP_NUM_THREADS": "1"})["OMP_NUM_THREADS"] == "1"
    assert worker_environment(1, {"OMP_NUM_THREADS": "8"})["OMP_NUM_THREADS"] == "1"


def test_manifest_mismatch_is_refused(tmp_path):
    """resume with another manifest, or records with other parameters, is refused."""
    jobs = expand_grid(range(3), [[1.0]], ["uniform"], constants={"problem": "a.toml"})
    out = tmp_path / "m.jsonl"
    run_campaign(jobs, cw.square_worker, out, progress=False,
                 manifest={"problem_sha256": "aaa", "methods": ["x"]})
    before = out.read_bytes()
    with pytest.raises(CampaignMismatchError, match=r"problem_sha256: stored 'aaa', now 'bbb'") \
            as info:
        run_campaign(jobs, cw.square_worker, out, resume=True, progress=False,
                     manifest={"problem_sha256": "bbb", "methods": ["x"]},
                     flags={"resume": "`--resume`"})
    assert "cannot `--resume` into" in str(info.value)
    assert info.value.differences == {"problem_sha256": ("aaa", "bbb")}
    other = expand_grid(range(3), [[1.0]], ["uniform"], constants={"problem": "b.toml"})
    with pytest.raises(CampaignMismatchError, match=r"parameter 'problem': stored 'a\.toml'"):
        run_campaign(other, cw.square_worker, out, resume=True, progress=False)
    assert out.read_bytes() == before
    same = run_campaign(jobs, cw.square_worker, out, resume=True, progress=False,
                        manifest={"problem_sha256": "aaa", "methods": ["x"]})
    assert (same.n_skipped, same.n_run) == (3, 0)


def test_progress_eta_ignores_setup_and_plain_lines():
    """ETA after a 60 s set-up and 0.1 s jobs is about right; non-terminal output is lines."""
    now = [0.0]
    buf = io.StringIO()
    bar = CampaignProgress(1000, 0, desc="c", stream=buf, enabled=True, slots=2,
                           interval=10.0, clock=lambda: now[0])
    now[0] = 60.0
    bar.update(2)  # each worker's first job carries the set-up
    assert bar.eta() is None
    assert "ETA set-up" in bar.text()
    for _ in range(98):
        now[0] += 0.05  # two workers, 0.1 s per job
        bar.update(1)
    assert bar.eta() == pytest.approx(900 * 0.05, rel=1e-6)
    bar.close()
    text = buf.getvalue()
    assert "\r" not in text
    assert text.splitlines()[-1] == "c: 100/1000 jobs (10%), 1:05 elapsed, ETA 0:45"
    assert format_duration(3725) == "1:02:05"


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_on_a_terminal_redraws_in_place():
    """On a terminal the line is redrawn with a carriage return and ended by close()."""
    now = [0.0]
    buf = _Tty()
    bar = CampaignProgress(3, 1, desc="t", stream=buf, enabled=True, clock=lambda: now[0])
    for _ in range(2):
        now[0] += 1.0
        bar.update(1)
    bar.close()
    text = buf.getvalue()
    assert text.startswith("\rt: 2/3 jobs (67%), 0:01 elapsed, ETA set-up\r")
    assert text.split("\r")[-1] == "t: 3/3 jobs (100%), 0:02 elapsed, ETA 0:00\n"
    assert "\n" not in text[:-1]
