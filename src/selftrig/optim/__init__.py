"""Optimisation layer: LP, MILP and convex QP with typed results.

* :func:`solve_lp`, :func:`solve_milp`, :func:`solve_qp`: one problem per call.
* :class:`LPModel`: many objectives / right-hand sides over fixed constraints (warm start).
* :class:`SparseLP`: one large sparse LP at a time (the inner tubes' fits).
"""

from selftrig.optim.model import LPModel
from selftrig.optim.result import OptResult, Status
from selftrig.optim.solve import Backend, feasible_point, solve_lp, solve_milp, solve_qp
from selftrig.optim.sparse import SparseLP

__all__ = ["Backend", "LPModel", "OptResult", "SparseLP", "Status", "feasible_point", "solve_lp",
           "solve_milp", "solve_qp"]
