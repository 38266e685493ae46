"""Smoke tests of the benchmark suite (selftrig bench): structure and honesty, not speed."""

from __future__ import annotations

import importlib
import json
import math
import time
from pathlib import Path

import numpy as np
import pytest

from selftrig.experiments.commands import load_suite

bm = load_suite()  # benchmarks/bench_suite of this checkout (not an installed module)
records = importlib.import_module("bench_suite.records")
scaling = importlib.import_module("bench_suite.scaling")
inner = importlib.import_module("bench_suite.inner")
report = importlib.import_module("bench_suite.report")
util = importlib.import_module("bench_suite._util")


@pytest.mark.slow
def test_quick_suite_writes_json_and_markdown(tmp_path: Path) -> None:
    """run_suite(quick=True) writes bench.json/bench.md with every section and target row."""
    path = bm.run_suite(quick=True, out=tmp_path)
    res = json.loads(path.read_text())
    for key in ("machine", "online", "offline", "scaling", "campaign", "targets"):
        assert key in res
    assert res["machine"]["versions"]["numpy"] == np.__version__
    ex1 = res["online"]["example1"]["methods"]
    for m in ("exact", "exact-milp", "paper-milp", "rstmpc"):
        assert ex1[m]["solve"]["n"] == res["online"]["example1"]["n_states"] > 0
    assert {t["key"] for t in res["targets"]} == set(bm.TARGETS)
    for t in res["targets"]:
        assert t["status"] in ("met", "missed", "not measured")
    md = (tmp_path / "bench.md").read_text()
    for desc, _, _ in bm.TARGETS.values():
        assert desc in md
    assert all(r["violations"] == 0 for r in res["campaign"]["runs"])
    for key in ("inner", "inner_scaling", "export", "long_horizon", "peers"):
        assert key in res and res["load"].get(key) is not None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bench.json", "bench.md"]
    rows = {r["name"]: r for r in res["inner"]["rows"]}
    assert rows["example2"]["status"].startswith("ok")
    assert 0.0 < rows["example2"]["volume_ratio_0"] <= 1.0
    assert res["long_horizon"]["distinct_sets"] < res["long_horizon"]["sets"]
    # strict JSON, typed records read back, and the saved file renders the same Markdown
    json.loads(path.read_text(), parse_constant=_no_constant)
    typed = records.from_json(records.SuiteResult, res)
    assert isinstance(typed.scaling, records.ScalingSection)
    assert all(isinstance(r, records.ScalingRow) for r in typed.scaling.rows)
    assert isinstance(typed.online["example1"].methods["exact"], records.DecisionTiming)
    assert records.to_json(typed) == res
    assert bm.render_markdown(res) == md


def _no_constant(name: str) -> None:
    raise AssertionError(f"non-strict JSON constant {name}")


def _sample_result() -> object:
    """A small SuiteResult with nested rows, non-finite floats and a skipped section."""
    R = records
    stats = R.SolveStats(n=3, median_us=1.5, p95_us=float("inf"), max_us=float("nan"))
    timing = R.DecisionTiming(states=3, infeasible_states=0, repeats=2, solve=stats,
                              wall=stats, constructor_s=0.25)
    online = R.OnlineExample(
        states_from="test", n_states=3,
        methods={"exact": timing, "rstmpc": R.Skipped("needs a cost")},
        ratios_vs_exact={"rstmpc": None}, exact_by_input_rule_median_us={"solver": 1.0},
        numpy_matvec_floor_us=float("nan"),
        exact_profile=R.Profile(top=[R.ProfileRow("f.py:1(g)", 2.0, 0.5)],
                                function_calls_per_decide=10.0))
    row = R.ScalingRow(nx=2, nu=1, N=10, status="timeout (tube)", budget_s=1.0,
                       tube_last_step=R.TubeStep(k=9, facets=4, seconds=0.1),
                       tube_partial_facets=[4], tube_partial_seconds=[0.1])
    machine = R.Machine(cpu="cpu", cores=2, affinity=2, platform="p", python="3.11",
                        versions={"numpy": np.__version__}, highs=None)
    return R.SuiteResult(
        quick=True, date="now", machine=machine, n20=False, online={"example1": online},
        scaling=R.ScalingSection(rows=[row], seed=1, per_config_budget_s=1.0,
                                 target_config_budget_s=2.0, fit_offline_s=R.Growth(),
                                 fit_facets_mean=R.Growth(), fit_tables_bytes=R.Growth()),
        inner=R.Skipped("section failed (see Notes)"), seconds=np.float64(3.0))


def test_records_round_trip_through_strict_json(tmp_path: Path) -> None:
    """A SuiteResult survives write_bench_json -> json.loads -> from_json unchanged."""
    res = _sample_result()
    path = records.write_bench_json(tmp_path / "bench.json", res)
    doc = json.loads(path.read_text(), parse_constant=_no_constant)
    assert doc["online"]["example1"]["methods"]["exact"]["solve"]["p95_us"] == "inf"
    assert doc["inner"] == {"skipped": "section failed (see Notes)"}
    row = doc["scaling"]["rows"][0]
    assert "offline_s" not in row and row["offline_peak_bytes"] is None  # absent vs null
    back = records.from_json(records.SuiteResult, doc)
    assert isinstance(back.inner, records.Skipped)
    assert isinstance(back.online["example1"].methods["rstmpc"], records.Skipped)
    assert back.scaling is not None
    assert back.scaling.rows[0].tube_last_step == records.TubeStep(k=9, facets=4, seconds=0.1)
    assert math.isnan(back.online["example1"].numpy_matvec_floor_us)
    assert records.to_json(back) == doc


def test_from_json_rejects_unknown_fields() -> None:
    """A document with a key that is not a field of its record is a TypeError, not dropped."""
    with pytest.raises(TypeError, match="no field"):
        records.from_json(records.ScalingRow, {"nx": 2, "nu": 1, "N": 3, "status": "ok",
                                               "offline_seconds": 1.0})


def test_scaling_config_times_out_instead_of_hanging() -> None:
    """A configuration whose tube explodes is cut at its budget and reported as timeout."""
    t0 = time.perf_counter()
    row = scaling._run_config(4, 1, 10, budget=1.5)
    # a hang guard, not a performance figure: the budget is 1.5 s, a hang would be minutes
    assert time.perf_counter() - t0 < 60.0
    assert row.status.startswith("timeout")
    assert row.offline_s is None and "offline_s" not in records.to_json(row)
    assert (row.tube_steps_done or 0) < 10


def test_scaling_config_small_system_completes() -> None:
    """A small configuration reports offline, facets per step, online time and sizes."""
    row = scaling._run_config(2, 1, 10, budget=30.0)
    assert isinstance(row, records.ScalingRow) and row.status == "ok"
    assert row.facets_per_step is not None and len(row.facets_per_step) == 11
    assert isinstance(row.online, records.SolveStats)
    assert row.online.n > 0 and (row.online.median_us or 0.0) > 0
    assert (row.tables_bytes or 0) > 0 and (row.offline_peak_bytes or 0) > 0


def test_growth_fit_recovers_power_law() -> None:
    """The N-exponent fit recovers t = 2 N^1.5 exactly from ok rows and ignores failures."""
    rows = [records.ScalingRow(nx=2, nu=1, N=N, status="ok", offline_s=2.0 * N**1.5)
            for N in (10, 50, 200)]
    rows.append(records.ScalingRow(nx=2, nu=1, N=400, status="timeout (tube)"))
    fit = scaling._fit_growth(rows, "offline_s").power_law_in_N
    assert len(fit) == 1 and fit[0].points == 3
    assert fit[0].exponent_N == pytest.approx(1.5)
    assert fit[0].c == pytest.approx(2.0)


def test_target_rows_report_met_missed_and_missing() -> None:
    """Target rows compare against the thresholds in the right direction; gaps stay visible."""
    res = {
        "online": {"example1": {"methods": {"exact": {"solve": {"median_us": 60.0}}},
                                "ratios_vs_exact": {"exact-milp": 150.0}}},
        "offline": {"example3": {"skipped": "not there"}},
        "campaign": {"runs": [{"workers": 2, "runs_per_method": 500, "jobs": 2000,
                               "seconds": 30.0}]},
        "scaling": {"rows": [{"nx": 6, "nu": 2, "N": 50, "status": "timeout (tube)"}]},
        "inner": {"median_volume_ratio_random": 0.79, "random_ok": 3, "random_systems": 4,
                  "rows": [{"name": "example1", "status": "inner failed: EmptySetError"},
                           {"name": "example2", "status": "ok", "inter_sampling_ratio": 0.89,
                            "closed_loop": {m: {"mean_inter_sampling": 3.0, "runs": 5}
                                            for m in ("exact", "inner")}}]},
        "inner_scaling": {"rows": [
            {"kind": "random", "nx": 6, "nu": 2, "N": 50, "status": "ok", "offline_s": 59.0},
            {"kind": "random", "nx": 10, "nu": 3, "N": 50, "status": "ok", "offline_s": 301.0,
             "online": {"median_us": 999.0}}]},
    }
    st = {t.key: t.status for t in report._target_rows(res, quick=False)}
    assert st == {"exact_median_ex1": "missed", "exact_vs_milp_ex1": "met",
                  "ex3_offline": "not measured", "campaign_500": "met",
                  "scaling_offline": "not measured", "scaling_online": "not measured",
                  "inner_volume_median": "missed", "inner_hold_ex1": "not measured",
                  "inner_hold_ex2": "missed", "inner_offline_6": "met",
                  "inner_offline_10": "missed", "inner_online_10": "met"}
    res["inner"]["rows"][1]["inter_sampling_ratio"] = 1.09  # within 10 % from above
    st = {t.key: t.status for t in report._target_rows(res, quick=False)}
    assert st["inner_hold_ex2"] == "met"
    res["seconds"] = 1.0
    res["targets"] = report._target_rows(res, quick=False)
    table = bm.summary_table(res)
    assert all(desc[:72] in table for desc, _, _ in bm.TARGETS.values())


def test_random_problem_is_seeded_and_controllable() -> None:
    """random_problem is reproducible, controllable and the same system for every N."""
    p1, p2 = bm.random_problem(4, 2, 10, 1), bm.random_problem(4, 2, 50, 1)
    np.testing.assert_array_equal(p1.A[0], p2.A[0])
    A, B = p1.A[0], p1.B[0]
    ctrb = np.hstack([np.linalg.matrix_power(A, i) @ B for i in range(4)])
    assert np.linalg.matrix_rank(ctrb) == 4
    assert max(abs(np.linalg.eigvals(A))) == pytest.approx(1.05)


def test_radial_coverage_of_scaled_box_is_the_scale() -> None:
    """Coverage of a box by itself is 1 and of its half-size copy is 0.5 along every ray."""
    from selftrig.sets import Polytope

    # cubes: their Chebyshev centre is unique (the origin), so the rays start there
    P = Polytope.box(-np.ones(3), np.ones(3))
    np.testing.assert_allclose(inner.radial_coverage(P, P, rays=50), 1.0)
    half = Polytope.box(-0.5 * np.ones(3), 0.5 * np.ones(3))
    np.testing.assert_allclose(inner.radial_coverage(half, P, rays=50), 0.5)


def test_lifted_outer_bound_contains_the_exact_tube() -> None:
    """Along every ray the lifted outer bound O_k reaches at least as far as X*_k."""
    from selftrig.reachability import compute_tube

    pb = bm.invariant_box_problem(2, 1, 6, 3)
    tube = compute_tube(pb, margin=0.0)
    for k in (0, 3):
        c, _ = tube.sets[k].chebyshev_ball()
        D = inner._directions(2, 40)
        outer = inner.outer_ray_lengths(inner.lifted_outer(pb, k), c, D)
        exact = inner._ray_lengths(tube.sets[k], c, D)
        assert np.all(outer >= exact - 1e-7)
        assert np.all(np.isfinite(outer))


def test_tables_bytes_counts_shared_tables_once() -> None:
    """A table object used by many instants is counted once in bytes and rows."""
    from types import SimpleNamespace

    t1 = SimpleNamespace(A_u=np.zeros((3, 1)))
    t2 = SimpleNamespace(A_u=np.zeros((5, 1)))
    ctrl = SimpleNamespace(tables=SimpleNamespace(tables=[t1, t1, t1, t2]))
    out = util._tables_bytes(ctrl)
    assert out.table_rows == 8
    assert out.distinct_tables == 2 and out.instants == 4
