"""One backward step of Lemma 4.1 (with erratum 2), shared by the tube, the horizon search
and the inner approximation.

A support evaluation of W_k per row for the Pontryagin difference (6a), a constraint
substitution for the pre-image (6b) and an exact elimination of the input coordinates for
the ``⊕ (-B_k U_k)`` part (Fourier-Motzkin, or the image of the lifted vertices when FM
would explode; :func:`selftrig.sets._projection.eliminate_auto`). No matrix is inverted
(A_k may be singular, Example 2) and no Minkowski sum is formed.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from selftrig.errors import EmptySetError
from selftrig.sets import (
    DEFAULT_ROW_LIMIT,
    Polytope,
    ProjectionBudgetError,
    ProjectionTooLargeError,
    eliminate_auto,
)
from selftrig.tolerance import Tolerance

logger = logging.getLogger(__name__)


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


def tighten(P: Polytope, margin: float) -> Polytope:
    """Return ``{x : a_i'x <= b_i - margin (1 + |b_i|)}`` for the (unit) rows of P.

    The robust-float margin of the tube (HELPERS.md "Tube margin"): a point of the
    tightened set has slack at least ``margin (1 + |b_i|)`` on every row of P, so a solver
    point that violates the tightened rows by less than half of that is still strictly
    inside P. ``margin = 0`` returns P itself. Direction: the result is a subset of P.
    """
    if margin == 0.0 or P.n_constraints == 0:
        return P
    b = np.asarray(P.b)
    return Polytope(np.array(P.A), b - margin * (1.0 + np.abs(b)))


def robust_target(target: Polytope, W: Polytope, *, k: int, tol: Tolerance,
                  target_name: str | None = None, margin: float = 0.0) -> Polytope:
    """Return Q_{k+1} = X*_{k+1} ⊖ W_k (eq. (6a), erratum 2), minimal, tightened by margin.

    Raises
    ------
    EmptySetError
        ``step=k`` when the difference is empty (the disturbance does not fit).

    Notes
    -----
    Exact: ``F x <= f - h_W(F')`` for the rows of X*_{k+1}; cost one support evaluation
    of W per row (closed form for boxes) plus the redundancy LPs of ``minimal``. With
    ``margin`` = ε > 0 the rows of the minimal H-form are then tightened by
    ``ε (1 + |f - h_W(F')|)`` (:func:`tighten`): a subset, toward safety.
    """
    name = target_name or f"X*_{k + 1}"
    Q = target.pontryagin_difference(W)
    if Q.is_empty():
        raise EmptySetError(
            f"{name} ⊖ W_{k} is empty: the disturbance W_{k} is larger than the target set "
            f"{name}{_width_witness(target, W)}", step=k)
    Q = Q.minimal(tol)
    if margin > 0.0:
        Q = tighten(Q, margin)
        if Q.is_empty():
            raise EmptySetError(
                f"{name} ⊖ W_{k} tightened by the tube margin {margin:.3g} (1 + |b|) is "
                f"empty: the target set is thinner than the margin; lower `margin` or "
                f"enlarge {name}", step=k)
        Q = Q.minimal(tol)
    return Q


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


@dataclass(frozen=True)
class Predecessor:
    """The result of one predecessor computation (eq. (6b)).

    Attributes
    ----------
    set : Polytope
        P_k ∩ within (minimal; empty polytope if empty).
    method : str
        The elimination used ("fourier-motzkin", "vertices", "adjacency", "none").
    lifted_vertices : ndarray or None
        For the vertex route, the vertices (z, u) of the lifted set: every vertex of
        ``set`` is the z part of one of them, and its u part is an input that works.
    lifted_rows : int
        Rows of the lifted system (the size estimate of the step).
    witness : SumWitness or None
        For the Minkowski route, a function giving candidate inputs for points of P_k.
    """

    set: Polytope
    method: str
    lifted_vertices: NDArray[np.float64] | None
    lifted_rows: int
    witness: SumWitness | None = None


#: largest state dimension for the Minkowski route (a convex hull in n_x dimensions)
MINKOWSKI_MAX_DIM = 7
#: largest number of summed points |V(Q)| |V(U)| for the Minkowski route
MINKOWSKI_MAX_POINTS = 2_000_000
#: the exact methods of one step, in the order tried after the preferred one fails
METHODS = ("minkowski", "vertices", "fourier-motzkin")


def minkowski_predecessor(  # noqa: PLR0917 - the step's data in the order of Lemma 4.1
        Q: Polytope, A: NDArray[np.float64], B: NDArray[np.float64], U: Polytope,
        within: Polytope, tol: Tolerance) -> tuple[Polytope, SumWitness | None] | None:
    """P_k ∩ within through the Minkowski sum M = Q ⊕ (-B U), all in n_x dimensions.

    Returns ``(P, witness)`` (see :class:`SumWitness`), or ``None`` when the route
    declines (a vertex enumeration fails, too many points). Raises
    :class:`selftrig.sets.ProjectionTooLargeError` *before* any large qhull call when the
    estimated hull of the sums (or Q's vertex check) exceeds the memory budget
    (``guard_vertex_hull`` and ``guard_hull`` of :mod:`selftrig.sets._projection`).

    Notes
    -----
    P_k = {z : A z ∈ Q ⊕ (-B U)} (eq. (6b) without the inverse of A). M is the convex
    hull of the sums ``q - B u`` of the vertices of Q and of U (exact: the vertices of a
    Minkowski sum are sums of vertices), one qhull hull in n_x dimensions; the pre-image
    is the row substitution ``G A z <= g`` (A may be singular) and ``within`` is
    intersected before the redundancy removal. Compared with eliminating u from the
    lifted set in n_x + n_u dimensions (Fourier-Motzkin or its vertices), no
    intermediate system is larger than the answer, and qhull works in the smaller and
    better-conditioned dimension (the lifted route fails with qhull "wide merge" errors
    on the issue #14 reproducer). Floating point: vertices of Q and U come from qhull
    (verified against their H-forms), the hull offsets are qhull's (~1e-13); a missed
    vertex can only shrink the result (toward safety), and the tube's vertex certificate
    checks the result independently. Cost: two vertex enumerations (n_x, n_u dims), one
    hull of ``|V(Q)| |V(U)|`` points, one redundancy removal in n_x dimensions.
    """
    from selftrig.errors import SolverError, UnboundedSetError
    from selftrig.sets import hrep_of_points
    from selftrig.sets._projection import guard_hull, guard_vertex_hull

    nx = A.shape[0]
    if nx > MINKOWSKI_MAX_DIM:
        return None
    try:
        VU = np.asarray(U.vertices())
        if nx >= 2 and Q.is_bounded():
            # before Q's own (uninterruptible) vertex check and the hull of the sums:
            # raises ProjectionTooLargeError when the sum's hull would not fit in memory
            guard_vertex_hull(np.asarray(Q.A), np.asarray(Q.b), tol,
                              multiplier=max(1, VU.shape[0]),
                              what="the Minkowski sum Q ⊕ (-B U)")
        VQ = np.asarray(Q.vertices())
    except (ProjectionTooLargeError, ProjectionBudgetError):
        raise  # the guards' refusals are RuntimeErrors too: not a decline of the route
    except (SolverError, UnboundedSetError, RuntimeError):  # cdd: RuntimeError ("GMP")
        return None
    if VQ.shape[0] == 0 or VU.shape[0] == 0:
        return Polytope.empty(nx), None
    if VQ.shape[0] * VU.shape[0] > MINKOWSKI_MAX_POINTS:
        return None
    if nx >= 2:
        guard_hull(VQ.shape[0] * VU.shape[0], nx, "the Minkowski sum Q ⊕ (-B U)")
    pts = (VQ[:, None, :] - (VU @ B.T)[None, :, :]).reshape(-1, nx)
    uidx = np.tile(np.arange(VU.shape[0]), VQ.shape[0])
    witness: SumWitness | None = None
    try:
        hull = _hull(pts) if nx >= 2 else None
        if hull is not None:
            G, g, simplices = hull
            witness = SumWitness(pts, VU[uidx], G, g, simplices)
        else:
            G, g, _ = hrep_of_points(pts, tol)
    except (QhullError, ValueError):
        try:
            G, g, _ = hrep_of_points(pts, tol)  # lower-dimensional sum: slabs
        except SolverError:
            return None
    rows = np.vstack([G @ A, np.asarray(within.A)])
    rhs = np.concatenate([g, np.asarray(within.b)])
    return Polytope._raw(rows, rhs).minimal(tol), witness


@dataclass(frozen=True)
class SumWitness:
    """Inputs for the points of P_k from the Minkowski sum M = conv{q_i - B u_j}.

    For z with ``y = A z`` in M, write ``y = (1 - θ) c + θ y_f`` with ``c`` the mean of
    the summed points (whose decomposition is the mean of their inputs) and ``y_f`` on a
    (triangulated) facet of M, a convex combination of that facet's points: the same
    weights on the inputs give ``u`` with ``A z + B u`` a convex combination of the
    ``q_i``, hence in Q. The certificate re-evaluates ``A z + B u`` against Q's rows, so
    this is only a fast way to *find* a witness (no LP), never part of the proof.
    """

    points: NDArray[np.float64]
    inputs: NDArray[np.float64]
    G: NDArray[np.float64]
    g: NDArray[np.float64]
    simplices: NDArray[np.intp]

    def __call__(self, V: NDArray[np.float64], A: NDArray[np.float64]) -> NDArray[np.float64]:
        """Return one candidate input per row of V (nan where none was found).

        Cost: one nearest-point query per row (a vertex of P_k off the boundary of X_k
        maps onto a summed point, whose input is the witness), then for the others one
        (rows x facets) product and a batched (n_x-1)-square solve per row and per tied
        facet (:func:`_barycentric`; no SVD).
        """
        from scipy.spatial import cKDTree

        c = self.points.mean(axis=0)
        uc = self.inputs.mean(axis=0)
        Y = V @ A.T
        out = np.full((V.shape[0], self.inputs.shape[1]), np.nan)
        denom = self.g - self.G @ c
        if np.any(denom <= 0):
            return out
        # the image of a vertex of P_k not on X_k's boundary is a vertex of M, i.e. one of
        # the summed points: its own input is the witness (most vertices, no facet search)
        dist, near = cKDTree(self.points).query(Y)
        hit = dist <= 1e-12 * (1.0 + np.abs(Y).max(axis=1))
        out[hit] = self.inputs[near[hit]]
        rest = np.flatnonzero(~hit)
        step = max(1, 4_000_000 // max(1, self.G.shape[0]))
        for s0 in range(0, rest.size, step):
            rows = rest[s0:s0 + step]
            Yb = Y[rows]
            D = ((Yb - c) @ self.G.T) / denom
            f = np.argmax(D, axis=1)
            th = D[np.arange(D.shape[0]), f]
            good = np.isfinite(th) & (th <= 1.0 + 1e-9)
            inner = good & (th <= 1e-15)
            out[rows[inner]] = uc
            sel = np.flatnonzero(good & ~inner)
            if sel.size == 0:
                continue
            idx = self.simplices[f[sel]]                      # (r, nx)
            yf = c + (Yb[sel] - c) / th[sel, None]
            lam = _barycentric(self.points[idx], self.G[f[sel]], yf)
            # coplanar triangles of a merged facet tie in D: the first may not contain
            # y_f (a negative weight); try the tied triangles (up to 256) of those rows
            neg = np.flatnonzero(lam.min(axis=1) < -1e-9)
            if neg.size:
                Dn, tn = D[sel[neg]], th[sel[neg]]
                tied = Dn >= (tn - 1e-12 * (1.0 + np.abs(tn)))[:, None]
                tied &= np.cumsum(tied, axis=1) <= 256
                rr, ff = np.nonzero(tied)
                lc = _barycentric(self.points[self.simplices[ff]], self.G[ff], yf[neg[rr]])
                score = lc.min(axis=1)
                # the best tied triangle of each row: sort by (row, -score), first of each
                order = np.lexsort((-score, rr))
                first = order[np.r_[True, rr[order][1:] != rr[order][:-1]]]
                r_best, f_best = rr[first], ff[first]
                better = score[first] > lam[neg[r_best]].min(axis=1)
                tgt = neg[r_best[better]]
                lam[tgt] = lc[first[better]]
                idx[tgt] = self.simplices[f_best[better]]
            lam = np.clip(lam, 0.0, None)
            tot = lam.sum(axis=1)
            okl = tot > 0
            lam[okl] /= tot[okl, None]
            t = np.minimum(th[sel], 1.0)[:, None]
            u = (1.0 - t) * uc + t * np.einsum("rk,rkj->rj", lam, self.inputs[idx])
            u[~okl] = np.nan
            out[rows[sel]] = u
        return out


def _barycentric(P: NDArray[np.float64], G: NDArray[np.float64], y: NDArray[np.float64]
                 ) -> NDArray[np.float64]:
    """Barycentric weights of y (r, n) in the facet simplices P (r, n, n; rows = points).

    ``y = sum_i lam_i p_i`` with ``sum lam = 1``: the edge system ``y - p_0 = E' mu``
    restricted to the n-1 coordinates other than the largest component of the facet
    normal G (an oblique projection of the facet plane onto a coordinate plane, which
    keeps the system square and its conditioning within sqrt(n) of the facet's), solved
    as one stacked ``solve``; singular simplices (flat triangles of a merged facet) fall
    back to least squares. Only a candidate: the certificate re-evaluates the input.
    """
    r, n, _ = P.shape
    if r == 0:
        return np.zeros((0, n))
    E = P[:, 1:, :] - P[:, :1, :]                                 # (r, n-1, n)
    d = y - P[:, 0, :]                                            # (r, n)
    j = np.argmax(np.abs(G), axis=1)
    keep = np.ones((r, n), dtype=bool)
    keep[np.arange(r), j] = False
    Ek = E.transpose(0, 2, 1)[keep].reshape(r, n - 1, n - 1)      # (r, coords, edges)
    dk = d[keep].reshape(r, n - 1)
    mu = np.zeros((r, n - 1))
    det = np.linalg.det(Ek)
    scale = np.abs(Ek).max(axis=(1, 2)) ** (n - 1)
    ok = np.abs(det) > 1e-12 * np.maximum(scale, 1e-300)
    if ok.any():
        mu[ok] = np.linalg.solve(Ek[ok], dk[ok][:, :, None])[:, :, 0]
    if not ok.all():
        mu[~ok] = (np.linalg.pinv(Ek[~ok]) @ dk[~ok][:, :, None])[:, :, 0]
    return np.concatenate([1.0 - mu.sum(axis=1, keepdims=True), mu], axis=1)


def _hull(pts: NDArray[np.float64]
          ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.intp]]:
    """Facets ``G y <= g`` (unit rows) and simplices of conv(pts), robust to qhull merges.

    qhull runs on centred points; when it stops on a "wide merge" (nearly degenerate
    sums of many vertices), it is re-run allowing them (``Q12``) and every offset is
    then recomputed as the exact support ``max_p G_f p`` of the points, so each row is
    a valid supporting halfspace of conv(pts) (the set can only be larger than conv(pts)
    near a ridge whose normal qhull rounded; the tube's vertex certificate checks that).
    The caller sizes the first call (:func:`selftrig.sets._projection.guard_hull`); the
    merging retry is sized here (ProjectionTooLargeError / ProjectionBudgetError).
    """
    from selftrig.sets._projection import guard_hull

    c = pts.mean(axis=0)
    Z = pts - c
    redo = False
    try:
        h = ConvexHull(Z)
    except QhullError:
        # the retry merges (slower on the degenerate sums that made the first one fail):
        # sized again with its options before it starts
        guard_hull(Z.shape[0], Z.shape[1], "the Minkowski sum Q ⊕ (-B U) (retry)",
                   options="Qt Qx Q12")
        h = ConvexHull(Z, qhull_options="Qt Qx Q12")
        redo = True
    G = h.equations[:, :-1]
    nrm = np.linalg.norm(G, axis=1)
    G = G / nrm[:, None]
    g = -h.equations[:, -1] / nrm
    if redo:
        step = max(1, 4_000_000 // max(1, Z.shape[0]))
        for s0 in range(0, G.shape[0], step):
            g[s0:s0 + step] = (Z @ G[s0:s0 + step].T).max(axis=0)
    return G, g + G @ c, np.asarray(h.simplices, dtype=np.intp)


def _choose(Q: Polytope, B: NDArray[np.float64], L: Polytope, bounded: bool,
            tol: Tolerance) -> str:
    """The first method to try: FM for one input with few pairs, else the Minkowski route.

    One FM step creates p q rows (p, q: lifted rows with a positive / negative input
    coefficient) and each further input multiplies them again, so FM is used only for
    n_u = 1 and p q <= :data:`selftrig.sets._projection.FM_PAIR_BUDGET`; otherwise the
    Minkowski route (n_x <= 7), else the lifted vertex route.
    """
    from selftrig.sets import FM_PAIR_BUDGET

    nx, nu = B.shape
    if not bounded:
        return "fourier-motzkin"
    col = np.asarray(L.A)[:, nx]
    pairs = int(np.count_nonzero(col > tol.zero)) * int(np.count_nonzero(col < -tol.zero))
    if nu == 1 and pairs <= FM_PAIR_BUDGET:
        return "fourier-motzkin"
    return "minkowski" if nx <= MINKOWSKI_MAX_DIM else "vertices"


def predecessor_info(Q: Polytope, A: NDArray[np.float64], B: NDArray[np.float64],
                     U: Polytope, *, within: Polytope | None, tol: Tolerance,
                     margin: float = 0.0, deadline: float | None = None,
                     prefer: str | None = None, exclude: tuple[str, ...] = (),
                     row_limit: int = DEFAULT_ROW_LIMIT) -> Predecessor:
    """Return P_k ∩ within (see :func:`predecessor`) with the method used and its witnesses.

    ``deadline`` (a ``time.perf_counter()`` value) stops a Fourier-Motzkin elimination
    with :class:`selftrig.sets._projection.ProjectionBudgetError`; ``prefer`` forces
    ``"minkowski"``, ``"vertices"`` or ``"fourier-motzkin"`` first (default: chosen
    from the lifted size, :func:`_choose`); ``exclude`` skips methods (used to recompute
    a step whose result failed its certificate with a different method). The methods
    are tried in the order preferred, then :data:`METHODS`; a method that declines
    passes to the next; Fourier-Motzkin (last) raises
    :class:`selftrig.sets.ProjectionTooLargeError` past ``row_limit``. Inside a
    :func:`selftrig.sets._projection.time_budget` scope every qhull call is sized in
    time before it starts: a Minkowski route refused that way
    (:class:`selftrig.sets.ProjectionBudgetError`) passes to Fourier-Motzkin when its
    estimated rows fit ``row_limit`` (FM stops at ``deadline``), else the error is raised.
    """
    nx, nu = B.shape
    Ut = tighten(U, margin)
    L = lifted(Q, A, B, Ut, within)
    # compact U and compact `within` make L compact without an LP
    bounded = (within is not None and within.is_bounded() and U.is_bounded()) or L.is_bounded()
    first = prefer or _choose(Q, B, L, bounded, tol)
    order = [first] + [m for m in METHODS if m != first]
    order = [m for m in order if m not in exclude]
    if not order:
        raise ValueError(f"every projection method is excluded: {exclude}")
    too_large: ProjectionTooLargeError | None = None
    too_slow: ProjectionBudgetError | None = None
    for method in order:
        if method == "minkowski":
            if not (bounded and within is not None and Q.is_bounded()):
                continue
            try:
                res = minkowski_predecessor(Q, A, B, Ut, within, tol)
            except ProjectionTooLargeError as exc:
                logger.info("Minkowski route refused by the memory guard: %s", exc)
                too_large = exc
                continue
            except ProjectionBudgetError as exc:
                # refused before an uninterruptible hull: FM (stopped by `deadline`
                # between blocks) may still finish in time, the vertex route would not
                logger.info("Minkowski route refused by the time budget: %s", exc)
                too_slow = exc
                continue
            if res is None:
                logger.debug("Minkowski route declined; trying the next method")
                continue
            return Predecessor(res[0], "minkowski", None, L.n_constraints, res[1])
        if too_large is not None or too_slow is not None:
            # the lifted set is affinely Q x U (z -> A z + B u), so the vertex route's
            # hull has the same |V(Q)| |V(U)| points; FM only when its rows fit
            if method == "vertices":
                continue
            est = fm_row_estimate(L, nx, nu, tol)
            if est > row_limit and too_large is not None:
                raise ProjectionTooLargeError(
                    f"{too_large}; Fourier-Motzkin would build about {est:.3g} rows > "
                    f"row limit {row_limit}", rows=too_large.rows, limit=too_large.limit,
                    nbytes=too_large.nbytes) from too_large
            if est > row_limit and too_slow is not None:
                raise too_slow
        if method == "fourier-motzkin" or (method == "vertices" and bounded):
            red, used, V = eliminate_auto(np.array(L.A), np.array(L.b), range(nx, nx + nu),
                                          tol, bounded=bounded, deadline=deadline,
                                          prefer=method, row_limit=row_limit)
            if method == "vertices" and used != "vertices" and "fourier-motzkin" in exclude:
                continue
            if red is None:
                return Predecessor(Polytope.empty(nx), used, None, L.n_constraints)
            P = Polytope._raw(*red).minimal(tol)
            return Predecessor(P, used, V, L.n_constraints)
    if too_large is not None:
        raise too_large
    if too_slow is not None:
        raise too_slow
    raise ValueError(f"no projection method applies (tried {order})")


def fm_row_estimate(L: Polytope, nx: int, nu: int, tol: Tolerance) -> float:
    """Estimate the largest Fourier-Motzkin system when eliminating the nu inputs of L.

    Parameters
    ----------
    L : Polytope
        The lifted set in (z, u), u the last ``nu`` coordinates.
    nx, nu : int
        State and input dimensions.
    tol : Tolerance
        ``tol.zero`` decides the sign of a coefficient.

    Returns
    -------
    float
        ``r_1 = p q + z`` for the last input (p, q, z: rows with a positive, negative, zero
        coefficient), then ``r_{j+1} = (r_j / 2)^2`` for each further input (the pairs of
        a system split evenly by sign, before redundancy removal).

    Notes
    -----
    A heuristic of the growth, used only to skip Fourier-Motzkin after the memory guard
    refused the vertex routes (the issue #14 reproducer built 3.3M rows at its second
    elimination). Cost: one pass over one column.
    """
    col = np.asarray(L.A)[:, nx + nu - 1]
    p = int(np.count_nonzero(col > tol.zero))
    q = int(np.count_nonzero(col < -tol.zero))
    r = float(p * q + (col.size - p - q))
    for _ in range(nu - 1):
        r = (r / 2.0) ** 2
    return r


def predecessor(Q: Polytope, A: NDArray[np.float64], B: NDArray[np.float64], U: Polytope,
                *, within: Polytope | None, tol: Tolerance, margin: float = 0.0) -> Polytope:
    """Return P_k ∩ within with P_k = {z : exists u in U, A z + B u in Q} (eq. (6b)), minimal.

    With ``margin`` = ε > 0 the rows of U are tightened by ``ε (1 + |e_i|)`` first
    (:func:`tighten`; the tube margin of HELPERS.md), which can only shrink P_k.

    Notes
    -----
    P_k = A^{-1}(Q ⊕ (-B U)) is the projection onto z of the lifted polyhedron
    {(z, u) : Q_A (A z + B u) <= Q_b, E u <= e}. The ``nu`` input coordinates are removed
    by the cheapest exact elimination for the lifted size
    (:func:`selftrig.sets._projection.eliminate_auto`): Fourier-Motzkin with redundancy
    removal after each variable for one input with few pairs, otherwise the image of
    the lifted vertices and one convex hull, with adjacency-pruned FM and plain FM as
    fallbacks. Intersecting with ``within`` (X_k) *before* the elimination gives the
    same set, because X_k does not involve u, but keeps the lifted set bounded and
    prunes the rows of P_k that X_k makes redundant during the elimination instead of
    in a second pass. Exact up to floating point and the redundancy tolerance (a removed
    row can enlarge the set by at most ``tol.abs (1 + |b_i|)``, 1e-9 by default).
    Returns an empty polytope when the set is empty.
    """
    return predecessor_info(Q, A, B, U, within=within, tol=tol, margin=margin).set


def empty_cause(Q: Polytope, A: NDArray[np.float64], B: NDArray[np.float64], U: Polytope,
                X: Polytope, *, k: int, x_name: str | None = None) -> str:
    """Explain why P_k ∩ X_k is empty (one feasibility LP): P_k itself, or the intersection."""
    xn = x_name or f"X_{k}"
    if lifted(Q, A, B, U).is_empty():
        return (f"the predecessor set P_{k} is empty: no input u in U_{k} brings "
                f"A_{k} z + B_{k} u into Q_{k + 1} = X*_{k + 1} ⊖ W_{k} for any state z")
    return (f"X*_{k} = P_{k} ∩ {xn} is empty: the states that can be steered robustly into "
            f"X*_{k + 1} (P_{k}) all violate the state constraints {xn}")
