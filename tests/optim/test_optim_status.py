"""Status mapping of the highspy adapter and stdout silence."""

from __future__ import annotations

import subprocess
import sys

import highspy
import numpy as np

from selftrig.optim import Status, _highs

_MS = highspy.HighsModelStatus


def test_every_highs_model_status_is_mapped():
    """Each HighsModelStatus has an explicit entry (no silent default)."""
    assert set(_MS.__members__.values()) == set(_highs.STATUS)


def test_mapping_table():
    """Limits are LIMIT, errors are NUMERICAL_ERROR, the rest as named."""
    expect = {
        _MS.kOptimal: Status.OPTIMAL,
        _MS.kInfeasible: Status.INFEASIBLE,
        _MS.kUnbounded: Status.UNBOUNDED,
        _MS.kTimeLimit: Status.LIMIT,
        _MS.kIterationLimit: Status.LIMIT,
        _MS.kSolutionLimit: Status.LIMIT,
        _MS.kInterrupt: Status.LIMIT,
        _MS.kSolveError: Status.NUMERICAL_ERROR,
        _MS.kUnknown: Status.NUMERICAL_ERROR,
        _MS.kModelError: Status.NUMERICAL_ERROR,
        _MS.kNotset: Status.NUMERICAL_ERROR,
    }
    for ms, status in expect.items():
        assert _highs.map_status(ms) is status, ms


def test_iteration_limit_is_read_from_model_status():
    """A simplex iteration limit of 0 on a non-trivial LP ends as LIMIT via the model status."""
    s = _highs.Session()
    s.set("simplex_iteration_limit", 0)
    A = np.array([[1.0, 2.0], [3.0, 1.0]])
    ok = _highs.pass_model(s, np.array([-1.0, -1.0]), A, np.full(2, -np.inf),
                           np.array([4.0, 6.0]), np.zeros(2), np.full(2, np.inf))
    assert ok
    s.run()
    ms = s.highs.getModelStatus()
    assert ms == _MS.kIterationLimit
    assert _highs.map_status(ms) is Status.LIMIT


def test_no_banner_on_stdout():
    """The first solve in a fresh process prints nothing on stdout (the CLI emits JSON there)."""
    code = (
        "import numpy as np\n"
        "from selftrig.optim import solve_lp, solve_milp, solve_qp, LPModel\n"
        "solve_lp([1.0], [[1.0], [-1.0]], [1.0, 1.0])\n"
        "solve_milp([1.0], [[1.0], [-1.0]], [1.0, 1.0], integrality=[1])\n"
        "solve_qp(np.eye(1), [1.0])\n"
        "LPModel([[1.0], [-1.0]], [1.0, 1.0]).minimize([1.0])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout == ""
    assert "Running HiGHS" not in out.stderr


def test_solver_per_thread():
    """Threads get their own solver and agree on the answer."""
    import threading

    from selftrig.optim import solve_lp

    results: list[float] = []

    def work() -> None:
        for _ in range(20):
            results.append(solve_lp([1.0, 1.0], [[-1.0, 0], [0, -1.0]], [1.0, 2.0]).fun)

    threads = [threading.Thread(target=work) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 60
    assert np.allclose(results, -3.0)


def test_threads_option_refused_falls_back():
    """If this thread's HiGHS scheduler runs with other threads, the session still solves."""
    import threading

    out: list[Status] = []

    def work() -> None:
        other = highspy.Highs()
        other.setOptionValue("output_flag", False)
        other.setOptionValue("threads", 2)
        other.addVar(0.0, 1.0)
        other.run()  # starts this thread's scheduler with 2 threads
        from selftrig.optim import solve_lp

        out.append(solve_lp([1.0], [[-1.0]], [1.0]).status)

    t = threading.Thread(target=work)
    t.start()
    t.join()
    assert out == [Status.OPTIMAL]
