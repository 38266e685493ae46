"""Issue #15 structure: error hierarchy and exit codes, the bench suite's location, progress."""

from __future__ import annotations

import io
import logging
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import TINY_CLI, write_problem
from test_cli_commands import assert_one_line_error, run_cli

import selftrig.experiments as experiments
from selftrig.cli import main
from selftrig.errors import InfeasibleProblemError, SelfTrigError, SolverError
from selftrig.experiments import progress
from selftrig.experiments.commands import SUITE_ENV, find_suite


class FakeTTY(io.StringIO):
    """A stderr that says it is a terminal (what the in-place status line needs)."""

    def isatty(self) -> bool:
        """Pretend to be a terminal."""
        return True


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Run every command in a temporary cwd so default output dirs land there."""
    monkeypatch.chdir(tmp_path)


# ---------------------------------------------------------------------------- errors
def test_infeasible_is_not_a_solver_error() -> None:
    """InfeasibleProblemError is a SelfTrigError and a ValueError, not a SolverError."""
    exc = InfeasibleProblemError("x outside X*_3", step=3, margin=-0.25, status="infeasible",
                                 backend="highs")
    assert isinstance(exc, SelfTrigError) and isinstance(exc, ValueError)
    assert not isinstance(exc, SolverError) and not isinstance(exc, RuntimeError)
    assert (exc.step, exc.margin, exc.status, exc.backend) == (3, -0.25, "infeasible", "highs")
    with pytest.raises(InfeasibleProblemError):  # `except SolverError` no longer catches it
        try:
            raise exc
        except SolverError:  # pragma: no cover - the old inheritance
            pytest.fail("InfeasibleProblemError was caught as a SolverError")


@pytest.mark.parametrize(("error", "code", "prefix"), [
    (InfeasibleProblemError("x0 is outside X*_0", step=0, margin=-1.0), 1,
     "selftrig: infeasible: x0 is outside X*_0"),
    (SolverError("the MILP hit its time limit", backend="highs"), 1,
     "selftrig: failed: SolverError"),
])
def test_exit_codes_of_infeasible_and_solver_errors(
        error: Exception, code: int, prefix: str, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    """An infeasible problem is 'infeasible' (exit 1); a solver failure is 'failed' (exit 1)."""
    def boom(*_a: object, **_k: object) -> int:
        raise error

    monkeypatch.setattr(experiments, "check_problem", boom)
    got, _, err = run_cli(capsys, "check", "example1")
    assert got == code
    assert_one_line_error(err, prefix)


# ---------------------------------------------------------------------------- bench suite
def test_find_suite_finds_the_checkout() -> None:
    """From the editable install the suite is the repository's benchmarks/ directory."""
    where = find_suite()
    assert (where / "bench_suite" / "__init__.py").is_file()
    assert where == Path(__file__).resolve().parents[2] / "benchmarks"
    assert find_suite(where / "bench_suite") == where  # the package directory also works


def test_bench_without_the_suite_is_one_line_and_exit_2(
        capsys: pytest.CaptureFixture[str], tmp_path: Path,
        monkeypatch: pytest.MonkeyPatch) -> None:
    """--suite or $SELFTRIG_BENCH_DIR without the suite: one line saying where to get it."""
    code, _, err = run_cli(capsys, "bench", "--quick", "--suite", str(tmp_path / "nowhere"))
    assert code == 2
    line = assert_one_line_error(err, "selftrig: error: benchmark suite not found")
    assert "--suite" in line and "benchmarks/" in line
    monkeypatch.setenv(SUITE_ENV, str(tmp_path))
    code, _, err = run_cli(capsys, "bench", "--quick")
    assert code == 2 and SUITE_ENV in assert_one_line_error(err, "selftrig: error:")
    assert not (tmp_path / "bench-out").exists()


def test_bench_uses_the_suite_it_is_given(capsys: pytest.CaptureFixture[str],
                                          monkeypatch: pytest.MonkeyPatch,
                                          tmp_path: Path) -> None:
    """`selftrig bench --suite PATH` imports that suite and prints its summary table."""
    import importlib

    suite = importlib.import_module("bench_suite") if "bench_suite" in sys.modules else None
    if suite is None:
        suite = experiments.commands.load_suite()
    calls: list[dict[str, object]] = []

    def fake_run_suite(**kw: object) -> Path:
        calls.append(kw)
        out = Path(str(kw["out"]))
        out.mkdir(parents=True, exist_ok=True)
        path = out / "bench.json"
        path.write_text('{"targets": [], "seconds": 1.0, "load": {}}')
        return path

    monkeypatch.setattr(suite, "run_suite", fake_run_suite)
    code, out, err = run_cli(capsys, "bench", "--quick", "--out", str(tmp_path / "b"),
                             "--suite", str(find_suite()))
    assert code == 0, err
    assert calls == [{"quick": True, "out": tmp_path / "b"}]
    assert "suite 1 s" in out and f"benchmarks: {tmp_path / 'b' / 'bench.json'}" in out


# ---------------------------------------------------------------------------- progress
def _step_record(k: int, facets: int) -> logging.LogRecord:
    return logging.LogRecord("selftrig.reachability.tube", logging.INFO, __file__, 1,
                             "X*_%d: %d facets, %.3f s, %s%s", (k, facets, 0.01, "exact", ""),
                             None)


def test_status_line_on_a_terminal_is_updated_in_place(monkeypatch: pytest.MonkeyPatch) -> None:
    """On a TTY the tube's step records become one line redrawn with \\r, then erased."""
    from selftrig.experiments.common import TUBE_LOGGER, _tube_step

    fake = FakeTTY()
    monkeypatch.setattr(sys, "stderr", fake)
    lines = io.StringIO()
    handler = progress.StatusAwareHandler(fake)
    plain = logging.StreamHandler(lines)
    tube = logging.getLogger(TUBE_LOGGER)
    tube.addHandler(handler)
    tube.addHandler(plain)
    tube.setLevel(logging.INFO)
    try:
        with progress.status_lines(TUBE_LOGGER, match=lambda r: _tube_step(3, r),
                                   desc="target tube"):
            for k, facets in ((2, 4), (1, 6), (0, 8)):
                tube.handle(_step_record(k, facets))
            tube.warning("a warning while the status line is shown")
    finally:
        tube.removeHandler(handler)
        tube.removeHandler(plain)
        tube.setLevel(logging.NOTSET)
    text = fake.getvalue()
    frames = [f for f in text.split("\r") if f.startswith("target tube")]
    assert [f.split(",")[0] for f in frames[:3]] == [
        "target tube: 1/3 steps", "target tube: 2/3 steps", "target tube: 3/3 steps"]
    assert re.search(r"X\*_0: 8 facets, [\d.e-]+ s/step", text)
    assert "a warning while the status line is shown\n" in text  # its own line
    assert text.endswith("\r\x1b[K")  # erased at the end: the terminal is clean
    assert "X*_" not in lines.getvalue()  # the step records are not printed as lines
    assert "a warning" in lines.getvalue()


def test_check_draws_a_status_line_on_a_terminal(monkeypatch: pytest.MonkeyPatch,
                                                 tmp_path: Path) -> None:
    """`selftrig check` on a TTY: an in-place tube status line, no per-step log lines."""
    fake = FakeTTY()
    monkeypatch.setattr(sys, "stderr", fake)
    monkeypatch.setattr(sys, "stdout", io.StringIO())
    path = write_problem(tmp_path)
    assert main(["check", str(path)]) == 0
    err = fake.getvalue()
    assert "\rtarget tube: 4/4 steps" in err
    assert not re.search(r"^tube: X\*_", err, re.M)


def test_paper_milp_set_up_reports_every_step_pair() -> None:
    """ensure_paper calls progress once per step pair; the rows do not depend on it."""
    from selftrig.control.precompute import TriggerTables
    from selftrig.scenarios import build_problem, load

    def fresh() -> TriggerTables:
        # a new problem and tube each time: the sets cache what they learn (vertices, LP
        # bases), and a cached route may round the last bit differently
        built = build_problem(load(str(write_problem(Path.cwd()))))
        return TriggerTables(built.problem, built.target_tube().sets)

    calls: list[tuple[int, int]] = []
    with_cb = fresh()
    with_cb.ensure_paper(progress=lambda done, total: calls.append((done, total)))
    plain = fresh()
    plain.ensure_paper()
    total = sum(t.horizon for t in {id(t): t for t in with_cb.tables}.values())
    assert calls == [(i, total) for i in range(1, total + 1)]
    for a, b in zip(with_cb.tables, plain.tables, strict=True):
        np.testing.assert_array_equal(a.b_paper, b.b_paper)


def test_paper_milp_set_up_lines_off_a_terminal(capsys: pytest.CaptureFixture[str],
                                                monkeypatch: pytest.MonkeyPatch,
                                                tmp_path: Path) -> None:
    """Off a TTY a long paper-milp set-up logs plain 'k/T step pairs' lines, no \\r."""
    from selftrig.experiments import common

    monkeypatch.setattr(common, "SETUP_EVERY", 0.0)  # as if every pair took the interval
    path = write_problem(tmp_path, TINY_CLI.replace("runs = 3", "runs = 1"))
    code, _, err = run_cli(capsys, "run", str(path), "--out", "p", "--no-report")
    assert code == 0, err
    assert "\r" not in err
    pairs = re.findall(r"^algorithm1-paper-milp set-up: (\d+)/(\d+) step pairs?, "
                       r"k=\d+, j=\d+ \(\d+ s\)$", err, re.M)
    assert pairs, err
    total = int(pairs[0][1])
    assert [int(d) for d, _ in pairs] == list(range(1, total + 1))


def test_no_progress_silences_the_set_up_lines() -> None:
    """--no-progress: the set-up's step-pair records are not shown (logger at WARNING)."""
    from selftrig.cli import PRECOMPUTE_LOGGER, _configure_logging, build_parser

    _configure_logging(build_parser().parse_args(["run", "example1", "--no-progress"]))
    try:
        assert not logging.getLogger(PRECOMPUTE_LOGGER).isEnabledFor(logging.INFO)
        with progress.status_lines(PRECOMPUTE_LOGGER, match=lambda r: (1, 1, ""),
                                   desc="set-up"):
            assert not logging.getLogger(PRECOMPUTE_LOGGER).filters  # nothing installed
    finally:
        _configure_logging(build_parser().parse_args(["run", "example1"]))
    assert logging.getLogger(PRECOMPUTE_LOGGER).isEnabledFor(logging.INFO)
