"""One backward step of Lemma 4.1 (with erratum 2), shared by the tube, the horizon search
and the inner approximation.

Everything here works on H-representations only: a support evaluation of W_k per row for
the Pontryagin difference (6a), a constraint substitution for the pre-image (6b) and a
Fourier-Motzkin elimination of the input coordinates for the ``⊕ (-B_k U_k)`` part. No
matrix is inverted (A_k may be singular, Example 2), no vertex is enumerated and no
Minkowski sum is formed.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from selftrig.errors import EmptySetError
from selftrig.sets import Polytope
from selftrig.tolerance import Tolerance


def _fmt(v: NDArray[np.float64]) -> str:
    return "[" + ", ".join(f"{x:.4g}" for x in v) + "]"


def _width_witness(target: Polytope, W: Polytope) -> str:
    """Return ' (along d: width of W ... > width of target ...)' when a row shows it, else ''.

    The witness is only a hint for the message: emptiness of X ⊖ W can come from a
    combination of rows, then no single direction is reported.
    """
    if target.is_empty():
        return ""
    D = target.A
    try:
        wt = target.support(D) + target.support(-D)
        ww = W.support(D) + W.support(-D)
    except EmptySetError:  # pragma: no cover - W and target are non-empty here
        return ""
    bad = np.flatnonzero(ww > wt)
    if bad.size == 0:
        return ""
    i = int(bad[np.argmax((ww - wt)[bad])])
    return (f" (along {_fmt(D[i])} the width of W is {ww[i]:.4g} but the width of the "
            f"target is only {wt[i]:.4g})")


def robust_target(target: Polytope, W: Polytope, *, k: int, tol: Tolerance,
                  target_name: str | None = None) -> Polytope:
    """Return Q_{k+1} = X*_{k+1} ⊖ W_k (eq. (6a), erratum 2), minimal.

    Raises
    ------
    EmptySetError
        ``step=k`` when the difference is empty (the disturbance does not fit).

    Notes
    -----
    Exact: ``F x <= f - h_W(F')`` for the rows of X*_{k+1}; cost one support evaluation
    of W per row (closed form for boxes) plus the redundancy LPs of ``minimal``.
    """
    name = target_name or f"X*_{k + 1}"
    Q = target.pontryagin_difference(W)
    if Q.is_empty():
        raise EmptySetError(
            f"{name} ⊖ W_{k} is empty: the disturbance W_{k} is larger than the target set "
            f"{name}{_width_witness(target, W)}", step=k)
    return Q.minimal(tol)


def lifted(Q: Polytope, A: NDArray[np.float64], B: NDArray[np.float64], U: Polytope,
           within: Polytope | None = None) -> Polytope:
    """Return {(z, u) : A z + B u in Q, u in U, z in within} in R^{nx + nu} (no LP)."""
    nx, nu = B.shape
    rows = [np.hstack([Q.A @ A, Q.A @ B]), np.hstack([np.zeros((U.n_constraints, nx)), U.A])]
    rhs = [Q.b, U.b]
    if within is not None:
        rows.append(np.hstack([within.A, np.zeros((within.n_constraints, nu))]))
        rhs.append(within.b)
    return Polytope(np.vstack(rows), np.concatenate(rhs))


def predecessor(Q: Polytope, A: NDArray[np.float64], B: NDArray[np.float64], U: Polytope,
                *, within: Polytope | None, tol: Tolerance) -> Polytope:
    """Return P_k ∩ within with P_k = {z : exists u in U, A z + B u in Q} (eq. (6b)), minimal.

    Notes
    -----
    P_k = A^{-1}(Q ⊕ (-B U)) is the projection onto z of the lifted polyhedron
    {(z, u) : Q_A (A z + B u) <= Q_b, E u <= e}; the ``nu`` input coordinates are removed by
    Fourier-Motzkin with redundancy removal after each variable (``Polytope.eliminate``).
    Intersecting with ``within`` (X_k) *before* the elimination gives the same set,
    because X_k does not involve u, but keeps the lifted set bounded and prunes the rows of
    P_k that X_k makes redundant during the elimination instead of in a second pass.
    Exact up to floating point and the redundancy tolerance (a removed row can enlarge
    the set by at most ``tol.abs (1 + |b_i|)``, 1e-9 by default). Returns an empty
    polytope when the set is empty. Cost: per eliminated input, p q combined rows (p, q:
    rows with positive/negative coefficient) and one LP per surviving row.
    """
    nx, nu = B.shape
    L = lifted(Q, A, B, U, within)
    if L.is_empty():
        return Polytope.empty(nx)
    return L.eliminate(range(nx, nx + nu), tol).minimal(tol)


def empty_cause(Q: Polytope, A: NDArray[np.float64], B: NDArray[np.float64], U: Polytope,
                X: Polytope, *, k: int, x_name: str | None = None) -> str:
    """Explain why P_k ∩ X_k is empty (one feasibility LP): P_k itself, or the intersection."""
    xn = x_name or f"X_{k}"
    if lifted(Q, A, B, U).is_empty():
        return (f"the predecessor set P_{k} is empty: no input u in U_{k} brings "
                f"A_{k} z + B_{k} u into Q_{k + 1} = X*_{k + 1} ⊖ W_{k} for any state z")
    return (f"X*_{k} = P_{k} ∩ {xn} is empty: the states that can be steered robustly into "
            f"X*_{k + 1} (P_{k}) all violate the state constraints {xn}")
