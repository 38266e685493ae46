"""The self-contained HTML report of ``selftrig reproduce all``."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from selftrig.experiments.comparison import ComparisonResult
from selftrig.report import Figure, Section, Table, build_report

__all__ = ["write_report"]

_CAPTIONS = {
    "trajectories": "State trajectories per method (analogue of Fig. 1), with the state "
                    "constraint box X and the terminal set Omega (red).",
    "realisation": "One realisation per method: the input and its sampling instants (dots); "
                   "dotted lines are the input bounds.",
    "tradeoff": "Communication/performance trade-off: mean inter-sampling time against mean "
                "cost J over the RSTMPC parameter beta and input modes and over Algorithm 1's "
                "input-selection rules.",
    "state_space_map": "State-space map: the inter-sampling time M(x) that Algorithm 1 picks "
                       "at k = 0 over a grid of X*_0 (blank: outside X*_0).",
    "fig2": "Analogue of Fig. 2: (a) the sets X*_k, the target set and one state trajectory "
            "(dots: sampling instants); (b) the input with its bounds and sampling instants.",
}


def _png_figures(paths: list[Path]) -> list[Figure]:
    figs = []
    for p in paths:
        if p.suffix == ".png":
            figs.append(Figure(p, caption=_CAPTIONS.get(p.stem, p.stem)))
    return figs


def _metric_rows(res: ComparisonResult) -> list[dict[str, Any]]:
    from selftrig.experiments.problem_report import metric_rows

    return metric_rows(res)


def _offline_log(res: ComparisonResult) -> str:
    from selftrig.experiments.problem_report import offline_log

    return offline_log(res)


def _comparison_section(title: str, res: ComparisonResult, extra: list[str]) -> Section:
    paras = [res.scenario.description,
             f"{res.results['runs']} closed-loop runs per method, seed {res.results['seed']}, "
             f"disturbance model {res.results['disturbance'].get('name', '')} (every method sees "
             "the same disturbance sequences: common random numbers).", *extra]
    tables = [Table(_metric_rows(res), caption="Metrics per method (solve time per sampling "
                                               "instant; violations and failed runs counted "
                                               "over all runs)")]
    if "tradeoff" in res.results:
        pts = res.results["tradeoff"]["points"]
        tables.append(Table([{"method": p["group"], "parameter": p["label"],
                              "mean cost J": p["cost"],
                              "mean inter-sampling time": p["inter_sampling_time"],
                              "violations": p["violations"], "failed runs": p["failures"]}
                             for p in pts],
                            caption=f"Trade-off sweep ({res.results['tradeoff']['runs_per_point']}"
                                    " runs per point)"))
    if "horizon_study" in res.results:
        tables.append(Table([{"horizon N": h["N"], "N - N_min": h["offset"],
                              "mean inter-sampling time": h["mean_inter_sampling_time"],
                              "mean samplings / run": h["mean_samplings"],
                              "mean cost J": h["mean_cost"], "violations": h["violations"],
                              "failed runs": h["failures"]}
                             for h in res.results["horizon_study"]],
                            caption="Beyond the paper: Algorithm 1 (exact, least-cost) with "
                                    "horizons longer than the minimal one of Remark 3.2 "
                                    "(same disturbance sequences)"))
    # the reconstruction of the baseline is stated once, in the notice box at the top
    notes = [n for n in res.scenario.notes if "reconstruction" not in n.lower()]
    return Section(title, paragraphs=paras, tables=tables, figures=_png_figures(res.figures),
                   notes=notes, logs=[_offline_log(res)])


def write_report(results: dict[str, Any], out: Path, *, seconds: float) -> Path:
    """Write ``out/report.html`` from the results of ``reproduce all``."""
    sections = []
    if "example1" in results:
        sections.append(_comparison_section(
            "Example 1: Algorithm 1 vs robust self-triggered MPC", results["example1"],
            []))
    if "example2" in results:
        r2 = results["example2"]
        dist = r2.results["control_updates_distribution"]
        sec = _comparison_section(
            "Example 2: time-varying system with singular A_k", r2,
            [f"The data as printed are robustly infeasible; selftrig reports: "
             f"“{r2.results['as_printed_diagnosis']}”",
             "Number of control updates per run (count: runs): "
             + ", ".join(f"{k}: {v}" for k, v in dist.items())])
        sections.append(sec)
    if "example3" in results:
        sections.append(results["example3"].report_section())
    meta = {"command": " ".join(sys.argv), "total seconds": round(seconds, 1)}
    for key, res in results.items():
        if isinstance(res, ComparisonResult):
            meta[f"{key} seed"] = res.results["seed"]
            meta[f"{key} runs"] = res.results["runs"]
    return build_report(sections, out / "report.html",
                        title="selftrig: reproduction of the paper's examples", metadata=meta)
