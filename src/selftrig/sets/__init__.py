"""Polytope geometry: the immutable H-polyhedron type and its operations."""

from selftrig.sets._projection import ProjectionTooLargeError
from selftrig.sets.polytope import Polytope, support_of_vertices

__all__ = ["Polytope", "ProjectionTooLargeError", "support_of_vertices"]
