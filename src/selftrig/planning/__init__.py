"""Motion planning with temporal tasks on top of the target tube (Example 3, Remark 3.1).

* :mod:`~selftrig.planning.workspace`: box workspace, box obstacles, infinity-norm safe
  distance, decomposition of the free space into overlapping maximal convex cells.
* :mod:`~selftrig.planning.tasks`: stages "reach R by k = d" / "stay in R for s steps"
  compiled into a target tube with earliest feasible arrival times and a convex inner
  approximation of the backward reachable sets.
"""

from selftrig.planning.tasks import CompiledTasks, Reach, Stay, compile_tasks
from selftrig.planning.workspace import Workspace

__all__ = ["CompiledTasks", "Reach", "Stay", "Workspace", "compile_tasks"]
