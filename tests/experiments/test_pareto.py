"""The Pareto comparison and the run-for-ever study of Example 1 (issue #12)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from selftrig.errors import InvalidInputError
from selftrig.experiments import pareto as pa
from selftrig.experiments.comparison import run_comparison
from selftrig.scenarios import load

# small integer coordinates make ties (equal holds, equal costs, equal points) frequent
_coord = st.one_of(st.integers(0, 6).map(float), st.none())
_points = st.lists(st.tuples(st.integers(0, 6).map(float), st.integers(0, 6).map(float)),
                   max_size=25)


def _brute(points: list[tuple[Any, Any]]) -> list[bool]:
    out = []
    for i, (t, J) in enumerate(points):
        if t is None or J is None:
            out.append(True)
            continue
        out.append(any(j != i and u is not None and K is not None and u >= t and K <= J
                       and (u > t or K < J) for j, (u, K) in enumerate(points)))
    return out


@given(_points)
def test_front_matches_brute_force(points: list[tuple[float, float]]) -> None:
    """mark_dominated equals the O(n^2) definition on random point sets with ties."""
    assert pa.mark_dominated(points) == _brute(points)


@given(st.lists(st.tuples(_coord, _coord), max_size=15))
def test_front_with_unmeasured_points(points: list[tuple[Any, Any]]) -> None:
    """A point without measurements is never on the front and dominates nothing."""
    assert pa.mark_dominated(points) == _brute(points)


@given(_points)
def test_front_is_non_empty_and_mutually_non_dominated(points: list[tuple[float, float]]
                                                       ) -> None:
    """Some point is on the front (if any), and no front point dominates another."""
    flags = pa.mark_dominated(points)
    front = [p for p, d in zip(points, flags, strict=True) if not d]
    assert bool(front) == bool(points)
    for a in front:
        for b in front:
            assert not (a[0] >= b[0] and a[1] <= b[1] and (a[0] > b[0] or a[1] < b[1]))


def test_front_refuses_nan() -> None:
    """A NaN coordinate is an error naming the point, not a silent front member."""
    with pytest.raises(InvalidInputError, match=r"points\[1\]"):
        pa.mark_dominated([(1.0, 2.0), (math.nan, 1.0)])


def _m(t: float, J: float) -> dict[str, float]:
    return {"mean_inter_sampling_time": t, "mean_cost": J}


@pytest.mark.parametrize(("alg", "rst", "holds", "cost", "verdict"), [
    ((2.0, 600.0), (1.5, 650.0), "holds longer", "at a lower cost", "Algorithm 1 dominates"),
    ((2.0, 700.0), (1.5, 650.0), "holds longer", "at a higher cost", "performance loss of 7.7 %"),
    ((1.5, 600.0), (2.0, 650.0), "holds shorter", "at a lower cost", "a trade-off"),
    ((1.5, 700.0), (2.0, 650.0), "holds shorter", "at a higher cost", "RSTMPC dominates"),
    ((2.0, 650.0), (2.0, 650.0), "holds as long", "at the same cost", "equal on both"),
    ((2.0, 650.0), (1.0, 650.0), "holds longer", "at the same cost", "Algorithm 1 dominates"),
])
def test_ordering_sentence_follows_the_numbers(alg: tuple[float, float],
                                               rst: tuple[float, float], holds: str,
                                               cost: str, verdict: str) -> None:
    """The sentence's ordering words and numbers come from the four means given."""
    s = pa.ordering_sentence(_m(*alg), _m(*rst), beta=1.25)
    assert s.startswith("Against RSTMPC at beta = 1.25, Algorithm 1 ")
    assert holds in s and cost in s and verdict in s
    assert f"{alg[0]:.3f} vs {rst[0]:.3f}" in s and f"{alg[1]:.1f} vs {rst[1]:.1f}" in s


def test_ordering_sentence_without_measurements() -> None:
    """A missing mean gives 'no ordering', not a made-up comparison; inf beta is named."""
    s = pa.ordering_sentence({"mean_inter_sampling_time": None, "mean_cost": None},
                             _m(1.0, 1.0), beta=math.inf)
    assert "beta = inf" in s and "no ordering" in s


def _pt(method: str, t: float, J: float, label: str, **params: Any) -> dict[str, Any]:
    return {"method": method, "params": params, "label": label,
            "mean_inter_sampling_time": t, "mean_cost": J}


def test_front_summary_dominance() -> None:
    """Alg. 1 dominates the zoh front iff every zoh front point is weakly matched."""
    zoh = [_pt("RSTMPC", 1.2, 650.0, "zoh b=1", input_mode="zoh", beta=1.0),
           _pt("RSTMPC", 1.9, 675.0, "zoh b=1.25", input_mode="zoh", beta=1.25)]
    seq = [_pt("RSTMPC", 5.0, 100.0, "seq", input_mode="sequence", beta=1.0)]
    alg = [_pt("Algorithm 1", 1.2, 650.0, "a"), _pt("Algorithm 1", 2.0, 670.0, "b")]
    s = pa.front_summary(alg + zoh + seq)
    assert s["algorithm1_dominates_rstmpc_zoh"] is True
    assert s["rstmpc_zoh_not_dominated"] == []
    assert s["front"] == ["seq"]  # the sequence point dominates everything overall
    assert "dominates the RSTMPC zoh front" in s["sentence"]
    s = pa.front_summary([_pt("Algorithm 1", 1.5, 660.0, "c"), *zoh])
    assert s["algorithm1_dominates_rstmpc_zoh"] is False
    assert s["rstmpc_zoh_not_dominated"] == ["zoh b=1", "zoh b=1.25"]
    assert "does not dominate" in s["sentence"] and "zoh b=1: 1.200 at J = 650.0" in s["sentence"]


def test_ordering_tables_pick_the_paper_configuration() -> None:
    """The tables use Alg. 1 at the minimal N, least-cost, maximal hold, and both betas."""
    pts = [_pt("Algorithm 1", 1.5, 660.0, "paper", N=6, input_rule="least-cost",
               hold_rule="max", beta=None),
           _pt("Algorithm 1", 9.0, 1.0, "other", N=8, input_rule="least-cost",
               hold_rule="max", beta=None),
           _pt("RSTMPC", 1.2, 650.0, "r1", input_mode="zoh", rule="A", beta=1.0),
           _pt("RSTMPC", 1.9, 675.0, "r125", input_mode="zoh", rule="A", beta=1.25),
           _pt("periodic MPC", 1.0, 649.0, "periodic", N=6)]
    tabs = pa.ordering_tables(pts, base_horizon=6)
    assert [t["beta"] for t in tabs] == [1.0, 1.25]
    assert [len(t["rows"]) for t in tabs] == [3, 3]
    assert "holds longer" in tabs[0]["sentence"] and "at a higher cost" in tabs[0]["sentence"]
    assert "holds shorter" in tabs[1]["sentence"] and "at a lower cost" in tabs[1]["sentence"]


def test_grid_jobs_cover_the_issue_grid() -> None:
    """The default grid: 7 betas x 4 horizons x 4 rules, 2 x 7 RSTMPC, periodic; ids unique."""
    jobs = pa.ParetoGrid().jobs("example1", runs=3, seed=0, length=24, base_horizon=6)
    assert len(jobs) == 7 * 4 * 4 + 2 * 7 + 1
    assert len({j["job_id"] for j in jobs}) == len(jobs)
    inf = [j for j in jobs if j["family"] == "algorithm1" and j["params"]["beta"] is None]
    assert all(j["params"]["hold_rule"] == "max" for j in inf) and len(inf) == 16
    json.dumps(jobs, allow_nan=False)  # strict JSON: inf is written as None


def test_sweep_schema_and_common_random_numbers(tmp_path: Path) -> None:
    """A tiny sweep: the point schema, 0 violations, and Alg. 1's point equals the table's."""
    res = run_comparison(load("example1"), out=tmp_path, runs=3, seed=2,
                         methods=["algorithm1-exact"], figures=False)
    grid = pa.ParetoGrid(betas=(1.0, math.inf), horizons=(6,), rules=("least-cost",),
                         rstmpc_betas=(1.25,), rstmpc_modes=("zoh",))
    pts = pa.pareto_sweep(res, 3, grid=grid)
    assert len(pts) == 4
    for p in pts:
        assert {"method", "params", "mean_inter_sampling_time", "mean_cost",
                "dominated"} <= set(p)
        assert p["violations"] == 0 and p["failures"] == 0
        assert isinstance(p["dominated"], bool)
    paper = next(p for p in pts if p["method"] == "Algorithm 1"
                 and p["params"]["hold_rule"] == "max")
    table = res.results["methods"]["algorithm1-exact"]
    # the same controller on the same sequences: the same numbers, bit for bit
    assert paper["mean_cost"] == table["mean_cost"]
    assert paper["mean_inter_sampling_time"] == table["mean_inter_sampling_time"]
    assert not all(p["dominated"] for p in pts)


@pytest.mark.slow
def test_pareto_figure_files(tmp_path: Path) -> None:
    """The figure is written as PNG and SVG, with an unmeasured point left out."""
    pts = [_pt("Algorithm 1", 1.5, 660.0, "N=6 lc b=inf", N=6, input_rule="least-cost",
               hold_rule="max", beta=None),
           _pt("RSTMPC", 1.9, 675.0, "zoh b=1.25", input_mode="zoh", rule="A", beta=1.25),
           _pt("periodic MPC", 1.0, 649.0, "periodic", N=6),
           {**_pt("Algorithm 1", 0.0, 0.0, "broken", N=8, input_rule="least-cost",
                  hold_rule="max", beta=None), "mean_cost": None}]
    for p, d in zip(pts, pa.mark_dominated([(p["mean_inter_sampling_time"], p["mean_cost"])
                                            for p in pts]), strict=True):
        p["dominated"] = d
    paths = pa.figure_pareto(pts, tmp_path)
    assert sorted(p.name for p in paths) == ["pareto.png", "pareto.svg"]
    assert all(p.stat().st_size > 0 for p in paths)


def test_forever_schema_and_no_violations() -> None:
    """A short run-for-ever study: the issue's keys per method, 0 violations, holds counted."""
    fe = pa.forever_study(runs=2, steps=60, seed=1)
    assert fe["runs"] == 2 and fe["steps"] == 60
    assert set(fe["methods"]) == set(pa.FOREVER_METHODS)
    for name, m in fe["methods"].items():
        assert {"violations", "failures", "transient_inter_sampling_time",
                "steady_state_inter_sampling_time", "steady_state_cost_per_step"} <= set(m)
        assert m["violations"] == 0 and m["failures"] == 0, name
        assert sum(m["steady_state_holds"].values()) == m["steady_state_samplings"], name
    assert fe["methods"]["periodic"]["steady_state_inter_sampling_time"] == pytest.approx(1.0)
    json.dumps(fe, allow_nan=False)


def test_forever_refuses_bad_counts() -> None:
    """runs/steps must be integers >= 1 (typed error naming the argument)."""
    with pytest.raises(InvalidInputError, match="`steps`"):
        pa.forever_study(runs=1, steps=0)
