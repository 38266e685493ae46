"""Polytope geometry: the immutable H-polyhedron type and its operations."""

from selftrig.sets.polytope import Polytope, support_of_vertices

__all__ = ["Polytope", "support_of_vertices"]
