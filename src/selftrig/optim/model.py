"""A reusable HiGHS LP over fixed constraints: many objectives, changing right-hand sides.

This is the hot path of the polytope layer: support functions ``h_P(d) = max d'x`` over
``P = {x : A x <= b}`` for many directions ``d`` (tightening, Pontryagin differences,
inclusion tests) and redundancy removal (one LP per facet). Loading the constraint matrix
once and changing only the cost vector (``changeColsCost``) or the row bounds
(``changeRowsBounds``) lets HiGHS start from the previous optimal basis: a new objective
needs a few primal simplex iterations, a new right-hand side a few dual ones.
"""

from __future__ import annotations

import highspy
import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_matrix, as_vector
from selftrig.errors import DimensionMismatchError, InvalidInputError
from selftrig.optim import _highs
from selftrig.optim.result import OptResult, Status
from selftrig.optim.solve import constraints

__all__ = ["LPModel"]

_MS = highspy.HighsModelStatus


class LPModel:
    """The LP ``min / max c'x  s.t.  A_ub x <= b_ub, A_eq x = b_eq, lb <= x <= ub`` for many c.

    Parameters
    ----------
    A_ub : array_like, shape (m, n)
        Inequality rows (finite). Use shape ``(0, n)`` for none.
    b_ub : array_like, shape (m,)
        Inequality right-hand side (finite).
    A_eq, b_eq : array_like, shapes (p, n) and (p,), optional
        Equality rows.
    bounds : (lower, upper), optional
        Variable bounds as in :func:`selftrig.optim.solve_lp`; free by default.

    Notes
    -----
    Cost: building costs one ``passModel`` (tens of microseconds); each objective then costs
    one warm-started simplex solve, typically 1.5-3x cheaper than :func:`solve_lp` on the same
    LP (``benchmarks/bench_optim.py``). Values carry HiGHS's tolerances (primal feasibility
    1e-7): a support value may be off by about ``1e-7 * |d|_1`` in either direction, so callers
    that need a one-sided guarantee must add their own margin (the ``sets`` layer does).

    An ``LPModel`` owns one HiGHS instance and is not thread-safe; build one per thread.
    """

    __slots__ = ("_crossed", "_feasible", "_index", "_m_eq", "_m_ub", "_n", "_session")

    def __init__(
        self,
        A_ub: ArrayLike,
        b_ub: ArrayLike,
        A_eq: ArrayLike | None = None,
        b_eq: ArrayLike | None = None,
        bounds: tuple[ArrayLike, ArrayLike] | None = None,
    ) -> None:
        Aub = np.asarray(A_ub, dtype=np.float64) if A_ub is not None else None
        if Aub is None or Aub.ndim != 2:
            shape = None if Aub is None else Aub.shape
            raise DimensionMismatchError(f"`A_ub` must be a 2-D array (m, n); got shape {shape}")
        n = Aub.shape[1]
        if n == 0:
            raise DimensionMismatchError("`A_ub` must have at least one column")
        A, rl, ru, lb, ub = constraints(n, Aub, b_ub, A_eq, b_eq, bounds)
        self._n = n
        self._m_ub = Aub.shape[0]
        self._m_eq = A.shape[0] - self._m_ub
        self._index = np.arange(n, dtype=np.int32)
        # None = unknown; True/False once a solve has decided feasibility (independent of c).
        self._feasible: bool | None = None
        self._crossed = bool((lb > ub).any())
        if self._crossed:
            self._feasible = False
        self._session = _highs.Session()
        if not _highs.pass_model(self._session, np.zeros(n), A, rl, ru, lb, ub):
            raise InvalidInputError(
                "HiGHS rejected the constraints of `A_ub`/`A_eq` (a coefficient above 1e15?)"
            )

    @property
    def n(self) -> int:
        """Number of variables."""
        return self._n

    @property
    def n_ub(self) -> int:
        """Number of inequality rows."""
        return self._m_ub

    @property
    def n_eq(self) -> int:
        """Number of equality rows."""
        return self._m_eq

    def set_rhs(self, b_ub: ArrayLike | None = None, b_eq: ArrayLike | None = None) -> None:
        """Replace the right-hand sides in place (the basis is kept as a warm start).

        Parameters
        ----------
        b_ub : array_like, shape (m,), optional
            New inequality right-hand side; unchanged if ``None``.
        b_eq : array_like, shape (p,), optional
            New equality right-hand side; unchanged if ``None``.
        """
        h = self._session.highs
        if b_ub is not None:
            bu = as_vector(b_ub, "b_ub", size=self._m_ub)
            if self._m_ub:
                h.changeRowsBounds(self._m_ub, np.arange(self._m_ub, dtype=np.int32),
                                   np.full(self._m_ub, -np.inf), bu)
        if b_eq is not None:
            be = as_vector(b_eq, "b_eq", size=self._m_eq)
            if self._m_eq:
                rows = np.arange(self._m_ub, self._m_ub + self._m_eq, dtype=np.int32)
                h.changeRowsBounds(self._m_eq, rows, be, be)
        if b_ub is not None or b_eq is not None:
            # Feasibility depends on the right-hand side; crossed variable bounds do not.
            self._feasible = False if self._crossed else None

    def _cost(self, c: ArrayLike, name: str) -> NDArray[np.float64]:
        return as_vector(c, name, size=self._n)

    def _run(self, c: NDArray[np.float64]) -> tuple[Status, str]:
        """Solve with cost ``c`` (already validated); return the status and HiGHS's text."""
        if self._feasible is False:
            return Status.INFEASIBLE, "infeasible (decided by an earlier solve)"
        s = self._session
        h = s.highs
        h.changeColsCost(self._n, self._index, c)
        s.run()
        ms = h.getModelStatus()
        status = _highs.map_status(ms)
        if ms == _MS.kUnboundedOrInfeasible:
            status = self._decide_unbounded_or_infeasible()
        if status is Status.INFEASIBLE:
            self._feasible = False
        elif status in (Status.OPTIMAL, Status.UNBOUNDED):
            self._feasible = True
        return status, h.modelStatusToString(ms)

    def _decide_unbounded_or_infeasible(self) -> Status:
        if self._feasible is True:
            return Status.UNBOUNDED
        h = self._session.highs
        saved = np.array(h.getLp().col_cost_, dtype=np.float64)
        h.changeColsCost(self._n, self._index, np.zeros(self._n))
        self._session.run()
        ms = h.getModelStatus()
        h.changeColsCost(self._n, self._index, saved)
        if ms == _MS.kOptimal:
            return Status.UNBOUNDED
        if ms in (_MS.kInfeasible, _MS.kUnboundedOrInfeasible):
            return Status.INFEASIBLE
        return _highs.map_status(ms)

    def minimize(self, c: ArrayLike) -> OptResult:
        """Return the solution of ``min c'x`` over the model's constraints.

        Parameters
        ----------
        c : array_like, shape (n,)
            The cost vector (finite).

        Returns
        -------
        OptResult
            ``x`` and ``fun = c'x`` when optimal; otherwise the status with ``x = None``.

        Raises
        ------
        InvalidInputError, DimensionMismatchError
            If ``c`` is not a finite vector of length :attr:`n`.
        """
        cv = self._cost(c, "c")
        status, message = self._run(cv)
        if status is Status.OPTIMAL:
            h = self._session.highs
            x = np.array(h.getSolution().col_value, dtype=np.float64)
            return OptResult(status, x, float(h.getObjectiveValue()), "highspy", message)
        return OptResult(status, None, float("nan"), "highspy", message)

    def maximize(self, c: ArrayLike) -> OptResult:
        """Return the solution of ``max c'x``; ``fun`` is the maximum (not its negative).

        Parameters
        ----------
        c : array_like, shape (n,)
            The objective vector (finite).

        Returns
        -------
        OptResult
            ``x`` and ``fun = max c'x`` when optimal; otherwise the status with ``x = None``.

        Raises
        ------
        InvalidInputError, DimensionMismatchError
            If ``c`` is not a finite vector of length :attr:`n`.
        """
        cv = self._cost(c, "c")
        status, message = self._run(-cv)
        if status is Status.OPTIMAL:
            h = self._session.highs
            x = np.array(h.getSolution().col_value, dtype=np.float64)
            return OptResult(status, x, -float(h.getObjectiveValue()), "highspy", message)
        return OptResult(status, None, float("nan"), "highspy", message)

    def minimize_many(
        self, C: ArrayLike
    ) -> tuple[NDArray[np.float64], tuple[Status, ...]]:
        """Return ``(values, statuses)`` of ``min c_i'x`` for every row ``c_i`` of ``C``.

        ``values[i]`` is the optimum when ``statuses[i]`` is ``OPTIMAL``, ``-inf`` when
        ``UNBOUNDED``, ``+inf`` when ``INFEASIBLE`` (the infimum over an empty set) and
        ``nan`` on ``LIMIT`` or ``NUMERICAL_ERROR``. Each solve starts from the previous basis.

        Parameters
        ----------
        C : array_like, shape (m, n)
            One cost vector per row.

        Returns
        -------
        values : ndarray, shape (m,)
            The optimal values (with the conventions above).
        statuses : tuple of Status
            One status per row; after the first ``INFEASIBLE`` every later row is
            ``INFEASIBLE`` too (the constraints are shared, so no further solve is run).
        """
        return self._many(C, sign=1.0)

    def maximize_many(
        self, C: ArrayLike
    ) -> tuple[NDArray[np.float64], tuple[Status, ...]]:
        """Return ``(values, statuses)`` of ``max c_i'x``: support values ``h_P(c_i)``.

        ``+inf`` for ``UNBOUNDED``, ``-inf`` for ``INFEASIBLE``, ``nan`` otherwise when not
        optimal.

        Parameters
        ----------
        C : array_like, shape (m, n)
            One direction per row.

        Returns
        -------
        values : ndarray, shape (m,)
            The maxima ``max c_i'x`` (with the conventions above).
        statuses : tuple of Status
            One status per row (all ``INFEASIBLE`` from the first infeasible row on).
        """
        return self._many(C, sign=-1.0)

    def solve_many(self, C: ArrayLike, *, maximize: bool = False) -> list[OptResult]:
        """Return one :class:`OptResult` (with ``x``) per row of ``C``; ``fun`` in C's sense.

        Parameters
        ----------
        C : array_like, shape (m, n)
            One cost vector per row.
        maximize : bool, default False
            Maximise ``c_i'x`` instead of minimising it (``fun`` is then the maximum).

        Returns
        -------
        list of OptResult
            One result per row of ``C``, in order.
        """
        Cm = self._costs(C)
        return [self.maximize(c) if maximize else self.minimize(c) for c in Cm]

    def _costs(self, C: ArrayLike) -> NDArray[np.float64]:
        return as_matrix(C, "C", cols=self._n)

    def _many(self, C: ArrayLike,
              sign: float) -> tuple[NDArray[np.float64], tuple[Status, ...]]:
        Cm = self._costs(C)
        k = Cm.shape[0]
        values = np.full(k, np.nan)
        statuses: list[Status] = []
        h = self._session.highs
        # sign = +1: minimise c'x; sign = -1: maximise c'x = -min (-c)'x.
        unbounded_value = -np.inf * sign
        for i in range(k):
            status, _ = self._run(sign * Cm[i])
            if status is Status.OPTIMAL:
                values[i] = sign * h.getObjectiveValue()
            elif status is Status.UNBOUNDED:
                values[i] = unbounded_value
            elif status is Status.INFEASIBLE:
                values[i:] = -unbounded_value
                statuses.extend([Status.INFEASIBLE] * (k - i))
                break
            statuses.append(status)
        return values, tuple(statuses)

    def __repr__(self) -> str:
        return f"LPModel(n={self._n}, n_ub={self._m_ub}, n_eq={self._m_eq})"
