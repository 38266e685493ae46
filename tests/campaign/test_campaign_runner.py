"""Tests of run_campaign: local processes, failures, resume after a kill, Dask."""

import json
import logging
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import campaign_workers as cw
import pytest

from selftrig.campaign import (
    CampaignSpec,
    aggregate_records,
    expand_grid,
    read_records,
    run_campaign,
)
from selftrig.errors import InvalidInputError

HERE = Path(__file__).resolve().parent


def _jobs(n_seeds=6, **constants):
    return expand_grid(range(n_seeds), [[1.0, 2.0], [0.5, -1.0]], ["uniform"],
                       axes={"method": ["alg1", "rstmpc"]}, constants=constants)


def _assert_once_each(path, jobs):
    recs = read_records(path)
    counts = Counter(r["job_id"] for r in recs)
    assert set(counts) == {j["job_id"] for j in jobs}
    assert max(counts.values()) == 1
    return {r["job_id"]: r for r in recs}


def test_two_workers_one_record_per_job(tmp_path):
    """Two local processes write exactly one record per job, equal to a serial run."""
    jobs = _jobs()
    out = tmp_path / "par.jsonl"
    summary = run_campaign(jobs, cw.square_worker, out, workers=2, progress=False)
    assert (summary.n_jobs, summary.n_run, summary.n_failed, summary.n_skipped) == (24, 24, 0, 0)
    assert summary.complete
    par = _assert_once_each(out, jobs)
    serial_out = tmp_path / "ser.jsonl"
    run_campaign(jobs, cw.square_worker, serial_out, workers=1, progress=False)
    ser = _assert_once_each(serial_out, jobs)
    for job in jobs:
        rec = par[job["job_id"]]
        assert rec["params"] == {k: v for k, v in job.items() if k != "job_id"}
        assert rec["failed"] is False
        assert rec["result"]["value"] == ser[job["job_id"]]["result"]["value"]
    meta = json.loads(summary.meta_path.read_text())
    assert meta["spec"]["n_jobs"] == 24
    assert set(meta["runs"][0]["versions"]) >= {"selftrig", "numpy", "scipy", "python"}
    assert meta["runs"][0]["finished"] is not None
    assert "default_rng" in meta["seed_policy"]


def test_failing_jobs_are_recorded_and_do_not_stop(tmp_path):
    """A worker raising for odd seeds gives failed records; the other jobs succeed."""
    jobs = _jobs()
    out = tmp_path / "flaky.jsonl"
    summary = run_campaign(jobs, cw.flaky_worker, out, workers=2, progress=False)
    recs = _assert_once_each(out, jobs)
    assert summary.n_failed == 12
    for job in jobs:
        rec = recs[job["job_id"]]
        if job["seed"] % 2:
            assert rec["failed"] is True
            assert rec["cause"] == f"ValueError: odd seed {job['seed']}"
            assert "flaky_worker" in rec["traceback"]
            assert rec["params"]["seed"] == job["seed"]
        else:
            assert rec["failed"] is False
            assert "value" in rec["result"]
    rows = aggregate_records(recs.values(), group_by="method")
    assert [(r["method"], r["count"], r["failures"]) for r in rows] == [
        ("alg1", 12, 6), ("rstmpc", 12, 6)]


def test_bad_worker_results_are_failures(tmp_path):
    """Unserialisable or non-dict results are recorded as that job's failure."""
    jobs = _jobs(n_seeds=3)
    out = tmp_path / "bad.jsonl"
    run_campaign(jobs, cw.bad_result_worker, out, progress=False)
    recs = _assert_once_each(out, jobs)
    causes = {r["params"]["seed"]: r["cause"] for r in recs.values()}
    assert causes[0].startswith("InvalidInputError: `result['obj']` is not JSON-serialisable")
    assert causes[1] == "InvalidInputError: `worker_fn` must return a dict; got list"
    assert causes[2] is None


def test_argument_checks(tmp_path):
    """Existing files are never overwritten; unpicklable workers and bad counts are refused."""
    jobs = _jobs(n_seeds=1)
    out = tmp_path / "o.jsonl"
    run_campaign(jobs, cw.square_worker, out, progress=False)
    before = out.read_bytes()
    with pytest.raises(InvalidInputError, match="already has records; pass resume=True"):
        run_campaign(jobs, cw.square_worker, out, progress=False)
    assert out.read_bytes() == before
    with pytest.raises(InvalidInputError, match="picklable top-level function"):
        run_campaign(jobs, lambda j: {}, tmp_path / "l.jsonl", workers=2, progress=False)
    with pytest.raises(InvalidInputError, match="`workers` must be an int >= 1"):
        run_campaign(jobs, cw.square_worker, tmp_path / "w.jsonl", workers=0, progress=False)
    with pytest.raises(InvalidInputError, match="`scheduler` must be"):
        run_campaign(jobs, cw.square_worker, tmp_path / "s.jsonl", scheduler=3, progress=False)
    assert not (tmp_path / "s.jsonl").exists()


def test_resume_after_truncated_last_line(tmp_path, caplog):
    """Resume cuts a half-written last line, reruns its job and duplicates nothing."""
    jobs = _jobs()
    out = tmp_path / "t.jsonl"
    run_campaign(jobs[:5], cw.square_worker, out, progress=False)
    full = out.read_bytes().splitlines(keepends=True)
    # keep 4 complete records and half of the 5th, as a kill mid-write would
    out.write_bytes(b"".join(full[:4]) + full[4][: len(full[4]) // 2])
    with caplog.at_level(logging.WARNING, logger="selftrig.campaign.runner"):
        summary = run_campaign(CampaignSpec(jobs=tuple(jobs), name="t"), cw.square_worker,
                               out, resume=True, workers=2, progress=False)
    assert "truncated last line" in caplog.text
    assert (summary.n_skipped, summary.n_run) == (4, len(jobs) - 4)
    _assert_once_each(out, jobs)
    assert all(line.endswith(b"\n") for line in out.read_bytes().splitlines(keepends=True))
    again = run_campaign(jobs, cw.square_worker, out, resume=True, progress=False)
    assert (again.n_skipped, again.n_run) == (len(jobs), 0)
    meta = json.loads(summary.meta_path.read_text())
    assert [r["resumed"] for r in meta["runs"]] == [False, True, True]


_KILL_SCRIPT = """
import sys
sys.path.insert(0, {here!r})
import campaign_workers as cw
from selftrig.campaign import expand_grid, run_campaign
jobs = expand_grid(range(12), [[1.0, 2.0]], ["uniform"], constants={{"sleep": 0.25}})
run_campaign(jobs, cw.slow_worker, {out!r}, workers=2, progress=False)
"""


def test_resume_after_sigkill(tmp_path):
    """A campaign SIGKILLed midway resumes to exactly one record per job."""
    out = tmp_path / "k.jsonl"
    proc = subprocess.Popen(
        [sys.executable, "-c", _KILL_SCRIPT.format(here=str(HERE), out=str(out))],
        start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if out.exists() and out.read_bytes().count(b"\n") >= 3:
                break
            if proc.poll() is not None:
                pytest.fail(f"campaign exited early: {proc.stderr.read().decode()}")
            time.sleep(0.05)
        else:
            pytest.fail("no records appeared within 60 s")
    finally:
        # the session id is the child's pid: this kills it and its pool workers only
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        proc.stderr.close()
    jobs = expand_grid(range(12), [[1.0, 2.0]], ["uniform"], constants={"sleep": 0.25})
    n_before = len(read_records(out))
    assert 3 <= n_before < 12
    summary = run_campaign(jobs, cw.square_worker, out, resume=True, workers=2, progress=False)
    assert summary.n_skipped == n_before
    assert summary.n_run == 12 - n_before
    _assert_once_each(out, jobs)


def test_dask_local_cluster(tmp_path, dask_client):
    """The Dask path writes one record per job, with failures recorded, and resumes."""
    jobs = _jobs(n_seeds=4)
    out = tmp_path / "d.jsonl"
    summary = run_campaign(jobs[:10], cw.flaky_worker, out, scheduler=dask_client,
                           progress=False)
    assert (summary.n_run, summary.n_failed) == (10, sum(j["seed"] % 2 for j in jobs[:10]))
    summary = run_campaign(jobs, cw.flaky_worker, out, scheduler=dask_client, resume=True,
                           progress=False)
    assert (summary.n_skipped, summary.n_run) == (10, len(jobs) - 10)
    recs = _assert_once_each(out, jobs)
    assert all(r["failed"] == bool(r["params"]["seed"] % 2) for r in recs.values())
    meta = json.loads(summary.meta_path.read_text())
    assert meta["runs"][1]["scheduler"] == dask_client.scheduler.address
    addr = dask_client.scheduler.address
    out2 = tmp_path / "d2.jsonl"
    run_campaign(jobs[:3], cw.square_worker, out2, scheduler=addr, progress=False)
    _assert_once_each(out2, jobs[:3])


def test_progress_bar_on_stderr(tmp_path, capsys):
    """progress=True draws a tqdm bar on stderr and nothing on stdout."""
    run_campaign(_jobs(n_seeds=2), cw.square_worker, tmp_path / "p.jsonl", progress=True)
    captured = capsys.readouterr()
    assert "8/8" in captured.err
    assert captured.out == ""
