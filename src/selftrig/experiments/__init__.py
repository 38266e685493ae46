"""The engine that runs scenarios: the paper's examples, problem files, campaigns, bench."""

from selftrig.experiments.commands import (
    bench,
    campaign,
    check_problem,
    reproduce,
    run_problem,
    state_space_map,
)

__all__ = ["bench", "campaign", "check_problem", "reproduce", "run_problem", "state_space_map"]
