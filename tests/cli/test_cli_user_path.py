"""The user's path through the CLI (issue #15): same inputs as Python, check, messages, progress."""

from __future__ import annotations

import json
import logging
import re
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import TINY_CLI, write_problem
from test_cli_commands import assert_one_line_error, run_cli

from problem_texts import CHAIN3, tiny_problem
from selftrig import SelfTriggeredController
from selftrig.cli import _Readable
from selftrig.errors import SolverError
from selftrig.scenarios import load

TIME_VARYING = """\
name = "tv"

[[system.segments]]
steps = [0, 2]
A = [[1.0, 0.5], [0.0, 1.0]]
B = [[0.125], [0.5]]

[[system.segments]]
steps = [3, 4]
A = [[1.0, 0.4], [0.0, 1.0]]
B = [[0.08], [0.4]]

[sets]
state = { box = { lower = [-5.0, -2.0], upper = [5.0, 2.0] } }
input = { box = { lower = [-1.0], upper = [1.0] } }
disturbance = { box = { lower = [-0.02, -0.02], upper = [0.02, 0.02] } }
terminal = { box = { lower = [-1.0, -1.0], upper = [1.0, 1.0] } }

[initial]
x0 = [1.5, 0.0]

[cost]
Q = [[1.0, 0.0], [0.0, 1.0]]
R = [[0.1]]

[comparison]
methods = ["algorithm1-exact", "rstmpc"]
"""


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Run every command in a temporary cwd so default output dirs land there."""
    monkeypatch.chdir(tmp_path)


def test_python_path_and_cli_run_decide_the_same_first_input(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """SelfTriggeredController(load(file)) gives the first input that `selftrig run` applied."""
    text = tiny_problem("same-input", 5, '[controller]\nsolver = "exact"\n'
                        'input_rule = "least-cost"\n[simulation]\nruns = 1\nseed = 0\n'
                        'stop = "horizon"\n').replace("R = [[0.1]]", "R = [[5.0]]")
    path = write_problem(tmp_path, text)
    code, _, err = run_cli(capsys, "run", str(path), "--out", "o", "--no-report", "-q")
    assert code == 0, err
    record = json.loads((tmp_path / "o" / "same-input" / "runs.jsonl").read_text()
                        .splitlines()[0])
    assert record["method"] == "algorithm1-exact/least-cost"
    u_cli = np.asarray(record["inputs"][0])
    sc = load(str(path))
    u_py = SelfTriggeredController(sc).decide(0, sc.problem.x0).u
    np.testing.assert_allclose(u_py, u_cli, rtol=0, atol=1e-12)
    # the old README path (identity weights) decides differently: the test can fail
    u_old = SelfTriggeredController(sc.problem, solver="exact", Q=np.eye(2),
                                    R=np.eye(1)).decide(0, sc.problem.x0).u
    assert not np.allclose(u_old, u_cli)


def test_check_rejects_a_method_that_cannot_apply(capsys: pytest.CaptureFixture[str],
                                                  tmp_path: Path) -> None:
    """rstmpc on a time-varying file: check exits 2 naming comparison.methods (was: ok)."""
    path = write_problem(tmp_path, TIME_VARYING)
    code, out, err = run_cli(capsys, "check", str(path), "-q")
    assert code == 2, out
    line = assert_one_line_error(err, "selftrig: error: ")
    assert "`comparison.methods`" in line and "'rstmpc'" in line and "time-varying" in line
    code, _, err = run_cli(capsys, "run", str(path), "-q", "--runs", "1")
    assert code == 2  # run says the same, not "internal error"
    assert "internal error" not in err


NOT_IN_X = """\
name = "not-in-x"

[problem]
horizon = 4

[system]
A = [[1.0, 0.2], [0.0, 0.9]]
B = [[0.02], [0.2]]

[sets]
input = { box = { lower = [-1.0], upper = [1.0] } }
disturbance = { box = { lower = [-0.01, -0.01], upper = [0.01, 0.01] } }
terminal = { box = { lower = [-0.5, -0.5], upper = [0.5, 0.5] } }

[sets.state.hrep]
A = [[1, 0], [-1, 0], [0, 1], [0, -1], [1, -1], [-1, 1]]
b = [2.0, 2.0, 2.0, 2.0, 0.6, 0.6]

[initial]
x0 = [0.3, 0.1]

[cost]
Q = [[1.0, 0.0], [0.0, 1.0]]
R = [[0.1]]

[simulation]
runs = 2
seed = 0

[comparison]
methods = ["algorithm1-exact", "periodic"]
"""


def test_check_sets_up_the_baselines(capsys: pytest.CaptureFixture[str],
                                     tmp_path: Path) -> None:
    """A terminal box that is not RPI and not inside X (the coupling row x1 - x2 <= 0.6):
    Algorithm 1 runs, the periodic MPC cannot be set up. check exits 2 naming the method
    and `sets.terminal` (it said "all apply", and run failed after Algorithm 1's runs);
    run fails before any run; with `max_rpi` both commands pass."""
    path = write_problem(tmp_path, NOT_IN_X)
    code, out, err = run_cli(capsys, "check", str(path), "-q")
    assert code == 2, out
    line = assert_one_line_error(err, "selftrig: error: ")
    assert "'periodic'" in line and "`terminal` fails" in line and "`sets.terminal" in line
    code, _, err = run_cli(capsys, "run", str(path), "-q", "--out", "o", "--no-report")
    assert code == 2 and "'periodic'" in err
    assert not (tmp_path / "o" / "not-in-x" / "runs.jsonl").exists()  # no run started
    fixed = NOT_IN_X.replace(
        'terminal = { box = { lower = [-0.5, -0.5], upper = [0.5, 0.5] } }',
        "terminal = { max_rpi = {} }")
    path = write_problem(tmp_path, fixed)
    code, out, err = run_cli(capsys, "check", str(path))
    assert code == 0, err
    assert "the MPC baselines were set up" in out
    code, _, err = run_cli(capsys, "run", str(path), "-q", "--out", "o", "--no-report")
    assert code == 0, err


def test_check_needs_an_initial_state(capsys: pytest.CaptureFixture[str],
                                      tmp_path: Path) -> None:
    """A file without x0: check exits 2 naming `initial.x0`."""
    path = write_problem(tmp_path, TINY_CLI.replace("[initial]\nx0 = [1.5, 0.0]\n", ""))
    code, _, err = run_cli(capsys, "check", str(path), "-q")
    assert code == 2
    assert "`initial.x0`" in assert_one_line_error(err, "selftrig: error: ")


def test_map_of_a_3d_system_needs_a_plane(capsys: pytest.CaptureFixture[str],
                                          tmp_path: Path) -> None:
    """map of n_x = 3 without --plane: exit 2 naming --plane; with it, a slice map."""
    path = write_problem(tmp_path, CHAIN3)
    code, _, err = run_cli(capsys, "map", str(path), "-q")
    assert code == 2
    assert "--plane" in assert_one_line_error(err, "selftrig: error: ")
    code, out, err = run_cli(capsys, "map", str(path), "--plane", "1,2", "--grid", "9",
                             "--out", "m", "-q")
    assert code == 0, err
    data = json.loads((tmp_path / "m" / "chain3" / "state_space_map.json").read_text())
    assert data["plane"] == [1, 2] and data["slice_at"] == [0.5, 0.1, 0.0]
    assert "slice of X*_0 at x3 = 0" in out
    code, _, err = run_cli(capsys, "map", str(path), "--plane", "1,4", "-q")
    assert code == 2 and "--plane 1,4" in err
    code, _, err = run_cli(capsys, "map", str(path), "--plane", "1,2", "--at", "0,0", "-q")
    assert code == 2 and "--at needs 3" in err


def test_run_writes_report_for_three_states(capsys: pytest.CaptureFixture[str],
                                            tmp_path: Path) -> None:
    """run FILE --out DIR writes DIR/report.html with every figure for n_x = 3."""
    path = write_problem(tmp_path, CHAIN3)
    code, out, err = run_cli(capsys, "run", str(path), "--out", "r", "--plane", "1,3", "-q")
    assert code == 0, err
    html = (tmp_path / "r" / "report.html").read_text()
    assert html.count("<img") >= 5  # time series, holds, tube, projection, slice map
    for text in ("Histogram of the holds", "Projections of X*_k onto (x1, x3)",
                 "x2 = 0.1", "Target tube: facets and seconds per step"):
        assert text in html, text
    assert "report: r/report.html" in out


def test_tube_flags(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """--tube-method/--budget-facets reach compute_tube; bad values exit 2 naming the flag."""
    path = write_problem(tmp_path)
    code, out, err = run_cli(capsys, "check", str(path), "--json", "--tube-method", "exact",
                             "--budget-facets", "5000", "-q")
    assert code == 0, err
    report = json.loads(out)
    assert report["tube_options"] == {"method": "exact", "budget_facets": 5000}
    assert report["tube_method"] == "exact"
    assert report["inner_from"] is None and report["switch_reason"] == ""
    code, out, err = run_cli(capsys, "check", str(path), "--json", "--tube-method", "inner",
                             "-q")
    assert code == 0, err
    report = json.loads(out)
    assert report["inner_from"] == len(report["tube_steps"]) - 1  # every step, from X*_N
    assert "inner" in report["switch_reason"]
    code, _, err = run_cli(capsys, "check", str(path), "--complexity", "0")
    assert code == 2 and "--complexity" in err
    code, _, err = run_cli(capsys, "run", str(path), "--budget-seconds", "-3")
    assert code == 2 and "--budget-seconds" in err
    bad = write_problem(tmp_path, TINY_CLI + "\n[tube]\nmethod = \"fast\"\n", "bad.toml")
    code, _, err = run_cli(capsys, "check", str(bad))
    assert code == 2 and "`tube.method` must be one of" in err


def test_check_explains_the_margin(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """The x0 margin says what it measures and in which units."""
    path = write_problem(tmp_path)
    code, out, _ = run_cli(capsys, "check", str(path), "-q")
    assert code == 0
    assert "distance to the nearest facet of X*_0" in out and "in state units" in out
    code, out, _ = run_cli(capsys, "check", str(path), "--json", "-q")
    assert "unit-norm rows" in json.loads(out)["x0_margin_meaning"]


def test_progress_is_plain_lines_off_a_terminal(capsys: pytest.CaptureFixture[str],
                                                tmp_path: Path) -> None:
    """Off a terminal: per-step tube lines, plural-correct counts, no carriage returns."""
    path = write_problem(tmp_path, TINY_CLI.replace("runs = 3", "runs = 1"))
    code, _, err = run_cli(capsys, "run", str(path), "--out", "p", "--no-report")
    assert code == 0, err
    assert "\r" not in err
    assert re.search(r"^tube: X\*_\d+: \d+ facets", err, re.M)  # the first is never throttled
    assert "1 run in" in err and "1 runs" not in err


def test_debug_shows_the_traceback_of_a_failure(capsys: pytest.CaptureFixture[str],
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    """A 'failed' error is one line; --debug adds its traceback."""
    import selftrig.experiments as experiments

    def boom(*_a: object, **_k: object) -> int:
        raise SolverError("the MILP hit its time limit", status="LIMIT", backend="highs")

    monkeypatch.setattr(experiments, "check_problem", boom)
    code, _, err = run_cli(capsys, "check", "example1")
    assert code == 1 and "Traceback" not in err and "--debug" in err
    code, _, err = run_cli(capsys, "check", "example1", "--debug")
    assert code == 1 and "Traceback" in err and "boom" in err


def test_verbose_debug_lines_are_one_readable_line() -> None:
    """-v: a multi-line debug message (a qhull dump) is shown as its first line only."""
    record = logging.LogRecord("selftrig.sets._projection", logging.DEBUG, __file__, 1,
                               "adjacency projection declined: %s", ("QH6154 Qhull precision "
                               "error: initial simplex is flat\n\nWhile executing: | qhull "
                               "i Qt\nOptions selected for Qhull 2019.1.r" + "x" * 500,), None)
    line = _Readable(full=False).format(record)
    assert "\n" not in line and len(line) < 240
    assert line.startswith("debug [sets._projection]: adjacency projection declined: QH6154")
    assert "\n" in _Readable(full=True).format(record)  # --debug keeps everything


def test_check_every_initial_state(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """check tests every row of `initial.states` (campaign starts from each of them)."""
    text = TINY_CLI.replace("x0 = [1.5, 0.0]", "states = [[1.5, 0.0], [4.9, 1.9]]")
    code, out, _ = run_cli(capsys, "check", str(write_problem(tmp_path, text)), "-q")
    assert code == 1
    assert "initial.states[1] = [4.9 1.9] is outside X*_0" in out


def test_campaign_with_tube_flags_writes_the_problem_it_ran(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """campaign --tube-method: the workers read OUT/problem.toml with the flags' [tube]."""
    import tomllib

    path = write_problem(tmp_path)
    code, _, err = run_cli(capsys, "campaign", str(path), "--runs", "1", "--out", "c",
                           "--tube-method", "exact", "--budget-facets", "999",
                           "--no-progress", "-q")
    assert code == 0, err
    derived = tomllib.loads((tmp_path / "c" / "problem.toml").read_text())
    assert derived["tube"] == {"method": "exact", "budget_facets": 999}
    code, _, err = run_cli(capsys, "campaign", str(write_problem(tmp_path, TIME_VARYING,
                                                                  "tv.toml")),
                           "--runs", "1", "--out", "c2", "-q")
    assert code == 2 and "'rstmpc'" in err
