"""Maximal robust positively invariant set (Kolmanovsky & Gilbert 1998).

Largest set of initial states from which ``x+ = A x + w``, ``w ∈ W``, stays in a given
admissible set ``Y`` for every disturbance sequence (baselines.md §5).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_matrix
from selftrig.errors import (
    DimensionMismatchError,
    EmptySetError,
    InvalidInputError,
    NotFinitelyDeterminedError,
    UnboundedSetError,
)
from selftrig.sets import Polytope

__all__ = ["MaximalRPIResult", "admissible_set", "maximal_rpi"]

_LOG = logging.getLogger(__name__)

# Row norm under which a propagated constraint row C_j A^t is treated as the zero row
# (A nilpotent or C_j in a stable eigenspace that has died out numerically).
_ZERO_ROW = 1e-12


@dataclass(frozen=True)
class MaximalRPIResult:
    """Result of :func:`maximal_rpi`.

    Attributes
    ----------
    set : Polytope
        ``O_∞`` in minimal H-representation.
    iterations : int
        ``t*``: the rows for ``t = 0..t*`` define ``O_∞``; those for ``t* + 1`` were all
        redundant (``t* = 0`` means ``Y ∩ {x : A x ∈ Y ⊖ W}`` is already invariant).
    """

    set: Polytope
    iterations: int


def _check_polytope(P: object, name: str, dim: int | None = None) -> Polytope:
    if not isinstance(P, Polytope):
        raise InvalidInputError(f"`{name}` must be a Polytope; got {type(P).__name__}")
    if dim is not None and P.dim != dim:
        raise DimensionMismatchError(f"`{name}` must have dimension {dim}; got {P.dim}")
    return P


def admissible_set(X: Polytope, U: Polytope, K: ArrayLike) -> Polytope:
    """Return ``Y = {x ∈ X : K x ∈ U}``, the state constraints of the closed loop ``u = K x``.

    Parameters
    ----------
    X : Polytope
        State constraint set, dimension nx.
    U : Polytope
        Input constraint set, dimension nu.
    K : array_like, shape (nu, nx)
        Feedback gain, ``u = K x``.

    Returns
    -------
    Polytope
        ``X ∩ K^{-1} U`` in H-representation (rows of X then rows ``H_u K``), not reduced.

    Notes
    -----
    Exact (no approximation); cost O(rows · nx · nu), no LP.
    """
    X = _check_polytope(X, "X")
    U = _check_polytope(U, "U")
    Km = as_matrix(K, "K", rows=U.dim, cols=X.dim)
    return Polytope(
        np.vstack([np.asarray(X.A), np.asarray(U.A) @ Km]),
        np.concatenate([np.asarray(X.b), np.asarray(U.b)]),
    )


def maximal_rpi(
    A_cl: ArrayLike,
    W: Polytope,
    Y: Polytope,
    *,
    max_iter: int = 200,
) -> MaximalRPIResult:
    """Maximal RPI set ``O_∞`` of ``x+ = A_cl x + w`` inside ``Y``.

    Parameters
    ----------
    A_cl : array_like, shape (n, n)
        Closed-loop matrix (Schur stable for finite determination to be guaranteed; an
        unstable matrix is accepted and then usually ends in one of the two errors).
    W : Polytope
        Compact disturbance set.
    Y : Polytope
        Compact admissible set, e.g. :func:`admissible_set` ``(X, U, K)``.
    max_iter : int, optional
        Largest ``t`` tried.

    Returns
    -------
    MaximalRPIResult
        ``O_∞`` and ``t*``.

    Raises
    ------
    EmptySetError
        If ``O_∞`` is empty (``.step`` is the ``t`` at which it was detected).
    NotFinitelyDeterminedError
        If new rows are still not redundant after ``max_iter`` steps.
    UnboundedSetError
        If Y is not bounded.

    Notes
    -----
    Kolmanovsky & Gilbert (1998), baselines.md §5, forward form:
    ``O_∞ = {x : C A^t x ≤ y - Σ_{i<t} h_W((C A^i)')  for all t ≥ 0}`` with ``Y = {C x ≤ y}``
    and row-wise support values ``h_W`` (computed from the vertices of W, so asymmetric W
    are handled exactly; no ``min_w`` shortcut). Rows for ``t + 1`` are appended until each
    is redundant, tested by one LP per row, ``max {C_j A^{t+1} x : current set}``, against the
    exact right-hand side; only non-redundant rows are kept.

    Direction: every intermediate set is an outer approximation of ``O_∞``; the returned set
    equals ``O_∞`` up to the LP accuracy of the redundancy tests (HiGHS, ~1e-9 absolute). It
    is contained in Y exactly (the rows of Y are kept). Emptiness is reported when a
    right-hand side is negative (A Schur and 0 ∈ W: then ``O_∞``, if non-empty, contains
    the origin) or when an LP on the current outer set is infeasible.

    Cost: ``t*`` rounds of ``rows(Y)`` LPs in n variables.
    """
    Am = as_matrix(A_cl, "A_cl")
    n = Am.shape[0]
    if Am.shape != (n, n):
        raise DimensionMismatchError(f"`A_cl` must be square; got shape {Am.shape}")
    W = _check_polytope(W, "W", n)
    Y = _check_polytope(Y, "Y", n)
    if isinstance(max_iter, bool) or not isinstance(max_iter, int | np.integer) or max_iter < 0:
        raise InvalidInputError(f"`max_iter` must be an integer >= 0; got {max_iter!r}")
    if Y.is_empty():
        raise EmptySetError("`Y` (the admissible set) is empty", step=0)
    if not Y.is_bounded():
        raise UnboundedSetError("`Y` must be bounded for the maximal RPI computation")
    VW = np.asarray(W.vertices(), dtype=np.float64)
    schur = float(np.max(np.abs(np.linalg.eigvals(Am)))) < 1.0
    # Exact test (no slack): the emptiness shortcut below relies on 0 ∈ W.
    zero_in_w = bool(W.n_constraints == 0 or np.min(W.b) >= 0.0)

    def h_w(D: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(np.max(D @ VW.T, axis=1), dtype=np.float64)

    Ym = Y.minimal()
    C, y = np.asarray(Ym.A), np.asarray(Ym.b)
    G, g = C.copy(), y.copy()
    tight = np.zeros_like(y)
    Ct = C.copy()  # C A^t
    for t in range(max_iter + 1):
        tight = tight + h_w(Ct)  # Σ_{i=0}^{t} h_W((C A^i)')
        Ct = Ct @ Am  # C A^{t+1}
        rhs = y - tight
        norms = np.linalg.norm(Ct, axis=1)
        zero = norms <= _ZERO_ROW
        if np.any(rhs[zero] < 0.0) or (schur and zero_in_w and np.any(rhs < 0.0)):
            j = int(np.argmin(rhs))
            raise EmptySetError(
                f"maximal_rpi: the maximal RPI set is empty: constraint {j} of `Y` is "
                f"tightened to {rhs[j]:.3g} < 0 after {t + 1} steps of the disturbance "
                "(the minimal RPI set does not fit in Y)",
                step=t + 1,
            )
        live = ~zero
        current = Polytope(G, g)
        try:
            h = np.atleast_1d(np.asarray(current.support(Ct[live]), dtype=np.float64))
        except EmptySetError as exc:
            raise EmptySetError(
                f"maximal_rpi: the maximal RPI set is empty (outer approximation after {t} "
                "steps is infeasible)", step=t,
            ) from exc
        new = np.zeros_like(zero)
        # Exact comparison (no slack) so a row is only dropped when the LP certifies it.
        new[live] = h > rhs[live]
        if not np.any(new):
            _LOG.debug("maximal_rpi: finitely determined, t* = %d, %d rows", t, G.shape[0])
            return MaximalRPIResult(set=current.minimal(), iterations=t)
        G = np.vstack([G, Ct[new]])
        g = np.concatenate([g, rhs[new]])
    raise NotFinitelyDeterminedError(
        f"maximal_rpi: not finitely determined within `max_iter` = {max_iter} steps "
        f"({G.shape[0]} rows so far); A_cl may not be Schur or the minimal RPI set may touch "
        "the boundary of Y"
    )
