"""Parametric convex QP adapter for the RSTMPC baseline.

The baseline solves, at every sampling instant, M_max QPs whose Hessian and constraint
matrix are fixed offline and whose linear term and right-hand side depend on the measured
state. :class:`ParametricQP` holds one such QP and one solver workspace, so the online
work is a data update plus a solve.

Backends (chosen by ``benchmarks/bench_qp.py``, see the numbers there):

* ``"daqp"`` (default): DAQP, a dual active-set solver for small dense strictly convex
  QPs (MIT licence). A ``daqp.Model`` workspace is set up once; each solve updates
  ``f`` and the upper bounds and warm-starts from the last active set. About 5-9 us per
  solve on the Example 1 QPs (N = 10, 7-10 variables, about 80 rows).
* ``"highspy"``: HiGHS's QP solver through a dedicated ``Highs`` instance whose costs
  and row bounds are changed per solve. About 1.0-1.3 ms per solve on the same QPs
  (about 100x slower); the fallback when ``daqp`` is not installed.

Each backend translates its status exactly once into :class:`selftrig.optim.Status`;
callers decide what ``INFEASIBLE`` means. Nothing here turns a failed solve into a value.
"""

from __future__ import annotations

import logging
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_matrix, as_vector
from selftrig.errors import DimensionMismatchError, InvalidInputError
from selftrig.optim import OptResult, Status

__all__ = ["ParametricQP", "QPBackend", "available_backends", "default_backend"]

logger = logging.getLogger(__name__)

QPBackend = Literal["daqp", "highspy"]

# DAQP exit flags (include/constants.h of DAQP). 2 = "soft optimal" cannot occur: no
# constraint is declared soft here, but it is still read as "not a hard optimum".
_DAQP_STATUS = {
    1: Status.OPTIMAL,
    -1: Status.INFEASIBLE,
    -3: Status.UNBOUNDED,
    -4: Status.LIMIT,
    -7: Status.LIMIT,  # time limit (newer DAQP versions)
}
_DAQP_INF = 1e30  # DAQP's own "infinite bound"


def _has_daqp() -> bool:
    try:
        import daqp  # noqa: F401
    except ImportError:
        return False
    return True


def available_backends() -> tuple[str, ...]:
    """Return the QP backends importable in this environment, preferred first."""
    return ("daqp", "highspy") if _has_daqp() else ("highspy",)


def default_backend() -> QPBackend:
    """Return ``"daqp"`` when it is installed, else ``"highspy"``."""
    return "daqp" if _has_daqp() else "highspy"


class ParametricQP:
    """A strictly convex QP ``min 1/2 z'Hz + f'z  s.t.  G z <= h`` with H, G fixed.

    Parameters
    ----------
    H : array_like, shape (n, n)
        Symmetric positive-definite Hessian (symmetrised on entry).
    G : array_like, shape (m, n)
        Constraint matrix. ``m`` may be 0.
    backend : {"daqp", "highspy"}, optional
        Solver; default :func:`default_backend`.
    primal_tol : float, optional
        Primal feasibility tolerance passed to the backend. The caller must keep its own
        constraint back-off above it (the RSTMPC baseline does).

    Notes
    -----
    Cost: one active-set solve per :meth:`solve`; the solver workspace is set up once,
    lazily (the object stays picklable: ``__getstate__`` drops the solver handle, which
    is rebuilt on the next solve). Positive definiteness is checked once with a
    Cholesky factorisation: both backends would otherwise report a non-convex or
    ill-posed problem only at solve time.
    """

    def __init__(self, H: ArrayLike, G: ArrayLike, *, backend: QPBackend | None = None,
                 primal_tol: float = 1e-9) -> None:
        Hm = as_matrix(H, "H")
        n = Hm.shape[0]
        if Hm.shape != (n, n):
            raise DimensionMismatchError(f"`H` must be square; got shape {Hm.shape}")
        self.H: NDArray[np.float64] = 0.5 * (Hm + Hm.T)
        try:
            np.linalg.cholesky(self.H)
        except np.linalg.LinAlgError:
            raise InvalidInputError("`H` must be positive definite") from None
        Garr = np.asarray(G, dtype=np.float64)
        if Garr.size == 0:
            Garr = np.zeros((0, n))
        self.G: NDArray[np.float64] = as_matrix(Garr, "G", cols=n) if Garr.shape[0] else Garr
        chosen = default_backend() if backend is None else backend
        if chosen not in ("daqp", "highspy"):
            raise InvalidInputError(
                f"`backend` must be one of ('daqp', 'highspy'); got {backend!r}"
            )
        if chosen == "daqp" and not _has_daqp():
            raise InvalidInputError("`backend`='daqp' requested but daqp is not installed")
        if not (np.isfinite(primal_tol) and primal_tol > 0):
            raise InvalidInputError(f"`primal_tol` must be finite and > 0; got {primal_tol!r}")
        self.backend: QPBackend = chosen
        self.primal_tol = float(primal_tol)
        self._work: Any = None

    @property
    def n(self) -> int:
        """Number of decision variables."""
        return int(self.H.shape[0])

    @property
    def m(self) -> int:
        """Number of inequality constraints."""
        return int(self.G.shape[0])

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_work"] = None  # solver handles are not picklable; rebuilt on demand
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    def solve(self, f: ArrayLike, h: ArrayLike) -> OptResult:
        """Solve with linear term ``f`` (n,) and right-hand side ``h`` (m,).

        Parameters
        ----------
        f : array_like, shape (n,)
            The linear term of the objective ``1/2 z'Hz + f'z`` (the x-dependent part).
        h : array_like, shape (m,)
            The right-hand side of ``G z <= h``; ``+inf`` entries are allowed, NaN not.

        Returns
        -------
        OptResult
            ``fun`` is ``1/2 z'Hz + f'z`` (without any constant). ``x`` is set only when
            the status is ``OPTIMAL``.
        """
        fv = as_vector(f, "f", size=self.n)
        hv = np.asarray(h, dtype=np.float64).reshape(-1)
        if hv.size != self.m:
            raise DimensionMismatchError(f"`h` must have length {self.m}; got {hv.size}")
        if np.any(np.isnan(hv)):
            raise InvalidInputError("`h` contains NaN")
        return self.solve_unchecked(fv, hv)

    def solve_unchecked(self, f: NDArray[np.float64], h: NDArray[np.float64]) -> OptResult:
        """Solve like :meth:`solve`, skipping the input validation (hot path).

        ``f`` and ``h`` must be float64 vectors of lengths n and m, without NaN; the RSTMPC
        baseline builds them from validated offline matrices and a validated state.

        Parameters
        ----------
        f : ndarray, shape (n,)
            The linear term (float64, finite).
        h : ndarray, shape (m,)
            The right-hand side (float64, no NaN).

        Returns
        -------
        OptResult
            As :meth:`solve`.
        """
        fv, hv = f, h
        if self.m == 0:
            z = np.asarray(-np.linalg.solve(self.H, fv), dtype=np.float64)
            return OptResult(Status.OPTIMAL, z, float(0.5 * z @ self.H @ z + fv @ z),
                             "closed-form", "unconstrained")
        if self.backend == "daqp":
            return self._solve_daqp(fv, hv)
        return self._solve_highs(fv, hv)

    # -- DAQP -------------------------------------------------------------------------
    def _solve_daqp(self, f: NDArray[np.float64], h: NDArray[np.float64]) -> OptResult:
        import daqp

        hu = np.minimum(h, _DAQP_INF)
        if self._work is None:
            work = daqp.Model()
            # The lower bounds never change: -1e30 is DAQP's "no bound".
            work.setup(self.H, f, self.G, hu, np.full(self.m, -_DAQP_INF))
            work.settings = {"primal_tol": self.primal_tol}
            self._work = work
        else:
            # Only f and the upper bounds change; the factorisation of H is reused and the
            # last active set is the warm start (the fastest option measured by
            # benchmarks/bench_qp.py, ahead of a one-shot daqp.solve).
            self._work.update(f=f, bupper=hu)
        x, fval, flag, _info = self._work.solve()
        status = _DAQP_STATUS.get(int(flag), Status.NUMERICAL_ERROR)
        msg = f"daqp exitflag {int(flag)}"
        if status is Status.OPTIMAL:
            z = np.array(x, dtype=np.float64)
            return OptResult(status, z, float(fval), "daqp", msg)
        return OptResult(status, None, float("nan"), "daqp", msg)

    # -- HiGHS ------------------------------------------------------------------------
    def _highs_setup(self, f: NDArray[np.float64], h: NDArray[np.float64]) -> Any:
        import highspy

        inf = highspy.kHighsInf
        hs = highspy.Highs()
        hs.setOptionValue("output_flag", False)
        hs.setOptionValue("primal_feasibility_tolerance", self.primal_tol)
        lp = highspy.HighsLp()
        n, m = self.n, self.m
        lp.num_col_ = n
        lp.num_row_ = m
        lp.col_cost_ = f
        lp.col_lower_ = np.full(n, -inf)
        lp.col_upper_ = np.full(n, inf)
        lp.row_lower_ = np.full(m, -inf)
        lp.row_upper_ = np.where(np.isfinite(h), h, inf)
        Gc = np.asfortranarray(self.G)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_ = np.arange(0, (n + 1) * m, m, dtype=np.int32)
        lp.a_matrix_.index_ = np.tile(np.arange(m, dtype=np.int32), n)
        lp.a_matrix_.value_ = Gc.T.reshape(-1).copy()
        lp.a_matrix_.num_col_ = n
        lp.a_matrix_.num_row_ = m
        hs.passModel(lp)
        tri = np.tril(self.H)
        start = np.zeros(n + 1, dtype=np.int32)
        idx, val = [], []
        for j in range(n):
            rows = np.arange(j, n, dtype=np.int32)
            idx.append(rows)
            val.append(tri[j:, j])
            start[j + 1] = start[j] + rows.size
        hs.passHessian(n, int(start[-1]), int(highspy.HessianFormat.kTriangular), start,
                       np.concatenate(idx).astype(np.int32),
                       np.concatenate(val).astype(np.float64))
        return hs

    def _solve_highs(self, f: NDArray[np.float64], h: NDArray[np.float64]) -> OptResult:
        import highspy

        ms_enum = highspy.HighsModelStatus
        if self._work is None:
            self._work = self._highs_setup(f, h)
        else:
            hs = self._work
            inf = highspy.kHighsInf
            cols = np.arange(self.n, dtype=np.int32)
            rows = np.arange(self.m, dtype=np.int32)
            hs.changeColsCost(self.n, cols, f)
            hs.changeRowsBounds(self.m, rows, np.full(self.m, -inf),
                                np.where(np.isfinite(h), h, inf))
        hs = self._work
        hs.run()
        ms = hs.getModelStatus()
        msg = hs.modelStatusToString(ms)
        if ms == ms_enum.kOptimal:
            z = np.array(hs.getSolution().col_value, dtype=np.float64)
            return OptResult(Status.OPTIMAL, z, float(hs.getInfo().objective_function_value),
                             "highspy", msg)
        if ms in (ms_enum.kInfeasible, ms_enum.kUnboundedOrInfeasible):
            # H is positive definite (checked in __init__), so the QP cannot be unbounded:
            # "unbounded or infeasible" after presolve can only mean infeasible.
            status = Status.INFEASIBLE
        elif ms in (ms_enum.kTimeLimit, ms_enum.kIterationLimit):
            status = Status.LIMIT
        else:
            status = Status.NUMERICAL_ERROR
        return OptResult(status, None, float("nan"), "highspy", msg)
