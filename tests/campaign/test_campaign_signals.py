"""SIGINT/SIGTERM/SIGKILL at seeded random points of a CLI campaign, then --resume.

Each test interrupts a `selftrig campaign` subprocess once its records file holds a random
number of records (the seed is the test parameter): SIGINT goes to the whole process group,
as a Ctrl-C does, SIGTERM and SIGKILL to the main process only, as `kill PID` does. It checks
the exit code, the time from the signal to the exit and that no process of the campaign
survives, then resumes through the CLI and checks by job id that every job has exactly one
record and that nothing written before the interruption was lost or rewritten.
"""

from __future__ import annotations

import json
import logging
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from selftrig.cli import main

psutil = pytest.importorskip("psutil")

PROBLEM = str(Path(__file__).resolve().parents[2] / "examples" / "own_problem.toml")
METHOD = "algorithm1-exact"
RUNS = 150
# from the signal to the exit of the campaign process, on a loaded 2-core machine
EXIT_BUDGET_S = 5.0


def _cli(out: Path, *extra: str) -> list[str]:
    return ["campaign", PROBLEM, "--runs", str(RUNS), "--method", METHOD, "--out", str(out),
            "-q", *extra]


def _expected_ids() -> Counter[str]:
    return Counter(f"seed={s},x0=0,dist=uniform,method={METHOD}" for s in range(RUNS))


def _lines(path: Path) -> int:
    return path.read_bytes().count(b"\n") if path.exists() else 0


def _interrupt(out: Path, sig: int, seed: int, *extra: str) -> dict:
    """Start the CLI, wait for a seeded random number of records, send ``sig``."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(1, RUNS // 4))
    proc = subprocess.Popen([sys.executable, "-m", "selftrig.cli", *_cli(out, *extra)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    records = out / "runs.jsonl"
    try:
        deadline = time.monotonic() + 90
        while _lines(records) < k:
            if proc.poll() is not None:
                pytest.fail(f"campaign ended before {k} records: {proc.stderr.read().decode()}")
            if time.monotonic() > deadline:
                pytest.fail(f"fewer than {k} records after 90 s")
            time.sleep(0.005)
        time.sleep(float(rng.uniform(0.0, 0.05)))
        family = psutil.Process(proc.pid).children(recursive=True)
        n_at_signal = _lines(records)
        t0 = time.monotonic()
        if sig == signal.SIGINT:
            os.killpg(proc.pid, sig)  # a Ctrl-C reaches the whole process group
        else:
            os.kill(proc.pid, sig)  # the main process only, as `kill PID` would
        rc = proc.wait(timeout=60)
        seconds = time.monotonic() - t0
        err = proc.stderr.read().decode()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        proc.stderr.close()
    # workers of a SIGKILLed campaign notice the orphaning within 0.5 s and exit
    gone, alive = psutil.wait_procs(family, timeout=3)
    del gone
    return {"rc": rc, "seconds": seconds, "err": err, "alive": alive, "k": k,
            "n_at_signal": n_at_signal, "before": records.read_bytes()}


def _resume_and_check(out: Path, before: bytes, capsys: pytest.CaptureFixture[str]) -> int:
    """Resume in-process through the CLI; every job once, the earlier records unchanged."""
    rc = main(_cli(out, "--resume"))
    capsys.readouterr()
    logging.getLogger("selftrig").handlers.clear()
    assert rc == 0
    data = (out / "runs.jsonl").read_bytes()
    intact = before[: before.rfind(b"\n") + 1]  # a SIGKILL may leave a truncated last line
    assert data.startswith(intact), "records written before the interruption were changed"
    ids = Counter(json.loads(line)["job_id"] for line in data.splitlines())
    assert ids == _expected_ids(), (
        f"lost {sorted(_expected_ids() - ids)[:5]}, duplicated "
        f"{[i for i, n in ids.items() if n > 1][:5]}")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["resumed_skipped"] == intact.count(b"\n")
    return intact.count(b"\n")


def _assert_clean_stop(res: dict, sig: int) -> None:
    assert res["rc"] == 128 + sig, res["err"]
    assert res["seconds"] < EXIT_BUDGET_S, res
    assert not res["alive"], f"processes left: {res['alive']}"
    assert res["before"].endswith(b"\n"), "a record was cut short"
    assert res["before"].count(b"\n") >= res["n_at_signal"]
    name = signal.Signals(sig).name
    assert f"interrupted by {name}" in res["err"]
    assert "continue with `--resume`" in res["err"]


def test_sigint_local_processes_then_resume(tmp_path, capsys):
    """Ctrl-C of a 2-process campaign: exit 130 within seconds, nothing left, resume exact."""
    out = tmp_path / "c"
    res = _interrupt(out, signal.SIGINT, 1, "--workers", "2")
    _assert_clean_stop(res, signal.SIGINT)
    meta = json.loads((out / "runs.jsonl.meta.json").read_text())
    assert meta["runs"][0]["interrupted"]["signal"] == signal.SIGINT
    assert meta["runs"][0]["blas_threads_per_worker"] >= 1
    _resume_and_check(out, res["before"], capsys)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL],
                         ids=["SIGINT", "SIGTERM", "SIGKILL"])
@pytest.mark.parametrize("workers", ["1", "2"])
def test_signal_local_random_points_then_resume(tmp_path, capsys, seed, sig, workers):
    """Any of SIGINT/SIGTERM/SIGKILL at a random point, serial or 2 processes, then resume."""
    out = tmp_path / "c"
    res = _interrupt(out, sig, 100 + seed, "--workers", workers)
    if sig == signal.SIGKILL:
        assert res["rc"] == -signal.SIGKILL
        assert not res["alive"], f"orphaned workers: {res['alive']}"
    else:
        _assert_clean_stop(res, sig)
    _resume_and_check(out, res["before"], capsys)


def test_sigterm_dask_local_cluster_then_resume(tmp_path, capsys, dask_cluster):
    """SIGTERM of a campaign on a LocalCluster: exit 143 within seconds, resume exact."""
    out = tmp_path / "d"
    res = _interrupt(out, signal.SIGTERM, 7, "--scheduler", dask_cluster.scheduler_address)
    _assert_clean_stop(res, signal.SIGTERM)
    _resume_and_check(out, res["before"], capsys)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_signal_dask_random_points_then_resume(tmp_path, capsys, dask_cluster, seed, sig):
    """SIGINT or SIGKILL at a random point of a Dask campaign, then resume on the cluster."""
    out = tmp_path / "d"
    res = _interrupt(out, sig, 200 + seed, "--scheduler", dask_cluster.scheduler_address)
    if sig == signal.SIGKILL:
        assert res["rc"] == -signal.SIGKILL
    else:
        _assert_clean_stop(res, sig)
    _resume_and_check(out, res["before"], capsys)
