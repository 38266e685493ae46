"""Optimisation layer: LP, MILP and convex QP with typed results."""

from selftrig.optim.result import OptResult, Status
from selftrig.optim.solve import Backend, solve_lp, solve_milp, solve_qp

__all__ = ["Backend", "OptResult", "Status", "solve_lp", "solve_milp", "solve_qp"]
