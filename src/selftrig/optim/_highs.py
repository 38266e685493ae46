"""Adapter to HiGHS through highspy (direct models, low per-call overhead).

Where the time goes (2-variable LP, measured with ``benchmarks/bench_optim.py``): building a
``HighsLp`` attribute by attribute, ``clearModel`` and re-setting options cost about as much as
the solve itself, and the Python subclass ``highspy.Highs`` adds callback machinery. This
adapter therefore

* uses the C++ binding ``highspy._core._Highs`` (no Python callback layer; it also logs
  nothing before ``output_flag`` is switched off, so no "Running HiGHS ..." banner reaches
  stdout),
* passes the model through the array overload of ``passModel`` (one call, row-wise nonzeros
  taken straight from the dense C-ordered matrix),
* records the options of a session and re-applies all of them before every run
  (:class:`Session`; HiGHS's MIP solver does not restore the tolerances it changes), and
* runs LPs single-threaded without presolve: for the small dense LPs of this library
  presolve and the worker-thread hand-off cost more than the simplex iterations.

What remains is HiGHS's own fixed cost per ``run()`` (in HiGHS 1.16 ``run()`` re-reads the CPU
topology from sysfs on every call), so a tiny LP costs a few tens of microseconds.

The adapter reads the *model* status, never only the call status, and maps every
``HighsModelStatus`` explicitly (:data:`STATUS`).
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
from collections.abc import Iterator
from typing import Any

import highspy
import numpy as np
from numpy.typing import NDArray

from selftrig.optim.result import OptResult, Status

__all__ = ["STATUS", "Session", "map_status", "session", "solve"]

_MS = highspy.HighsModelStatus
_HS = highspy.HighsStatus
_ROWWISE = int(highspy.MatrixFormat.kRowwise)
_COLWISE = int(highspy.MatrixFormat.kColwise)
_TRIANGULAR = int(highspy.HessianFormat.kTriangular)
_MINIMIZE = int(highspy.ObjSense.kMinimize)

#: Every HiGHS model status and what it means here. ``kUnboundedOrInfeasible`` is
#: provisional: :func:`solve` and ``LPModel`` decide it by a zero-objective feasibility solve.
STATUS: dict[Any, Status] = {
    _MS.kNotset: Status.NUMERICAL_ERROR,
    _MS.kLoadError: Status.NUMERICAL_ERROR,
    _MS.kModelError: Status.NUMERICAL_ERROR,
    _MS.kPresolveError: Status.NUMERICAL_ERROR,
    _MS.kSolveError: Status.NUMERICAL_ERROR,
    _MS.kPostsolveError: Status.NUMERICAL_ERROR,
    _MS.kModelEmpty: Status.NUMERICAL_ERROR,  # inputs are validated non-empty: HiGHS lost it
    _MS.kOptimal: Status.OPTIMAL,
    _MS.kInfeasible: Status.INFEASIBLE,
    _MS.kUnboundedOrInfeasible: Status.INFEASIBLE,
    _MS.kUnbounded: Status.UNBOUNDED,
    _MS.kObjectiveBound: Status.LIMIT,
    _MS.kObjectiveTarget: Status.LIMIT,
    _MS.kTimeLimit: Status.LIMIT,
    _MS.kIterationLimit: Status.LIMIT,
    _MS.kUnknown: Status.NUMERICAL_ERROR,
    _MS.kSolutionLimit: Status.LIMIT,
    _MS.kInterrupt: Status.LIMIT,
    _MS.kMemoryLimit: Status.LIMIT,
    _MS.kHighsInterrupt: Status.LIMIT,  # type: ignore[attr-defined]  # missing from the stubs
}

#: MILP optimality gap. HiGHS's default relative gap (1e-4) would let "optimal" mean
#: "within 0.01 % of optimal"; the controller compares MILP values with LP values, so the
#: gap is tightened for both backends (see ``_scipy.MIP_REL_GAP``).
MIP_REL_GAP = 1e-6

#: HiGHS's primal/dual feasibility tolerance of LPs and QPs: the value the callers' margins are
#: designed around (``control.solvers._TIGHTEN``, guide "Tolerances").
PRIMAL_FEASIBILITY_TOLERANCE = 1e-7

# Options every session starts from; per-call options are changed through Session.set.
# Every option any solve relies on is listed here, because ``Session.run`` re-applies all of
# them before every run: HiGHS 1.16 does not restore the options its MIP solver changes (it
# leaves ``primal_feasibility_tolerance`` at the MIP's 1e-6 after a branch and bound), so a
# cache of "the values set" would let one MILP loosen every later LP of the thread 10x.
_BASE_OPTIONS: dict[str, Any] = {
    "output_flag": False,  # first: nothing may log (and print the banner) before it
    "threads": 1,
    "presolve": "off",
    "time_limit": float("inf"),
    "mip_rel_gap": MIP_REL_GAP,
    "primal_feasibility_tolerance": PRIMAL_FEASIBILITY_TOLERANCE,
    "dual_feasibility_tolerance": PRIMAL_FEASIBILITY_TOLERANCE,
    "primal_residual_tolerance": PRIMAL_FEASIBILITY_TOLERANCE,
    "dual_residual_tolerance": PRIMAL_FEASIBILITY_TOLERANCE,
    "optimality_tolerance": PRIMAL_FEASIBILITY_TOLERANCE,
    "mip_feasibility_tolerance": 1e-6,
}


def map_status(model_status: Any) -> Status:
    """Translate a ``HighsModelStatus``; an unknown value is a numerical error."""
    return STATUS.get(model_status, Status.NUMERICAL_ERROR)


@contextlib.contextmanager
def _stdout_silenced() -> Iterator[None]:
    # Only for the fallback constructor (highspy.Highs logs its banner while constructing).
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        yield
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), fd)
        yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)


def _new_highs() -> Any:
    core = getattr(highspy, "_Highs", None)
    if core is not None:
        h = core()
        h.setOptionValue("output_flag", False)
        return h
    with _stdout_silenced():  # pragma: no cover - older highspy without _Highs
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
    return h  # pragma: no cover


class Session:
    """One HiGHS instance plus the option values currently set on it.

    Not thread-safe: use one per thread (:func:`session`) or one per ``LPModel``.
    """

    __slots__ = ("highs", "options")

    def __init__(self) -> None:
        self.highs = _new_highs()
        self.options: dict[str, Any] = {}
        for name, value in _BASE_OPTIONS.items():
            self.set(name, value)

    def set(self, name: str, value: Any) -> None:
        """Record (and set) the value of a HiGHS option for the following runs."""
        if self.options.get(name) != value:
            self.highs.setOptionValue(name, value)
            self.options[name] = value

    def apply(self) -> None:
        """Set every recorded option on the HiGHS instance, whatever HiGHS holds now.

        Called by :meth:`run` before every solve (about 0.5 us per option): a solve never
        inherits a value that an earlier solve of the same instance left behind.
        """
        setopt = self.highs.setOptionValue
        for name, value in self.options.items():
            if name != "output_flag":  # set once, first; re-setting it would log nothing new
                setopt(name, value)

    def run(self) -> None:
        """Run HiGHS with every recorded option re-applied; fall back to the thread's
        scheduler if ``threads=1`` is refused."""
        h = self.highs
        self.apply()
        status = h.run()
        if status == _HS.kError and h.getModelStatus() == _MS.kNotset and (
            self.options.get("threads") != 0
        ):
            # HiGHS's scheduler is per OS thread; if other code on this thread already
            # started it with another thread count, HiGHS refuses threads=1. Accept the
            # existing scheduler (threads=0) from now on.
            self.set("threads", 0)
            h.run()


_local = threading.local()


def session() -> Session:
    """Return this thread's shared session (constructed on first use)."""
    s: Session | None = getattr(_local, "session", None)
    if s is None:
        s = Session()
        _local.session = s
    return s


def _rowwise(A: NDArray[np.float64]) -> tuple[NDArray[np.int32], NDArray[np.int32],
                                             NDArray[np.float64]]:
    rows, cols = np.nonzero(A)
    start = np.zeros(A.shape[0] + 1, dtype=np.int32)
    np.cumsum(np.bincount(rows, minlength=A.shape[0]), out=start[1:])
    return start, cols.astype(np.int32), A[rows, cols]


def _lower_triangle_colwise(H: NDArray[np.float64]) -> tuple[NDArray[np.int32],
                                                             NDArray[np.int32],
                                                             NDArray[np.float64]]:
    # HiGHS's triangular Hessian format is the lower triangle stored column-wise; the
    # upper triangle of a C-ordered matrix read row-wise is exactly that (H symmetric).
    U = np.triu(H)
    return _rowwise(U)


def pass_model(  # noqa: PLR0917 - positional order mirrors scipy.optimize (public contract)
    s: Session,
    c: NDArray[np.float64],
    A: NDArray[np.float64],
    row_lower: NDArray[np.float64],
    row_upper: NDArray[np.float64],
    col_lower: NDArray[np.float64],
    col_upper: NDArray[np.float64],
    integrality: NDArray[np.bool_] | None = None,
    hessian: NDArray[np.float64] | None = None,
) -> bool:
    """Load a model into ``s`` in one ``passModel`` call; return whether HiGHS accepted it."""
    n = c.size
    m = A.shape[0]
    if m:
        fmt = _ROWWISE
        start, index, value = _rowwise(A)
    else:
        fmt = _COLWISE
        start, index, value = np.zeros(n + 1, np.int32), np.zeros(0, np.int32), np.zeros(0)
    # HiGHS reads n integrality entries even for an LP: never pass an empty array.
    integ = (np.zeros(n, np.int32) if integrality is None
             else integrality.astype(np.int32))
    if hessian is None:
        status = s.highs.passModel(n, m, int(value.size), fmt, _MINIMIZE, 0.0, c, col_lower,
                                   col_upper, row_lower, row_upper, start, index, value, integ)
    else:
        hs, hi, hv = _lower_triangle_colwise(hessian)
        status = s.highs.passModel(n, m, int(value.size), int(hv.size), fmt, _TRIANGULAR,
                                   _MINIMIZE, 0.0, c, col_lower, col_upper, row_lower,
                                   row_upper, start, index, value, hs, hi, hv, integ)
    return bool(status != _HS.kError)


def solve(  # noqa: PLR0917 - positional order mirrors scipy.optimize (public contract)
    c: NDArray[np.float64],
    A: NDArray[np.float64],
    row_lower: NDArray[np.float64],
    row_upper: NDArray[np.float64],
    col_lower: NDArray[np.float64],
    col_upper: NDArray[np.float64],
    *,
    integrality: NDArray[np.bool_] | None = None,
    hessian: NDArray[np.float64] | None = None,
    time_limit: float | None = None,
) -> OptResult:
    """Solve ``min c'x (+ x'Hx/2)  s.t.  row_lower <= A x <= row_upper, bounds``.

    Inputs are validated by the caller (finite data, consistent shapes, ``inf`` bounds).
    """
    s = session()
    is_mip = integrality is not None and bool(integrality.any())
    s.set("time_limit", float("inf") if time_limit is None else float(time_limit))
    # Presolve matters for branch and bound; for LPs and QPs it is pure overhead here.
    s.set("presolve", "on" if is_mip else "off")
    if not pass_model(s, c, A, row_lower, row_upper, col_lower, col_upper,
                      integrality if is_mip else None, hessian):
        return OptResult(Status.NUMERICAL_ERROR, None, float("nan"), "highspy",
                         "HiGHS rejected the model (a coefficient above its "
                         "large_matrix_value / infinite_bound limits?)")
    h = s.highs
    s.run()
    ms = h.getModelStatus()
    status = map_status(ms)
    message = h.modelStatusToString(ms)
    if ms == _MS.kUnboundedOrInfeasible:
        status = feasibility_status(s, A, row_lower, row_upper, col_lower, col_upper,
                                    integrality if is_mip else None)
        message += f"; feasibility re-solve says {status.value}"
    if status is Status.OPTIMAL:
        x = np.array(h.getSolution().col_value, dtype=np.float64)
        return OptResult(Status.OPTIMAL, x, float(h.getObjectiveValue()), "highspy", message)
    return OptResult(status, None, float("nan"), "highspy", message)


def feasibility_status(  # noqa: PLR0917 - positional order mirrors scipy.optimize (public contract)
    s: Session,
    A: NDArray[np.float64],
    row_lower: NDArray[np.float64],
    row_upper: NDArray[np.float64],
    col_lower: NDArray[np.float64],
    col_upper: NDArray[np.float64],
    integrality: NDArray[np.bool_] | None,
) -> Status:
    """Decide HiGHS's "unbounded or infeasible" by a zero-objective solve (replaces the model).

    With a zero objective the problem cannot be unbounded, so a feasible point means the
    original problem was unbounded; "unbounded or infeasible" again can only mean infeasible.
    """
    if not pass_model(s, np.zeros(A.shape[1]), A, row_lower, row_upper, col_lower, col_upper,
                      integrality):
        return Status.NUMERICAL_ERROR
    s.run()
    ms = s.highs.getModelStatus()
    if ms == _MS.kOptimal:
        return Status.UNBOUNDED
    if ms in (_MS.kInfeasible, _MS.kUnboundedOrInfeasible):
        return Status.INFEASIBLE
    return map_status(ms)
