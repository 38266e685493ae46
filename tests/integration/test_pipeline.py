"""The reproduction pipeline end to end on a handful of runs (Examples 1 and 2)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from selftrig.errors import EmptySetError
from selftrig.experiments import paper
from selftrig.experiments.comparison import run_comparison
from selftrig.scenarios import load

REQUIRED_METHOD_KEYS = {"mean_inter_sampling_time", "mean_samplings", "mean_cost",
                        "solve_time_median_s", "solve_time_p95_s", "violations", "failures"}


def test_example1_comparison_on_a_few_runs(tmp_path: Path) -> None:
    """Every method of Example 1 runs on common disturbances with zero violations."""
    res = run_comparison(load("example1"), out=tmp_path, runs=4, seed=3)
    data = json.loads((tmp_path / "example1" / "results.json").read_text())
    assert {"scenario", "horizon", "runs", "seed", "methods"} <= set(data)
    assert data["runs"] == 4 and data["seed"] == 3
    assert set(data["methods"]) == {"algorithm1-exact", "algorithm1-paper-milp", "rstmpc",
                                    "periodic"}
    for name, m in data["methods"].items():
        assert set(m) >= REQUIRED_METHOD_KEYS, name
        assert m["violations"] == 0 and m["failures"] == 0, name
    assert data["methods"]["periodic"]["mean_inter_sampling_time"] == pytest.approx(1.0)
    # the exact solver is never more conservative than the paper's MILP
    assert (data["methods"]["algorithm1-exact"]["mean_inter_sampling_time"]
            >= data["methods"]["algorithm1-paper-milp"]["mean_inter_sampling_time"] - 1e-12)
    # common random numbers: run i of every method saw the same disturbance sequence
    seqs = {name: [r.disturbances[:3].tolist() for r in recs]
            for name, recs in res.records.items()}
    first = next(iter(seqs.values()))
    assert all(s == first for s in seqs.values())
    lines = (tmp_path / "example1" / "runs.jsonl").read_text().splitlines()
    assert len(lines) == 16
    assert {p.name for p in res.figures} >= {"trajectories.png", "realisation.png"}


def test_example2_as_printed_diagnosis() -> None:
    """The printed Example 2 data stop with the erratum-5 diagnosis naming the step."""
    with pytest.raises(EmptySetError, match=r"X\*_10 ⊖ W_9 is empty") as info:
        paper.example2_as_printed()
    assert info.value.step is not None


def test_example2_runnable_results(tmp_path: Path) -> None:
    """The runnable Example 2 writes sets and runs in results.json with zero violations."""
    res = paper.example2(tmp_path, runs=3, seed=1)
    data = json.loads((tmp_path / "example2" / "results.json").read_text())
    assert len(data["sets"]) == 11
    assert {"k", "A", "b"} <= set(data["sets"][0])
    assert len(data["runs"]) == 3
    assert {"seed", "sampling_instants", "inputs", "states"} <= set(data["runs"][0])
    assert data["methods"]["algorithm1-exact"]["violations"] == 0
    assert data["methods"]["algorithm1-exact"]["failures"] == 0
    assert "X*_10" in data["as_printed_diagnosis"]
    assert (tmp_path / "example2" / "fig2.png").exists()
    assert res.ok


def test_example3_reproduction(tmp_path: Path) -> None:
    """Example 3 (both cases) meets every stage with zero unsafe steps."""
    from selftrig.experiments import example3

    ex = example3.run(tmp_path)
    assert ex.ok
    data = json.loads((tmp_path / "example3" / "results.json").read_text())
    assert [c["case"] for c in data["cases"]] == ["case1", "case2"]
    assert all(c["violations"] == 0 for c in data["cases"])
