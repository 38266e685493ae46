"""The benchmark suite behind ``selftrig bench`` (figures, not assertions; issue #8).

Sections (each writes its part of ``bench.json``; ``bench.md`` renders all of them):

* **online** -- time per sampling instant of Algorithm 1 with the ``exact``, ``exact-milp``
  and ``paper-milp`` solvers and of the RSTMPC baseline, all on the *same* states: the
  states at which Algorithm 1 (exact) sampled in closed-loop runs of the examples. Each
  state is decided ``repeats`` times and the per-state median is kept, then median / p95 /
  max over states; the ratios between solvers come from this one run.
* **offline** -- terminal set, minimal-horizon search, target tube (Lemma 4.1) and the
  controller's precomputed tables (:class:`selftrig.control.TriggerTables`, the "tube bank"
  of the online solver) of every example, plus the epsilon-mRPI and the maximal RPI set of
  Example 1: seconds (best of ``repeats`` without tracing) and the tracemalloc peak (one
  separate traced run, because tracing slows Python code down).
* **scaling** -- seeded random stabilisable systems over (n_x, n_u, N): offline seconds,
  facets per step, online time per sample, memory. Every configuration runs in a child
  process with a time budget and is reported as ``timeout`` instead of hanging.
* **campaign** -- Monte-Carlo throughput of Example 1 (all methods of its comparison) with
  1 and 2 local workers.

Nothing here asserts a target: every target row reports the measured value, the target
and whether it was met. Memory figures count Python and NumPy allocations (tracemalloc);
memory allocated inside HiGHS (C++) is not traced, so they are lower bounds.
"""

from __future__ import annotations

import cProfile
import dataclasses
import functools
import gc
import importlib
import logging
import math
import multiprocessing as mp
import os
import platform
import pstats
import shutil
import tempfile
import time
import tracemalloc
from collections.abc import Callable, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from selftrig.errors import EmptySetError, InfeasibleProblemError, SelfTrigError
from selftrig.experiments.common import write_json

__all__ = ["SCALING_GRID", "TARGETS", "OnlineCase", "machine_info", "random_problem",
           "render_markdown", "run_suite"]

log = logging.getLogger(__name__)

#: Online methods timed on the same states (name, family). "rstmpc" is the baseline.
ONLINE_METHODS = ("exact", "exact-milp", "paper-milp", "rstmpc")

#: Full scaling grid of the issue: n_x, n_u, N.
SCALING_GRID = {"nx": (2, 4, 6, 8), "nu": (1, 2, 3), "N": (10, 50, 200)}
_QUICK_GRID = {"nx": (2, 4), "nu": (1, 2), "N": (10,)}
#: The configuration that carries the scaling targets.
_TARGET_CONFIG = (6, 2, 50)
_SEED = 20240611

#: Targets of issue #8: key -> (description, threshold, unit). "<=" unless noted.
TARGETS: dict[str, tuple[str, float, str]] = {
    "exact_median_ex1": ("exact, Example 1: median solve time per sampling instant", 50.0, "us"),
    "exact_vs_milp_ex1": ("exact, Example 1: speed-up over exact-milp (median, same run)",
                          100.0, "x (>=)"),
    "ex3_offline": ("Example 3: target tube + precomputation (full horizon)", 2.0, "s"),
    "campaign_500": ("Example 1: 500 Monte-Carlo runs x all methods, 2 workers", 60.0, "s"),
    "scaling_offline": ("scaling n_x=6, n_u=2, N=50: offline", 60.0, "s"),
    "scaling_online": ("scaling n_x=6, n_u=2, N=50: online median per sample", 1000.0, "us"),
}


# ---------------------------------------------------------------------------- helpers
def machine_info() -> dict[str, Any]:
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

        h = highspy.Highs()
        highs = f"{h.versionMajor()}.{h.versionMinor()}.{h.versionPatch()}"
    except Exception:  # version query only; an old highspy lacks it
        highs = None
    return {"cpu": cpu, "cores": os.cpu_count(), "affinity": len(os.sched_getaffinity(0))
            if hasattr(os, "sched_getaffinity") else None,
            "platform": platform.platform(), "python": platform.python_version(),
            "versions": versions, "highs": highs}


def _stats_us(samples: Sequence[float]) -> dict[str, float | int | None]:
    """Median / p95 / max of durations in seconds, reported in microseconds."""
    if not samples:
        return {"n": 0, "median_us": None, "p95_us": None, "max_us": None}
    a = 1e6 * np.asarray(samples, dtype=float)
    return {"n": int(a.size), "median_us": float(np.median(a)),
            "p95_us": float(np.percentile(a, 95)), "max_us": float(a.max())}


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


def precomputed_bytes(ctrl: Any) -> dict[str, int]:
    """Sizes of the data an Algorithm 1 controller keeps for the online phase."""
    tube = sum(int(P.A.nbytes + P.b.nbytes) for P in ctrl.sets)
    tables = sum(_nbytes(t) for t in ctrl.tables.tables)
    rows = sum(int(t.A_u.shape[0]) for t in ctrl.tables.tables)
    return {"tube_bytes": tube, "tables_bytes": tables, "table_rows": rows}


def _scenario_available(name: str) -> bool:
    from selftrig.scenarios import list_scenarios

    return name in list_scenarios()


# ---------------------------------------------------------------------------- online
def _collect_states(off: Any, runs: int, seed: int) -> list[tuple[int, NDArray[np.float64]]]:
    """Sampling instants and states of closed-loop runs of Algorithm 1 (exact)."""
    from selftrig.experiments.common import (
        disturbance_model,
        draw_sequences,
        make_controller,
        monte_carlo,
    )
    from selftrig.scenarios.methods import parse_method

    spec = parse_method("algorithm1-exact")
    ctrl = make_controller(spec, off)
    seq = draw_sequences(off.built, runs, seed, [spec], disturbance_model(off.built))
    recs = monte_carlo(ctrl, spec, off.built, seq, seed=seed)
    states = []
    for r in recs:
        for k in r.sampling_instants:
            if k < off.built.problem.N and k < r.states.shape[0]:
                states.append((int(k), np.array(r.states[k], dtype=float)))
    return states


def _time_decisions(ctrl: Any, states: Sequence[tuple[int, NDArray[np.float64]]],
                    repeats: int) -> dict[str, Any]:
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
    out: dict[str, Any] = {"states": len(states), "infeasible_states": len(infeasible),
                           "repeats": repeats}
    out["solve"] = _stats_us(med_solve.tolist())
    out["wall"] = _stats_us(med_wall.tolist())
    return out


@dataclasses.dataclass
class OnlineCase:
    """What the online section needs of one example: states and a controller factory."""

    states: list[tuple[int, NDArray[np.float64]]]
    make: Callable[..., Any]  # make(method, **overrides) -> controller, or raises ValueError
    states_from: str
    slow_paper: bool = False  # paper-milp's LP (10) tables are long to build (skip if quick)


def _scenario_case(off: Any, runs: int) -> OnlineCase:
    from selftrig.experiments.common import make_controller

    def make(method: str, **kw: Any) -> Any:
        return make_controller("rstmpc" if method == "rstmpc" else f"algorithm1-{method}",
                               off, **kw)

    return OnlineCase(_collect_states(off, runs, seed=1), make,
                      f"{runs} closed-loop runs of algorithm1-exact")


def _profile_exact(ctrl: Any, states: Sequence[tuple[int, NDArray[np.float64]]],
                   loops: int) -> dict[str, Any]:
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
        rows.append({"function": f"{Path(fname).name}:{line}({func})", "calls_per_decide":
                     v[1] / max(1, loops * len(states)), "tottime_share": v[2] / total
                     if total else 0.0})
    rows.sort(key=lambda r: -r["tottime_share"])
    n_calls = sum(v[1] for v in raw.values()) / max(1, loops * len(states))
    return {"top": rows[:10], "function_calls_per_decide": n_calls}


def _numpy_floor(states: Sequence[tuple[int, NDArray[np.float64]]], ctrl: Any) -> float:
    """Median seconds of the irreducible online arithmetic ``b - G x`` (one matvec)."""
    samples = []
    for k, x in states:
        tab = ctrl.tables.tables[k]
        t0 = time.perf_counter()
        tab.b_exact - tab.G_x @ x
        samples.append(time.perf_counter() - t0)
    return float(np.median(samples)) if samples else math.nan


def bench_online(cases: dict[str, OnlineCase], *, quick: bool) -> dict[str, Any]:
    """Online solve times of every solver on the same closed-loop states, per example."""
    out: dict[str, Any] = {}
    for name, case in cases.items():
        states = case.states
        res: dict[str, Any] = {"states_from": case.states_from, "n_states": len(states),
                               "methods": {}}
        ctrls: dict[str, Any] = {}
        ctor: dict[str, float] = {}
        for method in ONLINE_METHODS:
            if quick and method == "paper-milp" and len(states) and case.slow_paper:
                res["methods"][method] = {"skipped": "quick mode (LP (10) tables take long)"}
                continue
            try:
                t0 = time.perf_counter()
                ctrls[method] = case.make(method)
                ctor[method] = time.perf_counter() - t0
            except ValueError as exc:  # RSTMPC needs a time-invariant system with a cost
                res["methods"][method] = {"skipped": " ".join(str(exc).split())}
        for method, ctrl in ctrls.items():
            fast = method in ("exact", "rstmpc")
            reps = (3 if quick else 25) if fast else (1 if quick else 3)
            res["methods"][method] = _time_decisions(ctrl, states, reps)
            res["methods"][method]["constructor_s"] = ctor[method]
            log.info("online %s %s: median %.1f us", name, method,
                     res["methods"][method]["solve"]["median_us"] or math.nan)
        ex = res["methods"]["exact"]["solve"]["median_us"]
        res["ratios_vs_exact"] = {
            m: (r["solve"]["median_us"] / ex if ex and "solve" in r and r["solve"]["median_us"]
                else None) for m, r in res["methods"].items() if m != "exact"}
        rules = {}
        for rule in ("least-cost", "closest-to-feedback", "max-margin", "solver"):
            c = case.make("exact", input_rule=rule)
            rules[rule] = _time_decisions(c, states, 2 if quick else 10)["solve"]["median_us"]
        res["exact_by_input_rule_median_us"] = rules
        res["numpy_matvec_floor_us"] = 1e6 * _numpy_floor(states, ctrls["exact"])
        res["exact_profile"] = _profile_exact(ctrls["exact"], states, 3 if quick else 20)
        out[name] = res
    return out


# ---------------------------------------------------------------------------- offline
def _offline_example(name: str, *, repeats: int) -> tuple[dict[str, Any], Any]:
    """Build (terminal set, horizon), tube, controller tables of one example; time + memory."""
    from selftrig.control import SelfTriggeredController, TriggerTables
    from selftrig.experiments.common import Offline
    from selftrig.reachability import compute_tube
    from selftrig.scenarios import build_problem, load

    scenario = load(name)
    t_build, built = _best_of(lambda: build_problem(scenario), 1)
    pb = built.problem
    t_tube, tube = _best_of(lambda: compute_tube(pb), repeats)
    t_tab, _ = _best_of(lambda: TriggerTables(pb, tube.sets), repeats)
    t_ctrl, ctrl = _best_of(lambda: SelfTriggeredController(tube, solver="exact"), repeats)
    t_paper, _ = _best_of(lambda: SelfTriggeredController(tube, solver="paper-milp"), 1)
    t_milp, _ = _best_of(lambda: SelfTriggeredController(tube, solver="exact-milp"), 1)
    res: dict[str, Any] = {
        "horizon": pb.N, "nx": pb.nx, "nu": pb.nu,
        "build_s": t_build, "build_info": {k: v for k, v in built.info.items() if k != "lqr"},
        "tube_s": t_tube, "facets": [int(s.facets) for s in tube.stats],
        "tables_s": t_tab, "controller_exact_s": t_ctrl,
        "controller_paper_milp_s": t_paper, "controller_exact_milp_s": t_milp,
        "tube_plus_precompute_s": t_tube + t_ctrl,
        "precomputed": precomputed_bytes(ctrl),
        "peak_tube_bytes": _traced_peak(lambda: compute_tube(pb)),
        "peak_controller_exact_bytes": _traced_peak(
            lambda: SelfTriggeredController(tube, solver="exact")),
    }
    return res, Offline(built, tube, t_tube)


def _offline_invariant(off: Any, *, repeats: int) -> dict[str, Any]:
    """Epsilon-mRPI and maximal RPI set of A + B K for Example 1's data."""
    from selftrig.invariant import admissible_set, maximal_rpi, minimal_rpi

    built = off.built
    pb = built.problem
    A_cl = pb.A[0] + pb.B[0] @ built.K
    W, X, U = pb.W[0], pb.X[0], pb.U[0]
    t_m, mres = _best_of(lambda: minimal_rpi(A_cl, W, epsilon=1e-3), repeats)
    Y = admissible_set(X, U, built.K)
    t_x, xres = _best_of(lambda: maximal_rpi(A_cl, W, Y), repeats)
    return {
        "mrpi": {"epsilon": 1e-3, "s": int(mres.s), "seconds": t_m,
                 "facets": int(mres.set.minimal().n_constraints),
                 "peak_bytes": _traced_peak(lambda: minimal_rpi(A_cl, W, epsilon=1e-3))},
        "maximal_rpi": {"iterations": int(xres.iterations), "seconds": t_x,
                        "facets": int(xres.set.minimal().n_constraints),
                        "peak_bytes": _traced_peak(lambda: maximal_rpi(A_cl, W, Y))},
    }


def _example3_offline(*, repeats: int) -> tuple[dict[str, Any], OnlineCase | None]:
    """Example 3: task compilation (its tube bank) + controller tables per Algorithm 1 case.

    Uses :mod:`selftrig.planning` (``load_example``, ``PlanningProblem.compile``). When the
    module or the scenario is missing, or its API differs, the result says so (visible
    skip) instead of failing the suite.
    """
    try:
        planning_cases = importlib.import_module("selftrig.planning.cases")
    except ImportError as exc:
        return {"skipped": f"selftrig.planning is not available ({exc})"}, None
    if not _scenario_available("example3"):
        return {"skipped": "scenarios/data/example3.toml is not available yet"}, None
    from selftrig.control import SelfTriggeredController
    from selftrig.scenarios import load
    from selftrig.simulation import simulate
    from selftrig.simulation.disturbances import disturbance_from_name

    try:
        pp = planning_cases.load_example(load("example3"))
        out: dict[str, Any] = {"cases": {}}
        online: OnlineCase | None = None
        for case in pp.cases:
            if case.method != "algorithm1":
                continue
            t_comp, comp = _best_of(functools.partial(pp.compile, case.W), repeats)
            tube = comp.tube
            t_ctrl, ctrl = _best_of(
                functools.partial(SelfTriggeredController, tube, solver="exact"), repeats)
            out["cases"][case.name] = {
                "horizon": comp.problem.N, "compile_s": t_comp, "controller_exact_s": t_ctrl,
                "tube_plus_precompute_s": t_comp + t_ctrl,
                "plans_tested": int(comp.plans_tested),
                "steps_computed": int(comp.steps_computed),
                "facets": [int(s.facets) for s in tube.stats],
                "precomputed": precomputed_bytes(ctrl),
                "peak_compile_bytes": _traced_peak(functools.partial(pp.compile, case.W)),
            }
            if online is None:
                rec = simulate(ctrl, comp.problem, disturbance_from_name("uniform"),
                               np.random.default_rng(case.seed))
                states = [(int(k), rec.states[k]) for k in rec.sampling_instants
                          if k < comp.problem.N]

                def make(method: str, t: Any = tube, **kw: Any) -> Any:
                    if method == "rstmpc":
                        raise ValueError("RSTMPC needs a cost and time-invariant constraints; "
                                         "Example 3 has neither")
                    return SelfTriggeredController(t, solver=method, **kw)

                online = OnlineCase(states, make, f"closed-loop run of case {case.name!r}",
                                    slow_paper=True)
    except (SelfTrigError, ValueError, AttributeError, TypeError) as exc:
        return {"skipped": f"example3 failed through selftrig.planning: "
                           f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}"}, None
    if not out["cases"]:
        return {"skipped": "example3 has no Algorithm 1 case"}, None
    worst = max(out["cases"].values(), key=lambda r: r["tube_plus_precompute_s"])
    out.update({k: worst[k] for k in ("horizon", "tube_plus_precompute_s", "facets",
                                      "precomputed", "controller_exact_s")})
    out["tube_s"] = worst["compile_s"]
    return out, online


def bench_offline(*, quick: bool) -> tuple[dict[str, Any], dict[str, OnlineCase]]:
    """Offline phase of the examples and the invariant sets; returns (results, online cases).

    The online cases carry the closed-loop states the online section times the solvers on.
    """
    repeats = 1 if quick else 3
    results: dict[str, Any] = {}
    cases: dict[str, OnlineCase] = {}
    for name in ("example1", "example2"):
        results[name], off = _offline_example(name, repeats=repeats)
        if name == "example1":
            results["invariant_example1"] = _offline_invariant(off, repeats=repeats)
        cases[name] = _scenario_case(off, 5 if quick else 30)
    results["example3"], case3 = _example3_offline(repeats=repeats)
    if case3 is not None:
        cases["example3"] = case3
    return results, cases


# ---------------------------------------------------------------------------- scaling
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


class _StepForwarder(logging.Handler):
    """Forwards the tube's per-step debug records to the parent (progress before a timeout)."""

    def __init__(self, conn: Any) -> None:
        super().__init__(logging.DEBUG)
        self.conn = conn

    def emit(self, record: logging.LogRecord) -> None:
        if record.msg == "X*_%d: %d facets, %.3f s" and isinstance(record.args, tuple):
            k, facets, sec = record.args
            self.conn.send({"status": "tube-step", "k": int(k),  # type: ignore[call-overload]
                            "facets": int(facets),  # type: ignore[call-overload]
                            "seconds": float(sec)})  # type: ignore[arg-type]


#: Address-space limit of a scaling child: an exploding elimination fails with MemoryError
#: in the child instead of exhausting the machine.
_CHILD_MEMORY_LIMIT = 6 * 2**30
#: States timed per scaling configuration (a subsample of the closed-loop sampling states).
_MAX_SCALING_STATES = 40


def _scaling_child(conn: Any, config: tuple[int, int, int], seed: int, budget: float) -> None:
    """Run one scaling configuration and send each phase's results through ``conn``."""
    nx, nu, N = config
    from selftrig.control import SelfTriggeredController
    from selftrig.reachability import compute_tube
    from selftrig.simulation import simulate
    from selftrig.simulation.disturbances import disturbance_from_name

    try:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (_CHILD_MEMORY_LIMIT, _CHILD_MEMORY_LIMIT))
    except (ImportError, ValueError, OSError):  # not POSIX or not permitted: no limit
        pass
    tube_log = logging.getLogger("selftrig.reachability.tube")
    handler = _StepForwarder(conn)
    tube_log.addHandler(handler)
    tube_log.setLevel(logging.DEBUG)
    tube_log.propagate = False
    try:
        pb = random_problem(nx, nu, N, seed)
        t0 = time.perf_counter()
        try:
            tube = compute_tube(pb)
        except EmptySetError as exc:
            conn.send({"status": f"empty at k={exc.step}", "tube_s": time.perf_counter() - t0})
            return
        finally:
            tube_log.removeHandler(handler)
        t_tube = time.perf_counter() - t0
        facets = [int(s.facets) for s in tube.stats]
        t0 = time.perf_counter()
        ctrl = SelfTriggeredController(tube, solver="exact")
        t_pre = time.perf_counter() - t0
        conn.send({"status": "offline", "tube_s": t_tube, "precompute_s": t_pre,
                   "offline_s": t_tube + t_pre, "facets_mean": float(np.mean(facets[:-1])),
                   "facets_max": max(facets), "facets_X0": facets[0],
                   "facets_per_step": facets, **precomputed_bytes(ctrl)})
        rng = np.random.default_rng([seed, nx, nu, N, 1])
        states: list[tuple[int, NDArray[np.float64]]] = []
        model = disturbance_from_name("uniform")
        runs = 2
        for run in range(runs):
            x0 = _interior_start(tube.sets[0], rng)
            rec = simulate(ctrl, pb, model, np.random.default_rng([seed, run]), x0=x0,
                           stop="horizon")
            states += [(int(k), rec.states[k]) for k in rec.sampling_instants if k < N]
        mean_hold = N * runs / max(1, len(states))
        if len(states) > _MAX_SCALING_STATES:  # an even subsample keeps early and late k
            pick = np.linspace(0, len(states) - 1, _MAX_SCALING_STATES).round().astype(int)
            states = [states[i] for i in pick]
        timing = _time_decisions(ctrl, states, 3)
        msg: dict[str, Any] = {"status": "online", "online": timing["solve"],
                               "online_infeasible": timing["infeasible_states"],
                               "mean_hold": mean_hold}
        if (timing["solve"]["median_us"] or 0.0) > 1000.0:
            msg["online_profile"] = _profile_exact(ctrl, states[:10], 1)["top"][:6]
        conn.send(msg)
        # Tracing slows Python code down several times: trace a second offline pass only
        # when the untraced one used a small part of the budget.
        peak = None
        if 4 * (t_tube + t_pre) < budget:
            peak = _traced_peak(lambda: SelfTriggeredController(compute_tube(pb),
                                                                solver="exact"))
        conn.send({"status": "ok", "offline_peak_bytes": peak})
    except MemoryError as exc:
        conn.send({"status": f"out of memory (limit {_CHILD_MEMORY_LIMIT / 2**30:.0f} GiB): "
                             f"{str(exc)[:120]}"})
    except Exception as exc:  # reported in the table, the suite goes on
        conn.send({"status": f"error: {type(exc).__name__}: {str(exc)[:200]}"})
    finally:
        conn.close()


def _run_config(nx: int, nu: int, N: int, budget: float) -> dict[str, Any]:
    """Run one configuration in a child process; ``timeout`` after ``budget`` seconds.

    The row keeps whatever the child reported before the deadline: the tube's finished
    steps (facets, seconds), the offline figures, the online figures.
    """
    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    ctx: Any = mp.get_context(method)
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_scaling_child, args=(send, (nx, nu, N), _SEED, budget),
                       daemon=True)
    t0 = time.perf_counter()
    proc.start()
    send.close()
    row: dict[str, Any] = {"nx": nx, "nu": nu, "N": N, "budget_s": budget}
    steps: list[dict[str, Any]] = []
    phase = "tube"
    final: str | None = None
    deadline = t0 + budget
    while final is None:
        left = deadline - time.perf_counter()
        if left <= 0:
            final = "ok" if phase == "trace" else f"timeout ({phase})"
            break
        if not recv.poll(min(left, 0.5)):
            if not proc.is_alive() and not recv.poll(0):
                final = f"crashed in {phase} (exit code {proc.exitcode})"
            continue
        try:
            msg = recv.recv()
        except EOFError:
            final = f"crashed in {phase} (exit code {proc.exitcode})"
            break
        status = msg.pop("status")
        if status == "tube-step":
            steps.append(msg)
        elif status == "offline":
            row.update(msg)
            phase = "online"
        elif status == "online":
            row.update(msg)
            phase = "trace"
        else:
            row.update(msg)
            final = status
    if proc.is_alive():
        proc.terminate()
    proc.join(5)
    if proc.is_alive():  # pragma: no cover - terminate ignored
        proc.kill()
        proc.join()
    recv.close()
    row["status"] = final
    row.setdefault("offline_peak_bytes", None)
    if "facets_per_step" not in row and steps:
        row["tube_steps_done"] = len(steps)
        row["tube_last_step"] = steps[-1]
        row["tube_partial_facets"] = [s["facets"] for s in steps]
        row["tube_partial_seconds"] = [s["seconds"] for s in steps]
    row["wall_s"] = time.perf_counter() - t0
    return row


def _fit_growth(rows: Sequence[dict[str, Any]], key: str) -> dict[str, Any]:
    """Fit ``key ~ c N^a`` per (n_x, n_u) and ``key ~ c g^{n_x}`` per (n_u, N) (ok rows)."""
    ok = [r for r in rows if r.get(key) is not None and r.get(key, 0) > 0
          and r["status"] in ("ok", "timeout (online)")]
    in_N: list[dict[str, Any]] = []
    for nx in sorted({r["nx"] for r in ok}):
        for nu in sorted({r["nu"] for r in ok}):
            pts = sorted((r["N"], r[key]) for r in ok if r["nx"] == nx and r["nu"] == nu)
            if len(pts) >= 2:
                a, logc = np.polyfit(np.log([p[0] for p in pts]), np.log([p[1] for p in pts]), 1)
                in_N.append({"nx": nx, "nu": nu, "exponent_N": float(a),
                             "c": float(np.exp(logc)), "points": len(pts)})
    in_nx: list[dict[str, Any]] = []
    for nu in sorted({r["nu"] for r in ok}):
        for N in sorted({r["N"] for r in ok}):
            pts = sorted((r["nx"], r[key]) for r in ok if r["nu"] == nu and r["N"] == N)
            if len(pts) >= 2:
                g, _ = np.polyfit([p[0] for p in pts], np.log([p[1] for p in pts]), 1)
                in_nx.append({"nu": nu, "N": N, "factor_per_state": float(np.exp(g)),
                              "points": len(pts)})
    return {"power_law_in_N": in_N, "exponential_in_nx": in_nx}


def bench_scaling(*, quick: bool, total_budget: float) -> dict[str, Any]:
    """Random systems over the grid, each configuration with its own time budget.

    A configuration is not started when one with n_x, n_u and N all no larger failed
    (timeout, out of memory, error), since it could only be slower, or when the section's
    total budget is spent; such rows say why.
    """
    grid = _QUICK_GRID if quick else SCALING_GRID
    per_config = 8.0 if quick else 40.0
    t_start = time.perf_counter()
    rows: list[dict[str, Any]] = []
    timed_out: set[tuple[int, int, int]] = set()
    configs = [(nx, nu, N) for nx in grid["nx"] for nu in grid["nu"] for N in grid["N"]]
    if not quick and _TARGET_CONFIG in configs:  # the target row first, with a larger budget
        configs.remove(_TARGET_CONFIG)
        configs.insert(0, _TARGET_CONFIG)
    for nx, nu, N in configs:
        dominated = [c for c in timed_out if c[0] <= nx and c[1] <= nu and c[2] <= N]
        spent = time.perf_counter() - t_start
        if dominated:
            c = min(dominated)
            rows.append({"nx": nx, "nu": nu, "N": N, "status": "skipped (n_x={}, n_u={}, "
                         "N={} failed)".format(*c)})
            continue
        if spent >= total_budget:
            rows.append({"nx": nx, "nu": nu, "N": N,
                         "status": "skipped (scaling section budget spent)"})
            continue
        budget = 90.0 if (nx, nu, N) == _TARGET_CONFIG else per_config
        budget = min(budget, max(5.0, total_budget - spent))
        row = _run_config(nx, nu, N, budget)
        log.info("scaling nx=%d nu=%d N=%d: %s (%.1f s)", nx, nu, N, row["status"],
                 row["wall_s"])
        if not row["status"].startswith(("ok", "empty")):
            timed_out.add((nx, nu, N))
        rows.append(row)
    rows.sort(key=lambda r: (r["nx"], r["nu"], r["N"]))
    return {"rows": rows, "seed": _SEED, "per_config_budget_s": per_config,
            "target_config_budget_s": 90.0,
            "fit_offline_s": _fit_growth(rows, "offline_s"),
            "fit_facets_mean": _fit_growth(rows, "facets_mean"),
            "fit_tables_bytes": _fit_growth(rows, "tables_bytes"),
            "seconds": time.perf_counter() - t_start}


# ---------------------------------------------------------------------------- campaign
def bench_campaign(*, quick: bool, workdir: Path) -> dict[str, Any]:
    """Runs per second of Example 1 (every method of its comparison), 1 and 2 workers.

    The per-process caches of the campaign worker are cleared first, so each measurement
    includes the offline phase every worker process redoes (cold start).
    """
    from selftrig.experiments import campaigns
    from selftrig.scenarios import load

    methods = list(load("example1").methods)
    plan = [(1, 5), (2, 10)] if quick else [(1, 100), (2, 500)]
    out: dict[str, Any] = {"methods": methods, "runs": []}
    for workers, runs in plan:
        campaigns._OFFLINE.clear()
        campaigns._CONTROLLERS.clear()
        d = workdir / f"campaign_w{workers}"
        if d.exists():
            shutil.rmtree(d)
        t0 = time.perf_counter()
        summary = campaigns.run_problem_campaign(
            "example1", variant=None, out=d, runs=runs, seed=0, methods=methods,
            disturbances=None, workers=workers, progress=False)
        sec = time.perf_counter() - t0
        jobs = runs * len(methods)
        out["runs"].append({
            "workers": workers, "runs_per_method": runs, "jobs": jobs, "seconds": sec,
            "jobs_per_s": jobs / sec, "runs_per_s": runs / sec, "ok": bool(summary["ok"]),
            "violations": sum(int(m["violations"]) for m in summary["methods"].values()),
            "failures": sum(int(m["failures"]) for m in summary["methods"].values())})
        log.info("campaign: %d workers, %d jobs in %.1f s", workers, jobs, sec)
    return out


# ---------------------------------------------------------------------------- targets
def _target_rows(res: dict[str, Any], quick: bool) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []

    def add(key: str, value: float | None, note: str = "", higher_is_better: bool = False,
            ) -> None:
        desc, thr, unit = TARGETS[key]
        if value is None:
            status = "not measured"
        elif higher_is_better:
            status = "met" if value >= thr else "missed"
        else:
            status = "met" if value <= thr else "missed"
        rows.append({"key": key, "target": desc, "measured": value, "threshold": thr,
                     "unit": unit, "status": status, "note": note})

    ex1 = res["online"].get("example1", {})
    m = ex1.get("methods", {})
    add("exact_median_ex1", m.get("exact", {}).get("solve", {}).get("median_us"),
        "Decision.solve_time, per-state median of repeats")
    ratio = ex1.get("ratios_vs_exact", {}).get("exact-milp")
    add("exact_vs_milp_ex1", ratio, "median exact-milp / median exact", higher_is_better=True)
    ex3 = res["offline"].get("example3", {})
    add("ex3_offline", ex3.get("tube_plus_precompute_s"), ex3.get("skipped", ""))
    camp = [r for r in res.get("campaign", {}).get("runs", []) if r["workers"] == 2]
    if camp:
        c = camp[0]
        if c["runs_per_method"] == 500:
            add("campaign_500", c["seconds"], f"{c['jobs']} jobs")
        else:  # a few runs are dominated by the workers' start-up: no extrapolation
            add("campaign_500", None, f"quick mode: {c['runs_per_method']} runs in "
                f"{c['seconds']:.1f} s (start-up dominated)")
    else:
        add("campaign_500", None)
    srow = next((r for r in res["scaling"]["rows"]
                 if (r["nx"], r["nu"], r["N"]) == _TARGET_CONFIG), None)
    note = "not in the quick grid" if srow is None else srow["status"]
    add("scaling_offline", None if srow is None else srow.get("offline_s"), note)
    online = None if srow is None else (srow.get("online") or {}).get("median_us")
    add("scaling_online", online, note)
    return rows


# ---------------------------------------------------------------------------- markdown
def _f(v: Any, fmt: str = ".3g") -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and math.isnan(v):
        return "-"
    return format(v, fmt)


def _mib(b: Any) -> str:
    return "-" if b is None else f"{b / 2**20:.2f}"


def render_markdown(res: dict[str, Any]) -> str:
    """The Markdown report of a suite result (the body of BENCHMARKS.md)."""
    mi = res["machine"]
    v = mi["versions"]
    lines = [f"Mode: {'quick' if res['quick'] else 'full'}; suite wall time "
             f"{res['seconds']:.0f} s; {res['date']}.", "",
             f"Machine: {mi['cpu']}, {mi['cores']} cores ({mi['affinity']} usable), "
             f"{mi['platform']}; Python {mi['python']}, numpy {v['numpy']}, scipy {v['scipy']}, "
             f"highspy {v['highspy']} (HiGHS {mi['highs']}), daqp {v['daqp']}, "
             f"selftrig {v['selftrig']}.", "", "## Targets", "",
             "| target | measured | target value | status | note |", "|---|---|---|---|---|"]
    for t in res["targets"]:
        unit = t["unit"].replace(" (>=)", "")
        cmp = ">=" if "(>=)" in t["unit"] else "<="
        lines.append(f"| {t['target']} | {_f(t['measured'])} {unit} | {cmp} {t['threshold']:g}"
                     f" {unit} | **{t['status']}** | {t['note']} |")
    lines += ["", "## Online: time per sampling instant (same states for every solver)", "",
              "Per state: median of the repeats of `Decision.solve_time`; then median / p95 / "
              "max over the states. `wall` is the median of the whole `decide` call. Ratio = "
              "median / median of `exact` in the same run.", "",
              "| example | solver | states | repeats | median [us] | p95 [us] | max [us] | "
              "wall median [us] | ratio vs exact | constructor [s] |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for ex, r in res["online"].items():
        for m, d in r["methods"].items():
            if "skipped" in d:
                lines.append(f"| {ex} | {m} | - | - | - | - | - | - | skipped: "
                             f"{d['skipped'][:70]} | - |")
                continue
            s, w = d["solve"], d["wall"]
            ratio = r["ratios_vs_exact"].get(m)
            inf = f" ({d['infeasible_states']} infeasible, excluded)" \
                if d["infeasible_states"] else ""
            lines.append(f"| {ex} | {m} | {s['n']}{inf} | {d['repeats']} | "
                         f"{_f(s['median_us'], '.1f')} | {_f(s['p95_us'], '.1f')} | "
                         f"{_f(s['max_us'], '.1f')} | {_f(w['median_us'], '.1f')} | "
                         f"{'1' if m == 'exact' else _f(ratio, '.1f')} | "
                         f"{_f(d.get('constructor_s'), '.3f')} |")
    lines += ["", "exact solver by input rule (median us): " + "; ".join(
        f"{ex}: " + ", ".join(f"{k} {_f(x, '.1f')}" for k, x in
                              r["exact_by_input_rule_median_us"].items())
        for ex, r in res["online"].items())]
    prof = res["online"].get("example1", {}).get("exact_profile")
    if prof:
        lines += ["", "### Profile of `exact` on Example 1 (cProfile, share of own time)", "",
                  f"{prof['function_calls_per_decide']:.0f} Python-level function calls per "
                  f"decision; one `b - G x` matvec alone costs "
                  f"{res['online']['example1']['numpy_matvec_floor_us']:.1f} us.", "",
                  "| function | calls / decision | share of time |", "|---|---|---|"]
        for row in prof["top"][:8]:
            lines.append(f"| `{row['function']}` | {row['calls_per_decide']:.1f} | "
                         f"{100 * row['tottime_share']:.0f} % |")
    for ex, r in res["online"].items():
        p = r.get("exact_profile")
        if ex != "example1" and p:
            top = "; ".join(f"`{q['function']}` {100 * q['tottime_share']:.0f} % "
                            f"({q['calls_per_decide']:.1f}/decision)" for q in p["top"][:4])
            lines += ["", f"Profile of `exact` on {ex}: {top}."]
    off = res["offline"]
    lines += ["", "## Offline", "",
              "Seconds: best of the repeats, untraced. Peak: tracemalloc peak of a separate "
              "run (Python + NumPy; HiGHS's own memory is not traced).", "",
              "| example | N | tube [s] | facets X*_0 / max | tables [s] | controller exact / "
              "paper-milp / exact-milp [s] | tube + precompute [s] | peak tube [MiB] | "
              "peak controller [MiB] | precomputed arrays [MiB] |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for ex in ("example1", "example2", "example3"):
        r = off.get(ex, {})
        if ex == "example3" and "cases" in r:
            for cname, c in r["cases"].items():
                pre = c["precomputed"]
                lines.append(
                    f"| example3 ({cname}) | {c['horizon']} | {c['compile_s']:.3f} (task "
                    f"compilation: {c['plans_tested']} plans, {c['steps_computed']} steps) | "
                    f"{c['facets'][0]} / {max(c['facets'])} | - | {c['controller_exact_s']:.4f}"
                    f" / - / - | {c['tube_plus_precompute_s']:.3f} | "
                    f"{_mib(c['peak_compile_bytes'])} | - | "
                    f"{_mib(pre['tube_bytes'] + pre['tables_bytes'])} |")
            continue
        if "skipped" in r or not r:
            lines.append(f"| {ex} | skipped: {r.get('skipped', 'not run')} |||||||||")
            continue
        pre = r["precomputed"]
        lines.append(
            f"| {ex} | {r['horizon']} | {r['tube_s']:.3f} | {r['facets'][0]} / "
            f"{max(r['facets'])} | {r['tables_s']:.4f} | {r['controller_exact_s']:.4f} / "
            f"{r['controller_paper_milp_s']:.3f} / {r['controller_exact_milp_s']:.3f} | "
            f"{r['tube_plus_precompute_s']:.3f} | {_mib(r['peak_tube_bytes'])} | "
            f"{_mib(r['peak_controller_exact_bytes'])} | "
            f"{_mib(pre['tube_bytes'] + pre['tables_bytes'])} |")
    inv = off.get("invariant_example1", {})
    if inv:
        mr, xr = inv["mrpi"], inv["maximal_rpi"]
        lines += ["", f"Example 1 invariant sets of A + B K: epsilon-mRPI (eps = 1e-3, s = "
                  f"{mr['s']}, {mr['facets']} facets) {mr['seconds']:.3f} s, peak "
                  f"{_mib(mr['peak_bytes'])} MiB; maximal RPI ({xr['iterations']} iterations, "
                  f"{xr['facets']} facets) {xr['seconds']:.3f} s, peak "
                  f"{_mib(xr['peak_bytes'])} MiB. Example build (terminal set + minimal-"
                  f"horizon search): {off['example1']['build_s']:.3f} s."]
    sc = res["scaling"]
    lines += ["", "## Scaling: random stabilisable systems", "",
              f"Seed {sc['seed']}; spectral radius 1.05, X = [-10, 10]^nx, U = [-1, 1]^nu, "
              f"W = [-0.02, 0.02]^nx, terminal [-1, 1]^nx. Budget per configuration "
              f"{sc['per_config_budget_s']:.0f} s ({sc['target_config_budget_s']:.0f} s for "
              f"n_x=6, n_u=2, N=50). Offline = tube + controller tables (exact). Online = "
              f"exact solver on (at most {_MAX_SCALING_STATES} of) the sampling states of 2 "
              "closed-loop runs, 3 repeats.", "",
              "| n_x | n_u | N | status | offline [s] | tube [s] | facets mean / max | "
              "online median [us] | online p95 [us] | precomputed [MiB] | offline peak [MiB] |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sc["rows"]:
        on = r.get("online") or {}
        pre = None if r.get("tables_bytes") is None else r["tables_bytes"] + r["tube_bytes"]
        lines.append(
            f"| {r['nx']} | {r['nu']} | {r['N']} | {r['status']} | {_f(r.get('offline_s'))} | "
            f"{_f(r.get('tube_s'))} | {_f(r.get('facets_mean'), '.1f')} / "
            f"{_f(r.get('facets_max'))} | {_f(on.get('median_us'), '.0f')} | "
            f"{_f(on.get('p95_us'), '.0f')} | {_mib(pre)} | {_mib(r.get('offline_peak_bytes'))} |")
    for r in sc["rows"]:
        if "tube_partial_facets" in r:
            f, s = r["tube_partial_facets"], r["tube_partial_seconds"]
            lines += ["", f"Profile of n_x={r['nx']}, n_u={r['nu']}, N={r['N']} ({r['status']}):"
                      f" {r['tube_steps_done']} of {r['N']} backward steps done; facets of "
                      f"X*_N, X*_N-1, ...: {', '.join(map(str, f))}; seconds per step: "
                      f"{', '.join(f'{x:.2f}' for x in s)}. The unfinished step eliminates "
                      "the inputs (Fourier-Motzkin up to lifted dimension 5, adjacency-pruned "
                      "FM above) and removes redundant rows (one LP per row); the exact sets "
                      "themselves grow by an order of magnitude in facets per step."]
        if r.get("online_profile"):
            top = "; ".join(f"`{p['function']}` {100 * p['tottime_share']:.0f} % "
                            f"({p['calls_per_decide']:.1f}/decision)"
                            for p in r["online_profile"][:4])
            lines += ["", f"Online profile of n_x={r['nx']}, n_u={r['nu']}, N={r['N']} "
                      f"(median {r['online']['median_us']:.0f} us): {top}."]
    for key, label in (("fit_offline_s", "offline seconds"), ("fit_facets_mean", "mean facets"),
                       ("fit_tables_bytes", "precomputed bytes")):
        fit = sc[key]
        pl = ", ".join(f"(n_x={f['nx']}, n_u={f['nu']}): N^{f['exponent_N']:.2f}"
                       for f in fit["power_law_in_N"])
        ex = ", ".join(f"(n_u={f['nu']}, N={f['N']}): x{f['factor_per_state']:.2f}"
                       for f in fit["exponential_in_nx"])
        lines += ["", f"Growth of {label}: in N (least squares, log-log) {pl or '-'}; per "
                  f"added state (log-linear) {ex or '-'}."]
    camp = res.get("campaign", {})
    if camp:
        lines += ["", "## Campaign throughput (Example 1, methods: "
                  + ", ".join(camp["methods"]) + ")", "",
                  "Cold start: each worker process rebuilds the offline data.", "",
                  "| workers | runs per method | jobs | seconds | runs/s (all methods) | "
                  "jobs/s | violations | failures |", "|---|---|---|---|---|---|---|---|"]
        for r in camp["runs"]:
            lines.append(f"| {r['workers']} | {r['runs_per_method']} | {r['jobs']} | "
                         f"{r['seconds']:.1f} | {r['runs_per_s']:.2f} | {r['jobs_per_s']:.1f} "
                         f"| {r['violations']} | {r['failures']} |")
    if res.get("notes"):
        lines += ["", "## Notes", ""] + [f"- {n}" for n in res["notes"]]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------- suite
def run_suite(*, quick: bool = False, out: Path = Path("bench-out"),
              sections: Sequence[str] | None = None) -> Path:
    """Run the benchmark suite and write ``out/bench.json`` and ``out/bench.md``.

    Parameters
    ----------
    quick : bool
        Small sizes for CI smoke tests (about a minute on 2 cores); the full suite takes
        about ten minutes.
    out : Path
        Output directory (created).
    sections : sequence of str, optional
        Subset of ``("online", "offline", "scaling", "campaign")``; default all. ``online``
        needs ``offline`` (it reuses its tubes) and adds it when missing.

    Returns
    -------
    Path
        The path of ``bench.json``.

    Notes
    -----
    Figures only: no target is asserted; each target row says met or missed.
    """
    t0 = time.perf_counter()
    wanted = set(sections or ("online", "offline", "scaling", "campaign"))
    if "online" in wanted:
        wanted.add("offline")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    res: dict[str, Any] = {"quick": quick, "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
                           "machine": machine_info(), "online": {}, "offline": {},
                           "scaling": {"rows": [], "seed": _SEED, "per_config_budget_s": 0.0,
                                       "target_config_budget_s": 0.0,
                                       **{k: {"power_law_in_N": [], "exponential_in_nx": []}
                                          for k in ("fit_offline_s", "fit_facets_mean",
                                                    "fit_tables_bytes")}},
                           "notes": []}
    cases: dict[str, OnlineCase] = {}
    if "offline" in wanted:
        res["offline"], cases = bench_offline(quick=quick)
        if "skipped" in res["offline"]["example3"]:
            res["notes"].append("Example 3 skipped: " + res["offline"]["example3"]["skipped"])
    if "online" in wanted:
        res["online"] = bench_online(cases, quick=quick)
        res["notes"].append("RSTMPC is a reconstruction of Brunner et al. (see docs); it "
                            "applies to time-invariant systems only (skipped on Example 2).")
    if "scaling" in wanted:
        res["scaling"] = bench_scaling(quick=quick, total_budget=15.0 if quick else 330.0)
    if "campaign" in wanted:
        with tempfile.TemporaryDirectory(prefix="selftrig-bench-") as tmp:
            res["campaign"] = bench_campaign(quick=quick, workdir=Path(tmp))
    res["seconds"] = time.perf_counter() - t0
    res["targets"] = _target_rows(res, quick)
    path = write_json(out / "bench.json", res)
    (out / "bench.md").write_text(render_markdown(res))
    return path
