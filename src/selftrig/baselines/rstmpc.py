"""Robust self-triggered tube MPC (RSTMPC), reconstructed after Brunner et al. (2014).

The comparison baseline of the seed paper's Example 1. The primary text of Brunner,
Heemels & Allgöwer could not be obtained; this module implements the reconstruction of
``/work/shared/spec/baselines.md`` §2 (M-dependent open-loop tubes, one QP per candidate
hold length M, cost-ratio or largest-hold triggering). :data:`RECONSTRUCTION_NOTE` says so
in one paragraph that the CLI and the report print.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_matrix, as_vector
from selftrig.baselines.qp import ParametricQP, QPBackend
from selftrig.control.base import Certificate, Decision
from selftrig.errors import (
    DimensionMismatchError,
    InfeasibleProblemError,
    InvalidInputError,
    SolverError,
)
from selftrig.optim import Status
from selftrig.tolerance import Tolerance, resolve

__all__ = [
    "DEFAULT_BETA",
    "DEFAULT_HORIZON",
    "RECONSTRUCTION_NOTE",
    "RobustSelfTriggeredMPC",
    "error_set_support",
]

logger = logging.getLogger(__name__)

RECONSTRUCTION_NOTE = (
    "The robust self-triggered MPC baseline is a RECONSTRUCTION of Brunner, Heemels & "
    "Allgower (ECC 2014 / Automatica 2016), whose text was not available: M-dependent "
    "open-loop tubes (support-function tightening), one convex QP per candidate hold "
    "length M = 1..M_max, terminal tube inside an RPI set Omega, and a reconstructed "
    "triggering rule (A: largest feasible M with V_M <= beta*V_1; B: largest feasible M). "
    "The input mode (zero-order hold or buffered sequence), the rule and beta are "
    "documented choices, not quotations; its numbers are not those of the original method."
)

#: Default horizon N (Brunner et al.'s value is unknown). On Example 1, P_1 is feasible at
#: x0 = (10, 6) from N = 6 on; N must be >= M_max for the terminal tube E_N^M of every
#: candidate to be defined; N = 10 leaves N - M >= 6 virtual-feedback steps after the
#: longest hold, enough for A_K^6 (spectral radius 0.29, 0.29^6 ~ 6e-4) to shrink the
#: open-loop error set E_M^M towards a terminal set of mRPI size. Measured: with Ω = the
#: outer ε-mRPI set (s = 7) the first holds from x0 are 2, 2, 2; with 1.5 Ω they are
#: 3, 4, 2, 1 (tests/baselines, benchmarks/bench_qp.py). Larger N costs more QP variables.
DEFAULT_HORIZON = 10

#: Default cost-ratio parameter of rule A: accept a hold of M steps when its predicted
#: cost is at most 25 % above the periodic (M = 1) cost. beta = 1 would forbid any
#: predicted performance loss and, in zero-order-hold mode (V_M >= V_1 there, P_M being
#: P_1 with extra constraints), reduce RSTMPC to periodic MPC; beta -> inf is rule B.
#: 1.25 sits between, and is the kind of bound used by the cost-decrease conditions of
#: the self-triggered MPC literature that Brunner et al. follow (Barradas Berglind et
#: al. 2012). It is a reconstruction parameter; sweep it for trade-off curves.
DEFAULT_BETA = 1.25

#: Back-off subtracted from every right-hand side of the QPs; it keeps the QP solver's
#: primal feasibility tolerance (set 1000x smaller) and the floating-point rounding of the
#: support sums from eating into the guaranteed constraints.
DEFAULT_BACKOFF = 1e-6

InputMode = Literal["zoh", "sequence"]
Rule = Literal["A", "B"]


class SupportSet(Protocol):
    """What the baseline needs from a polytope: H-rep and a batched support function."""

    @property
    def A(self) -> NDArray[np.float64]:
        """Constraint normals (rows)."""
        ...

    @property
    def b(self) -> NDArray[np.float64]:
        """Right-hand sides."""
        ...

    def support(self, directions: Any) -> Any:
        """Return max over the set of d'x for each row d of ``directions``."""
        ...


def _hrep(P: SupportSet, name: str, dim: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    try:
        H = np.array(P.A, dtype=np.float64)
        h = np.array(P.b, dtype=np.float64).reshape(-1)
    except AttributeError:
        raise InvalidInputError(
            f"`{name}` must be a Polytope (with .A, .b and .support); got {type(P).__name__}"
        ) from None
    if H.ndim != 2 or H.shape[1] != dim or H.shape[0] != h.size:
        raise DimensionMismatchError(
            f"`{name}` must be a polytope in dimension {dim}; got H-rep of shapes "
            f"{H.shape} and {h.shape}"
        )
    if not (np.all(np.isfinite(H)) and np.all(np.isfinite(h))):
        raise InvalidInputError(f"`{name}` has a non-finite H-representation")
    return H, h


def _support(P: SupportSet, D: NDArray[np.float64], name: str) -> NDArray[np.float64]:
    if D.shape[0] == 0:
        return np.zeros(0)
    val = np.asarray(P.support(D), dtype=np.float64).reshape(-1)
    if val.size != D.shape[0]:
        raise DimensionMismatchError(
            f"`{name}.support` returned {val.size} values for {D.shape[0]} directions"
        )
    if not np.all(np.isfinite(val)):
        raise InvalidInputError(f"`{name}` must be bounded (its support function is +inf)")
    return val


def _support_table(A: NDArray[np.float64], AK: NDArray[np.float64], W: SupportSet,
                   C: NDArray[np.float64], *, horizon: int, M_max: int) -> NDArray[np.float64]:
    """Return T[a, j, r] = h_W((A_K^a A^j)' c_r), a < horizon, j < M_max (one batch)."""
    nx = A.shape[0]
    Apow = [np.eye(nx)]
    for _ in range(1, M_max):
        Apow.append(A @ Apow[-1])
    AKpow = [np.eye(nx)]
    for _ in range(1, horizon):
        AKpow.append(AK @ AKpow[-1])
    # row c' (A_K^a A^j) is the direction (A_K^a A^j)' c.
    D = np.stack([np.stack([C @ (AKa @ Aj) for Aj in Apow]) for AKa in AKpow])
    vals = _support(W, D.reshape(-1, nx), "W")
    return vals.reshape(horizon, M_max, C.shape[0])


def _tube_from_table(T: NDArray[np.float64], M: int, i: int) -> NDArray[np.float64]:
    """h_{E_i^M}(c_r) for every row r, baselines.md §2.3 (exact sum of support values)."""
    out = np.zeros(T.shape[2])
    a = max(i - M, 0)
    for j in range(min(i, M)):
        out += T[a, j]
    for j in range(i - M):
        out += T[j, 0]
    return out


def error_set_support(A: ArrayLike, B: ArrayLike, K: ArrayLike, W: SupportSet,
                      directions: ArrayLike, *, M: int, i: int) -> NDArray[np.float64]:
    """Support function of the hold-M error set E_i^M along each direction.

    Implements baselines.md §2.3::

        E_i^M = ⊕_{j<i} A^j W                               (i <= M, open loop)
        E_i^M = A_K^{i-M} E_M^M ⊕ ⊕_{j<i-M} A_K^j W         (i > M, virtual feedback)

    Parameters
    ----------
    A, B, K : array_like
        System matrices and the feedback gain (u = K x, A_K = A + B K).
    W : Polytope
        Disturbance set; only ``support`` is used.
    directions : array_like, shape (k, nx)
        Directions c (one per row).
    M, i : int
        Hold length (>= 1) and prediction index (>= 0).

    Returns
    -------
    ndarray, shape (k,)
        h_{E_i^M}(c) per row.

    Notes
    -----
    Cost: one batched support call on W with ``max(i, 1) * M`` blocks of ``k`` directions.
    Exact (no approximation) up to floating-point rounding of the sums.
    """
    Am = as_matrix(A, "A")
    nx = Am.shape[0]
    Bm = as_matrix(B, "B", rows=nx)
    Km = as_matrix(K, "K", rows=Bm.shape[1], cols=nx)
    C = as_matrix(directions, "directions", cols=nx)
    if M < 1 or i < 0:
        raise InvalidInputError(f"`M` must be >= 1 and `i` >= 0; got M={M}, i={i}")
    T = _support_table(Am, Am + Bm @ Km, W, C, horizon=max(i, 1), M_max=M)
    return _tube_from_table(T, M, i)


@dataclass(frozen=True)
class _Candidate:
    """The condensed QP P_M(x) of one hold length M, all matrices precomputed offline.

    ``z`` are the free inputs (zoh: (v, u_M..u_{N-1}); sequence: u_0..u_{N-1}),
    ``u = T z``; cost ``V = 1/2 z'Hz + (F x)'z + x'Yx``; constraints ``G z <= c - S x``;
    rows of the condensed problem with a zero coefficient vector are kept aside and tested
    directly (``c0 - S0 x >= 0``), since an active-set solver should not see a zero row.
    """

    M: int
    T: NDArray[np.float64]
    F: NDArray[np.float64]
    Y: NDArray[np.float64]
    G: NDArray[np.float64]
    c: NDArray[np.float64]
    S: NDArray[np.float64]
    c0: NDArray[np.float64]
    S0: NDArray[np.float64]
    row_step: NDArray[np.int64]
    row_kind: tuple[str, ...]
    row_index: NDArray[np.int64]
    qp: ParametricQP


@dataclass(frozen=True)
class _Solved:
    status: Status
    V: float
    u: NDArray[np.float64] | None  # (N, nu) nominal input sequence
    slack: NDArray[np.float64] | None


class RobustSelfTriggeredMPC:
    """Robust self-triggered tube MPC (reconstruction of Brunner et al. 2014).

    RECONSTRUCTION: the original paper could not be obtained; this class follows the
    self-consistent reconstruction of baselines.md §2 (see :data:`RECONSTRUCTION_NOTE`).
    At each sampling instant it solves, for candidate holds M = 1..M_max, the QP P_M(x)
    of baselines.md §2.4 and picks M by rule A or B (§2.5).

    Parameters
    ----------
    A : array_like, shape (nx, nx)
        System matrix of the plant x+ = A x + B u + w.
    B : array_like, shape (nx, nu)
        Input matrix of the plant.
    X, U, W : Polytope
        State constraints, input constraints, disturbance set (compact, containing 0).
    terminal : Polytope
        Ω: robust positively invariant for x+ = A_K x + w with Ω ⊆ X and KΩ ⊆ U (checked
        at construction when ``check_terminal``).
    Q, R : array_like
        Stage weights (Q PSD, R PD).
    horizon : int, optional
        Prediction horizon N >= M_max; default :data:`DEFAULT_HORIZON` (10).
    M_max : int, optional
        Largest inter-sampling time; default 4 (the seed paper's Example 1).
    input_mode : {"zoh", "sequence"}, optional
        ``"zoh"`` (default): one input held over the whole hold (ū_i = ū_0 for i < M,
        substituted, not imposed as equalities). This is the seed paper's actuator model
        ("piecewise constant control inputs", Section 2), so the comparison with
        Algorithm 1 is like for like, and the only mode in which ``beta`` matters
        (baselines.md §2.5). ``"sequence"``: the actuator buffers ū_0..ū_{M-1}.
        baselines.md calls ``sequence`` its reconstruction default; we deviate on purpose.
    rule : {"A", "B"}, optional
        ``"A"`` (default): M = max{M feasible : V_M <= beta V_1}. ``"B"``: largest
        feasible M.
    beta : float, optional
        Parameter of rule A (>= 1, may be ``inf``); default :data:`DEFAULT_BETA` (1.25).
    K, P : array_like, optional
        Feedback gain (u = K x) and terminal weight. Default: LQR of (A, B, Q, R) and its
        DARE solution (:func:`selftrig.systems.lqr.lqr`).
    qp_solver : {"daqp", "highspy"}, optional
        QP backend; default DAQP when installed (see :mod:`selftrig.baselines.qp`).
    backoff : float, optional
        Absolute back-off of every QP right-hand side (default 1e-6, > solver tolerance).
    check_terminal : bool, optional
        Verify the RPI and admissibility conditions of Ω (default True).
    tol : Tolerance, optional
        Slack used by the terminal check.
    name : str, optional
        Controller name (default ``"rstmpc"``).

    Notes
    -----
    Offline: the support values h_{E_i^M}(row) for all rows of X, U (through Kᵀ), Ω, all
    M and i (one batched support call on W), and the condensed matrices of every P_M.
    Online cost per sampling instant: rule B solves P_{M_max}, P_{M_max-1}, ... and stops
    at the first feasible one; rule A solves P_1 and then P_{M_max} downwards, stopping at
    the first feasible one with V_M <= beta V_1 (equivalent to the max in §2.5). Hence
    rule B does not need P_1: it raises only when no P_M is feasible, and may accept a
    state where P_1 alone is infeasible but some P_M is feasible (sound: the argument of
    §2.7 goes from any P_M to P_1 at the next sample). Rule A needs V_1 and raises when
    P_1 is infeasible. Each QP
    has N·nu (sequence) or (N-M+1)·nu (zoh) variables.

    Soundness: between samples the true state lies in x̄_i ⊕ E_i^M ⊆ X (the tightening is
    exact, no approximation); every right-hand side is backed off by ``backoff`` and the
    returned solution is re-checked against the un-backed-off constraints, so a QP
    tolerance cannot turn into a constraint violation. Recursive feasibility (§2.7) holds
    for an RPI Ω, up to the back-off. If P_1 is infeasible, :meth:`decide` raises
    :class:`~selftrig.errors.InfeasibleProblemError`; it never returns a made-up input.
    """

    RECONSTRUCTION_NOTE: str = RECONSTRUCTION_NOTE

    def __init__(
        self,
        A: ArrayLike,
        B: ArrayLike,
        *,
        X: SupportSet,
        U: SupportSet,
        W: SupportSet,
        terminal: SupportSet,
        Q: ArrayLike,
        R: ArrayLike,
        horizon: int = DEFAULT_HORIZON,
        M_max: int = 4,
        input_mode: InputMode = "zoh",
        rule: Rule = "A",
        beta: float = DEFAULT_BETA,
        K: ArrayLike | None = None,
        P: ArrayLike | None = None,
        qp_solver: QPBackend | None = None,
        backoff: float = DEFAULT_BACKOFF,
        check_terminal: bool = True,
        tol: Tolerance | None = None,
        name: str = "rstmpc",
    ) -> None:
        self.A = as_matrix(A, "A")
        nx = self.A.shape[0]
        if self.A.shape != (nx, nx):
            raise DimensionMismatchError(f"`A` must be square; got shape {self.A.shape}")
        self.B = as_matrix(B, "B", rows=nx)
        nu = self.B.shape[1]
        self.nx, self.nu = nx, nu
        self.Q = as_matrix(Q, "Q", rows=nx, cols=nx)
        self.R = as_matrix(R, "R", rows=nu, cols=nu)
        _check_weight(self.Q, "Q", definite=False)
        _check_weight(self.R, "R", definite=True)
        if isinstance(horizon, bool) or not isinstance(horizon, int | np.integer):
            raise InvalidInputError(f"`horizon` must be an int; got {horizon!r}")
        if isinstance(M_max, bool) or not isinstance(M_max, int | np.integer) or M_max < 1:
            raise InvalidInputError(f"`M_max` must be an int >= 1; got {M_max!r}")
        if horizon < max(M_max, 1):
            raise InvalidInputError(
                f"`horizon` must be >= M_max = {M_max} (the terminal tube E_N^M needs "
                f"N >= M); got {horizon}"
            )
        if input_mode not in ("zoh", "sequence"):
            raise InvalidInputError(
                f"`input_mode` must be 'zoh' or 'sequence'; got {input_mode!r}"
            )
        if rule not in ("A", "B"):
            raise InvalidInputError(f"`rule` must be 'A' or 'B'; got {rule!r}")
        beta_f = float(beta)
        if np.isnan(beta_f) or beta_f < 1.0:
            raise InvalidInputError(f"`beta` must be >= 1 (or inf); got {beta!r}")
        if not (np.isfinite(backoff) and backoff > 0):
            raise InvalidInputError(f"`backoff` must be finite and > 0; got {backoff!r}")
        self.horizon = int(horizon)
        self.M_max = int(M_max)
        self.input_mode: InputMode = input_mode
        self.rule: Rule = rule
        self.beta = beta_f
        self.backoff = float(backoff)
        self.name = name
        self._tol = resolve(tol)

        if K is None or P is None:
            from selftrig.systems.lqr import lqr

            res = lqr(self.A, self.B, self.Q, self.R)
            K = res.K if K is None else K
            P = res.P if P is None else P
        self.K = as_matrix(K, "K", rows=nu, cols=nx)
        self.P = as_matrix(P, "P", rows=nx, cols=nx)
        _check_weight(self.P, "P", definite=False)
        self.AK = self.A + self.B @ self.K
        rho = float(np.max(np.abs(np.linalg.eigvals(self.AK))))
        if rho >= 1.0:
            raise InvalidInputError(
                f"`K` must make A + B K Schur stable; spectral radius is {rho:.6g}"
            )

        self._Hx, self._hx = _hrep(X, "X", nx)
        self._Hu, self._hu = _hrep(U, "U", nu)
        self._G, self._g = _hrep(terminal, "terminal", nx)
        _hrep(W, "W", nx)
        self._W = W
        if check_terminal:
            self._check_terminal(X, U, W, terminal)

        # Offline tightening tables: state rows, input rows (through K'), terminal rows.
        N = self.horizon
        self._tx = _support_table(self.A, self.AK, W, self._Hx, horizon=N,
                                  M_max=self.M_max)
        self._tu = _support_table(self.A, self.AK, W, self._Hu @ self.K, horizon=N,
                                  M_max=self.M_max)
        self._tf = _support_table(self.A, self.AK, W, self._G, horizon=N,
                                  M_max=self.M_max)
        backend = qp_solver
        self._cands: dict[int, _Candidate] = {
            M: self._build(M, backend) for M in range(1, self.M_max + 1)
        }
        self.qp_solver = self._cands[1].qp.backend

    # ------------------------------------------------------------------ offline
    def _check_terminal(self, X: SupportSet, U: SupportSet, W: SupportSet,
                        terminal: SupportSet) -> None:
        """Verify A_K Ω ⊕ W ⊆ Ω, Ω ⊆ X, K Ω ⊆ U by support functions (baselines.md §2.2)."""
        tol = self._tol
        checks = (
            ("A_K Ω ⊕ W ⊆ Ω", self._G @ self.AK, _support(W, self._G, "W"), self._g),
            ("Ω ⊆ X", self._Hx, np.zeros(self._hx.size), self._hx),
            ("K Ω ⊆ U", self._Hu @ self.K, np.zeros(self._hu.size), self._hu),
        )
        for what, D, extra, rhs in checks:
            lhs = _support(terminal, D, "terminal") + extra
            excess = lhs - rhs - tol.slack(rhs)
            if np.any(excess > 0):
                r = int(np.argmax(excess))
                raise InvalidInputError(
                    f"`terminal` fails {what}: row {r} exceeds its bound by "
                    f"{float(lhs[r] - rhs[r]):.3g} (pass an RPI set such as the ε-mRPI or "
                    f"maximal RPI set of A + B K, or check_terminal=False)"
                )

    def _build(self, M: int, backend: QPBackend | None) -> _Candidate:
        A, B, N, nx, nu = self.A, self.B, self.horizon, self.nx, self.nu
        Phi = [np.eye(nx)]
        for _ in range(N):
            Phi.append(A @ Phi[-1])
        Gam = np.zeros((N + 1, nx, N * nu))
        for i in range(1, N + 1):
            Gam[i] = A @ Gam[i - 1]
            Gam[i][:, (i - 1) * nu:i * nu] = B
        Qbar = [self.Q] * N + [self.P]
        Hfull = np.zeros((N * nu, N * nu))
        Ffull = np.zeros((N * nu, nx))
        Y = np.zeros((nx, nx))
        for i in range(N + 1):
            Hfull += Gam[i].T @ Qbar[i] @ Gam[i]
            Ffull += Gam[i].T @ Qbar[i] @ Phi[i]
            Y += Phi[i].T @ Qbar[i] @ Phi[i]
        for i in range(N):
            Hfull[i * nu:(i + 1) * nu, i * nu:(i + 1) * nu] += self.R
        # zoh: u_0 = ... = u_{M-1} = v, substituted so the QP has no equality rows.
        if self.input_mode == "zoh":
            nz = (N - M + 1) * nu
            Tm = np.zeros((N * nu, nz))
            for i in range(N):
                col = 0 if i < M else (i - M + 1) * nu
                Tm[i * nu:(i + 1) * nu, col:col + nu] = np.eye(nu)
        else:
            Tm = np.eye(N * nu)

        rows, cs, Ss, steps, kinds, idx = [], [], [], [], [], []
        nhx, nhu = self._hx.size, self._hu.size
        for i in range(1, N):
            rows.append(self._Hx @ Gam[i])
            cs.append(self._hx - _tube_from_table(self._tx, M, i))
            Ss.append(self._Hx @ Phi[i])
            steps += [i] * nhx
            kinds += ["state"] * nhx
            idx += list(range(nhx))
        for i in range(N):
            if self.input_mode == "zoh" and 0 < i < M:
                continue  # identical to the rows of u_0 after substitution
            sel = np.zeros((nu, N * nu))
            sel[:, i * nu:(i + 1) * nu] = np.eye(nu)
            rows.append(self._Hu @ sel)
            # Inputs applied during the hold are exact; later ones carry K E_i^M.
            tight = np.zeros(nhu) if i < M else _tube_from_table(self._tu, M, i)
            cs.append(self._hu - tight)
            Ss.append(np.zeros((nhu, nx)))
            steps += [i] * nhu
            kinds += ["input"] * nhu
            idx += list(range(nhu))
        ng = self._g.size
        rows.append(self._G @ Gam[N])
        cs.append(self._g - _tube_from_table(self._tf, M, N))
        Ss.append(self._G @ Phi[N])
        steps += [N] * ng
        kinds += ["terminal"] * ng
        idx += list(range(ng))

        Gz = np.vstack(rows) @ Tm
        c = np.concatenate(cs)
        S = np.vstack(Ss)
        scale = max(1.0, float(np.max(np.abs(Gz)))) if Gz.size else 1.0
        zero = np.max(np.abs(Gz), axis=1) <= 1e-14 * scale
        H = Tm.T @ Hfull @ Tm
        qp = ParametricQP(2.0 * H, Gz[~zero], backend=backend,
                          primal_tol=min(1e-9, self.backoff * 1e-3))
        return _Candidate(
            M=M, T=Tm, F=2.0 * Tm.T @ Ffull, Y=Y, G=Gz[~zero], c=c[~zero], S=S[~zero],
            c0=c[zero], S0=S[zero], row_step=np.array(steps)[~zero],
            row_kind=tuple(k for k, z in zip(kinds, zero, strict=True) if not z),
            row_index=np.array(idx)[~zero], qp=qp,
        )

    def tightening(self, M: int) -> dict[str, NDArray[np.float64]]:
        """Return the offline tightening of P_M: support values per step and row.

        Parameters
        ----------
        M : int
            The candidate hold, 1 <= M <= M_max.

        Returns
        -------
        dict
            ``"state"`` (N+1, rows of X): h_{E_i^M}(H_x rows); ``"input"`` (N+1, rows of
            U): h_{E_i^M}(Kᵀ H_u rows); ``"terminal"`` (N+1, rows of Ω).

        Raises
        ------
        InvalidInputError
            If ``M`` is not a candidate hold.
        """
        if M not in self._cands:
            raise InvalidInputError(f"`M` must be in 1..{self.M_max}; got {M!r}")
        N = self.horizon
        return {
            key: np.stack([_tube_from_table(T, M, i) for i in range(N + 1)])
            for key, T in (("state", self._tx), ("input", self._tu), ("terminal", self._tf))
        }

    # ------------------------------------------------------------------ online
    def _solve(self, M: int, x: NDArray[np.float64]) -> _Solved:
        cand = self._cands[M]
        if cand.c0.size and np.any(cand.c0 - cand.S0 @ x < 0.0):
            return _Solved(Status.INFEASIBLE, float("inf"), None, None)
        rhs = cand.c - cand.S @ x
        res = cand.qp.solve_unchecked(cand.F @ x, rhs - self.backoff)
        if res.status is not Status.OPTIMAL or res.x is None:
            return _Solved(res.status, float("inf"), None, None)
        z = res.x
        slack = rhs - cand.G @ z
        if slack.min() < 0.0:
            # The back-off exceeds the solver tolerance, so this is a solver failure.
            logger.warning("P_%d: %s solution violates a constraint by %.3g; discarded",
                           M, res.backend, float(-slack.min()))
            return _Solved(Status.NUMERICAL_ERROR, float("inf"), None, None)
        V = float(res.fun + x @ cand.Y @ x)
        return _Solved(Status.OPTIMAL, V, (cand.T @ z).reshape(self.horizon, self.nu), slack)

    def candidate_costs(self, x: ArrayLike) -> dict[int, tuple[Status, float]]:
        """Solve P_M(x) for every M = 1..M_max; return {M: (status, V_M)} (inf if not optimal).

        Parameters
        ----------
        x : array_like, shape (nx,)
            The measured state.

        Returns
        -------
        dict of int to (Status, float)
            The status and optimal cost V_M(x) of each candidate (``inf`` unless optimal).

        Notes
        -----
        Cost: M_max QP solves. For diagnostics and tests (the set 𝓕(x) of §2.5); the
        controller itself stops early (see the class Notes).
        """
        xv = as_vector(x, "x", size=self.nx)
        return {M: (s.status, s.V) for M in self._cands for s in (self._solve(M, xv),)}

    def decide(self, k: int, x: ArrayLike) -> Decision:
        """Return the inputs for steps k..k+M-1 and the next sampling instant k+M.

        Parameters
        ----------
        k : int
            The sampling instant (the MPC is time-invariant; ``k`` only dates the decision).
        x : array_like, shape (nx,)
            The measured state.

        Returns
        -------
        Decision
            The input(s) of the chosen P_M for steps k..k+M-1, ``hold`` = M, a
            :class:`~selftrig.control.Certificate` (the row of least slack) and ``info``
            with the costs ``"V"`` and statuses of the candidates that were solved.

        Raises
        ------
        InfeasibleProblemError
            Rule A: if P_1(x) is infeasible (x outside the feasible set of the periodic
            MPC). Rule B: if no P_M(x), M = 1..M_max, is feasible.
        SolverError
            If the QP backend fails on P_1 for another reason (status other than
            infeasible), or the re-check of its solution fails.
        """
        t0 = time.perf_counter()
        xv = as_vector(x, "x", size=self.nx)
        solved: dict[int, _Solved] = {}
        chosen: int | None = None
        limited_by = "M_max"
        if self.rule == "B":
            for M in range(self.M_max, 0, -1):
                solved[M] = self._solve(M, xv)
                if solved[M].status is Status.OPTIMAL:
                    chosen = M
                    break
                limited_by = "infeasible"
            if chosen is None:
                self._raise_p1(k, solved[1])
        else:
            solved[1] = self._solve(1, xv)
            if solved[1].status is not Status.OPTIMAL:
                self._raise_p1(k, solved[1])
            bound = self.beta * solved[1].V
            chosen = 1
            for M in range(self.M_max, 1, -1):
                solved[M] = s = self._solve(M, xv)
                if s.status is not Status.OPTIMAL:
                    limited_by = "infeasible"
                    continue
                # A relative slack of 1e-9 keeps ties (beta = 1, V_M = V_1) decided
                # by the rule, not by round-off in the two QP objectives.
                if bound + 1e-9 * max(1.0, abs(bound)) >= s.V:
                    chosen = M
                    break
                limited_by = "cost"
        if chosen is None:  # unreachable: _raise_p1 raised; keeps the type checker sound
            raise SolverError(f"{self.name}: no hold chosen at k={k}")
        sol = solved[chosen]
        assert sol.u is not None and sol.slack is not None
        inputs = np.array(sol.u[:chosen], dtype=np.float64)
        cand = self._cands[chosen]
        r = int(np.argmin(sol.slack))
        cert = Certificate(
            binding_step=k + int(cand.row_step[r]),
            binding_row=int(cand.row_index[r]),
            binding_kind=cand.row_kind[r],
            margin=float(sol.slack[r]),
            limiting_step=None,
        )
        elapsed = time.perf_counter() - t0
        info: dict[str, Any] = {
            "V": {M: s.V for M, s in sorted(solved.items())},
            "feasible": sorted(M for M, s in solved.items() if s.status is Status.OPTIMAL),
            "status": {M: s.status.value for M, s in sorted(solved.items())},
            "solved": sorted(solved),
            "qp_solves": len(solved),
            "limited_by": "M_max" if chosen == self.M_max else limited_by,
            "rule": self.rule,
            "beta": self.beta,
            "input_mode": self.input_mode,
            "qp_solver": self.qp_solver,
            "nominal_inputs": sol.u,
        }
        return Decision(u=inputs[0].copy(), inputs=inputs, hold=chosen,
                        next_sample=k + chosen, certificate=cert, solve_time=elapsed,
                        info=info)

    def _raise_p1(self, k: int, s: _Solved) -> None:
        which = "P_1(x)" if self.rule == "A" else f"every P_M(x), M = 1..{self.M_max},"
        msg = (f"{self.name}: {which} at k={k} is {s.status.value}; the state is outside "
               f"the feasible set of the robust MPC (horizon {self.horizon})")
        if s.status is Status.INFEASIBLE:
            raise InfeasibleProblemError(msg, status=s.status, backend=self.qp_solver, step=k)
        raise SolverError(msg, status=s.status, backend=self.qp_solver)


def _check_weight(M: NDArray[np.float64], name: str, *, definite: bool) -> None:
    if not np.allclose(M, M.T, rtol=1e-10, atol=1e-12):
        raise InvalidInputError(f"`{name}` must be symmetric")
    lam = float(np.min(np.linalg.eigvalsh(0.5 * (M + M.T))))
    scale = max(1.0, float(np.max(np.abs(M))))
    if definite and lam <= 1e-12 * scale:
        raise InvalidInputError(f"`{name}` must be positive definite; min eigenvalue {lam:.3g}")
    if not definite and lam < -1e-10 * scale:
        raise InvalidInputError(f"`{name}` must be positive semidefinite; min eigenvalue "
                                f"{lam:.3g}")
