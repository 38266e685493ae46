"""Figures of sets (matplotlib; imported only by the CLI, reports, examples, benchmarks)."""

from selftrig.plotting.sets import plot_polytope, plot_polytope_3d, plot_polytopes

__all__ = ["plot_polytope", "plot_polytope_3d", "plot_polytopes"]
