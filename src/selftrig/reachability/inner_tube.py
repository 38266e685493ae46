"""Certified inner tubes of bounded complexity (issue #11): affine images of a template.

Every set of the tube is ``Y_k = c_k + E_k P0`` with a compact template
``P0 = {z : T z <= 1}`` of at most ``m = complexity`` rows (the fixed ``±e_i`` plus seeded
directions, or for ``n_x <= 4`` by default a data-driven one: at most ``m`` facet normals of
the step's own policy set, see :func:`inner_step`), so ``Y_k = {x : T E_k^{-1} (x - c_k) <= 1}``
has at most ``m`` rows whatever the step. One
backward step (eq. (2), Lemma 4.1 with erratum 2, inner version) finds ``c, E`` and an
affine input ``u = v + K z`` such that every point of ``Y_k`` is steered robustly into
``Y_{k+1}``: for each row ``(a_x, a_u, b)`` of the lifted polytope
``L_k = {(x, u) : x in X_k, u in U_k, F (A_k x + B_k u) <= f - h_W(F)}`` (rows tightened
by the tube margin), Farkas' lemma gives

    max_{z in P0} a_x (c + E z) + a_u (v + K z) <= b
    <=>  exists lam >= 0 : lam T = a_x E + a_u K,  lam . 1 + a_x c + a_u v <= b,

linear in ``(lam, E, K, c, v)``. No projection, no vertex enumeration, no inverse of
``A_k`` (only of the LP's own shape matrix ``E``, whose condition number is checked).
The volume ``|det E| vol(P0)`` is raised by a trust-region sequential LP
(``E = E_ref M``; model ``sum_i log M_ii`` by tangent cuts, ``|M_ij| <= tau`` off the
diagonal; a step is accepted only if the true ``log |det E|`` grows).

For ``n_x <= 3`` (:func:`default_pieces`) the input may instead be piecewise affine:
one affine input per facet cone of the template (in 2-D as rich as a vertex control law,
without the vertices), with the template rows chosen from support LPs of the one-step
set (an outer bound, never a projection) and, for one input, from the rows active at each
LP's optimum (the one-step set's own facets through that point, see :func:`_outer_rows`);
the certificate then proves every lifted row on every cone.

The returned H-representation is re-checked *without the LP*: the multipliers are
polished to machine-precision residuals and every lifted row's worst case over the
returned set is bounded from above in floating point with explicit rounding terms
(:func:`check_certificate`); a set whose certified slack is below ``1e-9 (1 + |b|)`` is
shrunk about its centre or refused. See ``docs/inner-tubes.md`` for the argument.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_matrix
from selftrig.errors import (
    DimensionMismatchError,
    EmptySetError,
    InvalidInputError,
    SolverError,
)
from selftrig.optim import LPModel, SparseLP, Status
from selftrig.sets import Polytope
from selftrig.systems import Problem
from selftrig.tolerance import Tolerance, resolve

__all__ = [
    "InnerCertificate",
    "InnerStep",
    "check_certificate",
    "check_template",
    "default_complexity",
    "default_data_rounds",
    "default_pieces",
    "inner_chain",
    "inner_step",
    "inner_terminal",
    "row_bound",
    "template",
]

logger = logging.getLogger(__name__)

Array = NDArray[np.float64]

_U = 2.0 ** -53  # unit roundoff of float64
#: Inward margin every certified row must keep: slack >= _DELTA (1 + |b|).
_DELTA = 1e-9
#: Extra inward margin the LP is asked for, so that its 1e-9 feasibility error and the
#: polishing of the multipliers cannot eat the certified margin.
_DELTA_LP = 1e-6
#: Smallest diagonal dominance of M: below it the set is declared collapsed.
_D_MIN = 1e-7
#: Largest per-iteration growth of an axis (keeps the LP bounded).
_GROW = 8.0
_MAX_COND = 1e12
#: Weight (times n) of the smallest log-scaling in the LP objective (see _fit_once).
_MIN_WEIGHT = 0.0
#: The sequential LP stops when an accepted step gains less than this in log |det E|.
_GAIN_TOL = 1e-2
_SHRINKS = (1e-6, 1e-4, 1e-2, 1e-1)
#: Relative room asked for W_{k-1} in Y_k when the volume fit leaves too little (see
#: _fit_with_room); then ``_ROOM / 4`` and 0 are tried.
_ROOM = 0.25
#: Refits per room level (each adds the facet normals of the rejected fit).
_ROOM_ROUNDS = 3
#: A fitted terminal set is replaced by X_N itself when ``Y_N ⊖ W_{N-1}`` loses more than
#: this fraction of the width of ``X_N ⊖ W_{N-1}`` along a facet normal (_erosion_loss).
_TERMINAL_LOSS = 0.25
#: A point the set must contain (``contain=``) is held at this level of P0 (or deeper).
_POINT_LEVEL = 0.99
#: Data-driven templates (_data_refine): hit-and-run chains x steps kept per chain (the
#: samples only rank rows and compare volumes; they never enter a proof).
_DATA_CHAINS = 32
_DATA_STEPS = 100
_DATA_BURN = 30
#: Rows are ranked on samples of the policy set enlarged by this factor about the centre.
_DATA_ENLARGE = 1.5
#: A data-driven fit replaces the current set only if its estimated volume is larger by this.
_DATA_GAIN = 0.02
#: LPs of the sequential scheme per data-driven fit (its template already has the step's
#: normals, so the identity is close to the optimum; measured: more LPs add < 1 % volume).
_DATA_ITERS = 3
#: LPs of the default-template fit when data-driven rounds follow (it only supplies the
#: policy and the centre of the first round) and the start is warm.
_DATA_BASE_ITERS = 3
#: A piecewise-input refit replaces the set only if its volume is larger by this.
_PIECES_GAIN = 1e-3
#: Outer-template rounds (_outer_refine) and random directions per n^2 of their support LPs.
_OUTER_ROUNDS = 2
_OUTER_DIRS = 8
#: A lifted row is active at a support LP's optimum if its slack is below this (1 + |b|).
_ACTIVE = 1e-7


def _gamma(k: int) -> float:
    """Higham's gamma_k = k u / (1 - k u), doubled for safety (sums of k products)."""
    return 2.0 * (k + 2) * _U / (1.0 - (k + 2) * _U)


def default_complexity(n_x: int) -> int:
    """Return the default number of rows per set: ``8 n_x`` for ``n_x <= 2``, else ``4 n_x``.

    Parameters
    ----------
    n_x : int
        State dimension.

    Returns
    -------
    int
        ``8 n_x`` if ``n_x <= 2`` (16 rows in 2-D), else ``4 n_x`` (the row bound of every
        set but possibly ``Y_N``, see docs/inner-tubes.md). Measured (session 5, the
        benchmark's random 2-state systems, N = 10): ``m = 8 / 12 / 16`` give median
        vol(Y_0)/vol(X*_0) 0.842 / 0.889 / 0.922, the two systems whose X*_0 has 24
        facets 0.750-0.771 / 0.817-0.819 / 0.838-0.870, for 1.0 / 1.7 / 2.3x the CPU time of
        ``m = 8`` (2-5 s per tube); in 3-D ``m = 18`` instead of 12 cost 3.5x and lost
        volume on one system of four (0.929 -> 0.775), so larger systems keep ``4 n_x``.
    """
    n = int(n_x)
    return 8 * n if n <= 2 else 4 * n


def _start_rows(n_x: int) -> int:
    """Rows of the fixed start template when data-driven rounds follow: ``4 n_x``."""
    return 4 * int(n_x)


#: by default, no data rounds on a target with more rows than this many per template row
_DATA_MAX_TARGET_ROWS_PER_ROW = 16


def default_data_rounds(n_x: int) -> int:
    """Return the default number of data-driven template rounds per step (``_data_refine``).

    Parameters
    ----------
    n_x : int
        State dimension.

    Returns
    -------
    int
        2 for ``n_x <= 4`` (where the exact tube finishes and the volume gain is measured:
        median vol(Y_0)/vol(X*_0) 0.636 -> 0.864 on the benchmark's random systems), 0
        above: at n_x = 10 one round doubled the CPU time of a step and was accepted on 1
        step of 8, so larger systems keep the default template unless ``data`` is given.
    """
    return 2 if int(n_x) <= 4 else 0


def default_pieces(n_x: int) -> bool:
    """Return whether :func:`inner_step` refits with a piecewise-affine input by default.

    Parameters
    ----------
    n_x : int
        State dimension.

    Returns
    -------
    bool
        True for ``n_x <= 3`` (measured gain, see docs/inner-tubes.md), False above: the
        LP has ``m`` times the multipliers, and at ``n_x = 4`` it cost 15x the CPU time
        for no measured volume gain (random systems seeds 1, 3: 0.481 -> 0.486,
        0.251 -> 0.249), so larger systems keep the single affine input and their cost.
    """
    return int(n_x) <= 3


def check_template(T: ArrayLike) -> Array:
    """Return ``T`` as a float array if ``P0 = {z : T z <= 1}`` is compact, else raise.

    Parameters
    ----------
    T : array_like, shape (m, n)
        Template rows.

    Returns
    -------
    ndarray
        The rows, unchanged.

    Raises
    ------
    InvalidInputError
        If a row is not finite or ``P0`` is unbounded (rank ``T < n`` or no ``y > 0`` with
        ``T' y = 0``): an unbounded template cannot be an image inside a compact X_k, and
        the radius bound of the certificate would not exist.

    Notes
    -----
    Cost: one SVD and one LP (:meth:`Polytope.is_bounded`).
    """
    Tm = np.asarray(T, dtype=np.float64)
    if Tm.ndim != 2 or Tm.shape[0] == 0 or not np.all(np.isfinite(Tm)):
        raise InvalidInputError(f"`T` must be a finite (m, n) array; got shape {Tm.shape}")
    if not Polytope(Tm, np.ones(Tm.shape[0])).is_bounded():
        raise InvalidInputError(
            f"`T`: the template {{z : T z <= 1}} ({Tm.shape[0]} rows in dimension "
            f"{Tm.shape[1]}) is unbounded; a template must be compact")
    return Tm


def template(n_x: int, complexity: int) -> Array:
    """Return the template rows ``T`` (``complexity x n_x``) of ``P0 = {z : T z <= 1}``.

    The first ``2 n_x`` rows are ``±e_i`` (so ``P0`` lies in the unit box and is compact);
    the others come in ``±`` pairs: first the diagonals ``e_i ± e_{i+1}`` (cyclic), then
    seeded random directions, each ``d`` scaled so that the cut ``|d z| <= 1`` removes the
    corners of the box at 3/4 of its extent along ``d`` (``d / (0.75 |d|_1)``).
    Deterministic in ``(n_x, complexity)``.

    Parameters
    ----------
    n_x : int
        State dimension (>= 1).
    complexity : int
        Number of rows ``m >= 2 n_x``.

    Returns
    -------
    ndarray, shape (complexity, n_x)
        The rows ``T``.

    Raises
    ------
    InvalidInputError
        If ``n_x < 1`` or ``complexity < 2 n_x``.
    """
    n, m = int(n_x), int(complexity)
    if n < 1:
        raise InvalidInputError(f"`n_x` must be >= 1; got {n_x!r}")
    if m < 2 * n:
        raise InvalidInputError(
            f"`complexity` must be >= 2 n_x = {2 * n} (the template needs ±e_i); got {m}")
    rows = [np.eye(n), -np.eye(n)]
    extra = m - 2 * n
    if extra:
        # first the diagonals e_i ± e_j of neighbouring axes (a regular octagon for n = 2),
        # then seeded random directions; each pair ±d cut at 3/4 of the box extent along d
        pairs: list[Array] = []
        for s in (1.0, -1.0):
            for i in range(n if n > 2 else 1):
                d = np.zeros(n)
                d[i], d[(i + 1) % n] = 1.0, s
                pairs.append(d)
        rng = np.random.default_rng(1_000_003 * n + m)
        need = (extra + 1) // 2
        if len(pairs) < need:
            pairs.extend(rng.normal(size=(need - len(pairs), n)))
        D = np.array(pairs[:need])
        D /= 0.75 * np.abs(D).sum(axis=1, keepdims=True)
        rows.append(np.vstack([D, -D])[:extra] if extra % 2 == 0
                    else np.vstack([D, -D[:-1]]))
    return np.vstack(rows)


# --------------------------------------------------------------------------- results
@dataclass(frozen=True)
class InnerCertificate:
    """The proof that one set of an inner tube satisfies its step's inclusion.

    For ``kind == "step"`` (k < N) the claim is ``set ⊆ X_k`` and, for every ``x`` in
    the set, the input ``u(x) = u0 + K x`` lies in the tightened ``U_k`` and
    ``A_k x + B_k u(x) + w`` lies in the tightened target for every ``w`` in ``W_k``; for
    ``kind == "terminal"`` the claim is ``set ⊆ X_N``.

    Attributes
    ----------
    k : int
        The step.
    kind : {"step", "terminal"}
        ``"step"`` (Y_k ⊆ X_k ∩ Pre(Y_{k+1} ⊖ W_k)) or ``"terminal"`` (Y_N ⊆ X_N).
    H, h : ndarray
        The certified H-representation (identical to ``set.A``, ``set.b``).
    a_x, a_u, b : ndarray
        The lifted rows ``a_x x + a_u u <= b`` (target rows shifted by the upper bound of
        ``h_W`` and tightened by the margin, tightened input rows, state rows).
    kinds : tuple of str
        ``"target"``, ``"input"`` or ``"state"`` per lifted row.
    K, u0 : ndarray
        The affine policy in state coordinates, ``u(x) = u0 + K x``.
    multipliers : ndarray, shape (rows, set rows)
        Farkas multipliers (>= 0): ``multipliers[r] @ H ~ a_x[r] + a_u[r] K``.
    slack : ndarray
        Certified lower bounds of ``b_r - max_{x in set} (a_x x + a_u u(x))_r``.
    required : ndarray
        The inward margin each slack had to reach, ``1e-9 (1 + |b_r|)``.
    radius : float
        Certified bound of ``|x|_inf`` over the set (used for the residual terms).
    margin : float
        The tube margin ε the rows were tightened with.
    centre, shape : ndarray
        ``c`` and ``E`` of ``set ≈ c + E P0`` (warm start of the next step; not part of the
        proof).
    shrink : float
        Relative shrink applied about the centre to pass the check (0 if none).
    volume_log : float
        ``log |det E|`` (the set's volume is ``|det E| vol(P0)``, up to rounding).
    template : ndarray or None
        The rows ``T`` of the template ``P0`` the set is an image of (``None``: the default
        :func:`template`; else a data-driven template, see :func:`inner_step`). Not part
        of the proof.
    warm_shape : ndarray or None
        ``E`` of the default-template fit at this step (warm start of the next step when
        ``template`` is data-driven; ``None``: ``shape``). Not part of the proof.
    cover : ndarray or None
        ``None``: one affine input ``u0 + K x`` on the whole set (``K`` is ``(n_u, n_x)``,
        ``multipliers`` is ``(rows, set rows)``). Else ``[Q | e]`` (``p x (n_x + 1)``): the
        pieces ``C_i = {x : Q_j x - e_j <= Q_i x - e_i for all j}`` (``p`` = set rows: the
        facet cones of the set) cover every x, and piece i has its own input
        ``u0[i] + K[i] x`` (``K`` is ``(p, n_u, n_x)``, ``u0`` ``(p, n_u)``);
        ``multipliers[r, i]`` (``rows x p x p``) bound row r over the superset
        ``{H_i x <= h_i} ∩ C_i`` of ``set ∩ C_i`` (C_i rounded outward, see
        ``_cover_rows``); a row with ``a_u = 0`` uses ``multipliers[r, 0]`` over the set.
    """

    k: int
    kind: Literal["step", "terminal"]
    H: Array
    h: Array
    a_x: Array
    a_u: Array
    b: Array
    kinds: tuple[str, ...]
    K: Array
    u0: Array
    multipliers: Array
    slack: Array
    required: Array
    radius: float
    margin: float
    centre: Array
    shape: Array
    shrink: float
    volume_log: float
    template: Array | None = None
    warm_shape: Array | None = None
    cover: Array | None = None

    @property
    def min_relative_slack(self) -> float:
        """Return ``min_r slack_r / (1 + |b_r|)`` (>= 1e-9 for a valid certificate)."""
        if self.slack.size == 0:
            return float("inf")
        return float(np.min(self.slack / (1.0 + np.abs(self.b))))


@dataclass(frozen=True)
class InnerStep:
    """One set of an inner tube with its certificate and the wall-clock time it took.

    Attributes
    ----------
    set : Polytope
        The certified set Y_k (H-representation).
    certificate : InnerCertificate
        The proof of its step's inclusion (:func:`check_certificate` re-checks it).
    seconds : float
        Wall-clock seconds of the step.
    """

    set: Polytope
    certificate: InnerCertificate
    seconds: float


# --------------------------------------------------------------------------- certified bounds
def _polish(lam: Array, H: Array, g: Array, rounds: int = 3) -> Array:
    """Refine ``lam >= 0`` so that ``lam H`` matches ``g`` to machine precision.

    A least-squares correction on the support of ``lam`` (the LP's basis), clipped to
    ``lam >= 0``; the result is only a candidate: the residual is bounded afterwards.
    """
    lam = np.maximum(lam, 0.0)
    for _ in range(rounds):
        r = g - lam @ H
        if not np.any(r):
            break
        S = np.flatnonzero(lam > 1e-14 * max(1.0, float(lam.max(initial=0.0))))
        if S.size == 0:
            break
        delta, *_ = np.linalg.lstsq(H[S].T, r, rcond=None)
        cand = lam.copy()
        cand[S] = np.maximum(lam[S] + delta, 0.0)
        if np.abs(g - cand @ H).sum() >= np.abs(r).sum():
            break
        lam = cand
    return lam


def row_bound(H: Array, h: Array, g: Array, *, lam: Array, radius: float,
              g_err: Array | float = 0.0) -> float:
    """Certified upper bound of ``max {g x : H x <= h}`` from multipliers ``lam``.

    Parameters
    ----------
    H, h : ndarray
        The set (non-empty, ``|x|_inf <= radius`` on it).
    g : ndarray
        The direction as computed.
    lam : ndarray
        Candidate multipliers (clipped to >= 0 here).
    radius : float
        Certified bound of ``|x|_inf`` over the set.
    g_err : ndarray or float
        Element-wise bound of ``|g_true - g|`` (rounding of the computed direction).

    Returns
    -------
    float
        An upper bound of ``max {g_true x : H x <= h}`` valid for the exact reals.

    Notes
    -----
    ``g x = lam H x + e x <= lam h + |e|_1 radius`` for ``lam >= 0`` and ``e = g - lam H``;
    every floating-point operation is covered by a gamma term, so the bound holds for the
    exact reals (rounded upward, never trusting a solver tolerance). Cost O(m n).
    """
    lam = np.maximum(lam, 0.0)
    m, n = H.shape
    e = g - lam @ H
    e_abs = np.abs(e) + _gamma(m + 1) * (np.abs(g) + lam @ np.abs(H)) + g_err
    val = float(lam @ h)
    err = _gamma(m) * float(lam @ np.abs(h))
    res = float(e_abs.sum()) * (1.0 + _gamma(n)) * radius
    return (val + err + res) * (1.0 + 4 * _U) + 4 * _U * abs(val)


class _DualSupport:
    """Certified support bounds of ``{x : A x <= b}`` through the dual LP (multipliers)."""

    def __init__(self, A: Array, b: Array, *, radius: bool = True) -> None:
        self.A, self.b = A, b
        m, n = A.shape
        self._lp = LPModel(np.zeros((0, m)), np.zeros(0), A.T, np.zeros(n),
                           bounds=(np.zeros(m), np.full(m, np.inf)))
        # radius=False: multipliers only (the caller bounds |x|_inf over a superset)
        self.radius = self._radius() if radius else float("inf")

    def multipliers(self, d: Array) -> Array | None:
        """Multipliers of ``min lam b : lam A = d, lam >= 0`` (None if the LP has none)."""
        self._lp.set_rhs(b_eq=d)
        res = self._lp.minimize(self.b)
        if res.status is not Status.OPTIMAL or res.x is None:
            return None
        return _polish(res.x, self.A, d)

    def _radius(self) -> float:
        n = self.A.shape[1]
        vals, rho = [], 0.0
        for s in (1.0, -1.0):
            for i in range(n):
                d = np.zeros(n)
                d[i] = s
                lam = self.multipliers(d)
                if lam is None:
                    raise SolverError(
                        f"certified bound of |x_{i}|: the set is unbounded or the dual LP "
                        "failed", backend="highspy")
                lam = np.maximum(lam, 0.0)
                m = self.A.shape[0]
                e = np.abs(d - lam @ self.A) + _gamma(m + 1) * (1.0 + lam @ np.abs(self.A))
                rho = max(rho, float(e.sum()))
                vals.append(float(lam @ self.b) + _gamma(m) * float(lam @ np.abs(self.b)))
        if rho >= 0.5:
            raise SolverError(f"certified radius: multiplier residual {rho:.3g} too large",
                              backend="highspy")
        # x_i <= lam b + |e|_1 |x|_inf for every i and sign, hence |x|_inf (1 - rho) <= max.
        return max(*vals, 0.0) / (1.0 - rho) * (1.0 + 1e-12) + 1e-300

    def bound(self, d: Array, g_err: Array | float = 0.0) -> float:
        """Certified upper bound of ``max d x`` over the set (``inf`` if none found)."""
        lam = self.multipliers(d)
        if lam is None:
            return float("inf")
        return row_bound(self.A, self.b, d, lam=lam, radius=self.radius, g_err=g_err)


def _support_upper(W: Polytope, D: Array) -> Array:
    """Upper bounds of ``h_W(d)`` for the rows ``d`` of ``D`` (rounded up, certified).

    Boxes: the closed form plus a gamma term; otherwise dual multipliers with a certified
    residual bound (:class:`_DualSupport`).
    """
    n = W.dim
    if W.is_box:
        E = np.vstack([np.eye(n), -np.eye(n)])
        hb = np.asarray(W.support(E), dtype=np.float64)  # exact: one product with ±1
        rad = np.maximum(np.abs(hb[:n]), np.abs(hb[n:]))
        h = np.asarray(W.support(D), dtype=np.float64)
        return np.asarray(h + _gamma(n) * (np.abs(D) @ rad) + 4 * _U * np.abs(h))
    ds = _DualSupport(np.asarray(W.A), np.asarray(W.b))
    return np.array([ds.bound(d) for d in D])


# --------------------------------------------------------------------------- lifted rows
@dataclass(frozen=True)
class _Rows:
    a_x: Array
    a_u: Array
    b: Array
    err_x: Array  # element-wise bound of |a_x true - a_x|
    err_u: Array
    kinds: tuple[str, ...]


def _down(x: Array, scale: Array) -> Array:
    """Round ``x`` (computed with error <= 8u scale) down to a certified lower bound."""
    return np.asarray(x - 8 * _U * (scale + np.abs(x)))


def _lifted_rows(target: Polytope, A: Array, B: Array, U: Polytope, W: Polytope,  # noqa: PLR0917 - order of eq. (6)
                 X: Polytope, margin: float) -> _Rows:
    """Rows of L_k with the tube margin (contract #14.1) and certified rounding."""
    n, nu = B.shape
    F, f = np.asarray(target.A), np.asarray(target.b)
    hw = _support_upper(W, F)
    ft = f - hw
    bt = _down(ft - margin * (1.0 + np.abs(ft)), np.abs(f) + np.abs(hw))
    G, g = np.asarray(U.A), np.asarray(U.b)
    bu = _down(g - margin * (1.0 + np.abs(g)), np.abs(g))
    Hx, hx = np.asarray(X.A), np.asarray(X.b)
    ax = np.vstack([F @ A, np.zeros((G.shape[0], n)), Hx])
    au = np.vstack([F @ B, G, np.zeros((Hx.shape[0], nu))])
    ex = np.vstack([_gamma(n) * (np.abs(F) @ np.abs(A)), np.zeros((G.shape[0] + Hx.shape[0], n))])
    eu = np.vstack([_gamma(n) * (np.abs(F) @ np.abs(B)),
                    np.zeros((G.shape[0] + Hx.shape[0], nu))])
    kinds = ("target",) * F.shape[0] + ("input",) * G.shape[0] + ("state",) * Hx.shape[0]
    return _Rows(ax, au, np.concatenate([bt, bu, hx]), ex, eu, kinds)


def _terminal_rows(X: Polytope) -> _Rows:
    Hx, hx = np.asarray(X.A), np.asarray(X.b)
    z = np.zeros((Hx.shape[0], 0))
    return _Rows(Hx, z, hx.copy(), np.zeros_like(Hx), z, ("state",) * Hx.shape[0])


# --------------------------------------------------------------------------- the LP
def _tangents() -> Array:
    return np.geomspace(_D_MIN, _GROW, 60)


@dataclass
class _Fit:
    c: Array
    E: Array
    v: Array
    Kz: Array
    lam: Array
    gain: float


@dataclass(frozen=True)
class _Widths:
    """Lower bounds ``width(c + E P0, d_j) >= w_j`` asked of the fit (room for W_{k-1})."""

    D: Array  # (q, n) directions in state coordinates
    w: Array  # (q,) required widths


def _p0_extremes(T: Array, G: Array) -> tuple[Array, Array]:
    """Maximisers and minimisers over ``P0 = {T z <= 1}`` of ``g z`` for the rows g of G.

    Only used to build the (restricting, not certified) width rows of the LP: a point
    slightly off P0 because of the LP tolerance only perturbs a heuristic constraint.
    """
    n = T.shape[1]
    lp = LPModel(T, np.ones(T.shape[0]), bounds=(np.full(n, -np.inf), np.full(n, np.inf)))
    zp, zm = np.zeros((G.shape[0], n)), np.zeros((G.shape[0], n))
    for j, g in enumerate(G):
        for out, sgn in ((zp, -1.0), (zm, 1.0)):
            res = lp.minimize(sgn * g)
            if res.status is not Status.OPTIMAL or res.x is None:
                raise SolverError("inner tube: LP over the template failed", backend="highspy")
            out[j] = res.x
    return zp, zm


def _fit_once(rows: _Rows, T: Array, E_ref: Array, lp: SparseLP, tau: float,  # noqa: PLR0917
              widths: _Widths | None = None, points: Array | None = None,
              c_ref: Array | None = None) -> _Fit | None:
    """One LP of the sequential scheme: best ``E = E_ref M`` (Farkas rows, module doc).

    The model objective is ``sum_i log M_ii`` (concave, tangent cuts: exact for pure
    scalings of the columns of ``E_ref``) with the off-diagonal entries in the trust region
    ``|M_ij| <= tau``; the caller accepts the step only if the true ``log |det E|`` grows.
    ``widths``: rows ``d' E_ref M (z+ - z-) >= w`` with ``z±`` the extreme points of
    ``d' E_ref z`` over P0; since ``z± ∈ P0``, they imply ``width(c + E P0, d) >= w``
    (a linear sufficient condition; they only restrict the LP, never the certificate).
    ``points``: rows ``c + E_ref M z_p = p`` with ``z_p`` the reference coordinates of
    ``p`` about ``c_ref``, pulled into ``_POINT_LEVEL P0``; they imply ``p ∈ c + E P0``
    (a sufficient condition).
    """
    n = E_ref.shape[0]
    nu = rows.a_u.shape[1]
    m = T.shape[0]
    R = rows.b.size
    tang = _tangents()
    G = tang.size
    oM = 0
    oK = oM + n * n
    oc = oK + nu * n
    ov = oc + n
    ot = ov + nu
    os_ = ot + n
    ol = os_ + 1
    nv = ol + R * m
    P = rows.a_x @ E_ref  # (R, n)
    blocks_r: list[Array] = []
    blocks_c: list[Array] = []
    blocks_v: list[Array] = []

    def add(r: Array, c: Array, v: Array) -> None:
        blocks_r.append(np.asarray(r, dtype=np.float64).ravel())
        blocks_c.append(np.asarray(c, dtype=np.float64).ravel())
        blocks_v.append(np.asarray(v, dtype=np.float64).ravel())

    # (1) equalities (r, l), row id r n + l:
    #     sum_i T[i,l] lam[r,i] - sum_j P[r,j] M[j,l] - sum_q au[r,q] K[q,l] = 0
    rr, ll = np.meshgrid(np.arange(R), np.arange(n), indexing="ij")
    row_id = rr * n + ll
    Tnz_i, Tnz_l = np.nonzero(T)
    r_rep = np.repeat(np.arange(R), Tnz_i.size)
    add(r_rep * n + np.tile(Tnz_l, R), ol + r_rep * m + np.tile(Tnz_i, R),
        np.tile(T[Tnz_i, Tnz_l], R))
    for j in range(n):
        add(row_id, oM + j * n + ll, -np.repeat(P[:, j:j + 1], n, axis=1))
    for q in range(nu):
        add(row_id, oK + q * n + ll, -np.repeat(rows.a_u[:, q:q + 1], n, axis=1))
    n_eq = R * n
    # (2) R inequalities: sum_i lam[r,i] + ax c + au v <= b - delta_lp
    base = n_eq
    add(np.repeat(base + np.arange(R), m), ol + np.arange(R * m), np.ones(R * m))
    for j in range(n):
        add(base + np.arange(R), np.full(R, oc + j), rows.a_x[:, j])
    for q in range(nu):
        add(base + np.arange(R), np.full(R, ov + q), rows.a_u[:, q])
    base += R
    # (3) t_i <= log a + (M_ii - a)/a for every tangent point a
    diag = oM + np.arange(n) * (n + 1)
    for gi, a in enumerate(tang):
        rid = base + gi * n + np.arange(n)
        add(rid, ot + np.arange(n), np.ones(n))
        add(rid, diag, -np.full(n, 1.0 / a))
    # (4) s <= t_i: the smallest log-scaling, rewarded so that no axis is sacrificed
    base_s = base + G * n
    add(base_s + np.arange(n), np.full(n, os_), np.ones(n))
    add(base_s + np.arange(n), ot + np.arange(n), -np.ones(n))
    n_rows = base_s + n
    n_w = 0
    if widths is not None and widths.D.shape[0]:
        # (5) width rows: coefficient of M[a, b] is (d' E_ref)[a] (z+ - z-)[b]
        G_ref = widths.D @ E_ref
        zp, zm = _p0_extremes(T, G_ref)
        n_w = widths.D.shape[0]
        coef = G_ref[:, :, None] * (zp - zm)[:, None, :]  # (q, n, n)
        add(np.repeat(n_rows + np.arange(n_w), n * n), np.tile(oM + np.arange(n * n), n_w),
            coef.reshape(-1))
    n_rows += n_w
    n_p = 0
    if points is not None and points.shape[0]:
        # (6) point rows, row (j, l): c_l + sum_ab E_ref[l, a] M[a, b] z_j[b] = p_j[l]
        cr = np.zeros(n) if c_ref is None else c_ref
        Z = np.linalg.solve(E_ref, (points - cr).T).T
        lvl = np.max(Z @ T.T, axis=1) / _POINT_LEVEL
        Z = Z / np.maximum(lvl, 1.0)[:, None]
        n_p = points.shape[0] * n
        rid = n_rows + np.arange(n_p)
        add(rid, oc + np.tile(np.arange(n), points.shape[0]), np.ones(n_p))
        coef = E_ref[None, :, :, None] * Z[:, None, None, :]  # (j, l, a, b)
        add(np.repeat(rid, n * n), np.tile(oM + np.arange(n * n), n_p), coef.reshape(-1))
    n_rows += n_p
    A = sp.csc_matrix((np.concatenate(blocks_v), (np.concatenate(blocks_r).astype(np.int64),
                                                  np.concatenate(blocks_c).astype(np.int64))),
                      shape=(n_rows, nv))
    rl = np.full(n_rows, -np.inf)
    ru = np.zeros(n_rows)
    rl[:n_eq] = 0.0
    ru[n_eq:n_eq + R] = rows.b - _DELTA_LP * (1.0 + np.abs(rows.b))
    ru[base:base_s] = np.repeat(np.log(tang) - 1.0, n)
    ru[base_s:base_s + n] = 0.0
    if n_w:
        assert widths is not None
        rl[base_s + n:base_s + n + n_w] = widths.w
        ru[base_s + n:base_s + n + n_w] = np.inf
    if n_p:
        assert points is not None
        rl[n_rows - n_p:] = points.reshape(-1)
        ru[n_rows - n_p:] = points.reshape(-1)
    lb = np.full(nv, -np.inf)
    ub = np.full(nv, np.inf)
    lb[oM:oM + n * n] = -tau
    ub[oM:oM + n * n] = tau
    lb[diag] = _D_MIN
    ub[diag] = _GROW
    lb[ol:] = 0.0
    cost = np.zeros(nv)
    cost[ot:ot + n] = -1.0
    cost[os_] = -_MIN_WEIGHT * n
    status, x = lp.solve(cost, A, rl, ru, lb, ub)
    if x is None:
        if status is Status.INFEASIBLE:
            return None
        raise SolverError(f"inner-tube LP failed: {status.value}", status=status,
                          backend="highspy")
    M = x[oM:oM + n * n].reshape(n, n)
    return _Fit(c=x[oc:oc + n], E=E_ref @ M, v=x[ov:ov + nu],
                Kz=x[oK:oK + nu * n].reshape(nu, n), lam=x[ol:].reshape(R, m),
                gain=_merit(E_ref @ M) - _merit(E_ref))


def _merit(E: Array) -> float:
    """``log |det E| + w n log sigma_min(E)``: volume, and no axis sacrificed for it."""
    sign, logdet = np.linalg.slogdet(E)
    if sign == 0:
        return -np.inf
    smin = float(np.linalg.svd(E, compute_uv=False)[-1])
    return float(logdet) + _MIN_WEIGHT * E.shape[0] * float(np.log(max(smin, 1e-300)))


def _fit(rows: _Rows, T: Array, E_ref: Array, *, iters: int, k: int, what: str,
         widths: _Widths | None = None, points: Array | None = None,
         c_ref: Array | None = None) -> _Fit:
    """Trust-region sequential LP: re-base ``E_ref <- E`` while ``log |det E|`` grows.

    A step is accepted when the true gain ``log |det M|`` (not the LP's model value) is
    positive; otherwise the off-diagonal trust region is divided by 4. Stops after
    ``iters`` LPs or when an accepted gain is below ``_GAIN_TOL`` (1 % of volume).
    """
    lp = SparseLP(feasibility_tolerance=1e-9)
    best: _Fit | None = None
    tau = 0.5
    for it in range(iters):
        fit = _fit_once(rows, T, E_ref if best is None else best.E, lp, tau, widths,
                        points, c_ref if best is None else best.c)
        if fit is None:
            if best is None:
                raise EmptySetError(
                    f"inner step {k}: no affine image of the template fits {what} (the set is "
                    f"empty or thinner than {_D_MIN:g} times the reference shape)", step=k)
            break
        logger.debug("inner step %d LP %d (tau %.3g): log-volume gain %.4g", k, it, tau,
                     fit.gain)
        if best is None or fit.gain > 0.0:
            small = best is not None and fit.gain < _GAIN_TOL
            best = fit
            if small:
                break
            tau = min(2.0 * tau, 1.0)
        else:
            # a rejected step that changes the volume by under _GAIN_TOL means the model
            # sees no better point nearby: stop; else retry in a smaller trust region
            tau *= 0.25
            if fit.gain > -_GAIN_TOL or tau < 1e-3:
                break
    assert best is not None
    return best


# --------------------------------------------------------------------------- piecewise policy
@dataclass
class _PFit:
    """A fit with one affine input per piece of a cover of P0 (see :func:`_fit_pieces`)."""

    c: Array
    E: Array
    v: Array  # (p, nu)
    Kz: Array  # (p, nu, n)
    lam_u: Array  # (R_u, p, m + p - 1): multipliers over each piece (rows with a_u != 0)
    lam_s: Array  # (R_s, m): multipliers over P0 (rows with a_u = 0)
    gain: float


def _piece_rows(T: Array, i: int) -> tuple[Array, Array]:
    """Rows of the facet cone i of P0: ``T_i z <= 1`` and ``(T_j - T_i) z <= 0`` (j != i).

    The other rows ``T_j z <= 1`` are implied (``T_j z <= T_i z <= 1``), so the piece has
    ``m`` rows; the m pieces cover P0 (every z has a largest ``T_i z``).
    """
    others = np.delete(np.arange(T.shape[0]), i)
    return (np.vstack([T[i:i + 1], T[others] - T[i]]),
            np.concatenate([[1.0], np.zeros(others.size)]))


def _fit_pieces_once(rows: _Rows, T: Array, E_ref: Array, lp: SparseLP,
                     tau: float) -> _PFit | None:
    """One LP of the sequential scheme with a piecewise-affine input (Farkas per piece).

    The pieces are the facet cones of P0 (:func:`_piece_rows`, i = 1..m); each has its
    own input ``v_i + K_i z``. A lifted row with ``a_u != 0`` must hold on every piece
    under its input (Farkas over the piece's m rows), a row with ``a_u = 0`` on P0.
    Linear in ``(M, c, v_i, K_i, lam)``; the objective and trust region are those of
    :func:`_fit_once`. Size: ``R_u m^2 + R_s m + ...`` variables, ``(R_u m + R_s) n``
    equalities (``R_u`` rows with an input term).
    """
    n = E_ref.shape[0]
    nu = rows.a_u.shape[1]
    m = p = T.shape[0]
    q = m
    iu = np.flatnonzero(np.any(rows.a_u != 0.0, axis=1)) if nu else np.zeros(0, dtype=np.intp)
    is_ = np.setdiff1d(np.arange(rows.b.size), iu)
    Ru, Rs = iu.size, is_.size
    tang = _tangents()
    G = tang.size
    oM = 0
    oK = oM + n * n
    oc_ = oK + p * nu * n
    ov = oc_ + n
    ot = ov + p * nu
    olu = ot + n
    ols = olu + Ru * p * q
    nv = ols + Rs * m
    P = rows.a_x @ E_ref
    br: list[NDArray[np.int64]] = []
    bc: list[NDArray[np.int64]] = []
    bv: list[Array] = []

    def add(r: ArrayLike, c: ArrayLike, v: ArrayLike) -> None:
        br.append(np.asarray(r, dtype=np.int64).ravel())
        bc.append(np.asarray(c, dtype=np.int64).ravel())
        bv.append(np.asarray(v, dtype=np.float64).ravel())

    ll = np.arange(n)
    # (1) piece equalities, id ((a p + i) n + l) for the a-th row of iu:
    #     sum_s Tp_i[s, l] lam[a, i, s] - sum_j P[r, j] M[j, l] - sum_s au[r, s] K_i[s, l] = 0
    off_u = np.zeros((p, q))
    for i in range(p):
        Tp, op = _piece_rows(T, i)
        off_u[i] = op
        si, sl = np.nonzero(Tp)
        for a in range(Ru):
            add(((a * p + i) * n + sl), olu + (a * p + i) * q + si, Tp[si, sl])
    if Ru:
        aa, ii, lg = np.meshgrid(np.arange(Ru), np.arange(p), ll, indexing="ij")
        rid = (aa * p + ii) * n + lg
        for j in range(n):
            add(rid, oM + j * n + lg, -P[iu][aa, j])
        for s in range(nu):
            add(rid, oK + (ii * nu + s) * n + lg, -rows.a_u[iu][aa, s])
    base = Ru * p * n
    # (1') P0 equalities for rows with a_u = 0, id base + a n + l
    if Rs:
        si, sl = np.nonzero(T)
        for a in range(Rs):
            add(base + a * n + sl, ols + a * m + si, T[si, sl])
        a2, l2 = np.meshgrid(np.arange(Rs), ll, indexing="ij")
        for j in range(n):
            add(base + a2 * n + l2, oM + j * n + l2, -P[is_][a2, j])
    n_eq = base + Rs * n
    # (2) inequalities: off . lam + ax c + au v_i <= b - delta_lp
    b_lp = rows.b - _DELTA_LP * (1.0 + np.abs(rows.b))
    rid0 = n_eq
    ru_list: list[Array] = []
    for a, r in enumerate(iu):
        for i in range(p):
            rid = rid0 + a * p + i
            add(np.full(q, rid), olu + (a * p + i) * q + np.arange(q), off_u[i])
            add(np.full(n, rid), oc_ + ll, rows.a_x[r])
            add(np.full(nu, rid), ov + i * nu + np.arange(nu), rows.a_u[r])
        ru_list.append(np.full(p, b_lp[r]))
    rid0 += Ru * p
    for a, r in enumerate(is_):
        add(np.full(m, rid0 + a), ols + a * m + np.arange(m), np.ones(m))
        add(np.full(n, rid0 + a), oc_ + ll, rows.a_x[r])
    ru_list.append(b_lp[is_])
    n_in = Ru * p + Rs
    base_t = n_eq + n_in
    diag = oM + ll * (n + 1)
    for gi, a in enumerate(tang):
        rid = base_t + gi * n + ll
        add(rid, ot + ll, np.ones(n))
        add(rid, diag, -np.full(n, 1.0 / a))
    n_rows = base_t + G * n
    A = sp.csc_matrix((np.concatenate(bv), (np.concatenate(br), np.concatenate(bc))),
                      shape=(n_rows, nv))
    rl = np.full(n_rows, -np.inf)
    ru = np.zeros(n_rows)
    rl[:n_eq] = 0.0
    ru[n_eq:base_t] = np.concatenate(ru_list)
    ru[base_t:] = np.repeat(np.log(tang) - 1.0, n)
    lb = np.full(nv, -np.inf)
    ub = np.full(nv, np.inf)
    lb[oM:oM + n * n] = -tau
    ub[oM:oM + n * n] = tau
    lb[diag] = _D_MIN
    ub[diag] = _GROW
    lb[olu:] = 0.0
    cost = np.zeros(nv)
    cost[ot:ot + n] = -1.0
    status, x = lp.solve(cost, A, rl, ru, lb, ub)
    if x is None:
        if status is Status.INFEASIBLE:
            return None
        raise SolverError(f"inner-tube LP (pieces) failed: {status.value}", status=status,
                          backend="highspy")
    M = x[oM:oM + n * n].reshape(n, n)
    return _PFit(c=x[oc_:oc_ + n], E=E_ref @ M, v=x[ov:ov + p * nu].reshape(p, nu),
                 Kz=x[oK:oK + p * nu * n].reshape(p, nu, n),
                 lam_u=x[olu:ols].reshape(Ru, p, q), lam_s=x[ols:].reshape(Rs, m),
                 gain=_merit(E_ref @ M) - _merit(E_ref))


def _fit_pieces(rows: _Rows, T: Array, E_ref: Array, *, iters: int,
                k: int) -> _PFit | None:
    """Trust-region sequential LP of :func:`_fit_pieces_once` (as :func:`_fit`); None if none.

    Started at a certified single-policy fit ``E_ref`` (``M = I`` with every piece's input
    equal to that policy is feasible), so the result is not smaller than the start.
    """
    lp = SparseLP(feasibility_tolerance=1e-9)
    best: _PFit | None = None
    tau = 0.5
    for it in range(iters):
        fit = _fit_pieces_once(rows, T, E_ref if best is None else best.E, lp, tau)
        if fit is None:
            break
        logger.debug("inner step %d pieces LP %d (tau %.3g): log-volume gain %.4g", k, it,
                     tau, fit.gain)
        if not np.isfinite(fit.gain):  # a singular shape: no set, retry in a smaller region
            tau *= 0.25
            if tau < 1e-3:
                break
            continue
        if best is None or fit.gain > 0.0:
            small = best is not None and fit.gain < _GAIN_TOL
            best = fit
            if small:
                break
            tau = min(2.0 * tau, 1.0)
        else:
            tau *= 0.25
            if fit.gain > -_GAIN_TOL or tau < 1e-3:
                break
    return best


def _cover_pad(D: Array, a: Array, radius: float) -> Array:
    """Offsets ``>= `` the exact ones of the rounded piece rows (see :func:`_cover_rows`)."""
    n = D.shape[1] if D.ndim == 2 else 0
    return np.asarray(a + 4 * _U * (np.abs(a) + np.abs(D).sum(axis=1) * radius)
                      * (1.0 + _gamma(n)))


def _cover_rows(Q: Array, e: Array, i: int, radius: float) -> tuple[Array, Array]:
    """Piece i of the cover ``{x : Q_j x - e_j <= Q_i x - e_i for all j}``, rounded outward.

    The exact pieces cover every x (each x has a largest ``Q_j x - e_j``). The computed
    rows ``D = fl(Q_j - Q_i)``, ``a = fl(e_j - e_i)`` carry a relative error ``<= u``, so
    on ``|x|_inf <= radius`` the exact piece lies in ``{D x <= a + 4u (|a| + |D|_1 radius)}``
    (a superset: proving a row there proves it on the exact piece).
    """
    others = np.delete(np.arange(Q.shape[0]), i)
    D = Q[others] - Q[i]
    a = e[others] - e[i]
    return D, _cover_pad(D, a, radius)


def _certify_pieces(rows: _Rows, T: Array, fit: _PFit, *, k: int,
                    margin: float) -> tuple[Polytope, InnerCertificate]:
    """Build and certify the set of a piecewise fit (the cover and inputs in x coordinates).

    As :func:`_certify`, per piece: every lifted row with ``a_u != 0`` is bounded over
    ``Y ∩ piece_i`` (rounded outward) under the piece's input ``u0_i + K_i x``; rows with
    ``a_u = 0`` over Y. Shrinks about c like :func:`_certify`; raises SolverError if even
    the largest shrink fails.
    """
    nu = rows.a_u.shape[1]
    p = T.shape[0]
    required = _DELTA * (1.0 + np.abs(rows.b))
    cond = np.linalg.cond(fit.E)
    if not np.isfinite(cond) or cond > _MAX_COND:
        raise SolverError(f"inner step {k}: the shape matrix E is ill-conditioned "
                          f"(cond {cond:.3g})", backend="highspy")
    Einv = np.linalg.inv(fit.E)
    Q = T @ Einv
    e = 1.0 + Q @ fit.c
    K = np.einsum("psn,nl->psl", fit.Kz, Einv)
    u0 = fit.v - np.einsum("psl,l->ps", K, fit.c)
    iu = np.flatnonzero(np.any(rows.a_u != 0.0, axis=1))
    is_ = np.setdiff1d(np.arange(rows.b.size), iu)
    for shrink in (0.0, *_SHRINKS):
        E = fit.E * (1.0 - shrink)
        Y, norms = _hrep(fit.c, E, T, k)
        if Y.n_constraints != T.shape[0]:
            raise SolverError(f"inner step {k}: a template row vanished", backend="highspy")
        H, h = np.asarray(Y.A), np.asarray(Y.b)
        ds = _DualSupport(H, h)
        lams = np.zeros((rows.b.size, p, p))
        ub = np.full(rows.b.size, -np.inf)
        for a, r in enumerate(is_):
            g = rows.a_x[r].copy()
            lam = _polish(fit.lam_s[a] * norms, H, g) if shrink == 0.0 else None
            val = row_bound(H, h, g, lam=lam, radius=ds.radius, g_err=rows.err_x[r]) \
                if lam is not None else np.inf
            if val > rows.b[r] - required[r]:
                alt = ds.multipliers(g)
                if alt is not None:
                    v2 = row_bound(H, h, g, lam=alt, radius=ds.radius, g_err=rows.err_x[r])
                    if v2 < val:
                        val, lam = v2, alt
            ub[r] = val
            if lam is not None:
                lams[r, 0, :T.shape[0]] = np.maximum(lam, 0.0)
        for i in range(p):
            D, d = _cover_rows(Q, e, i, ds.radius)
            Hc, hc = np.vstack([H[i:i + 1], D]), np.concatenate([h[i:i + 1], d])
            scale = np.concatenate([norms[i:i + 1], np.ones(p - 1)])
            dsi: _DualSupport | None = None
            for a, r in enumerate(iu):
                au = rows.a_u[r]
                g = rows.a_x[r] + au @ K[i]
                g_err = (rows.err_x[r] + rows.err_u[r] @ np.abs(K[i])
                         + _gamma(nu) * (np.abs(au) @ np.abs(K[i])))
                const = float(au @ u0[i])
                const_err = (float(rows.err_u[r] @ np.abs(u0[i]))
                             + _gamma(nu) * float(np.abs(au) @ np.abs(u0[i])))
                lam = _polish(fit.lam_u[a, i] * scale, Hc, g) if shrink == 0.0 else None
                val = row_bound(Hc, hc, g, lam=lam, radius=ds.radius, g_err=g_err) \
                    if lam is not None else np.inf
                if val + const + const_err > rows.b[r] - required[r]:
                    if dsi is None:
                        dsi = _DualSupport(Hc, hc, radius=False)
                    alt = dsi.multipliers(g)
                    if alt is not None:
                        v2 = row_bound(Hc, hc, g, lam=alt, radius=ds.radius, g_err=g_err)
                        if v2 < val:
                            val, lam = v2, alt
                tot = (val + const + const_err) * (1.0 + 4 * _U) + 4 * _U * abs(const)
                ub[r] = max(ub[r], tot)
                if lam is not None:
                    lams[r, i] = np.maximum(lam, 0.0)
        slack = rows.b - ub
        if np.all(slack >= required):
            cert = InnerCertificate(
                k=k, kind="step", H=H, h=h, a_x=rows.a_x, a_u=rows.a_u, b=rows.b,
                kinds=rows.kinds, K=K, u0=u0, multipliers=lams, slack=slack,
                required=required, radius=ds.radius, margin=float(margin),
                centre=fit.c.copy(), shape=E.copy(), shrink=shrink,
                volume_log=float(np.linalg.slogdet(E)[1]), cover=np.hstack([Q, e[:, None]]))
            return Y, cert
        logger.debug("inner step %d (pieces): certified slack %.3g below the margin; "
                     "shrinking by %g", k, float(np.min(slack - required)), shrink)
    raise SolverError(f"inner step {k}: the piecewise certificate check failed even after "
                      f"shrinking the set by {_SHRINKS[-1]:g}", backend="highspy")


# --------------------------------------------------------------------------- room for W_{k-1}
def _unit_rows(D: Array) -> Array:
    D = np.asarray(D, dtype=np.float64)
    nrm = np.linalg.norm(D, axis=1)
    return np.asarray(D[nrm > 0] / nrm[nrm > 0, None])


def _room_target(Y: Polytope, W_next: Polytope, margin: float, rho: float) -> Polytope:
    """``Y ⊖ (w_c + (1 + rho)(W_next - w_c))`` with the rows tightened as step k-1 will.

    ``w_c`` is the Chebyshev centre of ``W_next``; ``rho = 0`` gives the robust target of
    the next (earlier) step up to its rounding terms. Only a test of the fit, not a proof.
    """
    F, f = np.asarray(Y.A), np.asarray(Y.b)
    hw = _support_upper(W_next, F)
    wc, _ = W_next.chebyshev_ball()
    Fw = F @ wc
    ft = f - Fw - (1.0 + rho) * (hw - Fw)
    return Polytope(F, ft - margin * (1.0 + np.abs(ft)) - 1e-7 * (1.0 + np.abs(ft)))


def _has_room(Y: Polytope, W_next: Polytope, margin: float, rho: float) -> bool:
    return not _room_target(Y, W_next, margin, rho).is_empty()


def _width_rows(D: Array, W_next: Polytope, margin: float, rho: float, scale: float) -> _Widths:
    """Required widths ``(1 + rho) width_W(d) + slack`` along the unit rows ``d`` of D."""
    ww = _support_upper(W_next, D) + _support_upper(W_next, -D)
    slack = 1e-6 * (1.0 + ww) + 2.0 * margin * (1.0 + scale) + 1e-6 * scale
    return _Widths(D, (1.0 + rho) * ww + slack)


def _fit_with_room(rows: _Rows, T: Array, E_ref: Array, *, iters: int, k: int, what: str,
                   W_next: Polytope | None, margin: float) -> _Fit:
    """The volume fit, redone with width rows when it leaves no room for ``W_next``.

    The next (earlier) step targets this set and needs ``Y ⊖ W_next`` non-empty; the greedy
    volume objective can make Y thin exactly there (issue: Example 1 died at k = 4). If the
    plain fit's ``Y ⊖ (1 + rho) W_next`` is empty (``rho = _ROOM``), the fit is redone with
    ``width(Y, d) >= (1 + rho) width(W_next, d) + slack`` along the facet normals of
    ``W_next``, of the reference shape and of each rejected fit (for a centrally symmetric
    Y and W these widths along Y's own normals are exactly ``Y ⊖ W ≠ ∅``), for
    ``rho = _ROOM, _ROOM / 4, 0`` (first that gives room wins). The width rows only
    restrict the LP: the returned set is certified like any other. Cost: the plain fit,
    plus up to ``3 x _ROOM_ROUNDS`` fits when the room test fails.
    """
    fit0 = _fit(rows, T, E_ref, iters=iters, k=k, what=what)
    if W_next is None:
        return fit0
    Y0 = _hrep(fit0.c, fit0.E, T, k)[0]
    if _has_room(Y0, W_next, margin, _ROOM):
        return fit0
    scale = float(np.max(np.abs(Y0.b), initial=0.0))
    base = [_unit_rows(np.asarray(W_next.A)), _unit_rows(T @ np.linalg.inv(E_ref)),
            np.asarray(Y0.A)]
    for rho in (_ROOM, 0.25 * _ROOM, 0.0):
        D = np.asarray(np.unique(np.round(np.vstack(base), 12), axis=0), dtype=np.float64)
        for rnd in range(_ROOM_ROUNDS):
            try:
                fit = _fit(rows, T, E_ref, iters=iters, k=k, what=what,
                           widths=_width_rows(D, W_next, margin, rho, scale))
                Y = _hrep(fit.c, fit.E, T, k)[0]
            except (EmptySetError, SolverError):
                break  # no (usable) fit with that much room: ask for less
            if _has_room(Y, W_next, margin, rho):
                logger.info("inner step %d: refit with room %.3g for W_%d (%d width rows, "
                            "round %d): log-volume %.4g -> %.4g", k, rho, k - 1, D.shape[0],
                            rnd, _merit(fit0.E), _merit(fit.E))
                return fit
            D = np.asarray(np.unique(np.round(np.vstack([D, np.asarray(Y.A)]), 12), axis=0),
                           dtype=np.float64)
    logger.info("inner step %d: no fit with room for W_%d found; keeping the volume fit",
                k, k - 1)
    return fit0


def _erosion_loss(Y: Polytope, X: Polytope, W_next: Polytope, margin: float) -> float:
    """Largest relative loss of width of ``Y ⊖ W`` against ``X ⊖ W`` (Y ⊆ X).

    Along the unit facet normals ``d`` of X and Y: ``1 - width(Y ⊖ W, d) / width(X ⊖ W, d)``
    (1 if ``Y ⊖ W`` is empty, 0 if ``X ⊖ W`` is: nothing to lose). A test of the fit, not
    part of any proof. Cost: 4 support LPs per direction on the two erosions.
    """
    QX = _room_target(X, W_next, margin, 0.0)
    if QX.is_empty():
        return 0.0
    QY = _room_target(Y, W_next, margin, 0.0)
    if QY.is_empty():
        return 1.0
    D = np.vstack([_unit_rows(np.asarray(X.A)), _unit_rows(np.asarray(Y.A))])
    wx = np.asarray(QX.support(D)) + np.asarray(QX.support(-D))
    wy = np.asarray(QY.support(D)) + np.asarray(QY.support(-D))
    ok = wx > 1e-12 * (1.0 + np.abs(wx))
    if not np.any(ok):
        return 0.0
    return float(np.max(1.0 - wy[ok] / wx[ok]))


def _fit_containing(rows: _Rows, T: Array, fit: _Fit, pts: Array, *, iters: int,
                    k: int) -> _Fit:
    """``fit``, or a refit through the points ``pts`` if ``fit`` misses one (best effort)."""
    Y = _hrep(fit.c, fit.E, T, k)[0]
    viol = pts @ np.asarray(Y.A).T - np.asarray(Y.b)[None, :]
    if np.all(viol <= -1e-6 * (1.0 + np.abs(np.asarray(Y.b)))[None, :]):
        return fit
    try:
        out = _fit(rows, T, fit.E, iters=iters, k=k, what="through the given points",
                   points=pts, c_ref=fit.c)
        _hrep(out.c, out.E, T, k)  # refuses an ill-conditioned shape
    except (EmptySetError, SolverError):
        logger.info("inner step %d: no fit through the given points; keeping the volume fit",
                    k)
        return fit
    logger.info("inner step %d: refit through %d point(s): log-volume %.4g -> %.4g", k,
                pts.shape[0], _merit(fit.E), _merit(out.E))
    return out


# --------------------------------------------------------------------------- certification
def _hrep(c: Array, E: Array, T: Array, k: int) -> tuple[Polytope, Array]:
    """Return ``Polytope(T E^{-1} (x - c) <= 1)`` and the row norms used to normalise."""
    cond = np.linalg.cond(E)
    if not np.isfinite(cond) or cond > _MAX_COND:
        raise SolverError(f"inner step {k}: the shape matrix E is ill-conditioned "
                          f"(cond {cond:.3g})", backend="highspy")
    Hr = T @ np.linalg.inv(E)
    hr = 1.0 + Hr @ c
    norms = np.linalg.norm(Hr, axis=1)
    return Polytope(Hr / norms[:, None], hr / norms), norms


def _bounds(rows: _Rows, Y: Polytope, K: Array, u0: Array, *, lam: Array | None,
            ds: _DualSupport) -> tuple[Array, Array]:
    """Certified upper bounds of each lifted row over Y under ``u = u0 + K x``; multipliers."""
    H, h = np.asarray(Y.A), np.asarray(Y.b)
    R = rows.b.size
    nu = rows.a_u.shape[1]
    out = np.empty(R)
    lams = np.zeros((R, H.shape[0]))
    for r in range(R):
        au = rows.a_u[r]
        g = rows.a_x[r] + au @ K if nu else rows.a_x[r].copy()
        g_err = rows.err_x[r] + (rows.err_u[r] @ np.abs(K) if nu else 0.0)
        if nu:
            g_err = g_err + _gamma(nu) * (np.abs(au) @ np.abs(K))
        const = float(au @ u0) if nu else 0.0
        const_err = (float(rows.err_u[r] @ np.abs(u0)) + _gamma(nu) * float(np.abs(au) @ np.abs(u0))
                     if nu else 0.0)
        cand = _polish(lam[r], H, g) if lam is not None else None
        val = (row_bound(H, h, g, lam=cand, radius=ds.radius, g_err=g_err)
               if cand is not None else np.inf)
        if val + const + const_err > rows.b[r] - _DELTA * (1.0 + abs(rows.b[r])):
            alt = ds.multipliers(g)
            if alt is not None:
                v2 = row_bound(H, h, g, lam=alt, radius=ds.radius, g_err=g_err)
                if v2 < val:
                    val, cand = v2, alt
        out[r] = (val + const + const_err) * (1.0 + 4 * _U) + 4 * _U * abs(const)
        if cand is not None:
            lams[r] = np.maximum(cand, 0.0)
    return out, lams


def _certify(rows: _Rows, T: Array, fit: _Fit, *, k: int, kind: Literal["step", "terminal"],
             margin: float) -> tuple[Polytope, InnerCertificate]:
    """Build the returned set from the fit and certify it, shrinking about c if needed."""
    n = T.shape[1]
    nu = rows.a_u.shape[1]
    required = _DELTA * (1.0 + np.abs(rows.b))
    for shrink in (0.0, *_SHRINKS):
        E = fit.E * (1.0 - shrink)
        Y, norms = _hrep(fit.c, E, T, k)
        if Y.n_constraints != T.shape[0]:
            raise SolverError(f"inner step {k}: a template row vanished", backend="highspy")
        # the policy is kept in state coordinates, u = v + K (x - c): shrinking about c then
        # scales every row's variable part by (1 - shrink) and can only add slack
        Einv = np.linalg.inv(fit.E)
        K = fit.Kz @ Einv if nu else np.zeros((0, n))
        u0 = fit.v - K @ fit.c if nu else np.zeros(0)
        # the LP's multipliers belong to z = E^{-1}(x - c); rows of Y are T E^{-1} / norms
        lam = fit.lam * norms[None, :] if shrink == 0.0 else None
        ds = _DualSupport(np.asarray(Y.A), np.asarray(Y.b))
        ub, lams = _bounds(rows, Y, K, u0, lam=lam, ds=ds)
        slack = rows.b - ub
        if np.all(slack >= required):
            logdet = np.linalg.slogdet(E)[1]
            cert = InnerCertificate(
                k=k, kind=kind, H=np.asarray(Y.A), h=np.asarray(Y.b), a_x=rows.a_x,
                a_u=rows.a_u, b=rows.b, kinds=rows.kinds, K=K, u0=u0, multipliers=lams,
                slack=slack, required=required, radius=ds.radius, margin=float(margin),
                centre=fit.c.copy(), shape=E.copy(), shrink=shrink, volume_log=float(logdet))
            return Y, cert
        logger.debug("inner step %d: certified slack %.3g below the margin; shrinking by %g",
                     k, float(np.min(slack - required)), shrink)
    raise SolverError(f"inner step {k}: the certificate check failed even after shrinking "
                      f"the set by {_SHRINKS[-1]:g}", backend="highspy")


def check_certificate(  # noqa: PLR0917 - same positional order as inner_step
        cert: InnerCertificate, target: Polytope | None, A: ArrayLike | None,
                      B: ArrayLike | None, U: Polytope | None, W: Polytope | None,
                      X: Polytope, *, margin: float) -> Array:
    """Re-derive the lifted rows from the data and re-check ``cert`` without any LP solve.

    Parameters
    ----------
    cert : InnerCertificate
        The certificate to re-check (from :func:`inner_step` or :func:`inner_terminal`).
    target, A, B, U, W : Polytope / array_like or None
        The step data (``None`` for a terminal certificate).
    X : Polytope
        X_k (or X_N).
    margin : float
        The tube margin ε to check against (tightened target and input rows).

    Returns
    -------
    ndarray
        Certified slacks (each >= ``1e-9 (1 + |b|)``).

    Raises
    ------
    SolverError
        If a row's certified slack is below the inward margin (the claim is not proved).

    Notes
    -----
    Uses only the certificate's multipliers and policy; the radius bound is recomputed
    from ``cert.H, cert.h`` by the self-bounding dual argument (2 n small LPs whose answers
    are themselves checked, so a wrong LP answer can only make the check fail).
    """
    if cert.kind == "terminal":
        if np.array_equal(cert.H, np.asarray(X.A)) and np.array_equal(cert.h, np.asarray(X.b)):
            return np.zeros(cert.h.size)  # Y_N = X_N itself
        rows = _terminal_rows(X)
    else:
        if target is None or A is None or B is None or U is None or W is None:
            raise InvalidInputError("`target`, `A`, `B`, `U`, `W` are required for a step")
        Am = as_matrix(A, "A")
        Bm = as_matrix(B, "B", rows=Am.shape[0])
        rows = _lifted_rows(target, Am, Bm, U, W, X, margin)
    if rows.b.size != cert.multipliers.shape[0]:
        raise DimensionMismatchError(
            f"`cert` has {cert.multipliers.shape[0]} rows of multipliers; the data give "
            f"{rows.b.size} lifted rows")
    ds = _DualSupport(cert.H, cert.h)
    out = _check_pieces(cert, rows, ds) if cert.cover is not None else \
        _check_single(cert, rows, ds)
    need = _DELTA * (1.0 + np.abs(rows.b))
    bad = np.flatnonzero(out < need)
    if bad.size:
        r = int(bad[np.argmin(out[bad] - need[bad])])
        raise SolverError(
            f"certificate of step {cert.k} fails on lifted row {r} ({rows.kinds[r]}): "
            f"certified slack {out[r]:.3g} < required {need[r]:.3g}")
    return out


def _check_pieces(cert: InnerCertificate, rows: _Rows, ds: _DualSupport) -> Array:
    """Certified slacks of a piecewise certificate from its stored data alone."""
    H, h = cert.H, cert.h
    assert cert.cover is not None
    nu = rows.a_u.shape[1]
    n = H.shape[1]
    cov = np.asarray(cert.cover, dtype=np.float64)
    p = cov.shape[0]
    if (cov.ndim != 2 or cov.shape[1] != n + 1 or cert.K.shape != (p, nu, n)
            or cert.u0.shape != (p, nu)
            or cert.multipliers.shape != (rows.b.size, p, p) or p != H.shape[0]):
        raise DimensionMismatchError(
            f"`cert`: cover {cov.shape}, K {cert.K.shape}, u0 {cert.u0.shape} and "
            f"multipliers {cert.multipliers.shape} do not match {p} pieces, {rows.b.size} "
            f"lifted rows and {H.shape[0]} set rows")
    Q, e = cov[:, :n], cov[:, n]
    out = np.full(rows.b.size, np.inf)
    iu = np.any(rows.a_u != 0.0, axis=1) if nu else np.zeros(rows.b.size, dtype=bool)
    for r in np.flatnonzero(~iu):
        val = row_bound(H, h, rows.a_x[r], lam=cert.multipliers[r, 0, :H.shape[0]],
                        radius=ds.radius, g_err=rows.err_x[r])
        out[r] = rows.b[r] - val
    for i in range(p):
        D, d = _cover_rows(Q, e, i, ds.radius)
        # row i of the set and piece i of the cover: a superset of (set ∩ C_i)
        Hc, hc = np.vstack([H[i:i + 1], D]), np.concatenate([h[i:i + 1], d])
        for r in np.flatnonzero(iu):
            au = rows.a_u[r]
            g = rows.a_x[r] + au @ cert.K[i]
            g_err = (rows.err_x[r] + rows.err_u[r] @ np.abs(cert.K[i])
                     + _gamma(nu) * (np.abs(au) @ np.abs(cert.K[i])))
            const = float(au @ cert.u0[i])
            const_err = (float(rows.err_u[r] @ np.abs(cert.u0[i]))
                         + _gamma(nu) * float(np.abs(au) @ np.abs(cert.u0[i])))
            val = row_bound(Hc, hc, g, lam=cert.multipliers[r, i], radius=ds.radius,
                            g_err=g_err)
            tot = (val + const + const_err) * (1 + 4 * _U) + 4 * _U * abs(const)
            out[r] = min(out[r], rows.b[r] - tot)
    return out


def _check_single(cert: InnerCertificate, rows: _Rows, ds: _DualSupport) -> Array:
    """Certified slacks of a single-policy certificate from its stored data alone."""
    H, h = cert.H, cert.h
    nu = rows.a_u.shape[1]
    out = np.empty(rows.b.size)
    for r in range(rows.b.size):
        au = rows.a_u[r]
        g = rows.a_x[r] + (au @ cert.K if nu else 0.0)
        g_err = rows.err_x[r] + (rows.err_u[r] @ np.abs(cert.K)
                                 + _gamma(nu) * (np.abs(au) @ np.abs(cert.K)) if nu else 0.0)
        const = float(au @ cert.u0) if nu else 0.0
        const_err = (float(rows.err_u[r] @ np.abs(cert.u0))
                     + _gamma(nu) * float(np.abs(au) @ np.abs(cert.u0)) if nu else 0.0)
        val = row_bound(H, h, g, lam=cert.multipliers[r], radius=ds.radius, g_err=g_err)
        out[r] = rows.b[r] - ((val + const + const_err) * (1 + 4 * _U) + 4 * _U * abs(const))
    return out


# --------------------------------------------------------------------------- warm starts
_WARM: OrderedDict[int, tuple[Polytope, InnerCertificate]] = OrderedDict()
_WARM_LOCK = threading.Lock()
_WARM_SIZE = 64


def _remember(P: Polytope, cert: InnerCertificate) -> None:
    with _WARM_LOCK:
        _WARM[id(P)] = (P, cert)
        _WARM.move_to_end(id(P))
        while len(_WARM) > _WARM_SIZE:
            _WARM.popitem(last=False)


def _recall(P: Polytope) -> InnerCertificate | None:
    with _WARM_LOCK:
        hit = _WARM.get(id(P))
    return hit[1] if hit is not None and hit[0] is P else None


def _box_shape(P: Polytope) -> tuple[Array, Array]:
    """Centre and half-widths (as a diagonal E) of a certified bounding box of P."""
    n = P.dim
    D = np.vstack([np.eye(n), -np.eye(n)])
    h = np.asarray(P.support(D), dtype=np.float64)
    hi, lo = h[:n], -h[n:]
    half = np.maximum(0.5 * (hi - lo), 1e-6 * (1.0 + np.abs(hi) + np.abs(lo)))
    return 0.5 * (hi + lo), np.diag(half)


# --------------------------------------------------------------------------- data templates
def _hit_and_run(A: Array, b: Array, x0: Array, rng: np.random.Generator) -> Array:
    """Seeded hit-and-run samples of ``{A x <= b}`` (compact) from the interior point x0.

    ``_DATA_CHAINS`` chains of ``_DATA_STEPS`` steps, the first ``_DATA_BURN`` dropped;
    about uniform. Heuristic only (ranking rows, comparing volumes): never part of a proof.
    Cost O(chains x steps x rows x n).
    """
    n = x0.size
    X = np.repeat(x0[None, :], _DATA_CHAINS, axis=0)
    out = []
    for it in range(_DATA_STEPS):
        D = rng.normal(size=(_DATA_CHAINS, n))
        D /= np.linalg.norm(D, axis=1, keepdims=True)
        AD = D @ A.T
        S = np.maximum(b[None, :] - X @ A.T, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            tp = np.where(AD > 1e-15, S / AD, np.inf).min(axis=1)
            tm = np.where(AD < -1e-15, S / AD, -np.inf).max(axis=1)
        ok = np.isfinite(tp) & np.isfinite(tm)
        t = np.where(ok, rng.uniform(size=_DATA_CHAINS) * (tp - tm) + tm, 0.0)
        X = X + np.where(ok, t, 0.0)[:, None] * D
        if it >= _DATA_BURN:
            out.append(X.copy())
    return np.vstack(out)


def _policy_rows(rows: _Rows, fit: _Fit) -> tuple[Array, Array, Array]:
    """Rows ``g x <= o`` of the policy set {x : every lifted row holds with u = u0 + K x}.

    The policy set contains every set certified with this policy (it is the largest one),
    so it is the natural shape of the next fit. Returns unit rows, offsets, the policy K.
    """
    n = fit.E.shape[0]
    nu = rows.a_u.shape[1]
    K = fit.Kz @ np.linalg.inv(fit.E) if nu else np.zeros((0, n))
    u0 = fit.v - K @ fit.c if nu else np.zeros(0)
    g = rows.a_x + rows.a_u @ K if nu else rows.a_x.copy()
    o = rows.b - rows.a_u @ u0 if nu else rows.b.copy()
    nrm = np.linalg.norm(g, axis=1)
    keep = nrm > 1e-12 * max(1.0, float(nrm.max(initial=0.0)))
    return g[keep] / nrm[keep, None], o[keep] / nrm[keep], K


def _irredundant(g: Array, o: Array) -> NDArray[np.bool_]:
    """Mask of the rows of ``{g x <= o}`` (unit rows) kept by :meth:`Polytope.minimal`.

    Heuristic use only (ranking rows): a row is matched to the minimal representation by
    its normal and offset; rows that match nothing are treated as redundant.
    """
    Pm = Polytope(g, o).minimal()
    A, b = np.asarray(Pm.A), np.asarray(Pm.b)
    nrm = np.linalg.norm(A, axis=1)
    A, b = A / nrm[:, None], b / nrm
    keep = np.zeros(g.shape[0], dtype=bool)
    for a, bb in zip(A, b, strict=True):
        d = np.abs(g - a).sum(axis=1) + np.abs(o - bb) / (1.0 + abs(bb))
        j = int(np.argmin(d))
        if d[j] <= 1e-6:
            keep[j] = True
    return keep


def _select_rows(g: Array, o: Array, c: Array, m: int,
                 rng: np.random.Generator) -> tuple[NDArray[np.intp], Array] | None:
    """At most ``m`` rows of ``{g x <= o}`` (c strictly inside), greedy by the volume lost.

    Samples of the set enlarged by ``_DATA_ENLARGE`` about c; a row's cost is the number of
    samples that only it cuts off (the volume its removal adds, within the enlargement).
    Rows are dropped cheapest first (redundant rows cost 0); the kept rows must be compact
    (:func:`check_template`), else removed rows are put back, most costly first.
    Returns the kept rows and the samples of the enlargement (None if no compact choice).
    """
    off = o - g @ c
    # enlarge only the irredundant rows: a redundant row would cut the enlargement and hide
    # the volume that the rows beyond it guard
    irr = _irredundant(g, o)
    big = np.where(irr, g @ c + _DATA_ENLARGE * off, np.inf)
    S = _hit_and_run(g[irr], big[irr], c, rng)
    V = (S @ g.T - o[None, :]) > 0.0
    alive = np.ones(g.shape[0], dtype=bool)
    dropped: list[int] = []
    while alive.sum() > m:
        nv = V[:, alive].sum(axis=1)
        sole = (V & (nv == 1)[:, None]).sum(axis=0).astype(np.float64)
        sole[~alive] = np.inf
        # ties (typically redundant rows): drop the farthest row first
        j = int(np.lexsort((-off, sole))[0])
        alive[j] = False
        dropped.append(j)
    while True:
        try:
            check_template(g[alive] / off[alive, None])
            return np.flatnonzero(alive), S
        except InvalidInputError:
            if not dropped:
                return None
            alive[dropped.pop()] = True
            if alive.sum() > m:  # put back one more, drop nothing: over budget
                return None


def _data_refine(rows: _Rows, fit: _Fit, T: Array, *, m: int, k: int,
                 rounds: int, iters: int, margin: float, W_next: Polytope | None,
                 contain: Array | None) -> tuple[Polytope, InnerCertificate, Array]:
    """Certify ``fit`` (template ``T``) or, if larger, a data-driven one; also its template.

    Round: the policy set ``{x : x in X_k, u0 + K x in U_k, F (A x + B (u0 + K x)) <= f~}``
    of the current fit (an H-polytope, no projection) has the step's own facet normals;
    ``_select_rows`` keeps at most ``m`` of them (compact), they become the template
    ``P_d`` about the current centre and shape, and the usual LP fits ``c + E P_d`` (with
    a new policy) into the lifted rows; the result is certified like any other. It
    replaces the current set when its volume, estimated from samples of the selected
    rows' polytope S (which contains the current set: ratio ``|det M| / frac(S in Y)``),
    is larger by ``_DATA_GAIN``, keeps room for ``W_next`` and contains ``contain``.
    Only the chosen set is certified (if its check fails, the default fit is certified
    instead). Soundness does not depend on any of these choices.
    """
    best_fit, best_T = fit, T
    best_Y = _hrep(fit.c, fit.E, T, k)[0]
    rng = np.random.default_rng([int(k) & 0xFFFFFFFF, m, 11])
    for rnd in range(rounds):
        g, o, _ = _policy_rows(rows, best_fit)
        c_ref, E_ref = best_fit.c, best_fit.E
        if np.any(o - g @ c_ref <= 0.0):
            break  # the centre is not strictly inside the policy set (should not happen)
        try:
            sel = _select_rows(g, o, c_ref, m, rng)
        except (EmptySetError, SolverError) as exc:  # a heuristic: never fail the step
            logger.debug("inner step %d: data-driven round %d: selection failed: %s", k, rnd,
                         exc)
            break
        if sel is None:
            break
        idx, _ = sel
        if idx.size > m:  # the row bound must not depend on the selection heuristic
            break
        gs, os_ = g[idx], o[idx]
        Td = (gs @ E_ref) / (os_ - gs @ c_ref)[:, None]
        try:
            check_template(Td)  # _select_rows ensures it; a non-compact template is refused
        except InvalidInputError as exc:
            logger.debug("inner step %d: data-driven round %d: %s", k, rnd, exc)
            break
        try:
            fd = _fit(rows, Td, E_ref, iters=min(iters, _DATA_ITERS), k=k,
                      what="with a data-driven template")
            Yd = _hrep(fd.c, fd.E, Td, k)[0]
        except (EmptySetError, SolverError) as exc:
            logger.debug("inner step %d: data-driven round %d failed: %s", k, rnd, exc)
            break
        # vol(Yd) = |det M| vol(S) with S = c_ref + E_ref P_d ⊇ best_Y; vol(best_Y) = f vol(S)
        pts = _hit_and_run(gs, os_, c_ref, rng)
        f = float(np.mean(np.all(pts @ np.asarray(best_Y.A).T <= np.asarray(best_Y.b), axis=1)))
        logdet_m = float(np.linalg.slogdet(np.linalg.solve(E_ref, fd.E))[1])
        gain = logdet_m - np.log(max(f, 1.0 / pts.shape[0]))
        room = W_next is None or _has_room(Yd, W_next, margin, 0.0)
        inside = contain is None or bool(np.all(
            contain @ np.asarray(Yd.A).T <= np.asarray(Yd.b)[None, :]))
        logger.debug("inner step %d: data-driven round %d, %d rows, log-volume gain %.3g "
                     "(room %s, contains %s)", k, rnd, Td.shape[0], gain, room, inside)
        if gain <= np.log1p(_DATA_GAIN) or not room or not inside:
            break
        best_fit, best_Y, best_T = fd, Yd, Td
    if best_fit is not fit:
        try:
            Yd, cd = _certify(rows, best_T, best_fit, k=k, kind="step", margin=margin)
            return Yd, cd, best_T
        except SolverError as exc:
            logger.info("inner step %d: the data-driven set failed its check (%s); keeping "
                        "the first fit", k, exc)
    return (*_certify(rows, T, fit, k=k, kind="step", margin=margin), T)


# --------------------------------------------------------------------------- public API
def _check_common(complexity: int, margin: float, n: int) -> int:
    if int(complexity) != complexity:
        raise InvalidInputError(f"`complexity` must be an integer; got {complexity!r}")
    if int(complexity) < 2 * n:
        raise InvalidInputError(
            f"`complexity` must be >= 2 n_x = {2 * n}; got {complexity!r}")
    if not (np.isfinite(margin) and margin >= 0.0):
        raise InvalidInputError(f"`margin` must be finite and >= 0; got {margin!r}")
    return int(complexity)


def inner_terminal(X_N: Polytope, *, complexity: int, margin: float,
                   tol: Tolerance | None = None, k: int = -1,
                   next_W: Polytope | None = None) -> InnerStep:
    """Return Y_N ⊆ X_N with at most ``complexity`` rows (start of the inner recursion).

    Parameters
    ----------
    X_N : Polytope
        The terminal set (compact, non-empty).
    complexity : int
        Row budget ``m >= 2 n_x``.
    margin : float
        Recorded in the certificate (the terminal inclusion needs no tightening).
    tol : Tolerance, optional
        Unused (accepted for the shared signature): the check is exact in floating point.
    k : int
        The index N recorded in the certificate and messages (-1: not given).
    next_W : Polytope, optional
        W_{N-1}: when given, a fitted Y_N keeps room for it (``Y_N ⊖ W_{N-1}`` non-empty,
        see :func:`inner_step`); without it the fit maximises the volume only.

    Returns
    -------
    InnerStep
        ``X_N`` itself when it has at most ``complexity`` rows, else the fitted
        ``c + E P0`` (inner approximation, certified inside X_N).

    Notes
    -----
    Cost: one sequential-LP fit of ``P0`` into X_N (also computed when X_N is kept, since
    its ``c, E`` warm-start step N - 1) and the certificate check (2 n_x + rows small LPs).
    """
    resolve(tol)
    if not isinstance(X_N, Polytope):
        raise InvalidInputError(f"`X_N` must be a Polytope; got {type(X_N).__name__}")
    n = X_N.dim
    m = _check_common(complexity, margin, n)
    t0 = time.perf_counter()
    if X_N.is_empty():
        raise EmptySetError("inner tube: the terminal set X_N is empty")
    T = template(n, m)
    rows = _terminal_rows(X_N)
    _, E0 = _box_shape(X_N)
    if next_W is not None and (not isinstance(next_W, Polytope) or next_W.dim != n):
        raise InvalidInputError(f"`next_W` must be a Polytope of dimension {n}")
    keep = X_N.n_constraints <= m
    if keep:
        fit = _fit(rows, T, E0, iters=8, k=int(k), what="in X_N")
    else:
        fit = _fit_with_room(rows, T, E0, iters=8, k=int(k), what="in X_N", W_next=next_W,
                             margin=float(margin))
        Y, cert = _certify(rows, T, fit, k=int(k), kind="terminal", margin=margin)
        if next_W is not None:
            lost = _erosion_loss(Y, X_N, next_W, margin)
            if lost > _TERMINAL_LOSS:
                # the m-row fit would starve step N-1 (Example 1: the fitted Y_N ⊖ W was a
                # sliver half as long as X_N ⊖ W and the chain died at k = 4): keep X_N
                logger.info("inner terminal: the %d-row fit loses %.0f %% of the width of "
                            "X_N ⊖ W_N-1 along some normal; keeping X_N (%d rows)", m,
                            100 * lost, X_N.n_constraints)
                keep = True
    if keep:
        H, h = np.asarray(X_N.A), np.asarray(X_N.b)
        ds = _DualSupport(H, h)
        # Y_N = X_N: the inclusion is the identity, nothing to prove (slack 0 is exact).
        cert = InnerCertificate(
            k=int(k), kind="terminal", H=H, h=h, a_x=rows.a_x, a_u=rows.a_u, b=rows.b,
            kinds=rows.kinds, K=np.zeros((0, n)), u0=np.zeros(0),
            multipliers=np.eye(H.shape[0]), slack=np.zeros(H.shape[0]),
            required=np.zeros(H.shape[0]), radius=ds.radius,
            margin=float(margin), centre=fit.c, shape=fit.E, shrink=0.0,
            volume_log=float(np.linalg.slogdet(fit.E)[1]))
        Y = X_N
    _remember(Y, cert)
    return InnerStep(Y, cert, time.perf_counter() - t0)


def inner_step(  # noqa: PLR0917 - positional order fixed by the session contract (#11)
        target: Polytope, A: ArrayLike, B: ArrayLike, U: Polytope, W: Polytope,
               X: Polytope, *, k: int, complexity: int, margin: float,
               tol: Tolerance | None = None, warm: InnerCertificate | None = None,
               iters: int = 10, next_W: Polytope | None = None,
               room: bool = True, contain: ArrayLike | None = None,
               data: int | None = None, pieces: bool | None = None) -> InnerStep:
    """Return a certified Y_k ⊆ X_k ∩ Pre_k(Y_{k+1} ⊖ W_k) with ``complexity`` rows.

    Parameters
    ----------
    target : Polytope
        Y_{k+1} (any H-representation; compact).
    A, B : array_like
        A_k (may be singular) and B_k.
    U, W, X : Polytope
        U_k, W_k, X_k.
    k : int
        The step (for messages and the certificate).
    complexity : int
        Row bound ``m >= 2 n_x`` of the returned set (``m`` rows with the default
        template, ``<= m`` with a data-driven one); the bound holds for every step.
    margin : float
        Tube margin ε: the target rows are ``F x <= f - h_W(F) - ε (1 + |f - h_W(F)|)``
        and the input rows ``e - ε (1 + |e|)`` (contract #14.1); ``h_W`` is an upper bound.
    tol : Tolerance, optional
        Unused (accepted for the shared signature).
    warm : InnerCertificate, optional
        Certificate of Y_{k+1} (its ``shape`` starts the sequential LP). Default: the
        certificate remembered for ``target`` when it was returned by this module, else a
        bounding box of X_k.
    iters : int
        Maximum LPs of the sequential scheme.
    next_W : Polytope, optional
        W_{k-1}, the disturbance of the step that will target the returned set. Default:
        ``W`` (W_k) as a proxy when ``k >= 1`` (exact for time-invariant W), none for
        ``k = 0``.
    room : bool
        Keep room for ``next_W``: if the volume fit leaves ``Y ⊖ 1.25 W_{k-1}`` empty, it
        is redone with linear width rows (sufficient conditions on the widths of Y, see
        ``docs/inner-tubes.md``). Only restricts the LP; soundness is unchanged.
    contain : array_like, optional
        Points (one per row, e.g. x0 for k = 0) the set should contain: if the fit misses
        one, it is redone with linear point rows (``p = c + E z_p``, ``z_p`` fixed in
        ``0.99 P0``); if that LP is infeasible the volume fit is kept (logged). Best effort,
        not a guarantee; the certificate is unaffected.
    data : int, optional
        Rounds of the data-driven template (default :func:`default_data_rounds`, and 0
        when the target has more than 16 rows per template row; 0: only the default
        template). A round takes the facet normals of the current fit's
        *policy set* (the states where ``u = u0 + K x`` satisfies every lifted row: rows
        of X_k, of U_k through K and of the target through ``A_k + B_k K``), keeps at most
        ``complexity`` of them (compact), refits with them as the template and keeps the
        result if its (sampled) volume is larger. Soundness is unchanged: every candidate
        is certified the same way.
    pieces : bool, optional
        Refit with a piecewise-affine input (default :func:`default_pieces`: ``n_x <= 3``):
        one affine input per facet cone of the template (``_refine_pieces``, kept only if
        ``log |det E|`` grows: same template, exact comparison), then ``_OUTER_ROUNDS``
        rounds whose template is chosen from support LPs of the one-step set
        (``_outer_refine``, kept if the sampled volume grows by 2 %). The certificate
        then holds the cover and one input per piece (:class:`InnerCertificate`).

    Returns
    -------
    InnerStep

    Raises
    ------
    EmptySetError
        ``step=k`` when no affine image of the template fits (collapsed chain).
    SolverError
        When an LP fails or the certificate cannot be established.

    Notes
    -----
    Inner approximation of eq. (2) (Lemma 4.1 with erratum 2, margin of #14.1): every
    approximation is inside the recursion, the returned set is certified by
    :func:`check_certificate`'s argument. Cost per LP: ``R m + 2 n^2 + n_u n + ...``
    variables, ``R n_x`` equalities (``R`` = rows of target, U_k and X_k); HiGHS with
    presolve; 1-``iters`` LPs per step.
    """
    resolve(tol)
    for name, P in (("target", target), ("U", U), ("W", W), ("X", X)):
        if not isinstance(P, Polytope):
            raise InvalidInputError(f"`{name}` must be a Polytope; got {type(P).__name__}")
    Am = as_matrix(A, "A")
    n = Am.shape[0]
    if Am.shape != (n, n):
        raise DimensionMismatchError(f"`A` must be square; got shape {Am.shape}")
    Bm = as_matrix(B, "B", rows=n)
    nu = Bm.shape[1]
    for name, P, d in (("target", target, n), ("U", U, nu), ("W", W, n), ("X", X, n)):
        if P.dim != d:
            raise DimensionMismatchError(f"`{name}` must have dimension {d}; got {P.dim}")
    m = _check_common(complexity, margin, n)
    if int(iters) < 1:
        raise InvalidInputError(f"`iters` must be >= 1; got {iters!r}")
    rounds = default_data_rounds(n) if data is None else int(data)
    if data is None and target.n_constraints > _DATA_MAX_TARGET_ROWS_PER_ROW * m:
        # measured: the cart-pole's first inner step below an exact 1,020-facet X*_15
        # spent 66 s of its 94 s in the data rounds (each LP has a multiplier block per
        # target row); later steps, with m-row targets, keep their rounds
        rounds = 0
    if data is not None and (int(data) != data or rounds < 0):
        raise InvalidInputError(f"`data` must be an integer >= 0; got {data!r}")
    t0 = time.perf_counter()
    rows = _lifted_rows(target, Am, Bm, U, W, X, margin)
    nt = target.n_constraints
    if Polytope(target.A, rows.b[:nt]).is_empty():
        raise EmptySetError(f"inner step {k}: Y_{k + 1} ⊖ W_{k} (tightened by the margin) is "
                            "empty", step=k)
    ref = warm if warm is not None else _recall(target)
    if next_W is not None and (not isinstance(next_W, Polytope) or next_W.dim != n):
        raise InvalidInputError(f"`next_W` must be a Polytope of dimension {n}")
    W_next = (next_W if next_W is not None else (W if int(k) >= 1 else None)) if room else None
    what = f"in X_{k} ∩ Pre(Y_{k + 1} ⊖ W_{k})"
    # Measured: starting from the previous step's data-driven template instead costs more
    # (its dense rows make each LP slower) and gives no larger sets; the default template
    # is the start, the data-driven rounds follow. With data rounds the start has at most
    # default_complexity rows: a larger fixed template is rounder and its fit a worse start
    # (2-D, m = 16: 0.44 of X*_0 against 0.80 at m = 8; capped: 0.80)
    T = template(n, min(m, _start_rows(n)) if rounds else m)
    if ref is not None and ref.shape.shape == (n, n) and (
            ref.template is None or ref.warm_shape is not None):
        # a data-driven set's own shape belongs to its template: use the default one's
        E_ref = ref.shape if ref.template is None or ref.warm_shape is None else ref.warm_shape
        first = min(int(iters), _DATA_BASE_ITERS) if rounds else int(iters)
    else:
        _, E_ref = _box_shape(X)
        iters = first = max(int(iters), 8)
    fit = _fit_with_room(rows, T, E_ref, iters=first, k=k, what=what, W_next=W_next,
                         margin=float(margin))
    if contain is not None:
        fit = _fit_containing(rows, T, fit, as_matrix(contain, "contain", cols=n),
                              iters=int(iters), k=k)
    if rounds:
        pts = None if contain is None else as_matrix(contain, "contain", cols=n)
        Y, cert, T_used = _data_refine(rows, fit, T, m=m, k=int(k), rounds=rounds,
                                       iters=int(iters), margin=float(margin), W_next=W_next,
                                       contain=pts)
        if T_used is not T:
            cert = dataclasses.replace(cert, template=T_used, warm_shape=fit.E.copy())
    else:
        Y, cert = _certify(rows, T, fit, k=k, kind="step", margin=margin)
    if default_pieces(n) if pieces is None else bool(pieces):
        pts = None if contain is None else as_matrix(contain, "contain", cols=n)
        Y, cert = _refine_pieces(rows, Y, cert, k=int(k), iters=int(iters),
                                 margin=float(margin), W_next=W_next, contain=pts)
        if _OUTER_ROUNDS:
            Y, cert = _outer_refine(rows, Y, cert, m=m, k=int(k), iters=min(int(iters), 5),
                                    margin=float(margin), W_next=W_next, contain=pts,
                                    rounds=_OUTER_ROUNDS)
    _remember(Y, cert)
    return InnerStep(Y, cert, time.perf_counter() - t0)


def _outer_rows(rows: _Rows, D: Array) -> tuple[Array, Array]:
    """Valid rows of the one-step set ``{x : exists u, (x, u) in L_k}``, tight at support points.

    ``h(d) = max {d x : a_x x + a_u u <= b}`` (one LP in ``(x, u)`` per direction): the
    polytope ``{d_j x <= h(d_j)}`` *contains* the one-step set ``X_k ∩ Pre(Y_{k+1} ⊖ W_k)``
    (an outer bound, never projected). With one input (``n_u = 1``) the rows active at
    each LP's optimum ``(x*, u*)`` also give the one-step set's own facet normals through
    ``x*``: every supporting row of the one-step set at ``x*`` is a non-negative
    combination of active lifted rows with no ``u`` term, and the extreme ones are the
    active rows with ``a_u = 0`` and the pairs with opposite signs of ``a_u``
    (``-a_u,j (a_x,i x <= b_i) + a_u,i (a_x,j x <= b_j)``, one Fourier-Motzkin step *on the
    active set only*; measured, session 5: with the exact facet normals as template the
    piecewise fit reaches 1.000 of the one-step set, with the support rows alone 0.94).
    Those rows are valid (outer) and tight at ``x*``. Only a template choice: directions
    whose LP fails or is unbounded are dropped; nothing here enters a proof. Cost: one LP
    with ``n_x + n_u`` variables per direction, plus ``O(active^2)`` row combinations.
    """
    n, nu = rows.a_x.shape[1], rows.a_u.shape[1]
    L = np.hstack([rows.a_x, rows.a_u])
    lp = LPModel(L, rows.b, bounds=(np.full(n + nu, -np.inf), np.full(n + nu, np.inf)))
    keep, h = [], []
    extra_g: list[Array] = []
    extra_o: list[float] = []
    scale = 1.0 + np.abs(rows.b)
    for j, d in enumerate(D):
        res = lp.minimize(-np.concatenate([d, np.zeros(nu)]))
        if res.status is not Status.OPTIMAL or res.x is None:
            continue
        keep.append(j)
        h.append(float(d @ res.x[:n]))
        if nu != 1:
            continue
        act = np.flatnonzero(rows.b - L @ res.x <= _ACTIVE * scale)
        au = rows.a_u[act, 0]
        tiny = 1e-12 * max(1.0, float(np.abs(rows.a_u).max(initial=0.0)))
        for i in act[np.abs(au) <= tiny]:
            extra_g.append(rows.a_x[i])
            extra_o.append(float(rows.b[i]))
        pos, neg = act[au > tiny], act[au < -tiny]
        for i in pos:
            for jj in neg:
                wi, wj = -rows.a_u[jj, 0], rows.a_u[i, 0]
                extra_g.append(wi * rows.a_x[i] + wj * rows.a_x[jj])
                extra_o.append(float(wi * rows.b[i] + wj * rows.b[jj]))
    Do, ho = D[keep], np.asarray(h)
    if extra_g:
        G, o = np.asarray(extra_g), np.asarray(extra_o)
        nrm = np.linalg.norm(G, axis=1)
        ok = nrm > 1e-12 * max(1.0, float(nrm.max()))
        G, o = G[ok] / nrm[ok, None], o[ok] / nrm[ok]
        # one row per normal (the tightest): the same facet is found from both its ends
        key = np.round(G, 9)
        _, first = np.unique(key, axis=0, return_index=True)
        G, o = G[first], o[first]
        Do, ho = np.vstack([Do, G]), np.concatenate([ho, o])
    return Do, ho


def _outer_refine(rows: _Rows, Y: Polytope, cert: InnerCertificate, *, m: int, k: int,
                  iters: int, margin: float, W_next: Polytope | None,
                  contain: Array | None, rounds: int) -> tuple[Polytope, InnerCertificate]:
    """``(Y, cert)`` or a larger certified set whose template comes from the one-step set.

    Round: support LPs of the one-step set ``X_k ∩ Pre(Y_{k+1} ⊖ W_k)`` (:func:`_outer_rows`)
    along the unit normals of Y and ``_OUTER_DIRS n^2`` seeded random directions, plus
    (``n_u = 1``) the combinations of the rows active at their optima, give an outer
    polytope O; ``_select_rows`` keeps at most ``m`` of its rows (compact), which,
    written about Y's ``(c, E)``, are the template of a piecewise-input fit
    (:func:`_fit_pieces`); the result is certified like any other set. It replaces Y when
    its volume, estimated by sampling the selected polytope S (``S ⊇ O ⊇ Y``: ratio
    ``|det M| / frac(S in Y)``), is larger by ``_DATA_GAIN`` and it keeps room for
    ``W_next`` and contains ``contain``. No projection, no vertex enumeration: O is
    only a template; soundness rests on the certificate.
    """
    n = Y.dim
    rng = np.random.default_rng([int(k) & 0xFFFFFFFF, m, 23])
    for rnd in range(rounds):
        c_ref, E_ref = cert.centre, cert.shape
        R = rng.normal(size=(_OUTER_DIRS * n * n, n))
        D = np.vstack([_unit_rows(np.asarray(Y.A)), _unit_rows(R)])
        try:
            Do, ho = _outer_rows(rows, D)
            if np.any(ho - Do @ c_ref <= 0.0):
                break
            sel = _select_rows(Do, ho, c_ref, m, rng)
            if sel is None:
                break
            idx, _ = sel
            if idx.size > m:
                break
            gs, os_ = Do[idx], ho[idx]
            Td = check_template((gs @ E_ref) / (os_ - gs @ c_ref)[:, None])
            pf = _fit_pieces(rows, Td, E_ref, iters=iters, k=k)
            if pf is None:
                break
            Yd, cd = _certify_pieces(rows, Td, pf, k=k, margin=margin)
        except (EmptySetError, SolverError, InvalidInputError) as exc:
            logger.debug("inner step %d: outer-template round %d failed: %s", k, rnd, exc)
            break
        pts = _hit_and_run(gs, os_, c_ref, rng)
        f = float(np.mean(np.all(pts @ np.asarray(Y.A).T <= np.asarray(Y.b), axis=1)))
        gain = float(np.linalg.slogdet(np.linalg.solve(E_ref, cd.shape))[1]) - np.log(
            max(f, 1.0 / pts.shape[0]))
        room = W_next is None or _has_room(Yd, W_next, margin, 0.0)
        inside = contain is None or bool(np.all(
            contain @ np.asarray(Yd.A).T <= np.asarray(Yd.b)[None, :]))
        logger.debug("inner step %d: outer-template round %d, %d rows, log-volume gain %.3g "
                     "(room %s, contains %s)", k, rnd, Td.shape[0], gain, room, inside)
        if gain <= np.log1p(_DATA_GAIN) or not room or not inside:
            break
        Y, cert = Yd, dataclasses.replace(
            cd, template=Td, warm_shape=cert.warm_shape if cert.warm_shape is not None
            else (cert.shape if cert.template is None else None))
    return Y, cert


def _refine_pieces(rows: _Rows, Y: Polytope, cert: InnerCertificate, *, k: int, iters: int,
                   margin: float, W_next: Polytope | None,
                   contain: Array | None) -> tuple[Polytope, InnerCertificate]:
    """``(Y, cert)`` or, if certified and larger, the same template with a piecewise input.

    The pieces are the facet cones of the template (``Tc = T``, ``oc = 1``: piece i is
    where row i is the most active), so in 2-D the input is affine on each triangle
    (centre, two adjacent vertices), i.e. as rich as a vertex control law, found without
    the vertices. Both sets are images of the same template, so the comparison
    ``log |det E|`` is exact (no sampling). Kept only if it also keeps room for
    ``W_next`` and contains ``contain``; soundness does not depend on the choice.
    """
    T = cert.template if cert.template is not None else None
    if T is None:
        n = cert.H.shape[1]
        T = template(n, cert.H.shape[0])
    try:
        pf = _fit_pieces(rows, T, cert.shape, iters=iters, k=k)
        if pf is None:
            return Y, cert
        Yp, cp = _certify_pieces(rows, T, pf, k=k, margin=margin)
    except (EmptySetError, SolverError) as exc:
        logger.debug("inner step %d: piecewise refit failed: %s", k, exc)
        return Y, cert
    if cp.volume_log <= cert.volume_log + np.log1p(_PIECES_GAIN):
        return Y, cert
    if W_next is not None and not _has_room(Yp, W_next, margin, 0.0):
        return Y, cert
    if contain is not None and not np.all(
            contain @ np.asarray(Yp.A).T <= np.asarray(Yp.b)[None, :]):
        return Y, cert
    logger.debug("inner step %d: piecewise input (%d pieces): log-volume %.4g -> %.4g", k,
                 T.shape[0], cert.volume_log, cp.volume_log)
    return Yp, dataclasses.replace(cp, template=cert.template,
                                   warm_shape=cert.warm_shape if cert.warm_shape is not None
                                   else cert.shape)


def inner_chain(problem: Problem, *, complexity: int | None = None, margin: float = 1e-8,
                iters: int = 10, progress: bool = False,
                data: int | None = None) -> tuple[InnerStep, ...]:
    """Return the inner tube Y_0..Y_N of ``problem`` (index k), warm-started step to step.

    Each step gets ``next_W = W_{k-1}`` (room for the step that targets it, see
    :func:`inner_step`), the terminal ``next_W = W_{N-1}`` (X_N is kept when its m-row
    fit would starve step N-1) and step 0 ``contain = problem.x0`` (best effort).

    Parameters
    ----------
    problem : Problem
        The problem (any horizon, time-varying data allowed).
    complexity : int, optional
        Rows per set (default :func:`default_complexity`: ``8 n_x`` for ``n_x <= 2``,
        else ``4 n_x``).
    margin : float
        Tube margin ε (contract #14.1).
    iters : int
        Maximum LPs per step.
    progress : bool
        tqdm bar on stderr.
    data : int, optional
        Data-driven template rounds per step (see :func:`inner_step`; default
        :func:`default_data_rounds`).

    Returns
    -------
    tuple of InnerStep
        ``Y_0 .. Y_N`` with their certificates.

    Raises
    ------
    EmptySetError
        ``step=k`` at the first (backwards) step where the chain collapses.

    Notes
    -----
    Convenience driver for tests and benchmarks; ``compute_tube(method="inner")`` is the
    library entry point. Cost: N + 1 calls of :func:`inner_step` / :func:`inner_terminal`.
    """
    if not isinstance(problem, Problem):
        raise InvalidInputError(f"`problem` must be a Problem; got {type(problem).__name__}")
    from tqdm import tqdm

    N = problem.N
    m = default_complexity(problem.nx) if complexity is None else complexity
    out: list[InnerStep] = [None] * (N + 1)  # type: ignore[list-item]
    out[N] = inner_terminal(problem.X[N], complexity=m, margin=margin, k=N,
                            next_W=problem.W[N - 1] if N >= 1 else None)
    with tqdm(total=N, disable=not progress, desc="inner tube", unit="step") as bar:
        for k in range(N - 1, -1, -1):
            out[k] = inner_step(out[k + 1].set, problem.A[k], problem.B[k], problem.U[k],
                                problem.W[k], problem.X[k], k=k, complexity=m, margin=margin,
                                warm=out[k + 1].certificate, iters=iters,
                                next_W=problem.W[k - 1] if k >= 1 else None,
                                contain=(None if k > 0 or problem.x0 is None
                                         else np.asarray(problem.x0)[None, :]),
                                data=data)
            bar.update(1)
    return tuple(out)
