"""Exception hierarchy of selftrig.

Every class subclasses :class:`SelfTrigError` and the built-in exception a user would
naturally catch, so ``except ValueError`` keeps working for bad input.
"""

from __future__ import annotations

__all__ = [
    "CampaignMismatchError",
    "DimensionMismatchError",
    "EmptySetError",
    "InfeasibleProblemError",
    "InvalidInputError",
    "NotFinitelyDeterminedError",
    "NumericalWarning",
    "ProblemFileError",
    "SelfTrigError",
    "SolverError",
    "UnboundedSetError",
]


class SelfTrigError(Exception):
    """Base class of every error raised by selftrig."""


class InvalidInputError(SelfTrigError, ValueError):
    """An argument has a wrong value (NaN/inf, wrong dtype, out of range)."""


class CampaignMismatchError(InvalidInputError):
    """A campaign cannot be resumed: its output holds records of a different campaign.

    Parameters
    ----------
    message : str
        What differs (stored value and requested value).
    differences : dict, optional
        ``{name: (stored, requested)}`` for each differing manifest entry.
    """

    def __init__(self, message: str, *,
                 differences: dict[str, tuple[object, object]] | None = None) -> None:
        super().__init__(message)
        self.differences = dict(differences or {})


class DimensionMismatchError(SelfTrigError, ValueError):
    """Array shapes or set dimensions do not agree."""


class EmptySetError(SelfTrigError, ValueError):
    """A set that must be non-empty is empty.

    Parameters
    ----------
    message : str
        What is empty and why.
    step : int, optional
        The time step at which the set became empty (reachability).
    """

    def __init__(self, message: str, *, step: int | None = None) -> None:
        super().__init__(message)
        self.step = step


class UnboundedSetError(SelfTrigError, ValueError):
    """A set that must be compact is unbounded."""


class ProblemFileError(SelfTrigError, ValueError):
    """A problem file is malformed (unknown key, wrong type, inconsistent data)."""


class NotFinitelyDeterminedError(SelfTrigError, RuntimeError):
    """An iterative set computation did not converge within its iteration bound."""


class SolverError(SelfTrigError, RuntimeError):
    """An optimisation backend did not return a usable answer.

    Parameters
    ----------
    message : str
        Human-readable description.
    status : object, optional
        The :class:`selftrig.optim.Status` reported.
    backend : str, optional
        Name of the backend that failed.
    """

    def __init__(self, message: str, *, status: object = None, backend: str = "") -> None:
        super().__init__(message)
        self.status = status
        self.backend = backend


class InfeasibleProblemError(SelfTrigError, ValueError):
    """A control problem has no feasible solution (a domain event, not a solver failure).

    A state outside X*_k, a deadline that cannot be met, an LP that the solver proved
    infeasible: the question has no answer, the solver worked. Not a subclass of
    :class:`SolverError` (which means the backend failed to answer); catch both where
    either may happen.

    Parameters
    ----------
    message : str
        What has no feasible solution and why.
    status : object, optional
        The :class:`selftrig.optim.Status` reported, when an optimisation proved it.
    backend : str, optional
        Name of the backend that proved infeasibility ("" when none was involved).
    step : int, optional
        The time step k at which the problem is infeasible.
    margin : float, optional
        The signed margin of the state at ``step`` (negative: the state lies outside
        the feasible set by ``-margin``, the largest violation of a unit-norm row), in
        the units of the state. Every raiser uses this sign.
    """

    def __init__(
        self,
        message: str,
        *,
        status: object = None,
        backend: str = "",
        step: int | None = None,
        margin: float | None = None,
    ) -> None:
        super().__init__(message)
        self.status = status
        self.backend = backend
        self.step = step
        self.margin = margin


class NumericalWarning(RuntimeWarning):
    """A computation finished but its numerical quality is doubtful."""
