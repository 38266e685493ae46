"""Exact backward steps with a safety certificate (issue #11) and convergence detection.

One exact step of Lemma 4.1 (erratum 2) is :func:`selftrig.reachability._step.predecessor_info`
(Pontryagin difference, then the cheapest exact elimination of the inputs). This module
adds what makes it *provably* safe in floating point and cheap on long horizons:

* :func:`certify_set` -- the safety direction of X*_k ⊆ {z : ∃u ∈ U_k, A_k z + B_k u ∈
  Q_{k+1}} ∩ X_k, checked at every vertex of the computed set (a too-large set is a
  safety bug; a too-small one is only conservative, so only this direction is checked).
  By convexity of the lifted set, a certificate at the vertices covers the whole set.
* :func:`same_rows` / :func:`same_step_data` -- X*_k = X*_{k+1} on a time-invariant
  stretch, after which every earlier set of the stretch is the same object.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from selftrig.errors import SelfTrigError, SolverError, UnboundedSetError
from selftrig.optim import LPModel, Status
from selftrig.sets import Polytope
from selftrig.systems import Problem
from selftrig.tolerance import Tolerance

__all__ = [
    "CertificationError",
    "ExactCertificate",
    "certify_set",
    "certify_threshold",
    "same_rows",
    "same_step_data",
]

logger = logging.getLogger(__name__)

#: relative tolerance of :func:`same_rows` (rows and right-hand sides of two minimal
#: H-forms); the equality is only a trigger, the certificate decides soundness
_SAME_ROWS_REL = 1e-9


class CertificationError(SelfTrigError, RuntimeError):
    """An exact backward set failed its safety certificate even after recomputation.

    Parameters
    ----------
    message : str
        Which step, which vertex, how much.
    step : int
        The step k of X*_k.
    slack : float
        The worst certified relative slack (negative: some vertex has no input that
        reaches the tightened target).
    """

    def __init__(self, message: str, *, step: int, slack: float) -> None:
        super().__init__(message)
        self.step = step
        self.slack = slack


@dataclass(frozen=True)
class ExactCertificate:
    """The vertex certificate of one exact set X*_k (k < N).

    Attributes
    ----------
    k : int
        The step.
    vertices : int
        Number of vertices of X*_k checked.
    worst_slack : float
        ``min`` over the vertices v of ``max_u min_i s_i(v, u)`` where ``s_i`` are the
        relative slacks ``(b_i - row_i) / (1 + |b_i|)`` of the tightened target rows
        (``A_k v + B_k u``), the tightened input rows (u) and the state rows X_k (v),
        evaluated in floating point at the input found (not the LP's value).
    threshold : float
        The certificate holds when ``worst_slack >= -threshold`` (see
        :func:`certify_threshold`).
    lp_solves : int
        Vertices that needed an LP (the others were certified by the witness input of
        the lifted vertex they came from).
    seconds : float
        Wall-clock time of the certificate.
    method : str
        The projection that produced the certified set.
    """

    k: int
    vertices: int
    worst_slack: float
    threshold: float
    lp_solves: int
    seconds: float
    method: str

    @property
    def ok(self) -> bool:
        """Whether the certificate holds."""
        return self.worst_slack >= -self.threshold


def certify_threshold(margin: float, tol: Tolerance) -> float:
    """Relative slack the certificate may lose: ``margin / 4`` (``tol.abs`` if margin = 0).

    With the tube margin ε the controller accepts a solver point whose slack on the
    tightened rows is ``>= -ε/2 (1 + |b|)`` (HELPERS.md "Tube margin"); certifying every
    vertex to ``-ε/4`` leaves the other quarter to the controller's solver. Without a
    margin the best float can certify is the redundancy tolerance ``tol.abs``.
    """
    return margin / 4.0 if margin > 0.0 else tol.abs


def _rel_slack(A: NDArray[np.float64], b: NDArray[np.float64], Y: NDArray[np.float64]
               ) -> NDArray[np.float64]:
    """Row-wise ``min_i (b_i - a_i'y) / (1 + |b_i|)`` for the rows y of Y."""
    if A.shape[0] == 0:
        return np.full(Y.shape[0], np.inf)
    out: NDArray[np.float64] = ((b[None, :] - Y @ A.T) / (1.0 + np.abs(b))[None, :]).min(axis=1)
    return out


def _slack(  # noqa: PLR0917 - the step's data in the order of Lemma 4.1
        V: NDArray[np.float64], Ut: NDArray[np.float64], A: NDArray[np.float64],
        B: NDArray[np.float64], Q: Polytope, U: Polytope, X: Polytope | None
) -> NDArray[np.float64]:
    s = np.minimum(_rel_slack(np.asarray(Q.A), np.asarray(Q.b), V @ A.T + Ut @ B.T),
                   _rel_slack(np.asarray(U.A), np.asarray(U.b), Ut))
    if X is not None:
        s = np.minimum(s, _rel_slack(np.asarray(X.A), np.asarray(X.b), V))
    return s


def _best_inputs(V: NDArray[np.float64], A: NDArray[np.float64], B: NDArray[np.float64],
                 Q: Polytope, U: Polytope) -> tuple[NDArray[np.float64], int]:
    """For each vertex v, the input maximising the smallest relative slack (one LP each).

    LP in (u, t): max t s.t. ``F B u + t (1 + |f|) <= f - F A v``, ``E u + t (1 + |e|) <= e``,
    ``t <= 1``; one warm-started model, only the target right-hand side changes per vertex.
    """
    nu = B.shape[1]
    F, f = np.asarray(Q.A), np.asarray(Q.b)
    E, e = np.asarray(U.A), np.asarray(U.b)
    sf, se = 1.0 + np.abs(f), 1.0 + np.abs(e)
    G = np.vstack([np.hstack([F @ B, sf[:, None]]), np.hstack([E, se[:, None]])])
    ub = np.full(nu + 1, np.inf)
    ub[-1] = 1.0
    model = LPModel(G, np.concatenate([f, e]),
                    bounds=(np.full(nu + 1, -np.inf), ub))
    # tight tolerances: the slack sought is ~0 at a boundary vertex, the default 1e-7
    # would leave the point 1e-8 off (the polish below removes the rest)
    for opt in ("primal_feasibility_tolerance", "dual_feasibility_tolerance"):
        model._session.set(opt, 1e-10)
    c = np.zeros(nu + 1)
    c[-1] = 1.0
    out = np.full((V.shape[0], nu), np.nan)
    FA = V @ (F @ A).T
    for i in range(V.shape[0]):
        rhs = np.concatenate([f - FA[i], e])
        model.set_rhs(rhs)
        res = model.maximize(c)
        if res.status is Status.OPTIMAL and res.x is not None:
            out[i] = _polish(G, rhs, res.x)[:nu]
        elif res.status is not Status.INFEASIBLE:
            raise SolverError(f"certificate LP failed at vertex {i}: {res.status.value} "
                              f"({res.message})", status=res.status, backend=res.backend)
    return out, V.shape[0]


def _polish(G: NDArray[np.float64], rhs: NDArray[np.float64], y: NDArray[np.float64]
            ) -> NDArray[np.float64]:
    """Return the better of y and the basic solution of the rows most active at y.

    The LP point carries the solver's feasibility tolerance, far coarser than the
    certificate threshold (2.5e-9): the boundary vertices of X*_k have a best slack of
    exactly 0, so a raw LP point can look infeasible by 1e-8. The optimum of
    ``max t s.t. G y <= rhs`` is a basic solution: the ``n_u + 1`` linearly independent
    rows of smallest scaled residual at y, solved as equalities, recover it to machine
    precision. The better point by the smallest scaled slack is returned (the caller
    re-evaluates it, so a wrong refinement is harmless).
    """
    n = G.shape[1]
    scale = 1.0 + np.abs(rhs)
    order = np.argsort((rhs - G @ y) / scale)
    basis: list[int] = []
    for i in order[: 8 * n + 8]:
        trial = [*basis, int(i)]
        if np.linalg.matrix_rank(G[trial], tol=1e-9) == len(trial):
            basis = trial
            if len(basis) == n:
                break
    if len(basis) < n:
        return y
    try:
        z = np.asarray(np.linalg.solve(G[basis], rhs[basis]), dtype=np.float64)
    except np.linalg.LinAlgError:
        return y

    def score(v: NDArray[np.float64]) -> float:
        return float(((rhs - G[:, :-1] @ v[:-1]) / scale).min())
    return z if np.all(np.isfinite(z)) and score(z) > score(y) else y


def _vertices(S: Polytope) -> NDArray[np.float64]:
    """Vertices of S, checked to touch every facet (a missed vertex would hide a fault)."""
    V = np.asarray(S.vertices())
    if V.shape[0] == 0:
        return V
    A, b = np.asarray(S.A), np.asarray(S.b)
    gap = (b - (V @ A.T).max(axis=0)) / (1.0 + np.abs(b))
    if np.any(gap > 1e-7):
        # some facet is touched by no vertex: the enumeration is incomplete; use cdd
        V = np.asarray(S.vertices(backend="cdd"))
    return V


def certify_set(  # noqa: PLR0917 - the step's data in the order of Lemma 4.1
        S: Polytope, Q: Polytope, A: NDArray[np.float64], B: NDArray[np.float64],
                U: Polytope, X: Polytope | None, *, k: int, margin: float, tol: Tolerance,
                lifted_vertices: NDArray[np.float64] | None = None,
                witness: Callable[[NDArray[np.float64], NDArray[np.float64]],
                                  NDArray[np.float64]] | None = None,
                method: str = "") -> ExactCertificate:
    """Certify the safety direction of one backward step at the vertices of S.

    Parameters
    ----------
    S : Polytope
        The computed X*_k (compact).
    Q : Polytope
        The tightened robust target Q_{k+1} the step used.
    A, B : ndarray
        A_k, B_k.
    U : Polytope
        The tightened input set U_k the step used.
    X : Polytope or None
        X_k (checked at the vertices too), or None.
    lifted_vertices : ndarray, optional
        The lifted vertices (z, u) of the vertex route: a vertex of S is the z part of
        one of them, whose u part is tried first (no LP when it certifies).
    witness : callable, optional
        ``witness(V, A) -> inputs`` (nan rows where it has none), e.g. the
        :class:`~selftrig.reachability._step.SumWitness` of the Minkowski route; tried
        before the LPs.

    Returns
    -------
    ExactCertificate
        ``ok`` tells whether it holds; the caller decides what to do otherwise.

    Notes
    -----
    Claim certified: every vertex v of S has an input u with relative slack
    ``>= -threshold`` on the tightened target rows (of ``A v + B u``), the tightened
    input rows and the rows of X_k. The slack is evaluated in floating point at the u
    found (a witness, not a solver's claim), so the LP's tolerances do not enter the
    certificate; the vertices themselves come from qhull (or cdd when qhull's set misses
    a facet) with errors ~1e-13, well inside the threshold. Convexity extends the claim
    from the vertices to S. Cost: one vertex enumeration of S in dimension n_x, one
    nearest-neighbour query per vertex, one small LP (n_u + 1 variables) per vertex
    that the witness does not settle.
    """
    t0 = time.perf_counter()
    thr = certify_threshold(margin, tol)
    nx, nu = B.shape
    try:
        V = _vertices(S)
    except UnboundedSetError as exc:
        raise CertificationError(f"X*_{k} cannot be certified: {exc}", step=k,
                                 slack=-np.inf) from exc
    except SolverError as exc:  # no vertex list could be proven complete
        raise CertificationError(
            f"X*_{k} cannot be certified: its vertices could not be enumerated completely "
            f"({exc}); use method='inner' or 'auto' (problem file: [tube] method = \"auto\", "
            f"CLI: --tube-method auto)", step=k, slack=-np.inf) from exc
    s = np.full(V.shape[0], -np.inf)
    Ut = np.zeros((V.shape[0], nu))
    if lifted_vertices is not None and lifted_vertices.shape[0] and V.shape[0]:
        from scipy.spatial import cKDTree

        _, idx = cKDTree(lifted_vertices[:, :nx]).query(V)
        Ut = lifted_vertices[idx, nx:]
        s = _slack(V, Ut, A, B, Q, U, X)
    if witness is not None and V.shape[0]:
        Uw = witness(V, A)
        okw = ~np.isnan(Uw).any(axis=1)
        if okw.any():
            sw = np.full(V.shape[0], -np.inf)
            sw[okw] = _slack(V[okw], Uw[okw], A, B, Q, U, X)
            s = np.maximum(s, sw)
    # a witness slack a little below 0 is often the witness's own rounding (barycentric
    # weights), not the set's: those vertices get the LP too, for an honest worst slack
    bad = np.flatnonzero(s < -0.1 * thr)
    lp = 0
    if bad.size:
        Ub, lp = _best_inputs(V[bad], A, B, Q, U)
        ok = ~np.isnan(Ub).any(axis=1)
        sb = np.full(bad.size, -np.inf)
        if ok.any():
            sb[ok] = _slack(V[bad][ok], Ub[ok], A, B, Q, U, X)
        better = sb > s[bad]
        s[bad[better]] = sb[better]
    worst = float(s.min()) if s.size else float("inf")
    cert = ExactCertificate(k=k, vertices=int(V.shape[0]), worst_slack=worst, threshold=thr,
                            lp_solves=lp, seconds=time.perf_counter() - t0, method=method)
    if not cert.ok:
        i = int(np.argmin(s))
        logger.warning("X*_%d failed its vertex certificate: vertex %s has relative slack "
                       "%.3g < -%.3g", k, np.array2string(V[i], precision=6), worst, thr)
    return cert


def same_rows(P: Polytope, R: Polytope) -> bool:
    """Whether two minimal H-forms have the same rows (any order), to ~1e-9 relative."""
    if P is R:
        return True
    if P.dim != R.dim or P.n_constraints != R.n_constraints:
        return False
    if P.n_constraints == 0:
        return True
    Mp = np.hstack([np.asarray(P.A), np.asarray(P.b)[:, None]])
    Mr = np.hstack([np.asarray(R.A), np.asarray(R.b)[:, None]])
    op = np.lexsort(np.round(Mp[:, ::-1], 6).T)
    orr = np.lexsort(np.round(Mr[:, ::-1], 6).T)
    Mp, Mr = Mp[op], Mr[orr]
    scale = 1.0 + np.abs(Mp[:, -1:])
    return bool(np.all(np.abs(Mp - Mr) <= _SAME_ROWS_REL * scale))


def _same_array(a: NDArray[np.float64], b: NDArray[np.float64]) -> bool:
    return a is b or (a.shape == b.shape and bool(np.array_equal(a, b)))


def _same_set(P: Polytope, R: Polytope) -> bool:
    return P is R or (_same_array(np.asarray(P.A), np.asarray(R.A))
                      and _same_array(np.asarray(P.b), np.asarray(R.b)))


def same_step_data(problem: Problem, k: int, j: int) -> bool:
    """Whether steps k and j have identical data (A, B, U, W, X), exactly (no tolerance)."""
    return (_same_array(problem.A[k], problem.A[j]) and _same_array(problem.B[k], problem.B[j])
            and _same_set(problem.U[k], problem.U[j]) and _same_set(problem.W[k], problem.W[j])
            and _same_set(problem.X[k], problem.X[j]))
