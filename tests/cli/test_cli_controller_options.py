"""The file's `[controller] max_hold` reaches every command that builds a controller."""

from __future__ import annotations

import json
from pathlib import Path

from cli_helpers import TINY_CLI, write_problem

from selftrig.cli import main


def test_max_hold_is_honoured_by_run_and_map(tmp_path: Path) -> None:
    """run's holds and map's M(x) never exceed [controller] max_hold."""
    text = TINY_CLI.replace("[simulation]", "[controller]\nmax_hold = 1\n\n[simulation]")
    problem = write_problem(tmp_path, text)
    assert main(["run", str(problem), "--out", str(tmp_path / "o"), "--no-report", "-q"]) == 0
    records = next((tmp_path / "o").rglob("runs.jsonl")).read_text().splitlines()
    holds = [h for line in records for h in json.loads(line)["holds"]]
    assert holds and max(holds) <= 1
    assert main(["map", str(problem), "--out", str(tmp_path / "m"), "--grid", "9", "-q"]) == 0
    smap = json.loads(next((tmp_path / "m").rglob("state_space_map.json")).read_text())
    values = [v for row in smap["hold"] for v in row if v is not None]
    assert values and max(values) <= 1
