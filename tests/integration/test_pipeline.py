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


@pytest.mark.slow
def test_example1_pareto_and_forever_keys(tmp_path: Path) -> None:
    """reproduce example1 writes `pareto` and `forever` with the shared schema and figures."""
    import math

    from selftrig.experiments.pareto import ParetoGrid

    grid = ParetoGrid(betas=(1.0, math.inf), horizons=(6, 8), rules=("cost-to-go",),
                      rstmpc_betas=(1.0, 1.25), rstmpc_modes=("zoh",))
    res = paper.example1(tmp_path, runs=3, seed=1, tradeoff_runs=2, pareto_grid=grid,
                         forever_runs=2, forever_steps=50)
    data = json.loads((tmp_path / "example1" / "results.json").read_text())
    assert len(data["pareto"]) == 2 * 2 + 2 + 1
    for p in data["pareto"]:
        assert set(p) >= {"method", "params", "mean_inter_sampling_time", "mean_cost",
                          "dominated"}
        assert p["violations"] == 0 and p["failures"] == 0
    assert any(not p["dominated"] for p in data["pareto"])
    fe = data["forever"]
    assert (fe["runs"], fe["steps"]) == (2, 50)
    for m in fe["methods"].values():
        assert set(m) >= {"violations", "failures", "transient_inter_sampling_time",
                          "steady_state_inter_sampling_time", "steady_state_cost_per_step"}
        assert m["violations"] == 0 and m["failures"] == 0
    # the two ordering tables (RSTMPC at beta = 1 and 1.25), each with its sentence
    assert [t["beta"] for t in data["pareto_tables"]] == [1.0, 1.25]
    assert all(t["sentence"].startswith("Against RSTMPC at beta = ")
               for t in data["pareto_tables"])
    assert "Against RSTMPC at beta = 1.25" in res.table
    assert {"pareto.png", "pareto.svg", "forever.png", "forever.svg"} <= {
        p.name for p in res.figures}
    assert res.ok
