"""The `selftrig` command: every subcommand, exit codes 0/1/2 and one-line error messages."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from cli_helpers import TINY_CLI, write_problem

from selftrig import __version__
from selftrig.cli import main

TUTORIAL = Path(__file__).resolve().parents[2] / "examples" / "own_problem.toml"


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    """Call ``main`` and return (exit code, stdout, stderr); argparse exits become codes."""
    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(err: str, prefix: str) -> str:
    """The error output is exactly one line with ``prefix`` and no traceback."""
    lines = [line for line in err.splitlines() if line.startswith("selftrig:")]
    assert len(lines) == 1, err
    assert lines[0].startswith(prefix), err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Run every command in a temporary cwd so default output dirs land there."""
    monkeypatch.chdir(tmp_path)


def test_help_mentions_examples(capsys: pytest.CaptureFixture[str]) -> None:
    """`--help` exits 0 and lists example invocations of every command."""
    code, out, _ = run_cli(capsys, "--help")
    assert code == 0
    assert "examples:" in out
    for cmd in ("reproduce", "check", "run", "campaign", "map", "bench", "list"):
        assert cmd in out
    assert "selftrig check my_problem.toml" in out


def test_subcommand_help(capsys: pytest.CaptureFixture[str]) -> None:
    """Each subcommand has its own help with its flags."""
    code, out, _ = run_cli(capsys, "campaign", "--help")
    assert code == 0
    for flag in ("--runs", "--workers", "--scheduler", "--resume", "--quiet", "--verbose"):
        assert flag in out


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    """`--version` prints the package version."""
    code, out, _ = run_cli(capsys, "--version")
    assert code == 0 and out.strip() == f"selftrig {__version__}"


def test_no_command_is_bad_input(capsys: pytest.CaptureFixture[str]) -> None:
    """No subcommand prints the usage and exits 2."""
    code, _, err = run_cli(capsys)
    assert code == 2 and "usage: selftrig" in err


def test_list(capsys: pytest.CaptureFixture[str]) -> None:
    """`list` prints each shipped scenario with its description."""
    code, out, _ = run_cli(capsys, "list")
    assert code == 0
    assert re.search(r"^example1: Double integrator", out, re.M)
    assert re.search(r"^example2: Time-varying linear system", out, re.M)


def test_check_example2(capsys: pytest.CaptureFixture[str]) -> None:
    """`check example2` exits 0 and prints the horizon, the facets per step and x0."""
    code, out, _ = run_cli(capsys, "check", "example2", "--quiet")
    assert code == 0
    assert "example2: valid problem file; horizon N = 10" in out
    facets = re.findall(r"X\*_(\d+)=(\d+)", out)
    assert [int(k) for k, _ in facets] == list(range(11))
    assert all(int(f) >= 3 for _, f in facets)  # compact 2-D sets have >= 3 facets
    assert "is in X*_0" in out


def test_check_json(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """`check --json` prints a machine-readable report with a positive x0 margin."""
    code, out, _ = run_cli(capsys, "check", str(write_problem(tmp_path)), "--json", "-q")
    assert code == 0
    report = json.loads(out)
    assert report["valid"] and report["feasible"] and report["horizon"] == 4
    assert len(report["tube_steps"]) == 5 and report["x0_margin"] > 0


@pytest.mark.parametrize(("old", "new", "message"), [
    pytest.param("state =", "stat =", "unknown key `sets.stat` (did you mean `state`?)",
                 id="unknown-key"),
    pytest.param("B = [[0.125], [0.5]]", "B = [[0.125], [0.5], [1.0]]",
                 "`system.B` must have shape (2, any); got (3, 1)", id="shape"),
    pytest.param("x0 = [1.5, 0.0]", 'x0 = [1.5, "a"]',
                 "`initial.x0` must contain only numbers; found 'a'", id="non-numeric"),
    pytest.param("input = { box = { lower = [-1.0], upper = [1.0] } }",
                 "input = { hrep = { A = [[1.0]], b = [1.0] } }",
                 "`sets.input.hrep` is unbounded; every set of the problem must be compact",
                 id="unbounded"),
    pytest.param("horizon = 4", "horizon = -1", "`problem.horizon` must be an integer >= 1",
                 id="horizon"),
])
def test_check_bad_file_exits_2_with_one_line(capsys: pytest.CaptureFixture[str],
                                              tmp_path: Path, old: str, new: str,
                                              message: str) -> None:
    """A malformed problem file: exit 2, one `selftrig: error:` line naming the key."""
    path = write_problem(tmp_path, TINY_CLI.replace(old, new))
    code, out, err = run_cli(capsys, "check", str(path))
    assert code == 2
    line = assert_one_line_error(err, "selftrig: error: ")
    assert message in line
    assert out == ""


def test_check_missing_file(capsys: pytest.CaptureFixture[str]) -> None:
    """A path that does not exist is bad input (exit 2)."""
    code, _, err = run_cli(capsys, "check", "no_such_problem.toml")
    assert code == 2
    assert "problem file not found: no_such_problem.toml" in assert_one_line_error(
        err, "selftrig: error: ")


def test_check_unknown_variant(capsys: pytest.CaptureFixture[str]) -> None:
    """An unknown --variant is bad input naming the available variants."""
    code, _, err = run_cli(capsys, "check", "example2", "--variant", "nope")
    assert code == 2
    assert "unknown variant 'nope'; available: as-printed" in assert_one_line_error(
        err, "selftrig: error: ")


def test_check_x0_outside_tube_exits_1(capsys: pytest.CaptureFixture[str],
                                       tmp_path: Path) -> None:
    """A valid file whose x0 is outside X*_0 is a failed run (exit 1) with the violation."""
    path = write_problem(tmp_path, TINY_CLI.replace("x0 = [1.5, 0.0]", "x0 = [4.9, 1.9]"))
    code, out, _ = run_cli(capsys, "check", str(path), "-q")
    assert code == 1
    assert re.search(r"valid problem file; NOT feasible: x0 = \[4\.9 1\.9\] is outside X\*_0"
                     r".*largest constraint violation [0-9.]+", out)


def test_reproduce_example2_as_printed(capsys: pytest.CaptureFixture[str]) -> None:
    """The printed Example 2 data: exit 1, one line naming X*_10 and W_9."""
    code, _, err = run_cli(capsys, "reproduce", "example2", "--as-printed", "-q")
    assert code == 1
    line = assert_one_line_error(err, "selftrig: infeasible: ")
    assert "X*_10" in line and "W_9" in line and "empty" in line


def test_as_printed_only_for_example2(capsys: pytest.CaptureFixture[str]) -> None:
    """`--as-printed` with another target is bad input."""
    code, _, err = run_cli(capsys, "reproduce", "example1", "--as-printed")
    assert code == 2
    assert "--as-printed applies to example2 only" in assert_one_line_error(
        err, "selftrig: error: ")


RESULT_KEYS = {"scenario", "description", "notes", "horizon", "runs", "seed", "disturbance",
               "offline", "methods"}
METHOD_KEYS = {"runs", "failures", "violations", "mean_inter_sampling_time", "mean_samplings",
               "mean_cost", "solve_time_median_s", "solve_time_p95_s"}


def test_run_writes_results(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """`run --runs 3` exits 0 and writes results.json and one record per run and method."""
    path = write_problem(tmp_path)
    code, out, err = run_cli(capsys, "run", str(path), "--runs", "3", "--seed", "7",
                             "--out", str(tmp_path / "res"), "--no-progress")
    assert code == 0, err
    res = json.loads((tmp_path / "res" / "tiny-cli" / "results.json").read_text())
    assert set(res) >= RESULT_KEYS
    assert res["runs"] == 3 and res["seed"] == 7 and res["horizon"] == 4
    assert set(res["methods"]) == {"algorithm1-exact", "algorithm1-paper-milp"}
    for m in res["methods"].values():
        assert set(m) >= METHOD_KEYS
        assert m["runs"] == 3 and m["violations"] == 0 and m["failures"] == 0
        assert 1.0 <= m["mean_inter_sampling_time"] <= 4.0
    lines = (tmp_path / "res" / "tiny-cli" / "runs.jsonl").read_text().splitlines()
    assert len(lines) == 6
    assert "algorithm1-paper-milp" in out and "results:" in out


def test_quiet_and_verbose(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """`--quiet` drops the info log, `--verbose` keeps it; they are mutually exclusive."""
    path = write_problem(tmp_path)
    code, _, err_q = run_cli(capsys, "check", str(path), "--quiet")
    assert code == 0 and "offline:" not in err_q
    code, _, err_v = run_cli(capsys, "check", str(path), "--verbose")
    assert code == 0 and "offline: target tube" in err_v
    code, _, err = run_cli(capsys, "check", str(path), "--quiet", "--verbose")
    assert code == 2 and "not allowed with argument" in err


def test_campaign_and_resume(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """`campaign --runs 2 --workers 1` then `--resume`: no job runs twice, no duplicate."""
    path = write_problem(tmp_path)
    out_dir = tmp_path / "camp"
    args = ("campaign", str(path), "--runs", "2", "--workers", "1", "--out", str(out_dir),
            "--no-progress", "-q")
    code, out, err = run_cli(capsys, *args)
    assert code == 0, err
    records = [json.loads(x) for x in (out_dir / "runs.jsonl").read_text().splitlines()]
    assert len(records) == 4  # 2 seeds x 2 methods
    assert "algorithm1-exact" in out
    code, _, err = run_cli(capsys, *args)  # same directory without --resume: refused
    assert code == 2
    line = assert_one_line_error(err, "selftrig: error: ")
    assert "pass --resume" in line and "resume=True" not in line  # CLI words, not Python
    code, _, err = run_cli(capsys, *args, "--resume")
    assert code == 0, err
    again = [json.loads(x) for x in (out_dir / "runs.jsonl").read_text().splitlines()]
    ids = [r["job_id"] for r in again]
    assert len(ids) == len(set(ids)) == 4
    summary = json.loads((out_dir / "summary.json").read_text())
    assert summary["resumed_skipped"] == 4
    assert all(m["runs"] == 2 and m["violations"] == 0 for m in summary["methods"].values())


def test_campaign_bad_method(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """An unknown --method is bad input with the allowed forms."""
    code, _, err = run_cli(capsys, "campaign", str(write_problem(tmp_path)), "--runs", "1",
                           "--method", "algorithm2", "--out", str(tmp_path / "c"))
    assert code == 2
    assert "unknown method 'algorithm2'" in assert_one_line_error(err, "selftrig: error: ")


def test_map_writes_figure(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """`map --grid 5` writes the heat map (PNG, SVG) and its data."""
    path = write_problem(tmp_path, TUTORIAL.read_text())
    code, out, err = run_cli(capsys, "map", str(path), "--grid", "5", "--out",
                             str(tmp_path / "m"), "-q")
    assert code == 0, err
    d = tmp_path / "m" / "own-problem"
    assert (d / "state_space_map.png").stat().st_size > 0
    assert (d / "state_space_map.svg").is_file()
    data = json.loads((d / "state_space_map.json").read_text())
    holds = [h for row in data["hold"] for h in row if h is not None]  # None: outside X*_0
    assert holds and all(1 <= h <= 8 for h in holds)
    assert "M(x) over" in out


def test_map_grid_through_a_vertex_of_the_tube(capsys: pytest.CaptureFixture[str],
                                               tmp_path: Path) -> None:
    """The 5x5 grid of the tiny problem hits two vertices of X*_0; the map still succeeds."""
    code, _, err = run_cli(capsys, "map", str(write_problem(tmp_path)), "--grid", "5",
                           "--out", str(tmp_path / "m"), "-q")
    assert code == 0, err
    data = json.loads((tmp_path / "m" / "tiny-cli" / "state_space_map.json").read_text())
    holds = [h for row in data["hold"] for h in row if h is not None]
    assert len(holds) >= 7 and all(1 <= h <= 4 for h in holds)


@pytest.mark.parametrize("argv", [
    pytest.param(("check", "example2", "--frobnicate"), id="unknown-flag"),
    pytest.param(("frobnicate",), id="unknown-command"),
    pytest.param(("run", "example2", "--runs", "-3"), id="negative-runs"),
    pytest.param(("run", "example2", "--runs", "0"), id="zero-runs"),
    pytest.param(("run", "example2", "--runs", "three"), id="non-integer-runs"),
    pytest.param(("map", "example2", "--grid", "0"), id="zero-grid"),
    pytest.param(("campaign", "example2", "--runs", "1", "--workers", "-1"), id="neg-workers"),
    pytest.param(("campaign", "example2"), id="campaign-without-runs"),
    pytest.param(("campaign", "example2", "--runs", "1", "--workers", "2", "--scheduler",
                  "tcp://x:1"), id="workers-and-scheduler"),
    pytest.param(("reproduce", "example9"), id="bad-target"),
])
def test_bad_flags_exit_2(capsys: pytest.CaptureFixture[str], argv: tuple[str, ...]) -> None:
    """Unknown or out-of-range flags exit 2 with a message on stderr and no traceback."""
    code, _, err = run_cli(capsys, *argv)
    assert code == 2
    assert "error" in err and "Traceback" not in err


def test_negative_runs_message(capsys: pytest.CaptureFixture[str]) -> None:
    """The range check of --runs names the flag and the value."""
    code, _, err = run_cli(capsys, "run", "example2", "--runs", "-3")
    assert code == 2
    assert assert_one_line_error(err, "selftrig: error: ") == (
        "selftrig: error: --runs must be >= 1; got -3")


def test_console_script_subprocess(tmp_path: Path) -> None:
    """The installed `selftrig` console script reports bad input with exit code 2."""
    exe = Path(sys.executable).with_name("selftrig")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "selftrig.cli"]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    bad = subprocess.run([*cmd, "check", str(write_problem(tmp_path, "name = 1\n"))],
                         capture_output=True, text=True, cwd=tmp_path, env=env, timeout=120,
                         check=False)
    assert bad.returncode == 2
    assert bad.stderr == f"selftrig: error: {tmp_path / 'tiny.toml'}: `name` must be a string; " \
                         "got 1\n"
