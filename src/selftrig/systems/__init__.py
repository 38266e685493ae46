"""Constrained time-varying linear systems (the paper's system (5))."""

from selftrig.systems.problem import Problem

__all__ = ["Problem"]
