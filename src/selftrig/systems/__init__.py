"""Constrained time-varying linear systems (the paper's system (5)) and the LQR."""

from selftrig.systems.lqr import LQRResult, lqr
from selftrig.systems.problem import Problem

__all__ = ["LQRResult", "Problem", "lqr"]
