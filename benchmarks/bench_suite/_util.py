"""Helpers shared by the sections: timing, memory, child processes, seeded problems."""

from __future__ import annotations

import cProfile
import dataclasses
import gc
import math
import multiprocessing as mp
import os
import platform
import pstats
import time
import tracemalloc
from collections.abc import Callable, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from selftrig.errors import InfeasibleProblemError

from .records import (
    DecisionTiming,
    Machine,
    Precomputed,
    Profile,
    ProfileRow,
    SolveStats,
    TablesBytes,
)

#: Seed of the scaling systems.
_SEED = 20240611
#: Seeds of the inner-tube sections (random systems and closed-loop disturbances).
_INNER_SEED = 20261215


def _stop_process(proc: Any, recv: Any) -> None:
    """End a measurement subprocess (terminate, then kill) and close its pipe."""
    if proc.is_alive():
        proc.terminate()
    proc.join(5)
    if proc.is_alive():  # pragma: no cover - terminate ignored
        proc.kill()
        proc.join()
    recv.close()


def machine_info() -> Machine:
    """CPU, cores, OS, Python and the versions of the numerical packages used."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:  # not Linux: keep platform's answer
        pass
    versions: dict[str, str | None] = {}
    for pkg in ("selftrig", "numpy", "scipy", "highspy", "daqp"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    highs = None
    try:
        import highspy

        # the core class prints no "Running HiGHS" banner on construction (highspy.Highs does)
        h = getattr(highspy, "_Highs", highspy.Highs)()
        highs = f"{h.versionMajor()}.{h.versionMinor()}.{h.versionPatch()}"
    except Exception:  # version query only; an old highspy lacks it
        highs = None
    return Machine(cpu=cpu, cores=os.cpu_count(), affinity=len(os.sched_getaffinity(0))
                   if hasattr(os, "sched_getaffinity") else None,
                   platform=platform.platform(), python=platform.python_version(),
                   versions=versions, highs=highs)


def _stats_us(samples: Sequence[float]) -> SolveStats:
    """Median / p95 / max of durations in seconds, reported in microseconds."""
    if not samples:
        return SolveStats(n=0, median_us=None, p95_us=None, max_us=None)
    a = 1e6 * np.asarray(samples, dtype=float)
    return SolveStats(n=int(a.size), median_us=float(np.median(a)),
                      p95_us=float(np.percentile(a, 95)), max_us=float(a.max()))


def _best_of(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    """Smallest wall time over ``repeats`` calls (filters out other processes) and a result."""
    best, result = math.inf, None
    for _ in range(max(1, repeats)):
        gc.collect()
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def _traced_peak(fn: Callable[[], Any]) -> int:
    """Peak traced bytes (Python + NumPy allocations) of one call of ``fn``."""
    gc.collect()
    tracemalloc.start()
    try:
        fn()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return int(peak)


def _nbytes(obj: Any) -> int:
    """Bytes of the NumPy arrays held by a dataclass (nested dicts/tuples included)."""
    if isinstance(obj, np.ndarray):
        return int(obj.nbytes)
    if isinstance(obj, dict):
        return sum(_nbytes(v) for v in obj.values())
    if isinstance(obj, (tuple, list)):
        return sum(_nbytes(v) for v in obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return sum(_nbytes(getattr(obj, f.name)) for f in dataclasses.fields(obj))
    return 0


def precomputed_bytes(ctrl: Any) -> Precomputed:
    """Sizes of the data an Algorithm 1 controller keeps for the online phase."""
    # a converged tube and the controller share objects between instants: count each once
    tube = sum(int(P.A.nbytes + P.b.nbytes) for P in {id(P): P for P in ctrl.sets}.values())
    tabs = {id(t): t for t in ctrl.tables.tables}.values()
    tables = sum(_nbytes(t) for t in tabs)
    rows = sum(int(t.A_u.shape[0]) for t in tabs)
    return Precomputed(tube_bytes=tube, tables_bytes=tables, table_rows=rows)


def _tables_bytes(ctrl: Any) -> TablesBytes:
    """Bytes and rows of the controller's step tables, each shared table counted once."""
    seen: dict[int, Any] = {}
    for t in ctrl.tables.tables:
        seen.setdefault(id(t), t)
    return TablesBytes(tables_bytes=sum(_nbytes(t) for t in seen.values()),
                       table_rows=sum(int(t.A_u.shape[0]) for t in seen.values()),
                       distinct_tables=len(seen), instants=len(ctrl.tables.tables))


def _scenario_available(name: str) -> bool:
    from selftrig.scenarios import list_scenarios

    return name in list_scenarios()


def _time_decisions(ctrl: Any, states: Sequence[tuple[int, NDArray[np.float64]]],
                    repeats: int) -> DecisionTiming:
    """Per-state median over ``repeats`` of Decision.solve_time and of the call's wall time."""
    solve = np.full((repeats, len(states)), np.nan)
    wall = np.full((repeats, len(states)), np.nan)
    infeasible: set[int] = set()
    for rep in range(repeats):
        gc.collect()
        for i, (k, x) in enumerate(states):
            if i in infeasible:
                continue
            t0 = time.perf_counter()
            try:
                d = ctrl.decide(k, x)
            except InfeasibleProblemError:
                infeasible.add(i)
                continue
            wall[rep, i] = time.perf_counter() - t0
            solve[rep, i] = d.solve_time
    ok = [i for i in range(len(states)) if i not in infeasible]
    med_solve = np.median(solve[:, ok], axis=0) if ok else np.zeros(0)
    med_wall = np.median(wall[:, ok], axis=0) if ok else np.zeros(0)
    return DecisionTiming(states=len(states), infeasible_states=len(infeasible),
                          repeats=repeats, solve=_stats_us(med_solve.tolist()),
                          wall=_stats_us(med_wall.tolist()))


def _profile_exact(ctrl: Any, states: Sequence[tuple[int, NDArray[np.float64]]],
                   loops: int) -> Profile:
    """Where the time of ``decide`` goes: cProfile top functions and per-rule medians."""
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(loops):
        for k, x in states:
            ctrl.decide(k, x)
    prof.disable()
    st = pstats.Stats(prof)
    raw: dict[Any, Any] = st.stats  # type: ignore[attr-defined]
    total = sum(v[2] for v in raw.values())
    rows = []
    for (fname, line, func), v in raw.items():
        rows.append(ProfileRow(function=f"{Path(fname).name}:{line}({func})",
                               calls_per_decide=v[1] / max(1, loops * len(states)),
                               tottime_share=v[2] / total if total else 0.0))
    rows.sort(key=lambda r: -r.tottime_share)
    n_calls = sum(v[1] for v in raw.values()) / max(1, loops * len(states))
    return Profile(top=rows[:10], function_calls_per_decide=n_calls)


def _interior_start(P: Any, rng: np.random.Generator) -> NDArray[np.float64]:
    """A point 90 % of the way from the Chebyshev centre of P to its boundary (random ray)."""
    c, _ = P.chebyshev_ball()
    d = rng.normal(size=P.dim)
    d /= np.linalg.norm(d)
    ad = P.A @ d
    with np.errstate(divide="ignore"):
        t = np.where(ad > 1e-12, (P.b - P.A @ c) / np.where(ad > 1e-12, ad, 1.0), np.inf)
    step = float(t.min()) if np.isfinite(t).any() else 0.0
    return np.asarray(c + 0.9 * step * d, dtype=float)


#: Address-space limit of a scaling child: an exploding elimination fails with MemoryError
#: in the child instead of exhausting the machine.
_CHILD_MEMORY_LIMIT = 6 * 2**30


#: States timed per scaling configuration (a subsample of the closed-loop sampling states).
_MAX_SCALING_STATES = 40


def _child_entry(conn: Any, fn: Callable[..., Any], args: tuple[Any, ...]) -> None:
    """Send ``fn(*args)`` (a record) through ``conn``, or a status string if it failed."""
    try:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (_CHILD_MEMORY_LIMIT, _CHILD_MEMORY_LIMIT))
    except (ImportError, ValueError, OSError):  # not POSIX or not permitted: no limit
        pass
    try:
        conn.send(fn(*args))
    except MemoryError as exc:
        conn.send(f"out of memory: {str(exc)[:120]}")
    except Exception as exc:  # reported in the table, the suite goes on
        conn.send(f"error: {type(exc).__name__}: {' '.join(str(exc).split())[:200]}")
    finally:
        conn.close()


def _in_child(fn: Callable[..., Any], args: tuple[Any, ...],
              budget: float) -> tuple[Any, float]:
    """``fn(*args)`` in a child process: ``(record or failure status, wall seconds)``.

    The status is ``"timeout (B s)"`` after ``budget`` seconds, ``"crashed (...)"``,
    ``"out of memory: ..."`` or ``"error: ..."``; otherwise the record ``fn`` returned.
    """
    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    ctx: Any = mp.get_context(method)
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child_entry, args=(send, fn, args), daemon=True)
    t0 = time.perf_counter()
    proc.start()
    send.close()
    out: Any
    try:
        out = recv.recv() if recv.poll(budget) else f"timeout ({budget:.0f} s)"
    except EOFError:
        out = f"crashed (exit code {proc.exitcode})"
    _stop_process(proc, recv)
    return out, time.perf_counter() - t0


def random_problem(nx: int, nu: int, N: int, seed: int) -> Any:
    """A seeded random stabilisable system with compact boxes and a box terminal set.

    ``A`` has spectral radius 1.05 (mildly unstable) and ``(A, B)`` is controllable,
    hence stabilisable. ``X = [-10, 10]^nx``, ``U = [-1, 1]^nu``, ``W = [-0.02, 0.02]^nx``,
    terminal ``[-1, 1]^nx``. The tube is not guaranteed to be non-empty: an empty tube is
    reported, not hidden.
    """
    from selftrig.sets import Polytope
    from selftrig.systems import Problem

    # The seed does not depend on N: every horizon of one (n_x, n_u) is the same system, so
    # the N rows of the table are prefixes of one another (X*_k depends only on N - k).
    rng = np.random.default_rng([seed, nx, nu])
    while True:
        A = rng.normal(size=(nx, nx))
        A *= 1.05 / max(abs(np.linalg.eigvals(A)))
        B = rng.normal(size=(nx, nu))
        ctrb = np.hstack([np.linalg.matrix_power(A, i) @ B for i in range(nx)])
        if np.linalg.matrix_rank(ctrb) == nx:
            break
    return Problem.time_invariant(
        A, B, U=Polytope.box(-np.ones(nu), np.ones(nu)),
        W=Polytope.box(-0.02 * np.ones(nx), 0.02 * np.ones(nx)),
        X=Polytope.box(-10 * np.ones(nx), 10 * np.ones(nx)),
        terminal=Polytope.box(-np.ones(nx), np.ones(nx)), horizon=N, name=f"random{nx}x{nu}")


def invariant_box_problem(nx: int, nu: int, N: int, seed: int) -> Any:
    """A random system with a known robust control invariant box inside X_N (non-empty tube).

    ``A = A_cl - B K`` with ``||A_cl||_inf = 0.9`` and ``||K||_inf r = 0.5``; the box
    ``[-0.4, 0.4]^nx`` and ``W = [-0.02, 0.02]^nx`` satisfy ``A_cl Ω ⊕ W ⊆ Ω`` and
    ``K Ω ⊆ U = [-1, 1]^nu``, so Ω ⊆ X*_k for every k (X = [-5, 5]^nx, X_N = [-1, 1]^nx):
    an inner chain that collapses has lost the set, the problem did not. The same
    construction as ``benchmarks/bench_inner.py``.
    """
    from selftrig.sets import Polytope
    from selftrig.systems import Problem

    rng = np.random.default_rng([seed, nx, nu, 7])
    B = rng.normal(size=(nx, nu))
    K = rng.normal(size=(nu, nx))
    K *= 0.5 / (0.4 * np.abs(K).sum(axis=1).max())
    Acl = rng.normal(size=(nx, nx))
    Acl *= 0.9 / np.abs(Acl).sum(axis=1).max()
    return Problem.time_invariant(
        Acl - B @ K, B, U=Polytope.box(-np.ones(nu), np.ones(nu)),
        W=Polytope.box(-0.02 * np.ones(nx), 0.02 * np.ones(nx)),
        X=Polytope.box(-5 * np.ones(nx), 5 * np.ones(nx)),
        terminal=Polytope.box(-np.ones(nx), np.ones(nx)), horizon=N, name=f"invbox{nx}x{nu}")


def _with_horizon(pb: Any, N: int, name: str | None = None) -> Any:
    """The time-invariant problem ``pb`` with horizon ``N`` (same sets, same x0)."""
    from selftrig.systems import Problem

    return Problem.time_invariant(pb.A[0], pb.B[0], U=pb.U[0], W=pb.W[0], X=pb.X[1],
                                  terminal=pb.X[pb.N], horizon=N, x0=pb.x0,
                                  initial_set=pb.X[0], name=name or pb.name)


def _load_average() -> list[float] | None:
    """``os.getloadavg()`` (1/5/15 min), or None where the platform has none."""
    try:
        return [float(x) for x in os.getloadavg()]
    except (AttributeError, OSError):  # not available on this platform
        return None
