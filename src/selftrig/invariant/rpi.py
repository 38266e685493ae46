"""ε-outer approximation of the minimal robust positively invariant set.

Implements Raković, Kerrigan, Kouramas & Mayne, "Invariant approximations of the minimal
robust positively invariant set", IEEE TAC 50(3), 2005 (baselines.md §4), for the
autonomous system ``x+ = A x + w``, ``w ∈ W``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import ConvexHull, QhullError

from selftrig._validate import as_matrix, freeze
from selftrig.errors import (
    DimensionMismatchError,
    InvalidInputError,
    NotFinitelyDeterminedError,
    SolverError,
)
from selftrig.sets import Polytope

__all__ = ["MinimalRPIResult", "minimal_rpi", "minimal_rpi_support"]

_LOG = logging.getLogger(__name__)


def _support_v(V: NDArray[np.float64], D: NDArray[np.float64]) -> NDArray[np.float64]:
    """Support function of conv(V) along the rows of D (exact for a polytope)."""
    return np.asarray(np.max(D @ V.T, axis=1), dtype=np.float64)


def _schur_matrix(A: ArrayLike, name: str) -> NDArray[np.float64]:
    Am = as_matrix(A, name)
    if Am.shape[0] != Am.shape[1]:
        raise DimensionMismatchError(f"`{name}` must be square; got shape {Am.shape}")
    rho = float(np.max(np.abs(np.linalg.eigvals(Am))))
    if not rho < 1.0:
        raise InvalidInputError(
            f"`{name}` must be Schur stable (spectral radius < 1); got spectral radius {rho:.6g}"
        )
    return Am


def _disturbance_vertices(W: Polytope, n: int, *, need_interior: bool) -> NDArray[np.float64]:
    if not isinstance(W, Polytope):
        raise InvalidInputError(f"`W` must be a Polytope; got {type(W).__name__}")
    if W.dim != n:
        raise DimensionMismatchError(f"`W` must have dimension {n}; got {W.dim}")
    if need_interior and not (W.n_constraints > 0 and float(np.min(W.b)) > 0.0):
        # With any H-representation, 0 ∈ int W iff every right-hand side is > 0.
        raise InvalidInputError(
            "`W` must contain the origin in its interior (every right-hand side of its "
            f"H-representation must be > 0); min b = "
            f"{float(np.min(W.b)) if W.n_constraints else float('inf'):.3g}"
        )
    # vertices() raises UnboundedSetError for a non-compact W, EmptySetError for an empty one.
    return np.asarray(W.vertices(), dtype=np.float64)


def _as_directions(directions: ArrayLike, n: int) -> tuple[NDArray[np.float64], bool]:
    D = np.asarray(directions, dtype=np.float64)
    single = D.ndim == 1
    D = np.atleast_2d(D)
    if D.ndim != 2 or D.shape[1] != n:
        raise DimensionMismatchError(
            f"`directions` must have shape ({n},) or (k, {n}); got {np.shape(directions)}"
        )
    if not np.all(np.isfinite(D)):
        raise InvalidInputError("`directions` contains NaN or inf")
    return D, single


def _sum_support(
    A: NDArray[np.float64], VW: NDArray[np.float64], s: int, D: NDArray[np.float64]
) -> NDArray[np.float64]:
    """h_{F_s}(d) = Σ_{i<s} h_W((A^i)' d) for the rows d of D."""
    total = np.zeros(D.shape[0])
    Di = D.copy()  # rows d' A^i
    for _ in range(s):
        total += _support_v(VW, Di)
        Di = Di @ A
    return total


@dataclass(frozen=True)
class MinimalRPIResult:
    """Result of :func:`minimal_rpi`.

    Attributes
    ----------
    set : Polytope
        ``F(α, s) = (1 - α)^{-1} F_s`` in minimal H-representation (vertices cached).
    s : int
        Number of terms of ``F_s = ⊕_{i<s} A^i W``.
    alpha : float
        ``α°(s) = max_i h_W((A^s)' f_i) / g_i``, so that ``A^s W ⊆ α W``.
    M_s : float
        ``M(s)``, the radius of the smallest ∞-norm ball (centred at 0) containing ``F_s``.
    epsilon : float
        The requested accuracy: ``F_∞ ⊆ set ⊆ F_∞ ⊕ B_∞(epsilon)``.
    """

    set: Polytope
    s: int
    alpha: float
    M_s: float
    epsilon: float
    _A: NDArray[np.float64] = field(repr=False, compare=False)
    _VW: NDArray[np.float64] = field(repr=False, compare=False)

    def support(self, directions: ArrayLike) -> float | NDArray[np.float64]:
        """Support function of ``F(α, s)`` without using its H-representation.

        Parameters
        ----------
        directions : array_like, shape (n,) or (k, n)
            One direction, or one per row (need not be normalised).

        Returns
        -------
        float or ndarray, shape (k,)
            ``(1 - α)^{-1} Σ_{i<s} h_W((A^i)' d)``.

        Notes
        -----
        Cost O(s k n |V(W)|), no LP. Exact up to round-off.
        """
        D, single = _as_directions(directions, self._A.shape[0])
        h = _sum_support(self._A, self._VW, self.s, D) / (1.0 - self.alpha)
        return float(h[0]) if single else h


def minimal_rpi_support(
    A: ArrayLike,
    W: Polytope,
    directions: ArrayLike,
    *,
    s: int,
    alpha: float = 0.0,
) -> float | NDArray[np.float64]:
    """Support function of ``F(α, s) = (1 - α)^{-1} ⊕_{i<s} A^i W`` without building it.

    Parameters
    ----------
    A : array_like, shape (n, n)
        System matrix (not required to be stable here).
    W : Polytope
        Compact disturbance set.
    directions : array_like, shape (n,) or (k, n)
        Directions ``d``.
    s : int
        Number of terms (``s >= 0``; ``s = 0`` gives ``F_0 = {0}``).
    alpha : float, optional
        Scaling parameter in ``[0, 1)``; 0 gives ``h_{F_s}``.

    Returns
    -------
    float or ndarray, shape (k,)
        ``(1 - α)^{-1} Σ_{i<s} h_W((A^i)' d)``.

    Notes
    -----
    baselines.md §4 ("for constraint tightening you never need F_s explicitly"). Needs the
    vertices of W (one enumeration). Cost O(s k n |V(W)|). Exact up to round-off.
    """
    Am = as_matrix(A, "A")
    if Am.shape[0] != Am.shape[1]:
        raise DimensionMismatchError(f"`A` must be square; got shape {Am.shape}")
    if isinstance(s, bool) or not isinstance(s, int | np.integer) or s < 0:
        raise InvalidInputError(f"`s` must be an integer >= 0; got {s!r}")
    if not (np.isfinite(alpha) and 0.0 <= alpha < 1.0):
        raise InvalidInputError(f"`alpha` must be in [0, 1); got {alpha!r}")
    VW = _disturbance_vertices(W, Am.shape[0], need_interior=False)
    D, single = _as_directions(directions, Am.shape[0])
    h = _sum_support(Am, VW, int(s), D) / (1.0 - alpha)
    return float(h[0]) if single else h


def _hull_vertices(V: NDArray[np.float64]) -> NDArray[np.float64]:
    n = V.shape[1]
    if n == 1:
        return np.array([[V.min()], [V.max()]])
    try:
        hull = ConvexHull(V)
    except QhullError as exc:
        raise SolverError(f"Qhull failed on a Minkowski-sum vertex set: {exc}",
                          backend="qhull") from exc
    return V[hull.vertices]


def _minkowski_vertices(
    A: NDArray[np.float64], VW: NDArray[np.float64], s: int
) -> NDArray[np.float64]:
    """Vertices of F_s = ⊕_{i<s} A^i W for n <= 3 (pairwise sums, hull after each step)."""
    V = _hull_vertices(VW)
    Ai = np.eye(A.shape[0])
    for _ in range(1, s):
        Ai = A @ Ai
        piece = VW @ Ai.T
        V = _hull_vertices((V[:, None, :] + piece[None, :, :]).reshape(-1, A.shape[0]))
    return V


def minimal_rpi(
    A: ArrayLike,
    W: Polytope,
    epsilon: float = 1e-3,
    *,
    max_s: int = 1000,
) -> MinimalRPIResult:
    """ε-outer approximation ``F(α, s)`` of the minimal RPI set of ``x+ = A x + w``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Schur-stable system matrix (typically ``A + B K``).
    W : Polytope
        Compact disturbance set with the origin in its interior.
    epsilon : float, optional
        Accuracy ``ε > 0`` in the ∞-norm.
    max_s : int, optional
        Largest number of terms tried before giving up.

    Returns
    -------
    MinimalRPIResult
        The set and the parameters ``s``, ``α``, ``M(s)`` (see the class).

    Raises
    ------
    InvalidInputError
        If A is not Schur, if 0 is not in the interior of W, or if ``epsilon <= 0``.
    DimensionMismatchError
        If A and W disagree in dimension.
    NotFinitelyDeterminedError
        If the test ``α ≤ ε / (ε + M(s))`` fails for every ``s <= max_s``.

    Notes
    -----
    Algorithm 1 of Raković et al. (2005), baselines.md §4, exactly: the smallest
    ``s >= 1`` with ``α°(s) = max_i h_W((A^s)' f_i)/g_i ≤ ε / (ε + M(s))``, where
    ``M(s) = max_j max(Σ_{i<s} h_W((A^i)' e_j), Σ_{i<s} h_W(-(A^i)' e_j))`` (rows of
    ``A^i``, ``i = 0..s-1``). Then ``F(α, s) = (1-α)^{-1} F_s`` is RPI and
    ``F_∞ ⊆ F(α, s) ⊆ F_s ⊕ B_∞(ε) ⊆ F_∞ ⊕ B_∞(ε)``.

    Direction: an outer approximation of the minimal RPI set F_∞ (that is what makes it
    usable as a tube cross-section); it is itself exactly RPI up to round-off.

    Representation and cost: support values use the vertices of W (one enumeration), so
    the search is O(s² n² |V(W)|) flops. F_s is built in V-representation: for n <= 3 by
    pairwise vertex sums followed by a Qhull convex hull after each term (O(s |V(F_s)|
    |V(W)|) points per step); for n > 3 with the Polytope Minkowski sum. One final
    conversion gives the minimal H-representation.
    """
    Am = _schur_matrix(A, "A")
    n = Am.shape[0]
    if not (np.isfinite(epsilon) and epsilon > 0):
        raise InvalidInputError(f"`epsilon` must be finite and > 0; got {epsilon!r}")
    if isinstance(max_s, bool) or not isinstance(max_s, int | np.integer) or max_s < 1:
        raise InvalidInputError(f"`max_s` must be an integer >= 1; got {max_s!r}")
    VW = _disturbance_vertices(W, n, need_interior=True)
    F, g = np.asarray(W.A), np.asarray(W.b)

    eye = np.eye(n)
    m_pos = np.zeros(n)
    m_neg = np.zeros(n)
    A_prev = eye  # A^{s-1}
    A_s = Am.copy()  # A^s
    s = 0
    alpha = np.inf
    m_s = 0.0
    while s < max_s:
        s += 1
        alpha = float(np.max(_support_v(VW, F @ A_s) / g))
        # Rows e_j' A^{s-1}: the i = s-1 term of M(s).
        m_pos += _support_v(VW, A_prev)
        m_neg += _support_v(VW, -A_prev)
        m_s = float(max(m_pos.max(), m_neg.max()))
        if alpha <= epsilon / (epsilon + m_s):
            break
        A_prev = A_s
        A_s = A_s @ Am
    else:
        raise NotFinitelyDeterminedError(
            f"minimal_rpi: α°(s) ≤ ε/(ε + M(s)) not reached for s <= `max_s` = {max_s} "
            f"(last α = {alpha:.3g}, M(s) = {m_s:.3g}); increase `max_s` or `epsilon`"
        )
    # Clamp: α°(s) is a max of support values and can only be < 0 by round-off.
    alpha = max(alpha, 0.0)
    _LOG.debug("minimal_rpi: s=%d alpha=%.3g M(s)=%.4g", s, alpha, m_s)

    if n <= 3:
        V = _minkowski_vertices(Am, VW, s) / (1.0 - alpha)
        result_set = Polytope.from_vertices(V).minimal()
    else:
        Wp = Polytope.from_vertices(VW)
        Fs = Wp
        Ai = eye
        for _ in range(1, s):
            Ai = Am @ Ai
            Fs = (Fs + (Ai @ Wp)).minimal()
        result_set = Fs.scale(1.0 / (1.0 - alpha)).minimal()
    return MinimalRPIResult(
        set=result_set, s=s, alpha=alpha, M_s=m_s, epsilon=float(epsilon),
        _A=freeze(Am), _VW=freeze(VW.copy()),
    )
