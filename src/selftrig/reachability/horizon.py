"""The minimal horizon N for which x0 can reach the terminal set (Remark 3.2)."""

from __future__ import annotations

import logging
import time

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_vector
from selftrig.errors import EmptySetError, InfeasibleProblemError, InvalidInputError
from selftrig.reachability import _exact, _step
from selftrig.reachability._exact import CertificationError, ExactCertificate
from selftrig.reachability.tube import StepStats, TargetTube, resolve_margin
from selftrig.sets import Polytope, ProjectionTooLargeError
from selftrig.systems import Problem
from selftrig.tolerance import Tolerance, resolve

__all__ = ["BackwardSetsConvergedError", "minimal_horizon", "minimal_horizon_tube"]

logger = logging.getLogger(__name__)


class BackwardSetsConvergedError(InfeasibleProblemError):
    """The backward sets stopped changing without containing x0: no horizon works.

    Parameters
    ----------
    message : str
        The horizon at which S_j = S_{j-1} was detected, x0 and its best margin.
    status : object, optional
        Unused here (no optimisation proves it); kept from :class:`InfeasibleProblemError`.
    backend : str, optional
        Unused here (""); kept from :class:`InfeasibleProblemError`.
    step : int, optional
        The horizon j at which the backward sets converged.
    margin : float, optional
        As raised by :func:`minimal_horizon`: the smallest largest-constraint-violation of
        x0 over the backward sets S_1..S_j (positive, state units, unit-norm rows).
    """


def _certified_predecessor(
        Q: Polytope, A: NDArray[np.float64], B: NDArray[np.float64], U: Polytope,
        X: Polytope, *, j: int, tol: Tolerance, eps: float, certify: bool
) -> tuple[Polytope, ExactCertificate | None, str]:
    """S_j = Pre(Q) ∩ X, certified vertex by vertex as the tube's exact steps are.

    The same construction and certificate as an exact step of
    :func:`selftrig.reachability.compute_tube` (``_exact.certify_set``: every vertex of
    S_j has an input in the tightened U that reaches the tightened Q), recomputed by the
    other exact methods when the certificate fails, else :class:`CertificationError`.
    Returns ``(S_j, certificate or None, projection method)``.
    """
    info = _step.predecessor_info(Q, A, B, U, within=X, tol=tol, margin=eps)
    S = info.set
    if S.is_empty() or not certify:
        return S, None, info.method
    Ut = _step.tighten(U, eps)
    cert = _exact.certify_set(S, Q, A, B, Ut, X, k=j, margin=eps, tol=tol,
                              lifted_vertices=info.lifted_vertices, witness=info.witness,
                              method=info.method)
    failed = [cert]
    tried = {info.method} | ({"vertices"} if info.method == "adjacency" else set())
    for m in _step.METHODS:
        if cert.ok:
            break
        if m in tried:
            continue
        tried.add(m)
        logger.warning("S_%d (%s) failed its certificate (slack %.3g); recomputing it by %s",
                       j, cert.method, cert.worst_slack, m)
        try:
            info = _step.predecessor_info(Q, A, B, U, within=X, tol=tol, margin=eps,
                                          prefer=m, exclude=tuple(tried - {m}))
        except (ProjectionTooLargeError, ValueError):
            continue
        tried.add(info.method)
        S = info.set
        cert = _exact.certify_set(S, Q, A, B, Ut, X, k=j, margin=eps, tol=tol,
                                  lifted_vertices=info.lifted_vertices,
                                  witness=info.witness, method=info.method)
        failed.append(cert)
    if not cert.ok:
        detail = "; ".join(f"{c.method}: {c.worst_slack:.3g}" for c in failed)
        raise CertificationError(
            f"the {j}-step set S_{j} of the horizon search failed its vertex certificate "
            f"with every exact method (worst relative slack {detail}; required >= "
            f"-{cert.threshold:.3g}): the set would be unsafe", step=j,
            slack=min(c.worst_slack for c in failed))
    return S, cert, info.method


def _search(A: ArrayLike, B: ArrayLike, *, U: Polytope, W: Polytope, X: Polytope,
            terminal: Polytope, x0: ArrayLike, max_horizon: int, tol: Tolerance | None,
            eps: float, certify: bool = True
            ) -> tuple[Problem, list[Polytope], list[Polytope], list[float],
                       list[ExactCertificate | None], list[str]]:
    if int(max_horizon) != max_horizon or max_horizon < 1:
        raise InvalidInputError(f"`max_horizon` must be an integer >= 1; got {max_horizon!r}")
    t = resolve(tol)
    # horizon 1 problem: validates shapes, compactness and x0 once
    base = Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=terminal, horizon=1, x0=x0)
    Am, Bm = base.A[0], base.B[0]
    x = as_vector(x0, "x0", size=base.nx)
    # S[j] = states that can be steered robustly into `terminal` in j steps inside X,
    # i.e. X*_0 of the horizon-j problem (and X*_{N-j} of any longer one)
    S = [terminal.minimal(t)]
    Qs: list[Polytope] = []
    secs = [0.0]
    certs: list[ExactCertificate | None] = [None]
    methods = [""]
    best = -np.inf
    for j in range(1, int(max_horizon) + 1):
        t0 = time.perf_counter()
        try:
            Q = _step.robust_target(S[-1], W, k=0, tol=t,
                                    target_name=f"S_{j - 1} (the {j - 1}-step set)",
                                    margin=eps)
            Sj, cj, mj = _certified_predecessor(Q, Am, Bm, U, X, j=j, tol=t, eps=eps,
                                                certify=certify)
            if Sj.is_empty():
                raise EmptySetError(_step.empty_cause(Q, Am, Bm, _step.tighten(U, eps), X,
                                                      k=0, x_name="X"), step=0)
        except EmptySetError as exc:
            raise InfeasibleProblemError(
                f"no horizon works: the set of states that reach the terminal set robustly "
                f"in {j} steps is empty ({exc})", step=j,
                margin=None if not np.isfinite(best) else best) from exc
        S.append(Sj)
        Qs.append(Q)
        certs.append(cj)
        methods.append(mj)
        secs.append(time.perf_counter() - t0)
        margin = -float(Sj.violation(x))
        best = max(best, margin)
        logger.debug("horizon %d: %d facets, margin of x0 %.4g", j, Sj.n_constraints, margin)
        if margin >= 0.0:  # exact membership: the horizon must be one Algorithm 1 can act on
            return base, S, Qs, secs, certs, methods
        if Sj.is_equivalent(S[-2], t):
            raise BackwardSetsConvergedError(
                f"no horizon works: the backward sets converged after {j} steps (S_{j} equals "
                f"S_{j - 1}) without containing x0 = {_step._fmt(x)}; best margin "
                f"{best:.6g} (largest constraint violation {-best:.6g})",
                step=j, margin=best)
    raise InfeasibleProblemError(
        f"x0 = {_step._fmt(x)} cannot reach the terminal set robustly within "
        f"`max_horizon` = {max_horizon} steps; best margin {best:.6g} (largest constraint "
        f"violation {-best:.6g}) of x0 in the backward sets", step=int(max_horizon),
        margin=best)


def minimal_horizon(A: ArrayLike, B: ArrayLike, *, U: Polytope, W: Polytope, X: Polytope,
                    terminal: Polytope, x0: ArrayLike, max_horizon: int = 200,
                    tol: Tolerance | None = None, margin: float | None = None,
                    certify: bool = True) -> int:
    """Return the smallest N >= 1 with x0 in X*_0 of the time-invariant problem (Remark 3.2).

    Parameters
    ----------
    A, B : array_like
        The time-invariant dynamics x+ = A x + B u + w.
    U, W, X, terminal : Polytope
        Input set, disturbance set, state constraint (X_0..X_{N-1}) and X_N.
    x0 : array_like
        The initial state.
    max_horizon : int
        Largest horizon tried.
    tol : Tolerance, optional
        Tolerance policy of the set operations and of the convergence test
        (:data:`selftrig.tolerance.DEFAULT_TOL` when None).
    margin : float, optional
        The tube margin ε (default :data:`selftrig.reachability.DEFAULT_MARGIN`), as in
        :func:`selftrig.reachability.compute_tube`: the search runs on the tightened
        problem, so the horizon found is one whose tube the controller can act on.
    certify : bool
        Certify every backward set S_j vertex by vertex, as the exact steps of
        :func:`~selftrig.reachability.compute_tube` are (default True).

    Returns
    -------
    int
        The smallest N with x0 in X*_0 (exact membership, no tolerance slack).

    Raises
    ------
    BackwardSetsConvergedError
        (an InfeasibleProblemError) when S_j = S_{j-1} (up to ``tol.feas``) without x0
        inside: then S_i = S_j for all i > j and no horizon works.
    InfeasibleProblemError
        Past ``max_horizon`` (``.margin`` = the smallest largest-violation reached), or
        when a backward set is empty (chained to the EmptySetError).
    CertificationError
        When a backward set fails its vertex certificate with every exact method.
    ProjectionTooLargeError
        When a backward set is too large for the exact method (memory guard, row limit).

    Notes
    -----
    Incremental: for a time-invariant system X*_0 of horizon N is S_N, the set "N steps
    before the terminal set" (S_0 = terminal, S_{j+1} = Pre(S_j ⊖ W) ∩ X), so horizon
    N + 1 costs one more backward step of Lemma 4.1, never a recomputation. Convergence
    is declared with the tolerant equivalence test, so a sequence that still grows by
    less than ``tol.feas`` per step is treated as converged.
    """
    _, S, *_ = _search(A, B, U=U, W=W, X=X, terminal=terminal, x0=x0,
                       max_horizon=max_horizon, tol=tol, eps=resolve_margin(margin),
                       certify=certify)
    return len(S) - 1


def minimal_horizon_tube(A: ArrayLike, B: ArrayLike, *, U: Polytope, W: Polytope,
                         X: Polytope, terminal: Polytope, x0: ArrayLike,
                         max_horizon: int = 200, tol: Tolerance | None = None,
                         margin: float | None = None, certify: bool = True) -> TargetTube:
    """Return the TargetTube of the minimal horizon (same search as :func:`minimal_horizon`).

    The sets are reused from the search: X*_k of horizon N is S_{N-k}; ``margin`` as in
    :func:`minimal_horizon` (recorded in ``TargetTube.margin``).

    Parameters
    ----------
    A, B : array_like
        The time-invariant dynamics x+ = A x + B u + w.
    U, W, X, terminal : Polytope
        Input set, disturbance set, state constraint (X_0..X_{N-1}) and X_N.
    x0 : array_like
        The initial state.
    max_horizon : int, default 200
        Largest horizon tried.
    tol : Tolerance, optional
        As in :func:`minimal_horizon`.
    margin : float, optional
        The tube margin ε, as in :func:`minimal_horizon`.
    certify : bool
        Certify every set vertex by vertex (default True), exactly as an exact step of
        :func:`~selftrig.reachability.compute_tube`.

    Returns
    -------
    TargetTube
        The exact tube of the horizon-N problem (``method="exact"``);
        ``certificates[k]`` is the :class:`~selftrig.reachability.ExactCertificate` of
        X*_k (None for X*_N or with ``certify=False``), ``stats[k].certified_slack`` its
        worst slack, ``stats[k].projection`` the elimination used and
        ``stats[k].seconds`` the time of the search step that built X*_k.

    Raises
    ------
    BackwardSetsConvergedError, InfeasibleProblemError, CertificationError
        As in :func:`minimal_horizon`.
    ProjectionTooLargeError
        As in :func:`minimal_horizon`.
    """
    eps = resolve_margin(margin)
    _, S, Qs, secs, certs, methods = _search(A, B, U=U, W=W, X=X, terminal=terminal, x0=x0,
                                             max_horizon=max_horizon, tol=tol, eps=eps,
                                             certify=certify)
    N = len(S) - 1
    problem = Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=terminal, horizon=N, x0=x0)
    sets = tuple(S[N - k] for k in range(N + 1))
    Q = tuple(Qs[N - 1 - k] for k in range(N))
    cert_k = tuple(certs[N - k] for k in range(N + 1))
    stats = tuple(StepStats(k, sets[k].n_constraints, secs[N - k], projection=methods[N - k],
                            certified_slack=None if c is None else c.worst_slack)
                  for k, c in enumerate(cert_k))
    return TargetTube(problem=problem, sets=sets, stats=stats, Q=Q, margin=eps,
                      method="exact", certificates=cert_k)
