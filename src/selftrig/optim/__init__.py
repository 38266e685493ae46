"""Optimisation layer: LP, MILP and convex QP with typed results.

* :func:`solve_lp`, :func:`solve_milp`, :func:`solve_qp`: one problem per call.
* :class:`LPModel`: many objectives / right-hand sides over fixed constraints (warm start).
"""

from selftrig.optim.model import LPModel
from selftrig.optim.result import OptResult, Status
from selftrig.optim.solve import Backend, feasible_point, solve_lp, solve_milp, solve_qp

__all__ = ["Backend", "LPModel", "OptResult", "Status", "feasible_point", "solve_lp",
           "solve_milp", "solve_qp"]
