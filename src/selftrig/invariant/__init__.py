"""Robust positively invariant sets of ``x+ = A x + w``: ε-minimal and maximal."""

from selftrig.invariant.maximal import MaximalRPIResult, admissible_set, maximal_rpi
from selftrig.invariant.rpi import MinimalRPIResult, minimal_rpi, minimal_rpi_support

__all__ = [
    "MaximalRPIResult",
    "MinimalRPIResult",
    "admissible_set",
    "maximal_rpi",
    "minimal_rpi",
    "minimal_rpi_support",
]
