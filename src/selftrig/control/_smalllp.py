"""Small dense kernels for the multi-input path of P^1 (few variables, many rows).

The feasible input set of a hold of ``t`` steps is ``U_t(x) = {u : A[:e_t] u <= b[:e_t]}``
with ``nu <= 3`` columns and hundreds of rows, nested in ``t`` (Proposition 3.2: the
conditions of a longer hold contain those of a shorter one). HiGHS spends most of its time
in per-call overhead on such LPs; the kernels here avoid it.

* :func:`hold_search` -- the largest ``t`` with ``U_t(x)`` non-empty, in one pass: a
  Goldfarb-Idnani dual active-set method for ``min ||u - u_ref||^2`` over the growing prefix
  of rows. Adding rows that the current optimum satisfies does not move it, so each pass
  over all rows jumps to the first step that cuts the current point; only violated rows
  enter the active set (<= nu rows). An empty prefix ends with a Farkas certificate
  (``y >= 0`` on <= nu + 1 rows, ``y'A = 0``, ``y'b < 0``) that :func:`farkas_margin`
  re-checks on the original rows with a rounding bound.
* :func:`hold_search_fast` -- the same pass on a named :class:`HoldInput`, with one fused
  product per active-set change (rows pre-scaled and stacked with their right-hand sides,
  the next step checked before the rest, the ``nu <= 3`` algebra written out): same
  verdicts and hold as the reference, its point equal up to rounding; every answer is
  re-checked with the reference's arithmetic before it is returned, anything else is
  UNSURE (the backend then runs :func:`hold_search`).
* :func:`qp_point` / :func:`chebyshev_point` -- the input rules' QP and the Chebyshev
  centre LP through DAQP (dense dual active set, microsecond overhead). Floating point
  with tolerances: their points are always checked by the caller against the exact rows.

Nothing here decides soundness: a returned point is sound only after the exact check
``b - A u >= 0`` of the caller, and an "infeasible" verdict is used only with a verified
certificate margin; every other outcome is reported as ``UNSURE`` so that the caller can
fall back to HiGHS.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from selftrig.control.numerics import SMALL_KERNEL_VIOL

__all__ = [
    "HOLD_FEASIBLE",
    "HOLD_INFEASIBLE",
    "HOLD_UNSURE",
    "HoldInput",
    "HoldResult",
    "chebyshev_point",
    "farkas_margin",
    "hold_search",
    "hold_search_fast",
    "hold_search_reference",
    "qp_point",
]

#: an iterate beyond this magnitude means a near-dependent active set: answer UNSURE
_U_BLOWUP = 1e12

_LOG = logging.getLogger(__name__)

HOLD_FEASIBLE = "feasible"      # every step feasible: M = horizon
HOLD_INFEASIBLE = "infeasible"  # step M+1 certified infeasible (verified Farkas margin)
HOLD_UNSURE = "unsure"          # iteration cap, degeneracy or a certificate too weak

_EPS = float(np.finfo(float).eps)
# A row counts as violated by the kernel's point if its slack is below -_VIOL * scale_r,
# scale_r = 1 + |b_r| + ||a_r||_1 * ||u||_inf-bound (the size of the rounding of the slack).
# The kernel's "feasible" therefore means "a point violating no row by more than about
# 1e-11 of its scale": far inside HiGHS's primal tolerance (1e-7), far outside round-off.
_VIOL = SMALL_KERNEL_VIOL
# a_p is treated as a combination of the active normals if ||z||^2 <= _DEP ||a_p||^2
_DEP = 1e-20
_RATIO_EPS = 1e-14
# A certificate counts only if its verified margin exceeds the rounding of the exact check
# (a few ulps of the row scale): then no input can pass that check (no tolerance).
_CERT = 1e-12
# Default cap on the active-set changes of hold_search: base + per step of the table.
# The method is finite (the dual objective grows strictly); the cap only bounds the work
# of a degenerate case. A fixed 200 sent long horizons (Example 3, N = 140) to HiGHS.
_MAX_ITER_BASE = 200
_MAX_ITER_PER_STEP = 8


@dataclass(frozen=True)
class HoldResult:
    """Outcome of :func:`hold_search`.

    Attributes
    ----------
    M : int
        Number of leading steps whose rows the point ``u`` satisfies (up to ``_VIOL``);
        meaningful for ``status`` FEASIBLE or INFEASIBLE.
    u : ndarray or None
        The minimiser of ``||u - u_ref||`` over the rows of the first M steps (up to the
        tolerance), ``None`` if ``M = 0``.
    status : str
        ``"feasible"``, ``"infeasible"`` (step M+1 empty, certificate verified) or
        ``"unsure"`` (use another method).
    margin : float
        Verified lower bound of the uniform relaxation of the certificate rows needed to
        make step M+1 feasible (``nan`` unless INFEASIBLE).
    rows : ndarray of int
        The certificate's rows (empty unless INFEASIBLE).
    y : ndarray
        The certificate's multipliers (``y >= 0``).
    iterations : int
        Active-set changes.
    """

    M: int
    u: NDArray[np.float64] | None
    status: str
    margin: float = float("nan")
    rows: NDArray[np.int64] | None = None
    y: NDArray[np.float64] | None = None
    iterations: int = 0


def farkas_margin(A: NDArray[np.float64], b: NDArray[np.float64], rows: NDArray[np.int64],
                  y: NDArray[np.float64], u_bound: float) -> float:
    """Verified infeasibility margin of the certificate ``y`` on ``rows`` of ``A u <= b``.

    If some ``u`` with ``||u||_inf <= u_bound`` satisfied the rows, then
    ``y'b >= (y'A) u >= -||y'A||_1 u_bound``. The returned value is
    ``(-y'b - ||y'A||_1 u_bound - err) / sum(y)``, with ``err`` a bound of the rounding of
    both products (``4 (n + 1) eps`` times the sums of the absolute terms, a standard
    dot-product error bound with a factor 2 of room). Positive means: no such ``u`` exists,
    and every row of the set would have to be relaxed by at least the returned amount
    (uniformly) for one to exist.

    Notes
    -----
    ``u_bound`` must bound ``||u||_inf`` over the feasible set; the callers use the box of
    ``U_k``, whose rows are the first rows of every prefix. Cost ``O(|rows| nu)``.
    """
    As, bs = A[rows], b[rows]
    s = float(y.sum())
    if not (s > 0.0 and np.all(y >= 0.0)):
        return float("-inf")
    n = rows.size + 1
    res = y @ As
    yb = float(y @ bs)
    err = 4.0 * n * _EPS * (float(np.abs(y) @ np.abs(bs))
                            + u_bound * float((np.abs(y) @ np.abs(As)).sum()))
    return (-yb - float(np.abs(res).sum()) * u_bound - err) / s


def _solve_small(G: list[list[float]], rhs: list[float]) -> list[float] | None:
    """Solve the k x k system ``G r = rhs`` (k <= nu, tiny) by Gaussian elimination."""
    k = len(rhs)
    if k == 1:
        return [rhs[0] / G[0][0]] if G[0][0] != 0.0 else None
    if k == 2:
        det = G[0][0] * G[1][1] - G[0][1] * G[1][0]
        if det == 0.0:
            return None
        return [(rhs[0] * G[1][1] - G[0][1] * rhs[1]) / det,
                (G[0][0] * rhs[1] - G[1][0] * rhs[0]) / det]
    M = [[*row[:], r] for row, r in zip(G, rhs, strict=True)]
    for c in range(k):
        piv = max(range(c, k), key=lambda i: abs(M[i][c]))
        if M[piv][c] == 0.0:
            return None
        M[c], M[piv] = M[piv], M[c]
        for i in range(c + 1, k):
            f = M[i][c] / M[c][c]
            if f != 0.0:
                Mi, Mc = M[i], M[c]
                for jj in range(c, k + 1):
                    Mi[jj] -= f * Mc[jj]
    out = [0.0] * k
    for i in range(k - 1, -1, -1):
        acc = M[i][k] - sum(M[i][jj] * out[jj] for jj in range(i + 1, k))
        out[i] = acc / M[i][i]
    return out


def hold_search(
    A: NDArray[np.float64],
    b: NDArray[np.float64],
    ends: NDArray[np.int64],
    step_of_row: NDArray[np.int64],
    u_ref: NDArray[np.float64],
    *,
    u_bound: float,
    row_scale: NDArray[np.float64],
    max_iter: int | None = None,
) -> HoldResult:
    """Largest hold ``M`` with ``{u : A[:ends[M-1]] u <= b[:ends[M-1]]}`` non-empty.

    Goldfarb-Idnani dual active set for ``min 1/2 ||u - u_ref||^2`` (identity Hessian) over
    a prefix of rows that only grows: the prefix is extended to the end of the step of the
    first row that the current optimum violates; within the prefix the most violated row
    (relative to its threshold) enters the active set, with partial steps dropping active
    rows whose multiplier reaches zero. When the entering row is a non-positive combination
    of the active normals, the prefix is empty: ``y = [1, -r]`` on the entering and active
    rows is a Farkas certificate, verified by :func:`farkas_margin`.

    Parameters
    ----------
    A : ndarray, shape (R, nu)
        Rows of all steps, in step order (the rows of U_k first: they bound u).
    b : ndarray, shape (R,)
        Right-hand sides ``b(x)``.
    ends : ndarray of int, shape (T,)
        ``ends[t-1]`` = number of rows of the first t steps.
    step_of_row : ndarray of int, shape (R,)
        0-based step index of every row.
    u_ref : ndarray, shape (nu,)
        Reference point of the QP (any; ``K x`` gives the closest-to-feedback point).
    u_bound : float
        Bound of ``||u||_inf`` on the first step's set (box of ``U_k``), for the certificate.
    row_scale : ndarray, shape (R,)
        ``1 + ||a_r||_1 u_bound`` (x-independent); the violation threshold of row r is
        ``1e-11 (row_scale_r + |b_r|)``.
    max_iter : int, optional
        Cap on active-set changes (then UNSURE); default ``200 + 8 T`` (T steps: a long
        horizon needs about one or two changes per step that cuts the point).

    Returns
    -------
    HoldResult

    Notes
    -----
    Cost per active-set change: one matrix-vector product over the current prefix and
    ``O(nu^3)`` scalar work; plus one product over the remaining rows whenever the prefix
    is clean. The Gram matrix of the active rows and the products ``N'a`` of the entering
    row are kept across iterations (the same sums as :func:`hold_search_reference` forms
    afresh, hence the same rounding), and the matrix-vector products use the same slices
    (``[:e]``, ``[e:]``) as the reference: BLAS may round a row differently in a slice
    of another length, so only these slices give the same path. Exactness: FEASIBLE /
    INFEASIBLE verdicts need no tolerance beyond ``1e-11`` of the row scale (feasible)
    and a verified certificate margin above the rounding of the exact check
    (infeasible); anything else is UNSURE.
    """
    _R, nu = A.shape
    T = int(ends.size)
    if max_iter is None:
        max_iter = _MAX_ITER_BASE + _MAX_ITER_PER_STEP * T
    # 1 / (_VIOL (row_scale + |b|)) in place (the same IEEE operations, fewer temporaries)
    inv_tol = np.abs(b)
    inv_tol += row_scale
    inv_tol *= _VIOL
    np.divide(1.0, inv_tol, out=inv_tol)
    u = [float(c) for c in u_ref]
    W: list[int] = []
    Wn: list[list[float]] = []  # the active rows as Python floats (the algebra is tiny)
    # Gram matrix of the active rows, kept in step with W (each entry is the same sum of
    # products whenever it is formed, so caching it does not change any rounding)
    gram: list[list[float]] = []
    lam: list[float] = []
    e = 0            # current prefix (rows); only grows
    t_pref = 0       # step index of the row that extended the prefix last
    u_ok: list[float] | None = None  # optimum at the last extension: feasible for steps < t_pref
    it = 0
    while True:
        # NaN fails every comparison, so it is caught here as well
        if not all(abs(c) <= _U_BLOWUP for c in u):  # ill-conditioned step: give up
            _LOG.debug("hold_search: the iterate left the finite range; unsure")
            return _unsure(t_pref, u_ok, it)
        un = np.array(u)
        p = -1
        if e:
            # the same slices as ever: BLAS may round a row differently in another slice
            rel = A[:e] @ un
            np.subtract(b[:e], rel, out=rel)
            rel *= inv_tol[:e]
            p = int(rel.argmin())
            if rel.item(p) >= -1.0:
                p = -1
        if p < 0:  # the prefix is clean: extend it to the first violated step
            relr = A[e:] @ un
            np.subtract(b[e:], relr, out=relr)
            relr *= inv_tol[e:]
            viol = relr < -1.0
            first = int(viol.argmax()) if viol.size else 0
            if not (viol.size and viol.item(first)):
                return HoldResult(M=T, u=un, status=HOLD_FEASIBLE, iterations=it)
            i = e + first
            t_pref = int(step_of_row[i])
            u_ok = u[:] if t_pref > 0 else None
            e_new = int(ends[t_pref])
            # most violated of the new prefix (old rows are clean)
            sub = relr[: e_new - e]
            p = e + int(sub.argmin())
            e = e_new
        a = A[p].tolist()
        bp = float(b[p])
        lam_p = 0.0
        # N'a and ||a||^2 of the entering row: a is fixed while it enters; a drop deletes
        # the dropped row's entry (the others are the same sums as a recomputation)
        na = [sum(x * y for x, y in zip(n, a, strict=True)) for n in Wn]
        aa = sum(c * c for c in a)
        while True:  # add row p (partial steps drop active rows)
            it += 1
            if it > max_iter:
                _LOG.debug("hold_search: iteration cap %d reached", max_iter)
                return _unsure(t_pref, u_ok, it)
            k = len(W)
            if k:
                r = _solve_small(gram, na)
                if r is None:  # the active normals became dependent: give up (rare)
                    return _unsure(t_pref, u_ok, it)
                z = [a[c] - sum(r[i] * Wn[i][c] for i in range(k)) for c in range(nu)]
            else:
                r = []
                z = list(a)
            zz = sum(c * c for c in z)
            # nu independent active rows span R^nu: then z = 0 in exact arithmetic and
            # the computed z is round-off (thin slabs: near-antiparallel rows)
            dependent = k == nu or zz <= _DEP * aa
            viol_p = sum(x * y for x, y in zip(a, u, strict=True)) - bp
            t1 = np.inf if dependent else viol_p / zz
            t2, j = np.inf, -1
            for idx in range(k):
                if r[idx] > _RATIO_EPS:
                    q = lam[idx] / r[idx]
                    if q < t2:
                        t2, j = q, idx
            if dependent and j < 0:
                crow = np.asarray([p, *W], dtype=np.int64)
                y = np.maximum(np.array([1.0, *(-ri for ri in r)]), 0.0)
                m = farkas_margin(A, b, crow, y, u_bound)
                need = _CERT * float((row_scale[crow] + np.abs(b[crow])).max())
                if m > need:
                    return HoldResult(M=t_pref, u=None if u_ok is None else np.array(u_ok),
                                      status=HOLD_INFEASIBLE, margin=m, rows=crow, y=y,
                                      iterations=it)
                _LOG.debug("hold_search: certificate margin %.3g below %.3g", m, need)
                return _unsure(t_pref, u_ok, it)
            t = t1 if t1 <= t2 else t2
            u = [uc - t * zc for uc, zc in zip(u, z, strict=True)]
            lam = [li - t * ri for li, ri in zip(lam, r, strict=True)]
            lam_p += t
            if t1 <= t2:
                # the new Gram row: the same sums (same order of factors) as a full rebuild
                row_new = [sum(x * y for x, y in zip(n, a, strict=True)) for n in Wn]
                for gi, g in enumerate(gram):
                    g.append(sum(x * y for x, y in zip(a, Wn[gi], strict=True)))
                row_new.append(sum(x * y for x, y in zip(a, a, strict=True)))
                gram.append(row_new)
                W.append(p)
                Wn.append(a)
                lam.append(lam_p)
                break
            del W[j]
            del Wn[j]
            del lam[j]
            del na[j]
            del gram[j]
            for g in gram:
                del g[j]


def hold_search_reference(
    A: NDArray[np.float64],
    b: NDArray[np.float64],
    ends: NDArray[np.int64],
    step_of_row: NDArray[np.int64],
    u_ref: NDArray[np.float64],
    *,
    u_bound: float,
    row_scale: NDArray[np.float64],
    max_iter: int | None = None,
) -> HoldResult:
    """The plain form of :func:`hold_search` (the specification it equals bit for bit).

    The same Goldfarb-Idnani pass with every Gram matrix and product formed afresh per
    iteration; :func:`hold_search` caches them (the same sums, so the same rounding) and
    reads scalars without numpy calls. Kept for the equivalence tests. Since session 4
    both treat an entering row as dependent when ``nu`` rows are active (they span
    ``R^nu``, so ``z = 0`` exactly; the computed ``z`` of near-antiparallel rows is
    round-off that let a (nu+1)-th row in and ended in a bogus certificate, i.e. UNSURE
    and HiGHS), and both cap the active-set changes at ``200 + 8 T`` instead of 200.

    Parameters
    ----------
    A, b, ends, step_of_row, u_ref : ndarray
        As in :func:`hold_search`.
    u_bound : float
        As in :func:`hold_search`.
    row_scale : ndarray
        As in :func:`hold_search`.
    max_iter : int, optional
        As in :func:`hold_search`.

    Returns
    -------
    HoldResult
        The same result as :func:`hold_search` (every field, bit for bit).
    """
    _R, nu = A.shape
    T = int(ends.size)
    if max_iter is None:
        max_iter = _MAX_ITER_BASE + _MAX_ITER_PER_STEP * T
    inv_tol = 1.0 / (_VIOL * (row_scale + np.abs(b)))
    u = [float(c) for c in u_ref]
    W: list[int] = []
    Wn: list[list[float]] = []  # the active rows as Python floats (the algebra is tiny)
    lam: list[float] = []
    e = 0            # current prefix (rows); only grows
    t_pref = 0       # step index of the row that extended the prefix last
    u_ok: list[float] | None = None  # optimum at the last extension: feasible for steps < t_pref
    it = 0
    while True:
        un = np.array(u)
        if not np.all(np.abs(un) <= _U_BLOWUP):  # ill-conditioned step (or NaN): give up
            _LOG.debug("hold_search: the iterate left the finite range; unsure")
            return _unsure(t_pref, u_ok, it)
        p = -1
        if e:
            rel = (b[:e] - A[:e] @ un) * inv_tol[:e]
            p = int(rel.argmin())
            if rel[p] >= -1.0:
                p = -1
        if p < 0:  # the prefix is clean: extend it to the first violated step
            relr = (b[e:] - A[e:] @ un) * inv_tol[e:]
            viol = relr < -1.0
            if not viol.any():
                return HoldResult(M=T, u=un, status=HOLD_FEASIBLE, iterations=it)
            i = e + int(viol.argmax())
            t_pref = int(step_of_row[i])
            u_ok = u[:] if t_pref > 0 else None
            e_new = int(ends[t_pref])
            # most violated of the new prefix (old rows are clean)
            sub = relr[: e_new - e]
            p = e + int(sub.argmin())
            e = e_new
        a = A[p].tolist()
        bp = float(b[p])
        lam_p = 0.0
        while True:  # add row p (partial steps drop active rows)
            it += 1
            if it > max_iter:
                _LOG.debug("hold_search: iteration cap %d reached", max_iter)
                return _unsure(t_pref, u_ok, it)
            k = len(W)
            if k:
                G = [[sum(x * y for x, y in zip(Wn[i], Wn[j], strict=True)) for j in range(k)]
                     for i in range(k)]
                r = _solve_small(G, [sum(x * y for x, y in zip(n, a, strict=True)) for n in Wn])
                if r is None:  # the active normals became dependent: give up (rare)
                    return _unsure(t_pref, u_ok, it)
                z = [a[c] - sum(r[i] * Wn[i][c] for i in range(k)) for c in range(nu)]
            else:
                r = []
                z = list(a)
            zz = sum(c * c for c in z)
            # nu independent active rows span R^nu: z = 0 in exact arithmetic
            dependent = k == nu or zz <= _DEP * sum(c * c for c in a)
            viol_p = sum(x * y for x, y in zip(a, u, strict=True)) - bp
            t1 = np.inf if dependent else viol_p / zz
            t2, j = np.inf, -1
            for idx in range(k):
                if r[idx] > _RATIO_EPS:
                    q = lam[idx] / r[idx]
                    if q < t2:
                        t2, j = q, idx
            if dependent and j < 0:
                crow = np.asarray([p, *W], dtype=np.int64)
                y = np.maximum(np.array([1.0, *(-ri for ri in r)]), 0.0)
                m = farkas_margin(A, b, crow, y, u_bound)
                need = _CERT * float((row_scale[crow] + np.abs(b[crow])).max())
                if m > need:
                    return HoldResult(M=t_pref, u=None if u_ok is None else np.array(u_ok),
                                      status=HOLD_INFEASIBLE, margin=m, rows=crow, y=y,
                                      iterations=it)
                _LOG.debug("hold_search: certificate margin %.3g below %.3g", m, need)
                return _unsure(t_pref, u_ok, it)
            t = t1 if t1 <= t2 else t2
            u = [uc - t * zc for uc, zc in zip(u, z, strict=True)]
            lam = [li - t * ri for li, ri in zip(lam, r, strict=True)]
            lam_p += t
            if t1 <= t2:
                W.append(p)
                Wn.append(a)
                lam.append(lam_p)
                break
            del W[j]
            del Wn[j]
            del lam[j]


def _unsure(t_pref: int, u_ok: list[float] | None, it: int) -> HoldResult:
    return HoldResult(M=t_pref, u=None if u_ok is None else np.array(u_ok), status=HOLD_UNSURE,
                      iterations=it)



# ------------------------------------------------------------ the fused hold kernel
@dataclass(frozen=True, slots=True)
class HoldInput:
    """The data of one hold search (the arguments of :func:`hold_search`, named).

    Attributes
    ----------
    A : ndarray, shape (R, nu)
        Rows of all steps, in step order (the rows of ``U_k`` first: they bound u).
    b : ndarray, shape (R,)
        Right-hand sides ``b(x)``.
    ends : ndarray of int, shape (T,)
        ``ends[t-1]`` = number of rows of the first t steps.
    step_of_row : ndarray of int, shape (R,)
        0-based step index of every row (non-decreasing).
    u_ref : ndarray, shape (nu,)
        Reference point of the projection.
    u_bound : float
        Bound of ``||u||_inf`` on the first step's set (box of ``U_k``), for the certificate.
    row_scale : ndarray, shape (R,)
        ``1 + ||a_r||_1 u_bound``; the violation threshold of row r is
        ``1e-11 (row_scale_r + |b_r|)``.
    A_T : ndarray, shape (nu, R), optional
        ``A.T`` C-contiguous (offline, :class:`~selftrig.control.plan.InstantPlan`);
        formed per call when missing.
    max_iter : int, optional
        Cap on the active-set changes (then UNSURE); default ``200 + 8 T``.
    """

    A: NDArray[np.float64]
    b: NDArray[np.float64]
    ends: NDArray[np.int64]
    step_of_row: NDArray[np.int64]
    u_ref: NDArray[np.float64]
    u_bound: float
    row_scale: NDArray[np.float64]
    A_T: NDArray[np.float64] | None = None
    max_iter: int | None = None


def _solve_gram(G: list[list[float]], rhs: list[float]) -> list[float] | None:
    """``G r = rhs`` for k <= 3 (unrolled; partial pivoting for k = 3), None if singular."""
    k = len(rhs)
    if k == 1:
        g = G[0][0]
        return [rhs[0] / g] if g != 0.0 else None
    if k == 2:
        (a, c), (d, e) = G
        det = a * e - c * d
        if det == 0.0:
            return None
        return [(rhs[0] * e - c * rhs[1]) / det, (a * rhs[1] - d * rhs[0]) / det]
    if k != 3:
        return _solve_small(G, rhs)
    r0, r1, r2 = [*G[0], rhs[0]], [*G[1], rhs[1]], [*G[2], rhs[2]]
    if abs(r1[0]) > abs(r0[0]):
        r0, r1 = r1, r0
    if abs(r2[0]) > abs(r0[0]):
        r0, r2 = r2, r0
    p = r0[0]
    if p == 0.0:
        return None
    f1, f2 = r1[0] / p, r2[0] / p
    a11, a12, c1 = r1[1] - f1 * r0[1], r1[2] - f1 * r0[2], r1[3] - f1 * r0[3]
    a21, a22, c2 = r2[1] - f2 * r0[1], r2[2] - f2 * r0[2], r2[3] - f2 * r0[3]
    if abs(a21) > abs(a11):
        a11, a12, c1, a21, a22, c2 = a21, a22, c2, a11, a12, c1
    if a11 == 0.0:
        return None
    f = a21 / a11
    a22 -= f * a12
    c2 -= f * c1
    if a22 == 0.0:
        return None
    x2 = c2 / a22
    x1 = (c1 - a12 * x2) / a11
    return [(r0[3] - r0[1] * x1 - r0[2] * x2) / p, x1, x2]


def hold_search_fast(inp: HoldInput) -> HoldResult:
    """:func:`hold_search_reference`'s pass with one fused product per active-set change.

    The same Goldfarb-Idnani path over the growing prefix of rows (so the same number of
    active-set changes and, up to rounding, the same points and the same hold), with the
    cost of each change cut: the reference point is tested first with the reference's
    own arithmetic (feasible for the whole table: the answer, with no further work; else
    the pass starts at the first step that cuts it); the rows are scaled once by
    ``1 / tol_r`` and stacked with their right-hand sides into one ``(nu + 1, R)``
    array, so that the scaled residual ``(b_r - a_r u) / tol_r`` of a whole prefix is
    one product with ``[-u, 1]``; the extension looks at the next step's rows first (a
    step that cuts the point is usually the next one) and at the rest only when that
    step is clean; the algebra of ``nu <= 3`` is written out on Python floats (vectors
    padded to 3 components with exact zeros). Equivalence is relaxed from "bit for bit"
    to "same verdict and hold, point within rounding" (the sums are formed in another
    order; the tests bound the point's difference by 1e-9).

    Parameters
    ----------
    inp : HoldInput
        The rows, right-hand sides, steps, reference point and scales.

    Returns
    -------
    HoldResult
        As :func:`hold_search_reference`: ``M``, the projection ``u`` of ``u_ref`` onto
        ``U_M`` (the kernel's tolerance), the status and, for INFEASIBLE, the certificate
        of step ``M + 1``. The answer is checked before it is returned, with the
        reference's own arithmetic: the point against every row of the first M steps
        (violation at most ``1e-11`` of the row scale), the certificate by
        :func:`farkas_margin` above ``_CERT`` of the row scale. A failed check, the
        iteration cap, a blow-up or a singular active set give UNSURE: the caller then
        runs another kernel. ``nu`` outside 2..3: :func:`hold_search` answers.

    Notes
    -----
    Cost per active-set change: one ``(nu + 1) x e`` product over the current prefix
    (``e`` rows), one over the next step's rows and ``O(nu^3)`` scalar work; plus
    ``O(R nu)`` once per call (the scaling and the final check) and once per clean prefix
    whose next step is clean too. Approximation direction: that of the reference
    (FEASIBLE / INFEASIBLE need a point violating no row by more than ``1e-11`` of its
    scale and a certificate whose verified margin exceeds the rounding of the exact
    check).
    """
    A, b, ends, step = inp.A, inp.b, inp.ends, inp.step_of_row
    R, nu = A.shape
    if nu not in (2, 3):
        return hold_search(A, b, ends, step, inp.u_ref, u_bound=inp.u_bound,
                           row_scale=inp.row_scale, max_iter=inp.max_iter)
    T = int(ends.size)
    budget = inp.max_iter if inp.max_iter is not None else (
        _MAX_ITER_BASE + _MAX_ITER_PER_STEP * T)
    three = nu == 3
    u0, u1 = float(inp.u_ref[0]), float(inp.u_ref[1])
    u2 = float(inp.u_ref[2]) if three else 0.0
    big = _U_BLOWUP
    if not (abs(u0) <= big and abs(u1) <= big and abs(u2) <= big):  # also NaN
        return _unsure(0, None, 0)
    inv = np.abs(b)
    inv += inp.row_scale
    inv *= _VIOL
    np.divide(1.0, inv, out=inv)
    # The reference point first, in the reference's arithmetic: a point feasible for every
    # step is answered at once (checked as it is found); otherwise the pass starts at the
    # first step that cuts it, with that step's most violated row.
    un = np.array(inp.u_ref, dtype=np.float64)
    rel0 = b - A @ un
    rel0 *= inv
    if rel0.min() >= -1.0:
        return HoldResult(M=T, u=un, status=HOLD_FEASIBLE, iterations=0)
    viol0 = rel0 < -1.0
    first0 = int(viol0.argmax())
    if not viol0.item(first0):  # NaN residuals: no verdict
        return _unsure(0, None, 0)
    t_pref = int(step.item(first0))
    e = int(ends[t_pref])
    p = first0 + int(rel0[first0:e].argmin())
    u_ok: tuple[float, float, float] | None = (u0, u1, u2) if t_pref > 0 else None
    # column r of S is [a_r, b_r] / tol_r with tol_r = 1e-11 (scale_r + |b_r|)
    S = np.empty((nu + 1, R))
    np.multiply(A.T if inp.A_T is None else inp.A_T, inv, out=S[:nu])
    np.multiply(b, inv, out=S[nu])
    v = np.empty(nu + 1)
    v[nu] = 1.0
    W: list[int] = []
    Wn: list[tuple[float, float, float]] = []
    gram: list[list[float]] = []
    lam: list[float] = []
    it = 0
    pending = True  # the first row to add is known: no product before it
    while True:
        if pending:
            pending = False
        elif not (abs(u0) <= big and abs(u1) <= big and abs(u2) <= big):  # also NaN
            return _unsure(t_pref, _vec(u_ok, nu), it)
        else:
            if three:
                v[0], v[1], v[2] = -u0, -u1, -u2
            else:
                v[0], v[1] = -u0, -u1
            if e == R:
                rel = v @ S
                nxt = R
            else:  # the prefix and the next step's rows in one product
                s_next = int(step.item(e))
                nxt = int(ends[s_next])
                rel = v @ S[:, :nxt]
            p = int(rel[:e].argmin())  # e > 0: the pass starts with a non-empty prefix
            if rel.item(p) >= -1.0:  # clean prefix: the first violated step, next one first
                if e == R:
                    return _checked(inp, inv, T, (u0, u1, u2), it)
                q = e + int(rel[e:].argmin())
                if rel.item(q) < -1.0:
                    t_pref, p = s_next, q
                    u_ok = (u0, u1, u2)
                    e = nxt
                else:
                    relr = v @ S[:, nxt:]
                    viol = relr < -1.0
                    first = int(viol.argmax()) if viol.size else 0
                    if not (viol.size and viol.item(first)):
                        return _checked(inp, inv, T, (u0, u1, u2), it)
                    i = nxt + first
                    t_pref = int(step.item(i))
                    u_ok = (u0, u1, u2)
                    e_new = int(ends[t_pref])
                    p = i + int(relr[first: e_new - nxt].argmin())
                    e = e_new
        row = A[p].tolist()
        a0, a1 = row[0], row[1]
        a2 = row[2] if three else 0.0
        bp = b.item(p)
        lam_p = 0.0
        na = [n[0] * a0 + n[1] * a1 + n[2] * a2 for n in Wn]
        aa = a0 * a0 + a1 * a1 + a2 * a2
        while True:  # add row p (partial steps drop active rows)
            it += 1
            if it > budget:
                return _unsure(t_pref, _vec(u_ok, nu), it)
            k = len(W)
            z0, z1, z2 = a0, a1, a2
            r: list[float] = []
            if k:
                sol = _solve_gram(gram, na)
                if sol is None:
                    return _unsure(t_pref, _vec(u_ok, nu), it)
                r = sol
                for ri, n in zip(r, Wn, strict=True):
                    z0 -= ri * n[0]
                    z1 -= ri * n[1]
                    z2 -= ri * n[2]
            zz = z0 * z0 + z1 * z1 + z2 * z2
            dependent = k == nu or zz <= _DEP * aa
            t1 = math.inf if dependent else (a0 * u0 + a1 * u1 + a2 * u2 - bp) / zz
            t2, j = math.inf, -1
            for idx in range(k):
                if r[idx] > _RATIO_EPS:
                    qq = lam[idx] / r[idx]
                    if qq < t2:
                        t2, j = qq, idx
            if dependent and j < 0:
                crow = np.asarray([p, *W], dtype=np.int64)
                y = np.maximum(np.array([1.0, *(-ri for ri in r)]), 0.0)
                m = farkas_margin(A, b, crow, y, inp.u_bound)
                need = _CERT * float((inp.row_scale[crow] + np.abs(b[crow])).max())
                if not m > need:
                    _LOG.debug("hold_search_fast: certificate margin %.3g below %.3g", m, need)
                    return _unsure(t_pref, _vec(u_ok, nu), it)
                return _checked(inp, inv, t_pref, u_ok, it, margin=m, rows=crow, y=y)
            t = t1 if t1 <= t2 else t2
            u0, u1, u2 = u0 - t * z0, u1 - t * z1, u2 - t * z2
            lam = [li - t * ri for li, ri in zip(lam, r, strict=True)]
            lam_p += t
            if t1 <= t2:
                for gi, g in enumerate(gram):
                    g.append(na[gi])
                gram.append([*na, aa])
                W.append(p)
                Wn.append((a0, a1, a2))
                lam.append(lam_p)
                break
            del W[j], Wn[j], lam[j], na[j], gram[j]
            for g in gram:
                del g[j]


def _vec(u: tuple[float, float, float] | None, nu: int) -> list[float] | None:
    return None if u is None else list(u[:nu])


def _checked(inp: HoldInput, inv: NDArray[np.float64], M: int,
             u: tuple[float, float, float] | None, it: int, *, margin: float = math.nan,
             rows: NDArray[np.int64] | None = None,
             y: NDArray[np.float64] | None = None) -> HoldResult:
    """The result of M steps after the reference's test of its point, else UNSURE.

    The point must violate no row of the first M steps by more than ``1e-11`` of the
    row's scale, computed as :func:`hold_search_reference` computes it (``b - A u`` on
    the prefix slice, then scaled). FEASIBLE when ``M`` is the horizon, else INFEASIBLE
    with the (already verified) certificate.
    """
    T = int(inp.ends.size)
    status = HOLD_FEASIBLE if M == T else HOLD_INFEASIBLE
    if M == 0 or u is None:
        if M:
            return _unsure(M, None, it)
        return HoldResult(M=0, u=None, status=status, margin=margin, rows=rows, y=y,
                          iterations=it)
    un = np.array(u[: inp.A.shape[1]])
    e = int(inp.ends[M - 1])
    rel = inp.b[:e] - inp.A[:e] @ un
    rel *= inv[:e]
    if not bool(rel.min() >= -1.0):  # also NaN
        _LOG.debug("hold_search_fast: the point fails the check of %d steps", M)
        return _unsure(M, None, it)
    return HoldResult(M=M, u=un, status=status, margin=margin, rows=rows, y=y,
                      iterations=it)

# ---------------------------------------------------------------------- DAQP wrappers
_DAQP_OPTIMAL = 1
# Primal tolerance of the QP solves: well below the callers' tightening of the rows (1e-6),
# so that a tightened point is strictly feasible for the exact rows.
_DAQP_PRIMAL_TOL = 1e-9
# Proximal weight of DAQP for LPs (H = 0): it solves a short sequence of regularised QPs
# whose limit is an LP optimum; 1e-2 converged in 2-3 outer iterations on the tubes tried.
_EPS_PROX = 1e-2


def qp_point(H: NDArray[np.float64], f: NDArray[np.float64], A: NDArray[np.float64],
             b: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """``argmin 1/2 u'H u + f'u`` s.t. ``A u <= b`` by DAQP, or ``None`` if not solved.

    Notes
    -----
    ``H`` must be positive definite. DAQP runs with primal tolerance 1e-9: the point may
    violate rows by that much; the callers pass tightened rows and check the exact ones.
    Cost: tens of microseconds for a few hundred rows in <= 3 variables.
    """
    import daqp

    x, _, flag, _ = daqp.solve(np.ascontiguousarray(H), np.ascontiguousarray(f),
                               np.ascontiguousarray(A), np.ascontiguousarray(b),
                               primal_tol=_DAQP_PRIMAL_TOL)
    if flag != _DAQP_OPTIMAL or not np.all(np.isfinite(x)):
        return None
    return np.asarray(x, dtype=np.float64)


def chebyshev_point(A: NDArray[np.float64], b: NDArray[np.float64], *,
                    radius_cap: float) -> tuple[NDArray[np.float64], float] | None:
    """Chebyshev centre of ``{u : A u <= b}``: ``max t`` s.t. ``A u + ||a_r|| t <= b``.

    An LP in ``nu + 1`` variables solved by DAQP's proximal-point iterations; returns
    ``(u, t)`` or ``None`` if DAQP does not report an optimum or ``t < 0`` (empty set).

    Notes
    -----
    The LP optimum need not be unique (any centre of a maximal ball); the radius is DAQP's
    (tolerance 1e-6), the caller checks the exact rows at ``u``.
    """
    import daqp

    nu = A.shape[1]
    norms = np.sqrt(np.einsum("ij,ij->i", A, A))
    Ac = np.empty((A.shape[0] + 1, nu + 1))
    Ac[:-1, :nu] = A
    Ac[:-1, nu] = norms
    Ac[-1] = 0.0
    Ac[-1, nu] = 1.0
    bc = np.append(b, radius_cap)
    f = np.zeros(nu + 1)
    f[nu] = -1.0
    x, _, flag, _ = daqp.solve(np.zeros((nu + 1, nu + 1)), f, Ac, bc, eps_prox=_EPS_PROX)
    if flag != _DAQP_OPTIMAL or not np.all(np.isfinite(x)) or x[nu] < 0.0:
        return None
    return np.asarray(x[:nu], dtype=np.float64), float(x[nu])
