"""Discrete-time infinite-horizon LQR (the offline gain of baselines.md §2.2).

The gain uses the convention of the paper and of the tube-MPC literature, ``u = K x``, so the
closed loop is ``A_K = A + B K``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_matrix, freeze
from selftrig.errors import DimensionMismatchError, InvalidInputError

__all__ = ["LQRResult", "lqr"]

_LOG = logging.getLogger(__name__)

# Relative tolerance of the symmetry test of Q and R (they come from user data, so exact
# symmetry up to round-off of the user's own arithmetic is expected).
_SYM_RTOL = 1e-10


@dataclass(frozen=True)
class LQRResult:
    """Solution of the discrete algebraic Riccati equation and its LQR gain.

    Attributes
    ----------
    K : ndarray, shape (nu, nx)
        Optimal gain with the convention ``u = K x``, ``K = -(R + B'PB)^{-1} B'PA``.
    P : ndarray, shape (nx, nx)
        Stabilising solution of the DARE ``P = A'PA - A'PB (R + B'PB)^{-1} B'PA + Q``;
        the cost-to-go is ``x'Px``.
    closed_loop : ndarray, shape (nx, nx)
        ``A + B K``.
    spectral_radius : float
        Largest eigenvalue modulus of ``closed_loop`` (< 1).
    residual : float
        Relative Frobenius residual of the DARE,
        ``||A'PA - P - A'PB(R+B'PB)^{-1}B'PA + Q|| / max(1, ||P||, ||Q||, ||A'PA||)``.
    """

    K: NDArray[np.float64]
    P: NDArray[np.float64]
    closed_loop: NDArray[np.float64]
    spectral_radius: float
    residual: float


def _rank(M: NDArray[np.float64], rtol: float) -> int:
    sv = np.linalg.svd(M, compute_uv=False)
    if sv.size == 0:
        return 0
    return int(np.sum(sv > rtol * max(1.0, float(sv[0]))))


def _check_stabilisable(A: NDArray[np.float64], B: NDArray[np.float64], rtol: float) -> None:
    """PBH test: rank [A - λI, B] = n for every eigenvalue λ of A with |λ| >= 1."""
    n = A.shape[0]
    eigs = np.linalg.eigvals(A)
    # Margin so that modes numerically on the unit circle are also tested: a mode with
    # |λ| = 1 - 1e-12 is not usefully "stable" and the DARE solver would fail on it.
    for lam in eigs[np.abs(eigs) >= 1.0 - 1e-9]:
        pencil = np.hstack([A - lam * np.eye(n), B.astype(np.complex128)])
        if _rank(pencil, rtol) < n:
            raise InvalidInputError(
                f"(A, B) is not stabilisable: the mode λ = {complex(lam):.6g} of `A` "
                f"(|λ| = {abs(lam):.6g} >= 1) is uncontrollable from `B` (PBH rank test)"
            )


def _check_psd(M: NDArray[np.float64], name: str, *, definite: bool) -> NDArray[np.float64]:
    scale = max(1.0, float(np.max(np.abs(M))))
    if not np.allclose(M, M.T, rtol=0.0, atol=_SYM_RTOL * scale):
        raise InvalidInputError(f"`{name}` must be symmetric; max |{name} - {name}'| = "
                                f"{float(np.max(np.abs(M - M.T))):.3g}")
    sym = 0.5 * (M + M.T)
    lam_min = float(np.min(np.linalg.eigvalsh(sym)))
    if definite and lam_min <= _SYM_RTOL * scale:
        raise InvalidInputError(
            f"`{name}` must be positive definite; smallest eigenvalue {lam_min:.3g}"
        )
    if not definite and lam_min < -_SYM_RTOL * scale:
        raise InvalidInputError(
            f"`{name}` must be positive semidefinite; smallest eigenvalue {lam_min:.3g}"
        )
    return sym


def lqr(
    A: ArrayLike,
    B: ArrayLike,
    Q: ArrayLike,
    R: ArrayLike,
    *,
    residual_tol: float = 1e-8,
    rank_rtol: float = 1e-10,
) -> LQRResult:
    """Compute the infinite-horizon discrete LQR gain ``u = K x``.

    Parameters
    ----------
    A : array_like, shape (nx, nx)
        State matrix.
    B : array_like, shape (nx, nu)
        Input matrix.
    Q : array_like, shape (nx, nx)
        State weight, symmetric positive semidefinite.
    R : array_like, shape (nu, nu)
        Input weight, symmetric positive definite.
    residual_tol : float, optional
        Largest accepted relative DARE residual (see :class:`LQRResult`).
    rank_rtol : float, optional
        Relative singular-value threshold of the PBH rank test.

    Returns
    -------
    LQRResult
        Gain, Riccati solution, closed loop and the two quality figures.

    Raises
    ------
    DimensionMismatchError
        If the shapes do not agree.
    InvalidInputError
        If Q/R are not symmetric PSD/PD, if ``(A, B)`` is not stabilisable (PBH test,
        checked before calling the solver), or if the solver returns a solution that is
        not stabilising or whose residual exceeds ``residual_tol``.

    Notes
    -----
    Implements the DARE of baselines.md §2.2 (the seed paper's Example 1 takes K and the
    terminal weight P from it) with :func:`scipy.linalg.solve_discrete_are` (generalised
    Schur method, cost O(nx^3)). The result is checked, not trusted: the closed loop must
    be Schur and the residual small. No approximation direction applies: K is exact up to
    round-off; downstream set computations use ``closed_loop`` as given.
    """
    Am = as_matrix(A, "A")
    nx = Am.shape[0]
    if Am.shape != (nx, nx):
        raise DimensionMismatchError(f"`A` must be square; got shape {Am.shape}")
    Bm = as_matrix(B, "B", rows=nx)
    nu = Bm.shape[1]
    Qm = _check_psd(as_matrix(Q, "Q", rows=nx, cols=nx), "Q", definite=False)
    Rm = _check_psd(as_matrix(R, "R", rows=nu, cols=nu), "R", definite=True)
    if not (np.isfinite(residual_tol) and residual_tol > 0):
        raise InvalidInputError(f"`residual_tol` must be finite and > 0; got {residual_tol!r}")

    _check_stabilisable(Am, Bm, rank_rtol)
    try:
        P = scipy.linalg.solve_discrete_are(Am, Bm, Qm, Rm)
    except (np.linalg.LinAlgError, ValueError) as exc:
        # Stabilisable (A, B) but a mode of A on the unit circle unobservable through Q:
        # the Hamiltonian pencil has unit-circle eigenvalues, no stabilising solution.
        raise InvalidInputError(
            f"the DARE for (A, B, Q, R) has no stabilising solution ({exc}); check that "
            "(Q^(1/2), A) has no unobservable mode on the unit circle"
        ) from exc
    P = 0.5 * (P + P.T)
    S = Rm + Bm.T @ P @ Bm
    BtPA = Bm.T @ P @ Am
    K = -np.linalg.solve(S, BtPA)
    AtPA = Am.T @ P @ Am
    res = AtPA - P - BtPA.T @ np.linalg.solve(S, BtPA) + Qm
    scale = max(1.0, float(np.linalg.norm(P)), float(np.linalg.norm(Qm)),
                float(np.linalg.norm(AtPA)))
    residual = float(np.linalg.norm(res)) / scale
    closed = Am + Bm @ K
    rho = float(np.max(np.abs(np.linalg.eigvals(closed))))
    if not rho < 1.0:
        raise InvalidInputError(
            f"the DARE solution is not stabilising: spectral radius of A + B K is {rho:.6g}"
        )
    if not residual <= residual_tol:
        raise InvalidInputError(
            f"the DARE solution is inaccurate: relative residual {residual:.3g} > "
            f"`residual_tol` = {residual_tol:.3g}"
        )
    _LOG.debug("lqr: spectral radius %.6g, residual %.3g", rho, residual)
    return LQRResult(
        K=freeze(K), P=freeze(P), closed_loop=freeze(closed), spectral_radius=rho,
        residual=residual,
    )
