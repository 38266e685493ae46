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

__all__ = ["Problem", "zero_order_hold"]


def _check_set(P: Polytope, name: str, dim: int, *, compact: bool) -> None:
    if not isinstance(P, Polytope):
        raise InvalidInputError(f"`{name}` must be a Polytope; got {type(P).__name__}")
    if P.dim != dim:
        raise DimensionMismatchError(f"`{name}` must have dimension {dim}; got {P.dim}")
    if P.is_empty():
        raise EmptySetError(f"`{name}` is empty")
    if compact and not P.is_bounded():
        raise UnboundedSetError(f"`{name}` must be compact (Assumption 2.2); it is unbounded")


def _input_matrix(B: ArrayLike, name: str, nx: int) -> NDArray[np.float64]:
    """B as an (nx, nu) matrix; a 1-D B of length nx is the column of one input."""
    arr = np.asarray(B, dtype=float) if not isinstance(B, np.ndarray) else B
    if arr.ndim == 1 and arr.size == nx:
        arr = arr.reshape(nx, 1)
    return as_matrix(arr, name, rows=nx)


def zero_order_hold(A: ArrayLike, B: ArrayLike, dt: float
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Discretise ``dx/dt = A x + B u`` with a zero-order hold of sampling time ``dt``.

    Returns ``(Ad, Bd)`` with ``Ad = e^{A dt}``, ``Bd = int_0^dt e^{A s} ds B``, both read
    from one matrix exponential of the block matrix ``[[A, B], [0, 0]] dt`` (Van Loan),
    which needs no inverse of A (A may be singular). Exact up to the accuracy of
    ``scipy.linalg.expm`` (Padé with scaling and squaring, relative error ~1e-15).
    """
    from scipy.linalg import expm

    if not (isinstance(dt, int | float) and not isinstance(dt, bool) and np.isfinite(dt)
            and dt > 0):
        raise InvalidInputError(f"`dt` (the sampling time) must be a number > 0; got {dt!r}")
    Am = as_matrix(A, "A")
    if Am.shape[0] != Am.shape[1]:
        raise DimensionMismatchError(f"`A` must be square; got {Am.shape}")
    nx = Am.shape[0]
    Bm = _input_matrix(B, "B", nx)
    nu = Bm.shape[1]
    M = np.zeros((nx + nu, nx + nu))
    M[:nx, :nx], M[:nx, nx:] = Am, Bm
    E = expm(M * float(dt))
    return E[:nx, :nx].copy(), E[:nx, nx:].copy()


@dataclass(frozen=True, repr=False)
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
        nx = np.shape(self.A[0])[0]
        B0 = _input_matrix(self.B[0], "B[0]", nx)  # a 1-D B is the column of one input
        nu = B0.shape[1]
        A = tuple(freeze(as_matrix(a, f"A[{k}]", rows=nx, cols=nx)) for k, a in enumerate(self.A))
        B = tuple(freeze(as_matrix(_input_matrix(b, f"B[{k}]", nx), f"B[{k}]", rows=nx, cols=nu))
                  for k, b in enumerate(self.B))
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

    def __repr__(self) -> str:
        kind = "time-invariant" if self.is_time_invariant else "time-varying"
        x0 = "None" if self.x0 is None else "[" + ", ".join(f"{v:.4g}" for v in self.x0) + "]"
        name = f"{self.name!r}, " if self.name else ""
        return f"Problem({name}N={self.N}, nx={self.nx}, nu={self.nu}, {kind}, x0={x0})"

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
    def time_invariant(  # noqa: PLR0917 - positional use is documented API (issue #15)
        cls,
        A: ArrayLike,
        B: ArrayLike,
        U: Polytope,
        W: Polytope,
        X: Polytope,
        terminal: Polytope,
        horizon: int,
        x0: ArrayLike | None = None,
        *,
        initial_set: Polytope | None = None,
        name: str = "",
    ) -> Problem:
        """Build the time-invariant problem with X_0..X_{N-1} = X and X_N = terminal.

        Arguments may be positional, in the order ``A, B, U, W, X, terminal, horizon, x0``.
        ``B`` may be 1-D (the column of a single input). ``initial_set`` overrides X_0
        (default: X).

        Parameters
        ----------
        A : array_like, shape (nx, nx)
            The system matrix, the same for every k.
        B : array_like, shape (nx, nu) or (nx,)
            The input matrix; a 1-D ``B`` is the column of a single input.
        U : Polytope
            The compact input set (dimension nu), U_k = U for every k.
        W : Polytope
            The compact disturbance set (dimension nx; ``Polytope.point(0)`` for none).
        X : Polytope
            The compact state constraint set X_1..X_{N-1} (and X_0 without ``initial_set``).
        terminal : Polytope
            The compact terminal (target) set X_N.
        horizon : int
            The horizon N >= 1.
        x0 : array_like, shape (nx,), optional
            The initial state, when known.
        initial_set : Polytope, optional
            X_0 when it differs from ``X``.
        name : str, default ""
            A label for outputs.

        Returns
        -------
        Problem
            The validated problem (A_k = A, B_k = B, U_k = U, W_k = W).

        Raises
        ------
        InvalidInputError
            ``horizon`` is not an integer >= 1, or the matrices hold NaN/inf.
        DimensionMismatchError, EmptySetError, UnboundedSetError
            From the validation of :class:`Problem` (wrong shapes, empty or unbounded sets).
        """
        if isinstance(horizon, bool) or int(horizon) != horizon or horizon < 1:
            raise InvalidInputError(f"`horizon` must be an integer >= 1; got {horizon!r}")
        N = int(horizon)
        Am = as_matrix(A, "A")
        Bm = _input_matrix(B, "B", Am.shape[0])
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
    def from_statespace(  # noqa: PLR0917 - positional use is documented API (issue #15)
        cls,
        sys: object,
        U: Polytope,
        W: Polytope,
        X: Polytope,
        terminal: Polytope,
        horizon: int,
        x0: ArrayLike | None = None,
        *,
        dt: float | None = None,
        initial_set: Polytope | None = None,
        name: str = "",
    ) -> Problem:
        """Build a time-invariant problem from a state-space model (only A and B are used).

        Parameters
        ----------
        sys : control.StateSpace or scipy.signal.StateSpace
            Discrete-time (``sys.dt > 0`` or ``True``) or continuous-time (python-control
            ``dt = 0``, scipy ``dt = None``). A continuous-time system needs ``dt``.
        U, W, X, terminal, horizon, x0, initial_set, name
            As in :meth:`time_invariant` (positional in this order). ``W`` bounds the
            discrete-time disturbance w_k of system (5), whatever the model's origin.
        dt : float, optional
            Sampling time. For a continuous-time ``sys`` it is discretised with a
            zero-order hold (:func:`zero_order_hold`, exact for piecewise-constant
            inputs, which is what a self-triggered controller applies). For a
            discrete-time ``sys`` it must equal ``sys.dt`` when both are numbers.

        Raises
        ------
        InvalidInputError
            ``sys`` has no ``A``/``B``, is continuous without ``dt``, or ``dt`` disagrees
            with a discrete ``sys.dt``.
        """
        if not (hasattr(sys, "A") and hasattr(sys, "B")):
            raise InvalidInputError(
                "`sys` must be a state-space model with `A` and `B` (control.StateSpace or "
                f"scipy.signal.StateSpace); got {type(sys).__name__}; for bare matrices use "
                "Problem.time_invariant(A, B, ...)")
        A = np.asarray(sys.A, dtype=float)
        B = np.asarray(sys.B, dtype=float)
        sys_dt = getattr(sys, "dt", None)
        continuous = sys_dt is None or (sys_dt is not True and not sys_dt)
        if continuous:
            if dt is None:
                raise InvalidInputError(
                    "`sys` is a continuous-time system: pass its sampling time, "
                    "`Problem.from_statespace(sys, ..., dt=T)`, to discretise it by "
                    "zero-order hold, or pass a discrete-time system (control.c2d(sys, T) "
                    "or scipy.signal.cont2discrete((A, B, C, D), T))")
            A, B = zero_order_hold(A, B, dt)
        elif (dt is not None and sys_dt is not None and sys_dt is not True
              and not np.isclose(float(sys_dt), dt)):
            raise InvalidInputError(
                f"`sys` is already discrete-time with dt = {sys_dt}; `dt` = {dt} differs "
                "(leave `dt` out, or resample the model, e.g. control.sample_system of the "
                "continuous model)")
        return cls.time_invariant(A, B, U, W, X, terminal, horizon, x0,
                                  initial_set=initial_set, name=name)
