"""Example 3: robot motion planning with temporal tasks (both cases, figures, results)."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from selftrig.experiments.common import save_figure, write_json
from selftrig.experiments.progress import plural
from selftrig.planning import CaseResult, PlanningProblem, load_example, run_case
from selftrig.report import Figure, Section, Table
from selftrig.scenarios import Scenario, load

__all__ = ["Example3Result", "run"]

log = logging.getLogger("selftrig")


@dataclass
class Example3Result:
    """Both cases of Example 3 with their checks and figures."""

    scenario: Scenario
    planning: PlanningProblem
    cases: list[CaseResult]
    out_dir: Path
    figures: list[Path] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """Every case finished, every step was safe, every stage was met."""
        return all(c.ok for c in self.cases)

    def rows(self) -> list[dict[str, Any]]:
        """One table row per case."""
        rows = []
        for c in self.cases:
            arrivals = c.compiled.arrival_times
            rows.append({
                "case": c.name, "method": c.method, "horizon N": c.compiled.N,
                "control updates": c.n_updates,
                "planned arrivals": ", ".join(map(str, arrivals)),
                "stages met": f"{sum(s.satisfied for s in c.stage_checks)}/"
                              f"{len(c.stage_checks)}",
                "unsafe steps": int((~c.safe).sum()),
                "violations": c.violations,
                "offline [s]": c.timings.get("offline"),
                "online [s]": c.timings.get("online"),
            })
        return rows

    def summary_text(self) -> str:
        """The console summary."""
        from selftrig.experiments.common import format_table

        cols = [(k, k, "") for k in ("case", "method", "horizon N", "control updates",
                                       "planned arrivals", "stages met", "unsafe steps",
                                       "violations")]
        lines = [f"note: {n}" for n in self.scenario.notes]
        lines.append(format_table(self.rows(), cols))
        for c in self.cases:
            lines.append(f"{c.name}: update instants {c.sampling_instants}")
        lines.append(f"results: {self.out_dir / 'results.json'}")
        return "\n".join(lines)

    def report_section(self) -> Section:
        """The report section of Example 3."""
        paras = [self.scenario.description,
                 "Every state is checked against the true, non-convex safe region (walls and "
                 "obstacles at safe distance 0.1 in the infinity norm) and against the stage "
                 "requirements. The sets X*_k are convex inner approximations (Remark 3.1): "
                 "the predecessor set intersected with one free-space cell along a path "
                 "through the cell graph."]
        caps = {"workspace": "Workspace (analogue of Fig. 3): obstacles (black), safety "
                             "margin (grey), targets and the initial position.",
                "case1": "Case 1 (W = box 0.01, Algorithm 1; analogue of Fig. 4): stages 1 "
                         "and 3 over the sets X*_k, and the input with its update instants.",
                "case2": "Case 2 (W = {0}, minimum number of samplings by the P^4 MILP; "
                         "analogue of Fig. 5)."}
        figs = [Figure(p, caption=caps.get(p.stem, p.stem)) for p in self.figures
                if p.suffix == ".png"]
        return Section("Example 3: robot motion planning with temporal tasks", paragraphs=paras,
                       tables=[Table(self.rows(), caption="Control updates and checks per case")],
                       figures=figs, notes=list(self.scenario.notes))


def run(out: Path, *, seed: int | None = None, progress: bool = False) -> Example3Result:
    """Run both cases of Example 3, write ``out/example3/results.json`` and the figures."""
    scenario = load("example3")
    planning = load_example(scenario)
    out_dir = out / "example3"
    out_dir.mkdir(parents=True, exist_ok=True)
    results = []
    from dataclasses import replace

    for case in planning.cases:
        chosen = (replace(case, seed=int(seed))
                  if seed is not None and case.method == "algorithm1" else case)
        res = run_case(planning, chosen)
        log.info("example3 %s: %s, arrivals %s, %s, offline %.2f s",
                 res.name, plural(res.n_updates, "control update"), res.compiled.arrival_times,
                 plural(int(res.violations), "violation"),
                 res.timings.get("offline", 0.0))
        results.append(res)
    ex = Example3Result(scenario, planning, results, out_dir)
    write_json(out_dir / "results.json", {
        "scenario": scenario.name, "notes": list(scenario.notes),
        "cases": [{
            **row, "sampling_instants": c.sampling_instants,
            "arrival_times": list(c.compiled.arrival_times),
            "stage_checks": [{"stage": s.stage, "description": s.description,
                              "satisfied": s.satisfied, "first": s.first, "last": s.last}
                             for s in c.stage_checks],
            "max_penetration": c.max_penetration, "timings": c.timings,
            "seed": c.record.seed, "states": c.states.tolist(), "inputs": c.inputs.tolist(),
            "sets": [{"k": k, "A": S.A.tolist(), "b": S.b.tolist()}
                     for k, S in enumerate(c.compiled.tube.sets)]}
            for row, c in zip(ex.rows(), results, strict=True)]})
    ex.figures = _figures(ex)
    return ex


def _figures(ex: Example3Result) -> list[Path]:
    import matplotlib.pyplot as plt

    from selftrig.planning.figures import plot_case, plot_workspace

    paths = []
    fig, ax = plt.subplots(figsize=(5, 5))
    plot_workspace(ex.planning.workspace, ax, regions=dict(ex.planning.regions),
                   x0=list(ex.planning.x0))
    ax.set_title("Example 3: workspace")
    paths += save_figure(fig, ex.out_dir, "workspace")
    for c in ex.cases:
        fig = plt.figure(figsize=(15, 4.6))
        plot_case(c, ex.planning.workspace, fig)
        fig.tight_layout()
        paths += save_figure(fig, ex.out_dir, c.name)
    return paths
