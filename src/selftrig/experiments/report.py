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
    "pareto": "Pareto comparison: mean inter-sampling time against mean cost J for "
              "Algorithm 1 (cost-bounded hold rule beta x horizon N x input rule), RSTMPC "
              "(beta sweep, both input modes) and periodic MPC on the same disturbance "
              "sequences; ringed points and the black step line are the non-dominated front.",
    "forever": "Run for ever: the hold lengths decided after the state entered the tail "
               "set T (Algorithm 1 with its tail; RSTMPC and periodic MPC split at the same "
               "T).",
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
    tables += _pareto_tables(res.results)
    # the reconstruction of the baseline is stated once, in the notice box at the top
    notes = [n for n in res.scenario.notes if "reconstruction" not in n.lower()]
    return Section(title, paragraphs=paras, tables=tables, figures=_png_figures(res.figures),
                   notes=notes, logs=[_offline_log(res)])


def _pareto_tables(results: dict[str, Any]) -> list[Table]:
    """The ordering tables, the fronts, every Pareto point and the run-for-ever table."""
    from selftrig.experiments.pareto import forever_rows
    from selftrig.experiments.progress import plural

    tables: list[Table] = []
    runs = results.get("pareto_runs")
    for tab in results.get("pareto_tables", []):
        beta = "inf" if tab["beta"] is None else f"{tab['beta']:g}"
        tables.append(Table(
            [{"method": r["method"], "mean inter-sampling time": r["mean_inter_sampling_time"],
              "mean samplings / run": r["mean_samplings"], "mean cost J": r["mean_cost"],
              "violations": r["violations"], "failed runs": r["failures"]}
             for r in tab["rows"]],
            caption=f"Example 1 with RSTMPC ({tab['mode']}) at beta = {beta} ({runs} runs, "
                    f"the main table's disturbance sequences). {tab['sentence']}"))
    points = results.get("pareto", [])
    if points:
        summ = results.get("pareto_summary", {})

        def row(p: dict[str, Any]) -> dict[str, Any]:
            params = ", ".join(f"{k} = {'inf' if v is None and k == 'beta' else v}"
                               for k, v in p["params"].items())
            return {"method": p["method"], "parameters": params,
                    "mean inter-sampling time": p["mean_inter_sampling_time"],
                    "mean cost J": p["mean_cost"], "violations": p.get("violations"),
                    "failed runs": p.get("failures"),
                    "dominated": "yes" if p["dominated"] else "no (front)"}

        front = sorted((p for p in points if not p["dominated"]),
                       key=lambda p: p["mean_cost"])
        tables.append(Table([row(p) for p in front],
                            caption=f"Pareto comparison: the non-dominated points ({runs} runs "
                                    f"per configuration). {summ.get('sentence', '')}"))
        tables.append(Table([row(p) for p in points],
                            caption=f"Pareto comparison: all {len(points)} configurations "
                                    "(dominated: another point has a longer or equal mean "
                                    "inter-sampling time at a lower or equal mean cost, one "
                                    "strictly)"))
    fe = results.get("forever")
    if fe:
        tables.append(Table(
            [{"method": r["method"],
              "transient inter-sampling time": r["transient_inter_sampling_time"],
              "steady-state inter-sampling time": r["steady_state_inter_sampling_time"],
              "steady-state cost / step": r["steady_state_cost_per_step"],
              "mean entry step into T": r["mean_entry_step"],
              "violations": r["violations"], "failed runs": r["failures"]}
             for r in forever_rows(fe)],
            caption=f"Run for ever: {plural(int(fe['runs']), 'run')} of {fe['steps']:,} steps "
                    "per method on "
                    "common disturbance sequences, split at the entry into the tail set T "
                    "(every constraint checked at every step)"))
    return tables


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
