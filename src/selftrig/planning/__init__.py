"""Motion planning with temporal tasks on top of the target tube (Example 3, Remark 3.1).

* :mod:`~selftrig.planning.workspace`: box workspace, box obstacles, infinity-norm safe
  distance, decomposition of the free space into overlapping maximal convex cells.
* :mod:`~selftrig.planning.tasks`: stages "reach R by k = d" / "stay in R for s steps"
  compiled into a target tube with earliest feasible arrival times and a convex inner
  approximation of the backward reachable sets.
* :mod:`~selftrig.planning.cases`: Example 3 as data (``[planning]`` of a problem file),
  the two runs and their checks against the true safe region and the stages.
* :mod:`~selftrig.planning.figures`: Fig. 3-5 analogues (matplotlib imported lazily).
"""

from selftrig.planning.cases import (
    CaseResult,
    PlanningCase,
    PlanningProblem,
    StageCheck,
    check_stages,
    load_example,
    run_case,
)
from selftrig.planning.tasks import CompiledTasks, Reach, Stay, compile_tasks
from selftrig.planning.workspace import Workspace

__all__ = ["CaseResult", "CompiledTasks", "PlanningCase", "PlanningProblem", "Reach",
           "StageCheck", "Stay", "Workspace", "check_stages", "compile_tasks",
           "load_example", "run_case"]
