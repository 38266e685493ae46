"""Offline tables of the self-triggered conditions (Lemmas 4.2-4.4, erratum 3).

For every sampling instant ``k`` (= k_i) and every later step ``j`` (k < j <= N) the
condition ``r_j`` of (3d) -- "holding u from k to j-1 keeps the whole j-step tube inside
X*_j and u in U_{j-1}" -- is linear in ``(x, u)``:

* state rows (exact, erratum 3):
  ``F_j (G_[k,j] x + H_[k,j] u) <= f_j - h_Z(F_j')`` with
  ``h_Z(F_l) = sum_{m=k}^{j-1} h_{W_m}((prod_{l=m+1}^{j-1} A_l)' F_l')`` -- support values of
  ``Z_[k,j]`` computed from the supports of the ``W_m``, never by building ``Z``;
* input rows: ``E_{j-1} u <= e_{j-1}``.

Everything that does not depend on the measured state is stored here, once, so that the
online work is a matrix-vector product ``b(x) = b - G_x x`` plus the solver.

The paper's conservative variant (Theorem 4.1) replaces ``h_Z(F_l)`` by ``(S v)_l`` with
``S`` from LP (10) and ``Z = {z : V z <= v}``. By (8), ``S V = F_j``, so the rows
``S (V (G x + H u))`` of (11b) are the rows ``F_j (G x + H u)`` used here; only the right-hand
side ``f_j - S v`` differs. Using ``F_j`` directly avoids the LP's equality residual in ``S V``.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from selftrig.errors import DimensionMismatchError, InvalidInputError, SolverError
from selftrig.optim import solve_lp
from selftrig.sets import Polytope, support_of_vertices
from selftrig.systems import Problem

__all__ = ["KIND_INPUT", "KIND_STATE", "FusedScalarRows", "SmallRows", "StepTable", "TriggerTables"]

_LOG = logging.getLogger(__name__)

KIND_STATE = 0
KIND_INPUT = 1

#: DEBUG line logged after each step pair of :meth:`TriggerTables.ensure_paper`
#: (arguments: pairs done, pairs in total, k, j).
PAPER_PAIR_MSG = "LP (10): step pair %d/%d (k=%d, j=%d)"

# Entries of F_j H_[k,j] below this (relative to the row scale) are round-off of exact
# cancellations; they are set to 0 so that the closed form treats the row as u-independent,
# identically for every solver (all solvers read the same tables).
_ZERO_COEF = 1e-13


@dataclass(frozen=True, eq=False)
class StepTable:
    """The stacked conditions of one sampling instant ``k`` (x-independent parts).

    Rows are ordered by step ``j = k+1, ..., N``; within a step, the rows of ``U_{j-1}``
    come first, then the facets of ``X*_j``. The condition for holding the input for ``t``
    steps is ``A_u[:ends[t-1]] u <= b(x)[:ends[t-1]]`` with ``b(x) = b_exact - G_x x``.

    A table may serve several instants (:class:`TriggerTables` shares it between instants
    with identical windows): ``k`` and ``step`` are those of the instant it was built for;
    at instant ``k2`` the step of a row is ``step + (k2 - k)``.

    Attributes
    ----------
    k : int
        The sampling instant it was built for.
    A_u : ndarray, shape (R, nu)
        Coefficients of u (``F_j H_[k,j]`` or ``E_{j-1}``).
    G_x : ndarray, shape (R, nx)
        Coefficients of x (``F_j G_[k,j]``; zero for input rows).
    b_exact : ndarray, shape (R,)
        ``f_j - h_Z(F_j')`` (state rows) or ``e_{j-1}`` (input rows), tightened by the tube
        margin: ``b_raw - margin (1 + |b_raw|)`` (HELPERS.md "Tube margin"; equal to the raw
        rows when ``margin = 0``).
    step : ndarray of int, shape (R,)
        The step j whose condition r_j the row belongs to.
    kind : ndarray of int, shape (R,)
        ``KIND_STATE`` or ``KIND_INPUT``.
    row : ndarray of int, shape (R,)
        Index of the row in the H-representation of X*_j or of U_{j-1}.
    ends : ndarray of int, shape (N - k,)
        ``ends[t-1]`` = number of rows of steps k+1..k+t.
    G, H : ndarray, shapes (N-k+1, nx, nx), (N-k+1, nx, nu)
        ``G_[k,j]`` and ``H_[k,j]`` of Lemma 4.2 for j = k..N.
    u_box : tuple of ndarray
        Bounding box (lower, upper) of ``U_k`` (bounds of the MILP's u).
    weight : ndarray, shape (R,)
        ``1 + |b_raw|`` of every row: the scale of its tightening and of its allowance.
    margin : float
        The tube margin ε the rows are tightened by (0: the raw rows).
    allow : ndarray, shape (R,)
        ``(ε/2) weight``: a point is accepted when its slack on the tightened rows is
        ``>= -allow`` row by row, so that its slack on the raw rows is ``>= allow > 0``.
    inv_a : ndarray, shape (R,)
        For a scalar input, ``1 / A_u[:, 0]`` (0 where the coefficient is 0): the closed
        form's per-row bound on u.
    pos, neg, zero : ndarray of bool, shape (R,)
        Rows whose u-coefficient is positive (upper bounds on u), negative (lower bounds)
        or zero (u-independent rows), for the scalar closed form.
    b_paper : ndarray of shape (R,) or None
        The paper's right-hand sides (Theorem 4.1, LP (10)), tightened like ``b_exact`` and
        never looser than it; None until :meth:`TriggerTables.ensure_paper` computes them.
    gamma : dict
        Cache of the big-M constants Γ of (12), keyed ``"variant:factor:offset"``.
    milp : dict
        Cache of the MILP constraint matrices of P^3, keyed by Γ.
    scalar : ScalarRows or None
        The rows pre-divided by their u-coefficient (scalar input only), else None.
    """

    k: int
    A_u: NDArray[np.float64]
    G_x: NDArray[np.float64]
    b_exact: NDArray[np.float64]
    step: NDArray[np.int64]
    kind: NDArray[np.int64]
    row: NDArray[np.int64]
    ends: NDArray[np.int64]
    G: NDArray[np.float64]
    H: NDArray[np.float64]
    u_box: tuple[NDArray[np.float64], NDArray[np.float64]]
    # closed-form helpers for scalar input (x-independent)
    inv_a: NDArray[np.float64] = field(repr=False)
    pos: NDArray[np.bool_] = field(repr=False)
    neg: NDArray[np.bool_] = field(repr=False)
    zero: NDArray[np.bool_] = field(repr=False)
    b_paper: NDArray[np.float64] | None = field(default=None, repr=False)
    gamma: dict[str, float] = field(default_factory=dict, repr=False)
    milp: dict[float, NDArray[np.float64]] = field(default_factory=dict, repr=False)
    scalar: ScalarRows | None = field(default=None, repr=False)
    weight: NDArray[np.float64] | None = field(default=None, repr=False)
    margin: float = 0.0
    allow: NDArray[np.float64] | None = field(default=None, repr=False)

    @property
    def horizon(self) -> int:
        """The largest hold the table covers: ``N - k``, or ``max_hold`` when smaller."""
        return int(self.ends.size)

    def allowance(self, e: int) -> NDArray[np.float64] | float:
        """Acceptance allowance of the first ``e`` rows (``0.0`` without a margin).

        Parameters
        ----------
        e : int
            Number of leading rows (``ends[M-1]`` for a hold of M steps).

        Returns
        -------
        ndarray of shape (e,) or float
            ``allow[:e]``, or 0.0 when the table has no margin.
        """
        return 0.0 if self.allow is None else self.allow[:e]

    def rhs(self, x: NDArray[np.float64], variant: str = "exact") -> NDArray[np.float64]:
        """Return ``b(x)`` for the exact (erratum 3) or the paper's (Theorem 4.1) rows.

        Parameters
        ----------
        x : ndarray, shape (nx,)
            The measured state at the table's instant.
        variant : {"exact", "paper"}
            ``"exact"``: ``b_exact - G_x x``; any other value: ``b_paper - G_x x``.

        Returns
        -------
        ndarray, shape (R,)
            The right-hand sides of ``A_u u <= b(x)``.

        Raises
        ------
        InvalidInputError
            If the paper's rows were asked for before they were computed.
        """
        base = self.b_exact if variant == "exact" else self.b_paper
        if base is None:
            raise InvalidInputError(f"the {variant!r} right-hand side has not been computed")
        return base - self.G_x @ x


@dataclass(frozen=True, eq=False)
class ScalarRows:
    """The rows of a scalar-input StepTable pre-divided by their u-coefficient.

    A row ``a u <= b - g'x`` with ``a > 0`` is ``u <= c - d'x`` with ``c = b / a``,
    ``d = g / a``; with ``a < 0`` it is ``-u <= c - d'x`` with ``c = -b / a``, ``d = -g / a``.
    Both groups are stacked (upper bounds first, then negated lower bounds), each in step
    order, with the start of every step's segment (every step has both signs: ``U_{j-1}``
    is compact). Online, all bounds are one matrix-vector product.
    """

    c: NDArray[np.float64]
    D: NDArray[np.float64]
    starts: NDArray[np.int64]  # 2T segment starts: T for the upper bounds, T for the lower
    T: int
    b_zero: NDArray[np.float64]  # u-independent rows: b - g'x >= 0 required
    G_zero: NDArray[np.float64]
    t_zero: NDArray[np.int64]  # 0-based step index of each u-independent row


def _scalar_rows(A_u: NDArray[np.float64], G_x: NDArray[np.float64], b: NDArray[np.float64],
                 step_index: NDArray[np.int64], T: int) -> ScalarRows | None:
    a = A_u[:, 0]
    cs, Ds, starts = [], [], []
    offset = 0
    for mask in (a > 0, a < 0):
        idx = np.flatnonzero(mask)
        t = step_index[idx]
        if np.unique(t).size != T:  # a step without an upper or lower bound on u
            return None
        s = np.abs(a[idx])
        cs.append(b[idx] / s)
        Ds.append(G_x[idx] / s[:, None])
        starts.append(offset + np.searchsorted(t, np.arange(T)))
        offset += idx.size
    z = np.flatnonzero(a == 0)
    return ScalarRows(
        c=np.concatenate(cs), D=np.ascontiguousarray(np.vstack(Ds)),
        starts=np.concatenate(starts).astype(np.int64), T=T,
        b_zero=b[z], G_zero=np.ascontiguousarray(G_x[z]), t_zero=step_index[z])


@dataclass(frozen=True, eq=False)
class FusedScalarRows:
    """Every x-dependent quantity of one scalar-input decision as one affine map of x.

    ``v = off - mat.dot(x)`` stacks, in this order: the exact right-hand sides
    ``b_exact - G_x x`` of :class:`StepTable` (``R`` rows, the exact check reads
    ``v[:ends[M-1]]``), the membership slacks of ``X*_k`` (``b - A x``), the pre-divided
    bounds of :class:`ScalarRows` (``c - D x``) and its u-independent rows
    (``b_zero - G_zero x``). One ``minimum.reduceat(v, seg_starts)`` then gives, in one
    array: the largest membership violation, the per-step minima of the upper and of the
    negated lower bounds, and the per-step minima of the u-independent rows (the exact
    rows before ``seg_starts[0]`` are not reduced).

    Each entry of ``v`` is the same arithmetic as in the unfused computation (a row of a
    matrix-vector product minus its right-hand side; the BLAS kernel computes every row of
    a product the same way whatever the number of rows, which the tests check bit for
    bit), so fusing does not change the rounding of any quantity.

    Attributes
    ----------
    mat : ndarray, shape (R + m + 2 R_s + z, nx)
    off : ndarray, same length
    seg_starts : ndarray of int
        ``1 + 2T + n_zero_steps`` segment starts: the membership segment, the ``T`` upper
        bound segments, the ``T`` negated lower bound segments, the u-independent ones.
    zero_steps : tuple of int
        0-based step index of each u-independent segment (ascending).
    T : int
        Number of steps (the horizon ``N - k``).

    Notes
    -----
    Memory: ``(2R + m + z) (nx + 1)`` floats per sampling instant (each row of the table
    appears twice: as an exact row and, pre-divided, as a bound).
    """

    mat: NDArray[np.float64]
    off: NDArray[np.float64]
    seg_starts: NDArray[np.intp]
    zero_steps: tuple[int, ...]
    T: int

    @classmethod
    def build(cls, tab: StepTable, member_A: NDArray[np.float64],
              member_b: NDArray[np.float64]) -> FusedScalarRows:
        """Stack the rows (offline, ``O(R nx)``); ``member_A x <= member_b`` is ``X*_k``.

        Raises
        ------
        InvalidInputError
            If ``tab`` has no scalar rows or ``member_A`` no rows (an empty segment would
            make ``reduceat`` return a neighbour's value instead of a minimum).
        """
        sr = tab.scalar
        if sr is None or member_A.shape[0] == 0:
            raise InvalidInputError(
                "`tab` must have scalar rows and `member_A` at least one row for the fused path")
        R, m, nD = tab.G_x.shape[0], member_A.shape[0], sr.D.shape[0]
        zsteps, zstarts = np.unique(sr.t_zero, return_index=True)  # t_zero is ascending
        starts = np.concatenate([[R], R + m + sr.starts, R + m + nD + zstarts]).astype(np.intp)
        mat = np.ascontiguousarray(np.vstack([tab.G_x, member_A, sr.D, sr.G_zero]),
                                   dtype=np.float64)
        off = np.concatenate([tab.b_exact, member_b, sr.c, sr.b_zero]).astype(np.float64)
        return cls(mat=mat, off=off, seg_starts=starts,
                   zero_steps=tuple(int(t) for t in zsteps), T=sr.T)


@dataclass(frozen=True, eq=False)
class SmallRows:
    """x-independent data of the small dense kernel (``2 <= nu <= 3``) for one StepTable.

    Attributes
    ----------
    step0 : ndarray of int, shape (R,)
        0-based step index of every row (``step - k - 1``).
    u_bound : float
        ``max ||u||_inf`` over the box of ``U_k`` (bounds u on every prefix: the rows of
        ``U_k`` come first).
    row_scale : ndarray, shape (R,)
        ``1 + ||a_r||_1 u_bound``: the size of the rounding of a row's slack.
    u_center : ndarray, shape (nu,)
        Centre of the box of ``U_k`` (default reference point of the kernel's QP).
    dead_rows : ndarray of int, shape (R + 1,) or None
        ``dead_rows[e]`` = number of rows among the first ``e`` whose u-coefficients are
        all zero (u-independent rows), so that the input rules skip their row filter when
        a prefix has none (x-independent; None: always filter).
    """

    step0: NDArray[np.int64]
    u_bound: float
    row_scale: NDArray[np.float64]
    u_center: NDArray[np.float64]
    dead_rows: NDArray[np.int64] | None = None

    @classmethod
    def build(cls, tab: StepTable) -> SmallRows:
        """Derive the kernel's data from a StepTable (``O(R nu)``, offline)."""
        lo, hi = tab.u_box
        ub = float(max(np.abs(lo).max(initial=0.0), np.abs(hi).max(initial=0.0)))
        dead = np.concatenate([[0], np.cumsum(~np.any(tab.A_u != 0.0, axis=1))])
        return cls(step0=np.ascontiguousarray(tab.step - tab.k - 1),
                   u_bound=ub, row_scale=1.0 + np.abs(tab.A_u).sum(axis=1) * ub,
                   u_center=0.5 * (lo + hi), dead_rows=dead.astype(np.int64))


def _prepare_support(P: Polytope) -> None:
    # Vertices (low dimension) make every later support evaluation a max over a small
    # array instead of one LP per direction; a lower-dimensional W (a point) is fine.
    if not P.is_box:
        P.vertices()


def _box_of(U: Polytope) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    n = U.dim
    eye = np.eye(n)
    hi = np.asarray(U.support(eye), dtype=np.float64)
    lo = -np.asarray(U.support(-eye), dtype=np.float64)
    return lo, hi


class TriggerTables:
    """All offline data of Algorithm 1 for a tube ``X*_0..X*_N`` and a problem.

    Parameters
    ----------
    problem : Problem
        Dynamics and the sets U_k, W_k.
    sets : sequence of Polytope
        ``X*_0, ..., X*_N`` (any compact polytopes; the solvers' agreement does not depend
        on them being the true backward reachable sets).
    margin : float
        The tube margin ε (``TargetTube.margin``): every row ``a u <= b_raw`` (state rows
        ``f_j - h_Z(F_j')`` and input rows ``e``) is stored tightened to
        ``b_raw - ε (1 + |b_raw|)``, the tightening the tube's recursion used for its
        robust targets and inputs (HELPERS.md "Tube margin"). Direction: toward safety.
    max_hold : int, optional
        The largest hold: the table of instant ``k`` holds only the rows of steps
        ``k+1..min(N, k + max_hold)`` (memory ``O(N max_hold m)`` instead of ``O(N^2 m)``).
    tail : Tail, optional
        A checked :class:`~selftrig.control.tail.Tail` (``resolve_tail``): the model and
        the set ``X*_j = T`` for ``j > N``. Then every window has ``max_hold`` steps (the
        windows of ``k > N - max_hold`` cross N) and one more table, ``tables[N]``
        (membership T, window of T's under the tail model), serves every ``k >= N``:
        memory does not grow with the length of a run. ``max_hold`` is required.

    Notes
    -----
    Cost: ``O(N H)`` support evaluations of the ``W_m`` (``H = min(N, max_hold)``, batched
    over the facets of each ``X*_j``) and ``O(N H)`` small matrix products; memory
    ``O(N H m)`` rows. The paper's ``S`` matrices (LP (10)) and the big-M constants (12)
    are computed lazily, only for the MILP solvers.
    """

    def __init__(self, problem: Problem, sets: Sequence[Polytope], *, margin: float = 0.0,
                 max_hold: int | None = None, tail: Any = None) -> None:
        N = problem.N
        if len(sets) != N + 1:
            raise DimensionMismatchError(
                f"`sets` must hold X*_0..X*_N ({N + 1} polytopes); got {len(sets)}")
        if not (isinstance(margin, (int, float)) and math.isfinite(margin) and margin >= 0):
            raise InvalidInputError(f"`margin` must be a finite number >= 0; got {margin!r}")
        if max_hold is not None and (isinstance(max_hold, bool) or not isinstance(
                max_hold, (int, np.integer)) or max_hold < 1):
            raise InvalidInputError(f"`max_hold` must be an integer >= 1 or None; got {max_hold!r}")
        self.margin = float(margin)
        self.tail = tail
        if tail is not None and max_hold is None:
            raise InvalidInputError("`max_hold` is required with a tail (the holds of the "
                                    "tail are otherwise unbounded)")
        self.max_hold = None if max_hold is None else int(max_hold)
        self.H = (N if max_hold is None else min(N, int(max_hold))) if tail is None \
            else int(max_hold)  # type: ignore[arg-type]
        for j, P in enumerate(sets):
            if not isinstance(P, Polytope) or P.dim != problem.nx:
                raise DimensionMismatchError(
                    f"`sets[{j}]` must be a Polytope of dimension {problem.nx}")
        self.problem = problem
        self.sets = tuple(sets)
        self.N, self.nx, self.nu = N, problem.nx, problem.nu
        seen: set[int] = set()
        for W in (*problem.W, *(() if tail is None else (tail.W,))):
            if id(W) not in seen:
                _prepare_support(W)
                seen.add(id(W))
        self._hz: dict[int, NDArray[np.float64]] = {}
        self._boxes: dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
        self._set_id, self._dyn_id = self._content_ids()
        built: dict[tuple[Any, ...], StepTable] = {}
        tables: list[StepTable] = []
        for k in range(N if tail is None else N + 1):
            key = self._window_key(k)
            tab = built.get(key)
            if tab is None:
                tab = built[key] = self._build(k)
            tables.append(tab)
        #: ``tables[k]`` is the table of instant k; instants whose windows are identical
        #: (same objects) share one table, whose ``k``/``step`` are those of the first one.
        #: With a tail, ``tables[N]`` serves every instant ``k >= N`` (membership T)
        self.tables = tuple(tables)
        #: number of distinct tables built
        self.n_distinct = len(built)
        self._paper_done = False

    def _content_ids(self) -> tuple[list[int], list[int]]:
        """Canonical ids of the sets X*_j and of the dynamics ``(A_m, B_m, U_m, W_m)``.

        Equal ids mean bit-identical data (compared by the bytes of the arrays; objects
        seen before are looked up by identity first). Cost ``O(N)`` small byte copies.
        """
        by_obj: dict[int, bytes] = {}

        def poly(P: Polytope) -> bytes:
            key = by_obj.get(id(P))
            if key is None:
                key = by_obj[id(P)] = (np.asarray(P.A).tobytes() + b"|"
                                       + np.asarray(P.b).tobytes() + b"|" + str(P.dim).encode())
            return key

        canon: dict[Any, int] = {}
        n_sets = self.N + 1 if self.tail is None else self.N + self.H + 1
        set_id = [canon.setdefault(("X", poly(self._set(j))), len(canon))
                  for j in range(n_sets)]
        n_dyn = self.N if self.tail is None else self.N + self.H
        dyn_id = []
        for m in range(n_dyn):
            A, B, U, W = self._dyn(m)
            dyn_id.append(canon.setdefault((A.tobytes(), B.tobytes(), B.shape, poly(U),
                                            poly(W)), len(canon)))
        return set_id, dyn_id

    # ------------------------------------------------------------------ extended index
    def _set(self, j: int) -> Polytope:
        """``X*_j``: the tube's set for ``j <= N``, the tail set T after N."""
        # X*_N stays the constraint at N itself: a hold crossing N keeps the tube's promise
        return self.sets[j] if j <= self.N else self.tail.T

    def member(self, k: int) -> Polytope:
        """The set an instant's state must lie in: ``X*_k`` (k < N), T (the tail, k >= N).

        Parameters
        ----------
        k : int
            The sampling instant (>= 0; beyond N only with a tail).

        Returns
        -------
        Polytope
            X*_k, or the tail set T for ``k >= N``.
        """
        return self.sets[k] if k < self.N else self.tail.T

    def _dyn(self, m: int) -> tuple[NDArray[np.float64], NDArray[np.float64], Polytope,
                                    Polytope]:
        """``(A_m, B_m, U_m, W_m)``: the problem's for ``m < N``, the tail's after."""
        if m < self.N:
            p = self.problem
            return p.A[m], p.B[m], p.U[m], p.W[m]
        t = self.tail
        return t.A, t.B, t.U, t.W

    def _window(self, k: int) -> tuple[int, bool]:
        """``(T, ends_at_N)``: the window length of instant k and whether it ends at N."""
        if self.tail is None:
            T = min(self.N - k, self.H)
            return T, k + T == self.N
        return self.H, False

    def _window_key(self, k: int) -> tuple[Any, ...]:
        """What table k depends on (equal keys give bit-identical tables).

        The rows of instant k depend on ``T = min(N - k, H)``, on ``A_m, B_m, U_m, W_m``
        for ``m = k..k+T-1`` and on ``X*_{k+1}..X*_{k+T}``; its big-M (12) also on
        ``X*_k``; its certificates on whether the window ends at N. In a time-invariant
        stretch whose sets have converged (X*_k = X*_{k+1}, which ``compute_tube``
        returns as one object) consecutive keys are equal and one table serves.
        Cost ``O(T)`` per instant.
        """
        T, at_end = self._window(k)
        member = self._set_id[k] if k < self.N or self.tail is None else self._set_id[k + 1]
        return (T, at_end, member, tuple(self._set_id[k + 1:k + T + 1]),
                tuple(self._dyn_id[k:k + T]))

    # ------------------------------------------------------------------ exact tables
    def _support_table(self, j: int) -> NDArray[np.float64]:
        """``c[m - j + H] = h_{W_m}(Phi_{m,j}' F_j')`` for ``j - H <= m < j`` (0 padded).

        ``h_Z[k,j](F_j) = sum_{m=k}^{j-1} c[m - j + H]`` (Lemma 4.2 + additivity of
        supports); only the ``H = min(N, max_hold)`` instants before ``j`` are needed.
        Computed on first use (only the steps of the tables actually built) and cached.
        """
        c = self._hz.get(j)
        if c is not None:
            return c
        H = self.H
        F = self._set(j).A
        c = np.zeros((H, F.shape[0]))
        D = F.copy()  # rows: (Phi_{m,j}' F_l')', starting with Phi_{j-1,j} = I
        for m in range(j - 1, max(j - H, 0) - 1, -1):
            A_m, _, _, W_m = self._dyn(m)
            c[m - j + H] = W_m.support(D) if D.shape[0] else np.zeros(0)
            D = D @ A_m
        self._hz[j] = c
        return c

    def _hz_sum(self, k: int, j: int) -> NDArray[np.float64]:
        """``h_Z[k,j](F_j')`` for ``k < j <= k + H`` (sum of the stored supports)."""
        H = self.H
        return np.asarray(self._support_table(j)[k - j + H:].sum(axis=0), dtype=np.float64)

    def _u_box(self, k: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        U = self._dyn(k)[2]
        key = id(U)
        if key not in self._boxes:
            self._boxes[key] = _box_of(U)
        return self._boxes[key]

    def _build(self, k: int) -> StepTable:
        nx, nu = self.nx, self.nu
        T = self._window(k)[0]
        G = np.empty((T + 1, nx, nx))
        H = np.empty((T + 1, nx, nu))
        G[0], H[0] = np.eye(nx), np.zeros((nx, nu))
        for t in range(1, T + 1):
            A_m, B_m, _, _ = self._dyn(k + t - 1)
            G[t] = A_m @ G[t - 1]
            H[t] = A_m @ H[t - 1] + B_m
        A_blocks, G_blocks, b_blocks = [], [], []
        step, kind, row, ends = [], [], [], []
        total = 0
        for t in range(1, T + 1):
            j = k + t
            U = self._dyn(j - 1)[2]
            Xj = self._set(j)
            mu, mx = U.n_constraints, Xj.n_constraints
            hz = self._hz_sum(k, j) if mx else np.zeros(0)
            A_blocks += [U.A, Xj.A @ H[t]]
            G_blocks += [np.zeros((mu, nx)), Xj.A @ G[t]]
            b_blocks += [U.b, Xj.b - hz]
            step += [np.full(mu + mx, j)]
            kind += [np.full(mu, KIND_INPUT), np.full(mx, KIND_STATE)]
            row += [np.arange(mu), np.arange(mx)]
            total += mu + mx
            ends.append(total)
        A_u = np.vstack(A_blocks)
        scale = np.maximum(1.0, np.abs(A_u).max(axis=1, keepdims=True))
        A_u[np.abs(A_u) <= _ZERO_COEF * scale] = 0.0
        a = A_u[:, 0]
        pos, neg = a > 0, a < 0
        with np.errstate(divide="ignore"):
            inv_a = np.where(a != 0, 1.0 / np.where(a != 0, a, 1.0), 0.0)
        G_x, b_raw = np.vstack(G_blocks), np.concatenate(b_blocks)
        weight = 1.0 + np.abs(b_raw)
        eps = self.margin
        # the tube's tightening (its recursion used these very rows at j = k+1), once here
        b_exact = b_raw - eps * weight if eps > 0.0 else b_raw
        step_arr = np.concatenate(step).astype(np.int64)
        scalar = _scalar_rows(A_u, G_x, b_exact, step_arr - k - 1, T) if nu == 1 else None
        return StepTable(
            k=k, A_u=A_u, G_x=G_x, b_exact=b_exact, scalar=scalar,
            step=step_arr,
            kind=np.concatenate(kind).astype(np.int64),
            row=np.concatenate(row).astype(np.int64),
            ends=np.asarray(ends, dtype=np.int64), G=G, H=H, u_box=self._u_box(k),
            inv_a=inv_a, pos=pos, neg=neg, zero=~(pos | neg),
            weight=weight, margin=eps, allow=(0.5 * eps) * weight if eps > 0.0 else None,
        )

    # ------------------------------------------------------------------ paper variant
    def ensure_paper(self, progress: Callable[[int, int], None] | None = None) -> None:
        """Compute ``f_j - S v`` (LP (10)) for every pair (k, j); idempotent.

        Parameters
        ----------
        progress : callable, optional
            Called as ``progress(done, total)`` after each step pair (k, j) of a distinct
            table (a table shared by several instants counts once). Each pair is also
            logged at DEBUG on this module's logger (:data:`PAPER_PAIR_MSG`), which the
            CLI turns into a status line (terminal) or periodic lines (log file).

        Notes
        -----
        Builds ``Z_[k,j+1] = A_j Z_[k,j] ⊕ W_j`` as polytopes (vertex sums + hull, low
        dimension) and solves one LP (10) per facet of every ``X*_j``: ``O(N^2 m)`` LPs.
        ``S v >= h_Z(F)`` by weak duality; the stored value is ``max(S v, h_Z)`` so that the
        paper's rows are never looser than the exact ones despite LP round-off.
        """
        if self._paper_done:
            return
        # distinct tables still to do, in instant order (a shared table is one piece of work)
        todo = list({id(t): t for t in self.tables if t.b_paper is None}.values())
        total = sum(tab.horizon for tab in todo)
        done = 0
        for tab in todo:
            k = tab.k
            b_paper = tab.b_exact.copy()
            Z: Polytope | None = None
            for t in range(1, tab.horizon + 1):
                j = k + t
                A_m, _, _, W_m = self._dyn(j - 1)
                Z = W_m if Z is None else A_m @ Z + W_m
                Zm = Z.minimal()
                Xj = self._set(j)
                sl = slice(tab.ends[t - 1] - Xj.n_constraints, tab.ends[t - 1])
                sv = _paper_support(Zm, Xj.A)
                hz = self._hz_sum(k, j)
                b_paper[sl] = Xj.b - np.maximum(sv, hz)
                if tab.margin > 0.0:  # the exact rows' tightening, with the same weights
                    assert tab.weight is not None
                    b_paper[sl] -= tab.margin * tab.weight[sl]
                done += 1
                _LOG.debug(PAPER_PAIR_MSG, done, total, k, j)
                if progress is not None:
                    progress(done, total)
            b_paper = np.minimum(b_paper, tab.b_exact)  # never looser than the exact rows
            object.__setattr__(tab, "b_paper", b_paper)
        self._paper_done = True

    # ------------------------------------------------------------------ big-M (12)
    def gamma(self, k: int, variant: str, *, factor: float = 1.5, offset: float = 1.0) -> float:
        """Big-M constant Γ of (12) for the MILP at sampling instant ``k``.

        ``Γ = factor * max_r max_{u in box(U_k), x in X*_k} (A_u u + G_x x - b)_r + offset``,
        computed from support functions (the LPs of Remark 4.5, via the vertices of X*_k and
        the bounding box of U_k, which contains U_k so the bound is valid). With Γ above
        this, a relaxed row (δ_j = 1) can never cut off an input the MILP may pick (its u is
        bounded by box(U_k)). The safety factor and offset absorb a measured state that is
        outside X*_k by the membership tolerance and the MILP's feasibility tolerance.

        Parameters
        ----------
        k : int
            The sampling instant (index of its table).
        variant : {"exact", "paper"}
            Which right-hand sides ``b`` enter the bound.
        factor : float, default 1.5
            Safety factor on the largest row violation.
        offset : float, default 1.0
            Added to the scaled bound (also Γ when no row can be violated).

        Returns
        -------
        float
            Γ, cached per ``(variant, factor, offset)`` on the table.
        """
        tab = self.tables[k]
        key = f"{variant}:{factor}:{offset}"
        if key in tab.gamma:
            return tab.gamma[key]
        lo, hi = tab.u_box
        hu = np.where(tab.A_u > 0, tab.A_u * hi, tab.A_u * lo).sum(axis=1)
        Vk = self.member(k).vertices()
        hx = support_of_vertices(Vk, tab.G_x) if Vk.shape[0] else np.zeros(tab.G_x.shape[0])
        b = tab.b_exact if variant == "exact" else tab.b_paper
        assert b is not None
        worst = float(np.max(np.maximum(hu + hx - b, 0.0)))
        value = factor * worst + offset
        tab.gamma[key] = value
        return value


def _paper_support(Z: Polytope, F: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(S v)_l`` with ``S_l = argmin {1'a : a'V = F_l, a >= 0}`` (LP (10)).

    Raises
    ------
    SolverError
        If LP (10) is infeasible for a facet: then ``F_l`` is not a non-negative
        combination of Z's normals, which cannot happen for a bounded Z.
    """
    V, v = Z.A, Z.b
    m = V.shape[0]
    out = np.empty(F.shape[0])
    for idx, Fl in enumerate(F):
        res = solve_lp(np.ones(m), A_eq=V.T, b_eq=Fl, bounds=(np.zeros(m), np.full(m, np.inf)))
        if not res.is_optimal or res.x is None:
            raise SolverError(
                f"LP (10) for facet {idx} failed: {res.status.value} ({res.message})",
                status=res.status, backend=res.backend)
        out[idx] = float(res.x @ v)
    return out
