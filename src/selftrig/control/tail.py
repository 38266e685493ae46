"""The tail after the horizon: run Algorithm 1 for ever (issue #12).

A problem of horizon N may declare a *tail*: a time-invariant model ``(A, B, U, W)`` valid
for ``k >= N`` and a tail set ``T`` that is robustly invariant for some admissible policy.
The controller then decides at every ``k >= 0``: for ``k >= N`` the tube is the constant
sequence ``X*_k = T`` under the tail model, so one table serves every instant of the tail
and holds from ``k < N`` may cross N (predictions after N must stay in T).

Two ways to obtain T (each checked; :class:`NotInvariantError` when the check fails):

* ``"terminal-rpi"`` (:meth:`Tail.terminal_rpi`, also any :class:`Tail` with a gain ``K``):
  T is robustly positively invariant under ``u = K x`` with ``K T ⊆ U``. Checked by
  support functions (vertices of T): for every unit row ``F_i x <= f_i`` of T,
  ``h_T((A + B K)' F_i') <= f_i - h_W(F_i') - ε (1 + |f_i - h_W(F_i')|)`` and for every row
  of U, ``h_T(K' E_i') <= e_i - ε (1 + |e_i|)``: the rows of a hold of one step in the
  tail's table (tightened by the tube margin ε exactly as the controller tightens them)
  are satisfied by ``u = K x`` at every ``x`` of T. A set that is RPI only without that
  slack (e.g. the ε-outer mRPI approximation, tight on some facets) is replaced by
  ``θ T`` with the smallest ``θ = 1 + δ`` (``δ <= 1e-4``) found that passes, which is RPI
  with slack ``(θ - 1) h_W``; ``θ`` is recorded.
* ``"converged"`` (:meth:`Tail.converged`): T is the converged backward set
  ``X*_k = X*_{k+1}`` of a time-invariant stretch, a robust control invariant set: the
  tube's own recursion at that step (``X*_k = Pre_ε(X*_{k+1}) ∩ X``, certified by
  compute_tube) proves that every ``x`` of T has an input satisfying the tightened rows.
  The tail model must be the model of that step.

In both cases ``X*_N ⊆ T`` (the tube delivers ``x_N`` in ``X*_N``) and ``T ⊆ X`` (the
tail's state constraint) are checked.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_matrix
from selftrig.errors import DimensionMismatchError, InvalidInputError
from selftrig.sets import Polytope, support_of_vertices

__all__ = ["TAIL_KINDS", "NotInvariantError", "Tail", "resolve_tail"]

_LOG = logging.getLogger(__name__)

TAIL_KINDS = ("terminal-rpi", "max-rpi", "converged")

#: Largest inflation ``θ - 1`` tried for a set that is RPI without the margin's slack.
MAX_INFLATION = 1e-4
#: Vertex round-off allowed in the test X*_N ⊆ T (relative to 1 + max |b|).
ENTRY_ROUNDOFF = 1e-12
#: Round-off allowed in "T is RPI without the margin" before inflating (relative to 1 + |b|).
RPI_ROUNDOFF = 1e-9


class NotInvariantError(InvalidInputError):
    """A declared tail set is not robustly invariant (or does not fit the tube).

    Parameters
    ----------
    message : str
        What fails, naming the row and the excess.
    kind : str
        ``"state"`` (a row of T is left), ``"input"`` (``K T`` leaves U), ``"entry"``
        (``X*_N`` is not inside T) or ``"constraint"`` (T is not inside the state set).
    row : int
        The failing row of T (or of U, or of the state set).
    excess : float
        By how much the row fails (``> 0``), in the units of the unit-norm rows.
    """

    def __init__(self, message: str, *, kind: str, row: int, excess: float) -> None:
        super().__init__(message)
        self.kind, self.row, self.excess = kind, row, excess


@dataclass(frozen=True, eq=False)
class Tail:
    """A time-invariant model for ``k >= N`` and its invariant set.

    Attributes
    ----------
    A, B : ndarray
        The dynamics ``x+ = A x + B u + w`` for ``k >= N``.
    U, W : Polytope
        Input and disturbance sets for ``k >= N``.
    T : Polytope
        The tail set: every state from ``k = N`` on stays in T (compact, minimal).
    K : ndarray, shape (nu, nx), optional
        The gain of the invariance policy ``u = K x`` (required unless
        ``policy == "rci"``).
    X : Polytope, optional
        The state constraint for ``k > N`` (checked ``T ⊆ X``; default T itself).
    policy : {"feedback", "rci"}
        ``"feedback"``: T is checked RPI under ``u = K x``. ``"rci"``: T is the converged
        set of the tube (its recursion is the proof; only from :meth:`converged`).
    theta : float
        The inflation applied to the declared set (1: none; see the module notes).
    info : dict
        How the tail was built and checked (``"construction"``, ``"converged_step"``, and
        from :func:`resolve_tail` ``"slack"`` and ``"theta"``); not compared.
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    U: Polytope
    W: Polytope
    T: Polytope
    K: NDArray[np.float64] | None = None
    X: Polytope | None = None
    policy: Literal["feedback", "rci"] = "feedback"
    theta: float = 1.0
    info: dict[str, Any] = field(default_factory=dict, compare=False)

    @property
    def state_set(self) -> Polytope:
        """The state constraint for ``k > N`` (``X``, or T when none is given)."""
        return self.T if self.X is None else self.X

    @classmethod
    def terminal_rpi(cls, problem: Any, K: ArrayLike, T: Polytope | None = None) -> Tail:
        """The default tail of a time-invariant problem: its last model and ``T = X_N``.

        ``X`` is the last state constraint ``X_{N-1}``. Checked by :func:`resolve_tail`.

        Parameters
        ----------
        problem : Problem
            A problem whose last step's model (A_{N-1}, B_{N-1}, U_{N-1}, W_{N-1}) holds for
            every ``k >= N``.
        K : array_like, shape (nu, nx)
            The gain of ``u = K x`` that keeps T robustly invariant (e.g. the LQR gain).
        T : Polytope, optional
            The tail set; X_N of the problem when None.

        Returns
        -------
        Tail
            The unchecked tail (``policy="feedback"``).
        """
        N = problem.N
        return cls(A=np.asarray(problem.A[N - 1], dtype=np.float64),
                   B=np.asarray(problem.B[N - 1], dtype=np.float64), U=problem.U[N - 1],
                   W=problem.W[N - 1], T=problem.X[N] if T is None else T,
                   K=np.asarray(K, dtype=np.float64), X=problem.X[N - 1])

    @classmethod
    def maximal_rpi(cls, problem: Any, K: ArrayLike, *, slack: float = 0.01) -> Tail:
        """A large tail set: the maximal RPI set of ``A + B K`` with room for the margin.

        ``T = O_∞((A + B K), (1 + slack) W, (1 - slack) Y)`` with ``Y = {x in X_{N-1} :
        K x in U}`` (Kolmanovsky-Gilbert, :func:`selftrig.invariant.maximal_rpi`): the
        inflated disturbance and shrunk constraints give every row of the invariance check
        the slack ``slack h_W`` (resp. ``slack |y|``) that the tube margin needs; the set is
        then checked like any other by :func:`resolve_tail`. Longer holds than with a
        minimal RPI T (whose only admissible hold is often 1).

        Parameters
        ----------
        problem : Problem
            A problem whose last step's model holds for every ``k >= N``.
        K : array_like, shape (nu, nx)
            The gain of ``u = K x`` (e.g. the LQR gain); ``A + B K`` must be Schur stable.
        slack : float, default 0.01
            Relative room, in (0, 0.5), for the tube margin in the invariance check.

        Returns
        -------
        Tail
            The unchecked tail with ``info["construction"] = "maximal-rpi"``.

        Raises
        ------
        InvalidInputError
            If ``slack`` is not in (0, 0.5).
        """
        from selftrig.invariant import admissible_set
        from selftrig.invariant import maximal_rpi as _maximal

        N = problem.N
        A, B = np.asarray(problem.A[N - 1]), np.asarray(problem.B[N - 1])
        Km = np.asarray(K, dtype=np.float64)
        U, W, X = problem.U[N - 1], problem.W[N - 1], problem.X[N - 1]
        if not 0.0 < slack < 0.5:
            raise InvalidInputError(f"`slack` must be in (0, 0.5); got {slack!r}")
        Y = admissible_set(X, U, Km)
        # scale about the centre of Y so that an off-centre Y still shrinks into itself
        c, _ = Y.chebyshev_ball()
        Ys = (Y - c).scale(1.0 - slack) + c
        T = _maximal(A + B @ Km, W.scale(1.0 + slack), Ys).set
        return cls(A=A, B=B, U=U, W=W, T=T, K=Km, X=X, info={"construction": "maximal-rpi"})

    @classmethod
    def converged(cls, tube: Any) -> Tail:
        """The tail of a tube whose backward sets converged (``X*_k is X*_{k+1}``).

        Parameters
        ----------
        tube : TargetTube
            A tube whose sets converged (the same object for two consecutive steps of a
            time-invariant stretch).

        Returns
        -------
        Tail
            ``policy="rci"``, T = the converged set, the model of the converged step.

        Raises
        ------
        NotInvariantError
            If no two consecutive sets of the tube are the same set (no convergence) on a
            stretch whose model is constant.
        """
        from selftrig.reachability import same_step_data

        p, sets = tube.problem, tube.sets
        for k in range(p.N - 1):
            if sets[k] is sets[k + 1] and same_step_data(p, k, k + 1):
                return cls(A=np.asarray(p.A[k], dtype=np.float64),
                           B=np.asarray(p.B[k], dtype=np.float64), U=p.U[k], W=p.W[k],
                           T=sets[k], X=p.X[k], policy="rci", info={"converged_step": k})
        raise NotInvariantError(
            "`tail` = 'converged': the tube's backward sets did not converge (no k with "
            "X*_k = X*_{k+1} on a time-invariant stretch); use a longer horizon or "
            "tail='terminal-rpi'", kind="state", row=-1, excess=float("inf"))


def _vertices(P: Polytope, name: str) -> NDArray[np.float64]:
    V = np.asarray(P.vertices(), dtype=np.float64)
    if V.shape[0] == 0:
        raise InvalidInputError(f"`tail.{name}` must be a non-empty compact polytope")
    return V


def _inside(V: NDArray[np.float64], P: Polytope) -> tuple[float, int]:
    """Largest excess ``max_i (h_V(F_i) - f_i)`` of the hull of V over the rows of P."""
    if P.n_constraints == 0:
        return -np.inf, -1
    ex = support_of_vertices(V, P.A) - P.b
    i = int(np.argmax(ex))
    return float(ex[i]), i


def _feedback_check(tail: Tail, T: Polytope, margin: float) -> tuple[float, str, int]:
    """Smallest slack of ``u = K x`` over T on the tightened hold-1 rows (``>= 0``: RPI).

    Returns ``(worst, kind, row)``: ``worst = min`` over rows of
    ``b_tight - max_{x in T} row(x, Kx)``, scaled per row by ``1 + |b_raw|``.
    """
    assert tail.K is not None
    V = _vertices(T, "T")
    F, f = T.A, T.b
    hW = np.asarray(tail.W.support(F), dtype=np.float64)
    braw = f - hW
    lhs = support_of_vertices(V, F @ (tail.A + tail.B @ tail.K))
    s_state = (braw - margin * (1.0 + np.abs(braw)) - lhs) / (1.0 + np.abs(braw))
    E, e = tail.U.A, tail.U.b
    s_in = ((e - margin * (1.0 + np.abs(e)) - support_of_vertices(V, E @ tail.K))
            / (1.0 + np.abs(e)))
    i, j = int(np.argmin(s_state)), int(np.argmin(s_in)) if s_in.size else -1
    if j >= 0 and s_in[j] < s_state[i]:
        return float(s_in[j]), "input", j
    return float(s_state[i]), "state", i


def _check_shapes(tail: Tail, nx: int, nu: int) -> Tail:
    A = as_matrix(tail.A, "tail.A", rows=nx, cols=nx)
    B = as_matrix(tail.B, "tail.B", rows=nx, cols=nu)
    for name, P, d in (("U", tail.U, nu), ("W", tail.W, nx), ("T", tail.T, nx)):
        if not isinstance(P, Polytope) or P.dim != d:
            raise DimensionMismatchError(f"`tail.{name}` must be a Polytope of dimension {d}")
    if tail.X is not None and (not isinstance(tail.X, Polytope) or tail.X.dim != nx):
        raise DimensionMismatchError(f"`tail.X` must be a Polytope of dimension {nx}")
    K = None
    if tail.K is not None:
        K = as_matrix(tail.K, "tail.K", rows=nu, cols=nx)
    elif tail.policy == "feedback":
        raise InvalidInputError("`tail.K` is required for policy 'feedback' (u = K x keeps "
                                "T invariant); give the gain or use tail='converged'")
    return replace(tail, A=A, B=B, K=K)


def resolve_tail(tail: Tail, X_N: Polytope, *, nx: int, nu: int, margin: float) -> Tail:
    """Check a tail against the tube's last set and the margin; return the tail to use.

    Parameters
    ----------
    tail : Tail
        The declared tail (e.g. from :meth:`Tail.terminal_rpi`).
    X_N : Polytope
        ``X*_N`` of the tube (must lie in T).
    nx, nu : int
        State and input dimensions the tail's matrices and sets must have.
    margin : float
        The tube margin ε the controller tightens its rows by.

    Returns
    -------
    Tail
        ``tail`` with T minimal (and inflated by ``θ`` when it was RPI only without the
        margin's slack); ``info["slack"]`` the smallest weighted slack of the check.

    Raises
    ------
    NotInvariantError
        With a message naming the failing row: T is not RPI under ``u = K x`` (beyond
        round-off), ``K T ⊄ U``, ``X*_N ⊄ T`` or ``T ⊄ X``.

    Notes
    -----
    Cost: one vertex enumeration of T and ``O(rows)`` vertex supports per candidate θ (at
    most 8). Direction: every check is on the tightened rows (toward safety); the
    inflation only enlarges T when the enlarged set itself passes the check.
    """
    tail = _check_shapes(tail, nx, nu)
    T = tail.T.minimal()
    if T.is_empty() or not T.is_bounded():
        raise InvalidInputError("`tail.T` must be a non-empty compact polytope")
    theta, info = 1.0, dict(tail.info)
    if tail.policy == "feedback":
        worst, kind, row = _feedback_check(replace(tail, T=T), T, margin)
        if worst < 0.0:
            raw, _, _ = _feedback_check(replace(tail, T=T), T, 0.0)
            if raw < -RPI_ROUNDOFF:
                what = ("K T is not inside U" if kind == "input" else
                        "(A + B K) T ⊕ W is not inside T")
                raise NotInvariantError(
                    f"`tail.T` is not robustly invariant under u = K x: {what} (row {row} "
                    f"fails by {-raw:.3g} (1 + |b|) without the margin, {-worst:.3g} with "
                    f"the tube margin {margin:.3g})", kind=kind, row=row, excess=-raw)
            found = None
            delta = 1e-8
            while delta <= MAX_INFLATION:
                Tt = T.scale(1.0 + delta)
                w2, _, _ = _feedback_check(replace(tail, T=Tt), Tt, margin)
                if w2 >= 0.0:
                    found = (1.0 + delta, Tt, w2)
                    break
                delta *= 4.0
            if found is None:
                raise NotInvariantError(
                    f"`tail.T` is RPI under u = K x but not with the slack of the tube margin "
                    f"{margin:.3g} (row {row} of the {kind} rows fails by {-worst:.3g} (1 + |b|))"
                    f", and no inflation 1 + δ, δ <= {MAX_INFLATION:g}, gives that slack",
                    kind=kind, row=row, excess=-worst)
            theta, T, worst = found
            _LOG.info("tail set inflated by θ = 1 + %.3g (RPI without the margin's slack)",
                      theta - 1.0)
        info["slack"] = worst
    ex, i = _inside(_vertices(X_N, "X_N"), T)
    # vertex round-off (~1e-15): a state of X*_N outside T by that much still gets the
    # hold-1 input u = K x with slack >= -1e-12 (1 + |b|), far inside the allowance ε/2
    if ex > ENTRY_ROUNDOFF * (1.0 + float(np.abs(T.b).max(initial=0.0))):
        raise NotInvariantError(
            f"`tail.T` does not contain X*_N (row {i} of T is exceeded by {ex:.3g}): the tube "
            "delivers x_N in X*_N, so the tail could not start", kind="entry", row=i,
            excess=ex)
    if tail.X is not None:
        ex, i = _inside(_vertices(T, "T"), tail.X)
        if ex > 0.0:
            raise NotInvariantError(
                f"`tail.T` is not inside the state constraint `tail.X` (row {i} exceeded by "
                f"{ex:.3g})", kind="constraint", row=i, excess=ex)
    info["theta"] = theta
    return replace(tail, T=T, theta=theta, info=info)
