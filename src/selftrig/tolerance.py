"""The single tolerance policy of selftrig.

All membership, inclusion and emptiness decisions go through one frozen
:class:`Tolerance`. There is no mutable global: functions take ``tol: Tolerance | None``
and fall back to :data:`DEFAULT_TOL`.

Semantics (rows of every H-representation are normalised to unit 2-norm):

* membership  ``x in {A x <= b}``  iff  ``A x <= b + feas * (1 + |b|)``;
* inclusion   ``P subset {A x <= b}``  iff  ``h_P(a_i) <= b_i + feas * (1 + |b_i|)``;
* a number is zero iff ``|v| <= zero``.

Direction toward safety: the controller and the reachability code never *use* the
slack ``feas`` to accept a state or an input; they evaluate guarantees against the exact
right-hand sides and only the final verdict of a test (e.g. "is this point inside") is
lenient by ``feas``. Sets that are computed (tubes, invariant sets) are therefore not
inflated by the tolerance. ``feas`` must stay above HiGHS's primal feasibility tolerance
(1e-7), otherwise an LP solution that HiGHS calls feasible could fail our own test.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["DEFAULT_TOL", "Tolerance"]

_HIGHS_PRIMAL_FEAS = 1e-7


@dataclass(frozen=True, slots=True)
class Tolerance:
    """Numerical tolerances, frozen.

    Parameters
    ----------
    abs : float
        Absolute tolerance for comparing numbers.
    rel : float
        Relative tolerance for comparing numbers.
    zero : float
        Threshold below which a number (a row norm, a width) is treated as zero.
    feas : float
        Constraint slack used by membership and inclusion tests.
    """

    abs: float = 1e-9
    rel: float = 1e-9
    zero: float = 1e-10
    feas: float = 1e-6

    def __post_init__(self) -> None:
        for name in ("abs", "rel", "zero", "feas"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"Tolerance.{name} must be finite and >= 0; got {value!r}")
        if self.feas < _HIGHS_PRIMAL_FEAS:
            raise ValueError(
                f"Tolerance.feas must be >= the LP solver's feasibility tolerance "
                f"{_HIGHS_PRIMAL_FEAS:g}; got {self.feas:g}"
            )

    def slack(self, b: np.ndarray) -> np.ndarray:
        """Return the allowed constraint slack ``feas * (1 + |b|)`` for right-hand sides b.

        Parameters
        ----------
        b : ndarray
            Right-hand sides of normalised constraint rows ``a_i x <= b_i`` (any shape).

        Returns
        -------
        ndarray
            The slack, element-wise, same shape as ``b``.
        """
        return self.feas * (1.0 + np.abs(b))

    def is_zero(self, value: float | np.ndarray) -> bool | np.ndarray:
        """Return whether ``|value| <= zero`` (element-wise for arrays).

        Parameters
        ----------
        value : float or ndarray
            The number(s) to test.

        Returns
        -------
        bool or ndarray of bool
            ``|value| <= self.zero``, element-wise for an array.
        """
        return np.abs(value) <= self.zero


DEFAULT_TOL = Tolerance()


def resolve(tol: Tolerance | None) -> Tolerance:
    """Return ``tol`` or the default policy."""
    return DEFAULT_TOL if tol is None else tol
