"""The constrained time-varying linear problem of the paper (Section 2, system (5))."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_matrix, as_vector, freeze
from selftrig.errors import (
    DimensionMismatchError,
    EmptySetError,
    InvalidInputError,
    UnboundedSetError,
)
from selftrig.sets import Polytope

__all__ = ["Problem"]


def _check_set(P: Polytope, name: str, dim: int, *, compact: bool) -> None:
    if not isinstance(P, Polytope):
        raise InvalidInputError(f"`{name}` must be a Polytope; got {type(P).__name__}")
    if P.dim != dim:
        raise DimensionMismatchError(f"`{name}` must have dimension {dim}; got {P.dim}")
    if P.is_empty():
        raise EmptySetError(f"`{name}` is empty")
    if compact and not P.is_bounded():
        raise UnboundedSetError(f"`{name}` must be compact (Assumption 2.2); it is unbounded")


@dataclass(frozen=True)
class Problem:
    """A target-tube problem for x_{k+1} = A_k x_k + B_k u_k + w_k, k = 0..N-1.

    Attributes
    ----------
    A, B : tuple of ndarray
        ``N`` matrices each, shapes (nx, nx) and (nx, nu).
    U : tuple of Polytope
        Input sets U_0..U_{N-1} (compact, dimension nu).
    W : tuple of Polytope
        Disturbance sets W_0..W_{N-1} (compact, dimension nx; ``{0}`` allowed).
    X : tuple of Polytope
        Target tube X_0..X_N (compact, dimension nx); X_N is the terminal/target set.
    x0 : ndarray or None
        The initial state, when known.
    name : str
        A label for outputs.

    Notes
    -----
    Validated once at construction (shapes, NaN/inf, compactness of U, W, X as in
    Assumption 2.2). Each compactness check costs a few LPs per set.
    """

    A: tuple[NDArray[np.float64], ...]
    B: tuple[NDArray[np.float64], ...]
    U: tuple[Polytope, ...]
    W: tuple[Polytope, ...]
    X: tuple[Polytope, ...]
    x0: NDArray[np.float64] | None = None
    name: str = ""

    def __post_init__(self) -> None:
        N = len(self.A)
        if N < 1:
            raise InvalidInputError("the horizon N = len(A) must be >= 1")
        for label, seq, want in (("B", self.B, N), ("U", self.U, N), ("W", self.W, N),
                                 ("X", self.X, N + 1)):
            if len(seq) != want:
                raise DimensionMismatchError(
                    f"`{label}` must have {want} entries for horizon N = {N}; got {len(seq)}"
                )
        nx = self.A[0].shape[0]
        nu = self.B[0].shape[1]
        A = tuple(freeze(as_matrix(a, f"A[{k}]", rows=nx, cols=nx)) for k, a in enumerate(self.A))
        B = tuple(freeze(as_matrix(b, f"B[{k}]", rows=nx, cols=nu)) for k, b in enumerate(self.B))
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "U", tuple(self.U))
        object.__setattr__(self, "W", tuple(self.W))
        object.__setattr__(self, "X", tuple(self.X))
        # one check per distinct set *and* required dimension: the same object may be
        # passed as U and W, and must then fit both dimensions
        checked: set[tuple[int, int]] = set()
        for label, seq, dim in (("U", self.U, nu), ("W", self.W, nx), ("X", self.X, nx)):
            for k, P in enumerate(seq):
                if (id(P), dim) in checked:
                    continue
                _check_set(P, f"{label}[{k}]", dim, compact=True)
                checked.add((id(P), dim))
        if self.x0 is not None:
            object.__setattr__(self, "x0", freeze(as_vector(self.x0, "x0", size=nx)))

    @property
    def N(self) -> int:
        """The horizon N."""
        return len(self.A)

    @property
    def nx(self) -> int:
        """The state dimension."""
        return int(self.A[0].shape[0])

    @property
    def nu(self) -> int:
        """The input dimension."""
        return int(self.B[0].shape[1])

    @property
    def is_time_invariant(self) -> bool:
        """Whether A_k, B_k, U_k, W_k are the same objects/values for every k."""
        return (all(np.array_equal(a, self.A[0]) for a in self.A)
                and all(np.array_equal(b, self.B[0]) for b in self.B)
                and all(u is self.U[0] for u in self.U) and all(w is self.W[0] for w in self.W))

    @property
    def is_deterministic(self) -> bool:
        """Whether every W_k is the singleton {0} (Section 3.2)."""
        return all(np.allclose(w.support(np.vstack([np.eye(self.nx), -np.eye(self.nx)])), 0.0,
                               atol=1e-12) for w in self.W)

    @classmethod
    def time_invariant(
        cls,
        A: ArrayLike,
        B: ArrayLike,
        *,
        U: Polytope,
        W: Polytope,
        X: Polytope,
        terminal: Polytope,
        horizon: int,
        x0: ArrayLike | None = None,
        initial_set: Polytope | None = None,
        name: str = "",
    ) -> Problem:
        """Build the time-invariant problem with X_0..X_{N-1} = X and X_N = terminal.

        ``initial_set`` overrides X_0 (default: X).
        """
        if int(horizon) != horizon or horizon < 1:
            raise InvalidInputError(f"`horizon` must be an integer >= 1; got {horizon!r}")
        N = int(horizon)
        Am = as_matrix(A, "A")
        Bm = as_matrix(B, "B", rows=Am.shape[0])
        X0 = X if initial_set is None else initial_set
        return cls(
            A=(Am,) * N,
            B=(Bm,) * N,
            U=(U,) * N,
            W=(W,) * N,
            X=(X0,) + (X,) * (N - 1) + (terminal,),
            x0=None if x0 is None else np.asarray(x0, dtype=float),
            name=name,
        )

    @classmethod
    def from_statespace(cls, sys: object, **kwargs: object) -> Problem:
        """Build a time-invariant problem from a discrete-time ``control.StateSpace``.

        Requires the optional extra ``selftrig[control]``. Keyword arguments are those of
        :meth:`time_invariant`.
        """
        dt = getattr(sys, "dt", None)
        if dt is None or dt == 0 or not hasattr(sys, "A"):
            raise InvalidInputError("`sys` must be a discrete-time control.StateSpace (dt > 0)")
        return cls.time_invariant(np.asarray(sys.A), np.asarray(sys.B), **kwargs)  # type: ignore[attr-defined,arg-type]
