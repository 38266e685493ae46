"""Polytope geometry: the immutable H-polyhedron type and its operations."""

from selftrig.sets._hv import hrep_of_points, single_blas
from selftrig.sets._projection import (
    DEFAULT_ROW_LIMIT,
    FM_PAIR_BUDGET,
    TOO_LARGE_ADVICE,
    ProjectionBudgetError,
    ProjectionTooLargeError,
    eliminate_auto,
)
from selftrig.sets.polytope import Polytope, support_of_vertices

__all__ = ["DEFAULT_ROW_LIMIT", "FM_PAIR_BUDGET", "TOO_LARGE_ADVICE", "Polytope",
           "ProjectionBudgetError", "ProjectionTooLargeError", "eliminate_auto",
           "hrep_of_points", "single_blas", "support_of_vertices"]
