"""The campaign command: a resume into another problem's directory is refused with exit 2."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import pytest

from selftrig.cli import main

PROBLEM = Path(__file__).resolve().parents[2] / "examples" / "own_problem.toml"


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    rc = main(list(argv))
    out, err = capsys.readouterr()
    logging.getLogger("selftrig").handlers.clear()
    return rc, out, err


def test_resume_with_another_problem_file_exits_2(tmp_path, capsys):
    """--resume into a directory of a different problem file: exit 2, says what differs."""
    other = tmp_path / "other.toml"
    other.write_text(PROBLEM.read_text().replace("lower = [-0.02, -0.02]",
                                                 "lower = [-0.03, -0.02]"))
    out = tmp_path / "camp"
    common = ["--runs", "3", "--method", "algorithm1-exact", "--out", str(out), "-q"]
    assert _run(capsys, "campaign", str(PROBLEM), *common)[0] == 0
    records = (out / "runs.jsonl").read_bytes()
    rc, stdout, err = _run(capsys, "campaign", str(other), *common, "--resume")
    assert rc == 2
    assert stdout == ""  # no table of the other problem
    assert "cannot `--resume` into" in err
    assert "problem file content (sha256): stored" in err
    assert "another `--out` directory" in err
    assert "resume=True" not in err
    rc, _, err = _run(capsys, "campaign", str(PROBLEM), *common[:-1], "--method",
                      "algorithm1-paper-milp", "-q", "--resume")
    assert rc == 2
    assert "`--method`: stored" in err
    assert (out / "runs.jsonl").read_bytes() == records
    meta = json.loads((out / "runs.jsonl.meta.json").read_text())
    assert meta["manifest"]["methods"] == ["algorithm1-exact"]
    assert len(meta["manifest"]["problem_sha256"]) == 64
    rc, _, _ = _run(capsys, "campaign", str(PROBLEM), *common, "--resume")
    assert rc == 0
