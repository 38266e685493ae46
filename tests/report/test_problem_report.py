"""The report of any problem (holds, offline log) and the paper report's cosmetics."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import pytest

from selftrig.experiments.paper import _overlap, declutter_labels
from selftrig.experiments.problem_report import hold_lengths, offline_log
from selftrig.plotting.trajectories import plot_tradeoff


def _fake(records: dict[str, list[Any]], offline: dict[str, Any] | None = None) -> Any:
    results = {"runs": 1, "methods": {n: {"controller_offline_s": 0.01, "wall_time_s": 0.2}
                                      for n in records},
               "offline": offline or {}}
    return SimpleNamespace(records=records, results=results)


def test_hold_lengths_cover_every_step() -> None:
    """The applied holds of a run add up to its steps (the last one cut at the stop)."""
    runs = [SimpleNamespace(sampling_instants=[0, 3, 5], steps=9),
            SimpleNamespace(sampling_instants=[0], steps=4)]
    holds = hold_lengths(_fake({"a": runs}))["a"]
    assert holds == [3, 2, 4, 4]
    assert sum(holds) == sum(r.steps for r in runs)


def test_offline_log_has_no_raw_dict() -> None:
    """The log box reads as sentences: the terminal-set info is not a Python dict."""
    off = {"horizon": 6, "horizon_search": {"search": "minimal (Remark 3.2)"},
           "terminal": {"kind": "epsilon-mRPI", "epsilon": 0.001, "s": 7, "facets": 28,
                        "seconds": 0.04},
           "tube_seconds": 0.1, "tube_steps": [{"k": 0, "facets": 1}, {"k": 1, "facets": 8}]}
    text = offline_log(_fake({"m": []}, off))
    assert "{" not in text and "'" not in text
    assert "terminal set: epsilon-mRPI, 28 facets, 0.040 s (epsilon = 0.001, s = 7)" in text
    assert "k=0: 1" in text and "1 run in" in text


def test_tradeoff_labels_do_not_overlap() -> None:
    """After declutter_labels no two point labels of a crowded trade-off plot overlap."""
    # eight labelled points within a few pixels, and one far away that sets the scale
    pts = [{"group": f"g{i % 3}", "label": f"beta={i}", "cost": 600.0 + 2.0 * i,
            "inter_sampling_time": 1.5 + 0.004 * i} for i in range(8)]
    pts.append({"group": "far", "label": "N=18", "cost": 1600.0, "inter_sampling_time": 4.0})
    fig, ax = plt.subplots(figsize=(8.0, 5.6))
    labels = [a for a in plot_tradeoff(pts, ax) if hasattr(a, "xyann")]
    fig.tight_layout()
    renderer = fig.canvas.get_renderer()

    def overlaps() -> float:
        boxes = [a.get_window_extent(renderer) for a in labels]
        return sum(_overlap(boxes[i], boxes[j]) for i in range(len(boxes))
                   for j in range(i + 1, len(boxes)))

    assert overlaps() > 0  # the crowded layout does overlap before
    declutter_labels(ax, labels)
    assert overlaps() == 0
    plt.close(fig)


@pytest.mark.slow
def test_paper_report_states_the_reconstruction_once(tmp_path: Path) -> None:
    """reproduce example1's report section: the reconstruction note only in the notice."""
    from selftrig.experiments import paper
    from selftrig.experiments.pareto import ParetoGrid
    from selftrig.experiments.report import write_report

    grid = ParetoGrid(betas=(1.0,), horizons=(6,), rules=("least-cost",),
                      rstmpc_betas=(1.0, 1.25), rstmpc_modes=("zoh",))
    res = paper.example1(tmp_path, runs=3, tradeoff_runs=2, pareto_grid=grid,
                         forever_runs=1, forever_steps=30)
    path = write_report({"example1": res}, tmp_path, seconds=1.0)
    html = path.read_text().lower()
    notice_end = html.index("</aside>")
    assert "reconstruction" in html[:notice_end]
    assert "reconstruction" not in html[notice_end:]
    assert "{&#x27;" not in html  # no raw dict in the log box
    # the Pareto tables with their generated sentences, and the run-for-ever table
    assert html.count("against rstmpc at beta = ") >= 2
    assert "pareto comparison: the non-dominated points" in html
    assert "run for ever: 1 run of 30 steps" in html
