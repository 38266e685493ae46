"""Load ``examples/own_problem.toml``, build the problem and run every method it lists.

The same as ``selftrig run examples/own_problem.toml --runs 5``, from Python.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from selftrig import SelfTriggeredController, compute_tube, simulate
from selftrig.scenarios import build_problem, load
from selftrig.scenarios.methods import parse_method
from selftrig.simulation import disturbance_from_name

HERE = Path(__file__).resolve().parent


def main() -> None:
    """Validate the file, compute the tube, simulate each Algorithm 1 method 5 times."""
    scenario = load(str(HERE / "own_problem.toml"))  # raises ProblemFileError if malformed
    built = build_problem(scenario)
    problem = built.problem
    tube = compute_tube(problem)
    print(f"{scenario.name}: N = {problem.N}, facets {[s.facets for s in tube.stats]}")
    model = disturbance_from_name(scenario.simulation.get("disturbance", "uniform"))
    seed = int(scenario.simulation.get("seed", 0))
    for name in scenario.methods:
        spec = parse_method(name)
        ctrl = SelfTriggeredController(tube, solver=spec.solver, input_rule=spec.input_rule,
                                       Q=scenario.Q, R=scenario.R)
        runs = [simulate(ctrl, problem, model, np.random.default_rng([seed, i]))
                for i in range(5)]
        assert all(not r.failed and not r.violations for r in runs)
        mean_hold = sum(r.steps for r in runs) / sum(r.n_samplings for r in runs)
        print(f"{name}: mean inter-sampling time {mean_hold:.2f}, "
              f"mean cost {np.mean([r.cost for r in runs]):.2f}")


if __name__ == "__main__":
    main()
