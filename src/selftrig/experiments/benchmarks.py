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
* **inner** (#11) -- certified inner tubes (``compute_tube(problem, method="inner")``)
  against the exact tube where it finishes (Examples 1-2, seeded random systems with
  n_x = 2, 3, 4): volume ratio, radial coverage, and Algorithm 1 on both tubes on the same
  disturbance sequences (mean inter-sampling time, samplings, cost J), minimal horizons.
* **inner_scaling** (#11) -- inner tubes where the exact tube does not finish (n_x = 6, 10;
  n_x = 20 opt-in): offline time, rows, memory, online time, and a sandwich between Y_0
  and a lifted outer bound of X*_0 (:func:`lifted_outer`).
* **export** (#13) -- the exported C decision against the Python ``exact`` path
  (``benchmarks/bench_export.py`` of the source tree).
* **long_horizon** (#11) -- Example 1 at N = 100,000 with ``max_hold = 20``.
* **peers** (#16) -- ``benchmarks/bench_peers.py`` of the source tree when importable.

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

__all__ = ["SCALING_GRID", "SECTIONS", "TARGETS", "OnlineCase", "invariant_box_problem",
           "lifted_outer", "machine_info", "outer_ray_lengths", "radial_coverage",
           "random_problem", "render_markdown", "run_suite", "summary_table"]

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
    # issue #11 (inner tubes). "x (within)": |measured - 1| <= 1 - threshold.
    "inner_volume_median": ("inner: vol(Y_0)/vol(X*_0), median over random systems", 0.8,
                            "x (>=)"),
    "inner_hold_ex1": ("inner: mean inter-sampling time / exact, Example 1", 0.9,
                       "x (within)"),
    "inner_hold_ex2": ("inner: mean inter-sampling time / exact, Example 2", 0.9,
                       "x (within)"),
    "inner_offline_6": ("inner: n_x=6, n_u=2, N=50 offline (tube + controller)", 60.0, "s"),
    "inner_offline_10": ("inner: n_x=10, n_u=3, N=50 offline (tube + controller)", 300.0, "s"),
    "inner_online_10": ("inner: n_x=10, n_u=3, N=50 online exact median per decision", 1000.0,
                        "us"),
}


# ---------------------------------------------------------------------------- helpers
def _stop_process(proc: Any, recv: Any) -> None:
    """End a measurement subprocess (terminate, then kill) and close its pipe."""
    if proc.is_alive():
        proc.terminate()
    proc.join(5)
    if proc.is_alive():  # pragma: no cover - terminate ignored
        proc.kill()
        proc.join()
    recv.close()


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

        # the core class prints no "Running HiGHS" banner on construction (highspy.Highs does)
        h = getattr(highspy, "_Highs", highspy.Highs)()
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
    # a converged tube and the controller share objects between instants: count each once
    tube = sum(int(P.A.nbytes + P.b.nbytes) for P in {id(P): P for P in ctrl.sets}.values())
    tabs = {id(t): t for t in ctrl.tables.tables}.values()
    tables = sum(_nbytes(t) for t in tabs)
    rows = sum(int(t.A_u.shape[0]) for t in tabs)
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
    _stop_process(proc, recv)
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


# ---------------------------------------------------------------------------- inner tubes (#11)
#: Seeds of the inner-tube sections (random systems and closed-loop disturbances).
_INNER_SEED = 20261215
#: Rays of the radial coverage (seeded, uniform on the sphere).
_RAYS = 1000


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


def _ray_lengths(P: Any, c: NDArray[np.float64], D: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distance from ``c`` (inside P) to the boundary of the H-polytope P along each row of D."""
    ad = D @ P.A.T
    slack = np.maximum(P.b - P.A @ c, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(ad > 1e-14, slack[None, :] / np.where(ad > 1e-14, ad, 1.0), np.inf)
    return np.asarray(t.min(axis=1))


def _directions(n: int, rays: int, seed: int = _INNER_SEED) -> NDArray[np.float64]:
    D = np.random.default_rng([seed, n]).normal(size=(rays, n))
    return np.asarray(D / np.linalg.norm(D, axis=1, keepdims=True))


def radial_coverage(inner: Any, outer: Any, rays: int = _RAYS) -> NDArray[np.float64]:
    """Ray-length ratios inner/outer from the Chebyshev centre of ``inner`` (inner ⊆ outer).

    The centre of the inner set lies in both sets, so every ratio is in [0, 1] (1: no loss
    along that ray). ``rays`` seeded directions, uniform on the sphere.
    """
    c, _ = inner.chebyshev_ball()
    D = _directions(inner.dim, rays)
    return np.asarray(_ray_lengths(inner, c, D) / _ray_lengths(outer, c, D))


def lifted_outer(pb: Any, k: int) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                          NDArray[np.float64]]:
    """An outer bound of X*_k: ``{x : exists U, Mx x + Mu U <= m}`` (rows Mx, Mu, m).

    For x in X*_k the robust policy, run with the disturbance fixed at the Chebyshev
    centre w̄_j of W_j, gives an open-loop sequence u_k..u_{N-1} with u_j in U_j and
    ``A_j x_j + B_j u_j in X_{j+1} ⊖ W_j`` along the trajectory ``x_{j+1} = A_j x_j + B_j
    u_j + w̄_j`` (eq. (2): the successor set lies in X*_{j+1} ⊆ X_{j+1}); the lifted set of
    those constraints projects onto a superset of X*_k (direction: outer). Its support
    and ray lengths are LPs in the lifted space; the projection itself is never formed.
    """
    nx, nu, N = pb.nx, pb.nu, pb.N
    steps = N - k
    Phi = np.eye(nx)
    Gam = np.zeros((nx, steps * nu))
    off = np.zeros(nx)
    Mx, Mu, m = [pb.X[k].A], [np.zeros((pb.X[k].A.shape[0], steps * nu))], [pb.X[k].b]
    for j in range(k, N):
        i = j - k
        E = pb.U[j].A
        row = np.zeros((E.shape[0], steps * nu))
        row[:, i * nu:(i + 1) * nu] = E
        Mx.append(np.zeros((E.shape[0], nx)))
        Mu.append(row)
        m.append(pb.U[j].b)
        # x_{j+1} - w̄_j = A_j x_j + B_j u_j must lie in X_{j+1} ⊖ W_j
        wbar, _ = pb.W[j].chebyshev_ball()
        Gnext = pb.A[j] @ Gam
        Gnext[:, i * nu:(i + 1) * nu] += pb.B[j]
        Phi_n, off_n = pb.A[j] @ Phi, pb.A[j] @ off
        F, f = pb.X[j + 1].A, pb.X[j + 1].b
        f_t = f - np.asarray(pb.W[j].support(F), dtype=float)
        Mx.append(F @ Phi_n)
        Mu.append(F @ Gnext)
        m.append(f_t - F @ off_n)
        Phi, Gam, off = Phi_n, Gnext, off_n + wbar
    return np.vstack(Mx), np.vstack(Mu), np.concatenate(m)


def outer_ray_lengths(lifted: tuple[NDArray[np.float64], ...], c: NDArray[np.float64],
                      D: NDArray[np.float64]) -> NDArray[np.float64]:
    """Largest t with ``c + t d`` in the outer bound of :func:`lifted_outer` (one LP per d)."""
    from scipy.optimize import linprog

    Mx, Mu, m = lifted
    rhs = m - Mx @ c
    nU = Mu.shape[1]
    cost = np.zeros(1 + nU)
    cost[0] = -1.0
    out = np.full(D.shape[0], np.nan)
    bounds = [(0.0, None)] + [(None, None)] * nU
    for i, d in enumerate(D):
        res = linprog(cost, A_ub=np.hstack([(Mx @ d)[:, None], Mu]), b_ub=rhs, bounds=bounds,
                      method="highs")
        if res.status == 0:
            out[i] = res.x[0]
        elif res.status == 3:  # unbounded ray: the outer bound is not compact along d
            out[i] = np.inf
    return out


def _tables_bytes(ctrl: Any) -> dict[str, int]:
    """Bytes and rows of the controller's step tables, each shared table counted once."""
    seen: dict[int, Any] = {}
    for t in ctrl.tables.tables:
        seen.setdefault(id(t), t)
    return {"tables_bytes": sum(_nbytes(t) for t in seen.values()),
            "table_rows": sum(int(t.A_u.shape[0]) for t in seen.values()),
            "distinct_tables": len(seen), "instants": len(ctrl.tables.tables)}


def _closed_loop(tube: Any, pb: Any, *, x0: NDArray[np.float64], seeds: Sequence[int],
                 model: Any, stop: str = "horizon", terminal: Any = None,
                 Q: Any = None, R: Any = None) -> dict[str, Any]:
    """Closed-loop runs of Algorithm 1 (exact solver) on ``tube`` with seeded disturbances.

    The same ``seeds`` give the same disturbance sequences for every tube (the generator
    draws one w per step whatever the controller does), so exact and inner are compared
    on common random numbers.
    """
    from selftrig.control import SelfTriggeredController
    from selftrig.simulation import simulate

    ctrl = SelfTriggeredController(tube, solver="exact")
    steps = samplings = 0
    costs: list[float] = []
    failed = 0
    for s in seeds:
        rec = simulate(ctrl, pb, model, np.random.default_rng([_INNER_SEED, s]), x0=x0,
                       stop=stop, terminal=terminal, Q=Q, R=R)  # type: ignore[arg-type]
        failed += int(rec.failed)
        steps += int(rec.inputs.shape[0])
        samplings += len(rec.sampling_instants)
        costs.append(float(rec.cost))
    return {"runs": len(seeds), "failed": failed, "steps": steps, "samplings": samplings,
            "mean_inter_sampling": steps / max(1, samplings),
            "samplings_per_run": samplings / max(1, len(seeds)),
            "cost_mean": float(np.mean(costs)) if costs else None}


def _minimal_horizon(pb: Any, method: str, n_max: int,
                     complexity: int | None = None) -> int | None:
    """Smallest N <= n_max with x0 in the first set of the tube of horizon N (time-invariant)."""
    from selftrig.reachability import compute_tube

    for N in range(1, n_max + 1):
        try:
            tube = compute_tube(_with_horizon(pb, N), method=method,  # type: ignore[arg-type]
                                complexity=complexity)
        except (EmptySetError, InfeasibleProblemError):
            continue
        if bool(tube.sets[0].contains(pb.x0)):
            return N
    return None


def _conservatism_case(name: str, pb: Any, *, x0: NDArray[np.float64] | None, seeds: int,
                       model: Any, stop: str = "horizon", terminal: Any = None, Q: Any = None,
                       R: Any = None, horizon_search: bool = False, outer_rays: int = 0,
                       complexity: int | None = None) -> dict[str, Any]:
    """Exact against inner on one problem: sets (volume, coverage) and closed loop."""
    from selftrig.reachability import compute_tube

    row: dict[str, Any] = {"name": name, "nx": pb.nx, "nu": pb.nu, "N": pb.N,
                           "complexity": complexity}
    t0 = time.perf_counter()
    exact = compute_tube(pb)
    row["exact_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    try:
        inner = compute_tube(pb, method="inner", complexity=complexity)
    except (EmptySetError, InfeasibleProblemError) as exc:
        row["inner_s"] = time.perf_counter() - t0
        row["status"] = f"inner failed: {type(exc).__name__}: {' '.join(str(exc).split())[:160]}"
        return row
    row["inner_s"] = time.perf_counter() - t0
    try:
        ratios = [inner.sets[k].volume() / exact.sets[k].volume() for k in range(pb.N + 1)]
    except SelfTrigError as exc:  # volume() enumerates vertices; report, keep the rest
        row["volume_error"] = f"{type(exc).__name__}: {' '.join(str(exc).split())[:160]}"
        ratios = [math.nan]
    cov = radial_coverage(inner.sets[0], exact.sets[0])
    row.update({"status": "ok" if "volume_error" not in row else
                f"ok, volume failed ({row['volume_error']})",
                "volume_ratio_0": ratios[0], "volume_ratio_min": min(ratios),
                "coverage_median": float(np.median(cov)), "coverage_min": float(cov.min()),
                "rows_exact_0": int(exact.sets[0].n_constraints),
                "rows_inner_0": int(inner.sets[0].n_constraints)})
    if outer_rays:  # how loose the lifted outer bound of the scaling sandwich is, here
        c, _ = inner.sets[0].chebyshev_ball()
        D = _directions(pb.nx, outer_rays)
        o = outer_ray_lengths(lifted_outer(pb, 0), c, D)
        row["outer_rays"] = outer_rays
        row["sandwich_inner_median"] = float(np.nanmedian(_ray_lengths(inner.sets[0], c, D) / o))
        row["exact_over_outer_median"] = float(np.nanmedian(
            _ray_lengths(exact.sets[0], c, D) / o))
    if x0 is None:  # random systems: start inside Y_0 ⊆ X*_0, so both loops are feasible
        x0 = _interior_start(inner.sets[0], np.random.default_rng([_INNER_SEED, pb.nx, 3]))
    row["x0_in_inner"] = bool(inner.sets[0].contains(x0))
    if not row["x0_in_inner"]:
        # the problem's x0 is lost by Y_0: compare both tubes from the point of the segment
        # [c, x0] (c the Chebyshev centre of Y_0) 95 % of the way to the boundary of Y_0
        c, _ = inner.sets[0].chebyshev_ball()
        d = np.asarray(x0, dtype=float) - c
        t = float(_ray_lengths(inner.sets[0], c, (d / np.linalg.norm(d))[None, :])[0])
        x0 = c + 0.95 * t * d / np.linalg.norm(d)
        row["x0_used"] = x0.tolist()
    if seeds:
        kw = {"x0": x0, "seeds": range(seeds), "model": model, "stop": stop,
              "terminal": terminal, "Q": Q, "R": R}
        row["closed_loop"] = {"exact": _closed_loop(exact, pb, **kw),
                              "inner": _closed_loop(inner, pb, **kw)}
        e, i = (row["closed_loop"][m]["mean_inter_sampling"] for m in ("exact", "inner"))
        row["inter_sampling_ratio"] = i / e if e else None
    if horizon_search and pb.is_time_invariant and pb.x0 is not None:
        row["minimal_horizon"] = {m: _minimal_horizon(pb, m, 3 * pb.N, complexity) for m in
                                  ("exact", "inner")}
    return row


def bench_inner(*, quick: bool) -> dict[str, Any]:
    """The inner-tube conservatism table of issue #11 (where the exact tube finishes).

    Examples 1 (scenario, and the box-terminal variant of ``benchmarks/bench_inner.py``) and
    2, and seeded random systems with n_x = 2, 3, 4 (``random_problem`` and
    ``invariant_box_problem``): vol(Y_0)/vol(X*_0), radial coverage of X*_0 by Y_0 from the
    Chebyshev centre of Y_0 in 1,000 seeded directions, and Algorithm 1 (exact solver) on
    both tubes on the same disturbance sequences: mean inter-sampling time, samplings per
    run, cost J. Each random system runs in a child process with a time budget.
    """
    from selftrig.experiments.common import disturbance_model
    from selftrig.scenarios import build_problem, load
    from selftrig.sets import Polytope

    t_start = time.perf_counter()
    seeds = 5 if quick else 50
    outer_rays = 50 if quick else 200
    rows: list[dict[str, Any]] = []
    for name in ("example1", "example2"):
        built = build_problem(load(name))
        stop = built.scenario.simulation.get("stop", "horizon")
        pb = built.problem
        variants: list[tuple[str, Any, int | None]] = [(name, pb, None)]
        if name == "example1":
            # the scenario's terminal set is an epsilon-mRPI with 28 facets; the variant of
            # benchmarks/bench_inner.py (terminal box ±2) and twice the default complexity
            # show what the default inner method does with a simpler X_N / more rows
            box = _with_horizon(pb, pb.N, name="example1-box2")
            box = dataclasses.replace(box, X=(*box.X[:-1], Polytope.box([-2.0, -2.0],
                                                                        [2.0, 2.0])))
            variants += [("example1 (complexity 16)", pb, 16),
                         ("example1 (terminal box ±2)", box, None)]
        for label, problem, m in variants:
            rows.append(_conservatism_case(
                label, problem, x0=pb.x0, seeds=seeds, model=disturbance_model(built),
                stop=stop, terminal=problem.X[-1] if stop == "terminal" else None,
                Q=built.scenario.Q, R=built.scenario.R, horizon_search=not quick,
                outer_rays=outer_rays, complexity=m))
    configs: list[tuple[str, int, int, int, int]] = []
    n_seeds = 2 if quick else 4
    for nx in ((2,) if quick else (2, 3, 4)):
        nu = 2 if nx == 4 else 1
        for s in range(n_seeds):
            configs.append(("random", nx, nu, 10, s))
            configs.append(("invbox", nx, nu, 10, s))
    budget = 20.0 if quick else 120.0
    for kind, nx, nu, N, s in configs:
        row = _in_child(_conservatism_child, ((kind, nx, nu, N, s), 3 if quick else 20,
                                              outer_rays), budget)
        row.setdefault("name", f"{kind} n_x={nx} n_u={nu} N={N} seed {s}")
        row.update({"nx": nx, "nu": nu, "N": N, "kind": kind, "seed": s})
        rows.append(row)
    ok = [r for r in rows if r.get("status") == "ok"]
    rand = [r for r in ok if r.get("kind") is not None
            and not math.isnan(r.get("volume_ratio_0", math.nan))]
    by_kind = {k: float(np.median([r["volume_ratio_0"] for r in rand if r["kind"] == k]))
               for k in sorted({r["kind"] for r in rand})}
    return {"rows": rows, "seeds": seeds, "rays": _RAYS, "outer_rays": outer_rays,
            "median_volume_ratio_by_kind": by_kind,
            "median_volume_ratio_random": float(np.median([r["volume_ratio_0"] for r in rand]))
            if rand else None,
            "random_systems": len([r for r in rows if r.get("kind") is not None]),
            "random_ok": len(rand), "seconds": time.perf_counter() - t_start}


def _conservatism_child(config: tuple[str, int, int, int, int], seeds: int,
                        outer_rays: int) -> dict[str, Any]:
    """One random system of :func:`bench_inner` (run in a child process)."""
    kind, nx, nu, N, s = config
    from selftrig.simulation.disturbances import disturbance_from_name

    make = random_problem if kind == "random" else invariant_box_problem
    pb = make(nx, nu, N, _INNER_SEED + s)
    try:
        return _conservatism_case(f"{kind} n_x={nx} n_u={nu} N={N} seed {s}", pb, x0=None,
                                  seeds=seeds, model=disturbance_from_name("uniform"),
                                  outer_rays=outer_rays)
    except EmptySetError as exc:
        return {"status": f"exact tube empty (k={exc.step})"}


def _child_entry(conn: Any, fn: Callable[..., dict[str, Any]], args: tuple[Any, ...]) -> None:
    try:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (_CHILD_MEMORY_LIMIT, _CHILD_MEMORY_LIMIT))
    except (ImportError, ValueError, OSError):  # not POSIX or not permitted: no limit
        pass
    try:
        conn.send(fn(*args))
    except MemoryError as exc:
        conn.send({"status": f"out of memory: {str(exc)[:120]}"})
    except Exception as exc:  # reported in the table, the suite goes on
        conn.send({"status": f"error: {type(exc).__name__}: {' '.join(str(exc).split())[:200]}"})
    finally:
        conn.close()


def _in_child(fn: Callable[..., dict[str, Any]], args: tuple[Any, ...],
              budget: float) -> dict[str, Any]:
    """``fn(*args)`` in a child process; ``{"status": "timeout"}`` after ``budget`` seconds."""
    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    ctx: Any = mp.get_context(method)
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child_entry, args=(send, fn, args), daemon=True)
    t0 = time.perf_counter()
    proc.start()
    send.close()
    out: dict[str, Any]
    try:
        out = recv.recv() if recv.poll(budget) else {"status": f"timeout ({budget:.0f} s)"}
    except EOFError:
        out = {"status": f"crashed (exit code {proc.exitcode})"}
    _stop_process(proc, recv)
    out["wall_s"] = time.perf_counter() - t0
    return out


#: Inner scaling configurations: (kind, n_x, n_u, N, budget seconds, mode).
_INNER_SCALING = (("random", 6, 2, 50, 240.0, "quick"), ("invbox", 6, 2, 50, 240.0, "full"),
                  ("random", 10, 3, 50, 600.0, "full"), ("invbox", 10, 3, 50, 600.0, "full"),
                  ("invbox", 20, 3, 20, 1500.0, "n20"))


def _inner_scaling_child(kind: str, nx: int, nu: int, N: int, rays: int) -> dict[str, Any]:
    """Inner tube + controller of one system: times, rows, memory, online, sandwich."""
    from selftrig.control import SelfTriggeredController
    from selftrig.reachability import compute_tube
    from selftrig.simulation import simulate
    from selftrig.simulation.disturbances import disturbance_from_name

    make = random_problem if kind == "random" else invariant_box_problem
    pb = make(nx, nu, N, _SEED if kind == "random" else _INNER_SEED)
    row: dict[str, Any] = {}
    t0 = time.perf_counter()
    try:
        tube = compute_tube(pb, method="inner")
    except (EmptySetError, InfeasibleProblemError) as exc:
        return {"status": f"inner chain empty: {' '.join(str(exc).split())[:160]}",
                "tube_s": time.perf_counter() - t0}
    t_tube = time.perf_counter() - t0
    t0 = time.perf_counter()
    ctrl = SelfTriggeredController(tube, solver="exact")
    t_ctrl = time.perf_counter() - t0
    rows = [int(P.n_constraints) for P in tube.sets]
    step_s = [float(s.seconds) for s in tube.stats]
    row.update({"status": "ok", "tube_s": t_tube, "controller_s": t_ctrl,
                "offline_s": t_tube + t_ctrl, "rows_mean": float(np.mean(rows)),
                "rows_max": max(rows), "step_s_median": float(np.median(step_s))
                if step_s else t_tube / N, "step_s_max": max(step_s) if step_s else None,
                "tube_bytes": precomputed_bytes(ctrl)["tube_bytes"], **_tables_bytes(ctrl)})
    rng = np.random.default_rng([_INNER_SEED, nx, nu, N])
    states: list[tuple[int, NDArray[np.float64]]] = []
    steps = 0
    for run in range(2):
        x0 = _interior_start(tube.sets[0], rng)
        rec = simulate(ctrl, pb, disturbance_from_name("uniform"),
                       np.random.default_rng([_INNER_SEED, run]), x0=x0, stop="horizon")
        steps += int(rec.inputs.shape[0])
        states += [(int(k), rec.states[k]) for k in rec.sampling_instants if k < N]
    row["mean_inter_sampling"] = steps / max(1, len(states))
    if len(states) > _MAX_SCALING_STATES:
        pick = np.linspace(0, len(states) - 1, _MAX_SCALING_STATES).round().astype(int)
        states = [states[i] for i in pick]
    row["online"] = _time_decisions(ctrl, states, 3)["solve"]
    if rays:
        c, _ = tube.sets[0].chebyshev_ball()
        D = _directions(nx, rays)
        t0 = time.perf_counter()
        outer = outer_ray_lengths(lifted_outer(pb, 0), c, D)
        cov = _ray_lengths(tube.sets[0], c, D) / outer
        row["sandwich"] = {"rays": rays, "coverage_median": float(np.nanmedian(cov)),
                           "coverage_min": float(np.nanmin(cov)),
                           "coverage_p10": float(np.nanpercentile(cov, 10)),
                           "failed_lps": int(np.isnan(cov).sum()),
                           "seconds": time.perf_counter() - t0}
    return row


def bench_inner_scaling(*, quick: bool, n20: bool = False) -> dict[str, Any]:
    """The inner-tube scaling table of issue #11 (systems where the exact tube does not finish).

    Per configuration, in a child process with a budget: inner tube seconds (target: n_x = 6,
    n_u = 2, N = 50 within 60 s; n_x = 10, n_u = 3, N = 50 within 5 min), controller set-up,
    rows per set, time per step, precomputed bytes (shared tables counted once), online
    ``exact`` decision time (median over the sampling states of 2 closed-loop runs, target
    1 ms at n_x = 10), and the sandwich Y_0 ⊆ X*_0 ⊆ O_0 with O_0 the lifted outer bound of
    :func:`lifted_outer`: the radial coverage ray(Y_0) / ray(O_0) is a lower bound on the
    coverage of X*_0 by Y_0.
    """
    t_start = time.perf_counter()
    rows = []
    for kind, nx, nu, N, budget, mode in _INNER_SCALING:
        row: dict[str, Any] = {"kind": kind, "nx": nx, "nu": nu, "N": N, "budget_s": budget}
        if (mode == "full" and quick) or (mode == "n20" and not n20):
            row["status"] = "skipped (" + ("full mode only" if mode == "full" else
                                           "opt-in: run_suite(n20=True) or "
                                           "SELFTRIG_BENCH_N20=1") + ")"
            rows.append(row)
            continue
        rays = 0 if mode == "n20" else (50 if quick else _RAYS)
        row.update(_in_child(_inner_scaling_child, (kind, nx, nu, N, rays), budget))
        log.info("inner scaling %s nx=%d nu=%d N=%d: %s (%.1f s)", kind, nx, nu, N,
                 row["status"], row["wall_s"])
        rows.append(row)
    return {"rows": rows, "seconds": time.perf_counter() - t_start}


# ---------------------------------------------------------------------------- long horizon (#11)
def bench_long_horizon(*, quick: bool) -> dict[str, Any]:
    """Example 1 (time-invariant) at N = 100,000: tube seconds, distinct sets, max_hold set-up.

    A time-invariant tube converges (X*_k = X*_{k+1} from some k on) and the tube keeps
    one object per distinct set; the controller with ``max_hold = 20`` keeps one table
    per distinct window. Quick mode: N = 10,000.
    """
    from selftrig.control import SelfTriggeredController
    from selftrig.reachability import compute_tube
    from selftrig.scenarios import build_problem, load

    N = 10_000 if quick else 100_000
    pb = _with_horizon(build_problem(load("example1")).problem, N, name=f"example1-N{N}")
    t0 = time.perf_counter()
    tube = compute_tube(pb)
    t_tube = time.perf_counter() - t0
    t0 = time.perf_counter()
    ctrl = SelfTriggeredController(tube, solver="exact", max_hold=20)
    t_ctrl = time.perf_counter() - t0
    t0 = time.perf_counter()
    for k in (0, N // 2, N - 25):
        ctrl.decide(k, np.asarray(pb.x0, dtype=float))
    t_dec = (time.perf_counter() - t0) / 3
    return {"N": N, "tube_s": t_tube, "distinct_sets": len({id(P) for P in tube.sets}),
            "sets": len(tube.sets), "controller_s": t_ctrl, "max_hold": 20,
            "decide_s": t_dec, **_tables_bytes(ctrl)}


# ---------------------------------------------------------------------------- repo benchmarks
def _repo_benchmark(name: str) -> Any:
    """Import ``benchmarks/<name>.py`` of the source tree (None when not present)."""
    import importlib.util
    import sys

    root = Path(__file__).resolve().parents[3]
    path = root / "benchmarks" / f"{name}.py"
    if not path.is_file():
        return None
    if str(root) not in sys.path:  # bench_export imports tests.export.conftest
        sys.path.insert(0, str(root))
    mod_name = f"_selftrig_bench_{name}"
    if mod_name in sys.modules:
        return sys.modules[mod_name]
    spec = importlib.util.spec_from_file_location(mod_name, path)
    if spec is None or spec.loader is None:
        return None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[mod_name] = mod  # dataclasses look their module up while the body runs
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        del sys.modules[mod_name]
        raise
    return mod


def bench_export(*, quick: bool, workdir: Path | None = None) -> dict[str, Any]:
    """C export of issue #13 through ``benchmarks/bench_export.py`` (same run, same states).

    C decision time per call against the Python ``exact`` path, batch M(x) throughput, code
    and data size, Examples 1-3 (quick: Example 1, small sizes). Skipped with the reason
    when the source tree, the exporter or a C compiler is missing.
    """
    try:
        mod = _repo_benchmark("bench_export")
    except Exception as exc:  # an import error of a file being written: skip visibly
        return {"skipped": f"benchmarks/bench_export.py failed to import: {type(exc).__name__}:"
                           f" {' '.join(str(exc).split())[:200]}"}
    if mod is None:
        return {"skipped": "benchmarks/bench_export.py not found (not a source checkout)"}
    if mod.find_c_compiler() is None:
        return {"skipped": "no C compiler found"}
    kw = (dict(n_states=100, reps=100, grid=20_000, py_states=20) if quick else
          dict(n_states=2000, reps=1000, grid=4_000_000, py_states=300))
    rows = []
    t0 = time.perf_counter()
    try:
        ctrls = mod._controllers()
    except Exception as exc:
        return {"skipped": f"controllers of bench_export failed: {type(exc).__name__}: "
                           f"{' '.join(str(exc).split())[:200]}"}
    for name, ctrl in ctrls.items():
        if quick and name != "example1":
            continue
        try:
            rows.append(mod.bench(name, ctrl, workdir=workdir, **kw))
        except Exception as exc:  # reported per example
            rows.append({"example": name, "error": f"{type(exc).__name__}: "
                                                   f"{' '.join(str(exc).split())[:200]}"})
    return {"rows": rows, "settings": kw, "cflags": "-O2", "seconds": time.perf_counter() - t0}


def bench_peers(*, quick: bool) -> dict[str, Any]:
    """Peer geometry table through ``benchmarks/bench_peers.py`` when present and importable."""
    try:
        mod = _repo_benchmark("bench_peers")
    except Exception as exc:
        return {"skipped": f"benchmarks/bench_peers.py failed to import: {type(exc).__name__}: "
                           f"{' '.join(str(exc).split())[:200]}"}
    if mod is None or not hasattr(mod, "run_peer_benchmark"):
        return {"skipped": "benchmarks/bench_peers.py not found or without run_peer_benchmark"}
    dims, repeats = ((2,), 3) if quick else ((2, 3, 4, 5), 7)
    t0 = time.perf_counter()
    try:
        res = mod.run_peer_benchmark(dims, repeats, 0)
        table = res.table()
    except Exception as exc:
        return {"skipped": f"run_peer_benchmark failed: {type(exc).__name__}: "
                           f"{' '.join(str(exc).split())[:200]}"}
    return {"dims": list(dims), "repeats": repeats, "peers": dict(res.peers),
            "table": table, "seconds": time.perf_counter() - t0}


# ---------------------------------------------------------------------------- targets
def _target_rows(res: dict[str, Any], quick: bool) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []

    def add(key: str, value: float | None, note: str = "", higher_is_better: bool = False,
            ) -> None:
        desc, thr, unit = TARGETS[key]
        if value is None:
            status = "not measured"
        elif "(within)" in unit:
            status = "met" if abs(value - 1.0) <= 1.0 - thr + 1e-12 else "missed"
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
    inner = res.get("inner") or {}
    if "skipped" in inner:
        inner = {}
    add("inner_volume_median", inner.get("median_volume_ratio_random"),
        f"{inner.get('random_ok', 0)} of {inner.get('random_systems', 0)} random systems "
        "finished" if inner else "not run", higher_is_better=True)
    for key, ex in (("inner_hold_ex1", "example1"), ("inner_hold_ex2", "example2")):
        r: dict[str, Any] = next((r for r in inner.get("rows", []) if r.get("name") == ex), {})
        note = r.get("status", "not run")
        if r.get("closed_loop"):
            cl = r["closed_loop"]
            note = (f"{cl['inner']['mean_inter_sampling']:.2f} vs "
                    f"{cl['exact']['mean_inter_sampling']:.2f} steps, {cl['exact']['runs']} runs")
        others = [f"{v['name']}: {v['inter_sampling_ratio']:.3f}" for v in inner.get("rows", [])
                  if v.get("name", "").startswith(ex + " (") and v.get("inter_sampling_ratio")]
        if others:
            note += "; " + ", ".join(others)
        if r.get("x0_used"):
            note += "; from a point of Y_0 (x0 is not in Y_0)"
        add(key, r.get("inter_sampling_ratio"), note)
    sc_rows: list[dict[str, Any]] = (res.get("inner_scaling") or {}).get("rows", [])

    def scaling_row(cfg: tuple[str, int, int, int]) -> dict[str, Any]:
        return next((r for r in sc_rows if (r["kind"], r["nx"], r["nu"], r["N"]) == cfg), {})

    for key, cfg in (("inner_offline_6", ("random", 6, 2, 50)),
                     ("inner_offline_10", ("random", 10, 3, 50))):
        r6 = scaling_row(cfg)
        add(key, r6.get("offline_s"), f"{cfg[0]} system: {r6.get('status', 'not run')}")
    r10 = scaling_row(("random", 10, 3, 50))
    add("inner_online_10", (r10.get("online") or {}).get("median_us"),
        f"random system: {r10.get('status', 'not run')}")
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
             f"selftrig {v['selftrig']}.", "",
             "Load average (1/5/15 min, `os.getloadavg`) at the start and after each section: "
             + "; ".join(f"{k} {_load_str(x)}" for k, x in res.get("load", {}).items()) + ".",
             "", "## Targets", "",
             "| target | measured | target value | status | note |", "|---|---|---|---|---|"]
    for t in res["targets"]:
        unit = t["unit"].replace(" (>=)", "").replace(" (within)", "")
        cmp = ">=" if "(>=)" in t["unit"] else "<="
        if "(within)" in t["unit"]:
            lines.append(f"| {t['target']} | {_f(t['measured'])} {unit} | 1 ± "
                         f"{1 - t['threshold']:g} {unit} | **{t['status']}** | {t['note']} |")
            continue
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
    lines += _render_issue11(res)
    if res.get("notes"):
        lines += ["", "## Notes", ""] + [f"- {n}" for n in res["notes"]]
    return "\n".join(lines) + "\n"


def _load_str(load: Any) -> str:
    return "-" if not load else " / ".join(f"{x:.2f}" for x in load)


def summary_table(res: dict[str, Any]) -> str:
    """The target rows as a fixed-width text table (what ``bench`` shows at the end)."""
    lines = [f"{'target':72} {'measured':>12} {'target':>12}  status"]
    for t in res["targets"]:
        unit = t["unit"].split(" (")[0]
        kind = t["unit"].split(" ")[-1]
        goal = (f"1 ± {1 - t['threshold']:g}" if kind == "(within)" else
                f"{'>=' if kind == '(>=)' else '<='} {t['threshold']:g}")
        lines.append(f"{t['target'][:72]:72} {_f(t['measured']):>9} {unit:2} "
                     f"{goal:>9} {unit:2}  {t['status']}")
    loads = [v for v in res.get("load", {}).values() if v]
    lines.append(f"load average (1/5/15 min) at the end: "
                 f"{_load_str(loads[-1] if loads else _load_average())}; suite "
                 f"{res['seconds']:.0f} s")
    return "\n".join(lines)


def _render_issue11(res: dict[str, Any]) -> list[str]:
    """Markdown of the inner-tube, long-horizon, export and peer sections."""
    lines: list[str] = []
    load = res.get("load", {})
    for key in ("inner", "inner_scaling", "long_horizon"):
        if "skipped" in (res.get(key) or {}):
            lines += ["", f"## {key}: skipped", "", res[key]["skipped"]]
    inner = res.get("inner")
    if inner and "skipped" not in inner:
        lines += ["", "## Inner tubes (#11): conservatism where the exact tube finishes", "",
                  f"Load average (1/5/15 min) after this section: "
                  f"{_load_str(load.get('inner'))}. `compute_tube(problem, method=\"inner\")` "
                  f"(default complexity 4 n_x rows) against `compute_tube(problem)`. Coverage: "
                  f"ray length to the boundary of Y_0 over that of X*_0, from the Chebyshev "
                  f"centre of Y_0, {inner['rays']} seeded directions. Closed loop: Algorithm 1 "
                  f"(solver `exact`) on each tube, the same seeded disturbance sequences "
                  f"({inner['seeds']} runs per example, fewer per random system), random "
                  f"systems started 90 % of the way from the centre of Y_0 to its boundary. "
                  f"Hold = mean inter-sampling time (steps / samplings).", "",
                  "| problem | n_x | n_u | N | status | vol Y_0/X*_0 | min_k vol ratio | "
                  "coverage median / min | rows X*_0 / Y_0 | exact [s] | inner [s] | "
                  "hold exact / inner | samplings per run exact / inner | J exact / inner | "
                  "minimal N exact / inner | outer check: Y_0 / O_0, X*_0 / O_0 |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in inner["rows"]:
            cl = r.get("closed_loop") or {}
            e, i = cl.get("exact", {}), cl.get("inner", {})
            mh = r.get("minimal_horizon") or {}
            fails = sum(int(x.get("failed", 0)) for x in (e, i))
            st = r.get("status", "-")
            if fails:
                st += f" ({fails} failed runs)"
            if r.get("x0_in_inner") is False:
                st += " (x0 not in Y_0: closed loop from the point of [c, x0] 95 % of the way " \
                      "to the boundary of Y_0)"
            lines.append(
                f"| {r['name']} | {r['nx']} | {r['nu']} | {r['N']} | {st[:120]} | "
                f"{_f(r.get('volume_ratio_0'))} | {_f(r.get('volume_ratio_min'))} | "
                f"{_f(r.get('coverage_median'))} / {_f(r.get('coverage_min'))} | "
                f"{_f(r.get('rows_exact_0'))} / {_f(r.get('rows_inner_0'))} | "
                f"{_f(r.get('exact_s'))} | {_f(r.get('inner_s'))} | "
                f"{_f(e.get('mean_inter_sampling'))} / {_f(i.get('mean_inter_sampling'))} | "
                f"{_f(e.get('samplings_per_run'))} / {_f(i.get('samplings_per_run'))} | "
                f"{_f(e.get('cost_mean'), '.4g')} / {_f(i.get('cost_mean'), '.4g')} | "
                f"{_f(mh.get('exact'))} / {_f(mh.get('inner'))} | "
                f"{_f(r.get('sandwich_inner_median'))}, {_f(r.get('exact_over_outer_median'))} |")
        lines += ["", f"Median vol(Y_0)/vol(X*_0) over the random systems that finished "
                  f"({inner['random_ok']} of {inner['random_systems']}): "
                  f"{_f(inner.get('median_volume_ratio_random'))} (by kind: "
                  + ", ".join(f"{k} {_f(v)}" for k, v in
                              inner.get("median_volume_ratio_by_kind", {}).items())
                  + f"). Outer check: median over {inner.get('outer_rays')} rays of the ray "
                  "length ratio to the lifted outer bound O_0 of the scaling sandwich, for Y_0 "
                  "and for X*_0: how loose O_0 is where the exact set is known."]
    sc = res.get("inner_scaling")
    if sc and "skipped" not in sc:
        lines += ["", "## Inner tubes (#11): scaling where the exact tube does not finish", "",
                  f"Load average after this section: {_load_str(load.get('inner_scaling'))}. "
                  "`random`: `random_problem` (the exact scaling systems, seed 20240611); "
                  "`invbox`: a random system with a known robust control invariant box (its "
                  "exact tube is non-empty at every k). Offline = inner tube + "
                  "`SelfTriggeredController(tube)`. Memory: tube arrays + step tables, each "
                  "shared object counted once. Online: `exact` solver, per-state median of 3 "
                  f"repeats over (at most {_MAX_SCALING_STATES}) sampling states of 2 "
                  "closed-loop runs. Sandwich: Y_0 ⊆ X*_0 ⊆ O_0 with O_0 the lifted outer bound "
                  "(nominal trajectory at the centre of W, X_{j+1} ⊖ W_j; one LP per ray); "
                  "ray(Y_0)/ray(O_0) is a lower bound on the radial coverage of X*_0 by Y_0.",
                  "", "| system | n_x | n_u | N | status | offline [s] | inner tube [s] | "
                  "controller [s] | s per step median / max | rows per set mean / max | "
                  "precomputed [MiB] (distinct tables / instants) | online median / p95 [us] "
                  "| hold | sandwich coverage median / p10 / min (rays) |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in sc["rows"]:
            on = r.get("online") or {}
            sw = r.get("sandwich") or {}
            mem = None if r.get("tables_bytes") is None else r["tables_bytes"] + r["tube_bytes"]
            lines.append(
                f"| {r['kind']} | {r['nx']} | {r['nu']} | {r['N']} | {r['status'][:100]} | "
                f"{_f(r.get('offline_s'))} | {_f(r.get('tube_s'))} | "
                f"{_f(r.get('controller_s'))} | {_f(r.get('step_s_median'))} / "
                f"{_f(r.get('step_s_max'))} | {_f(r.get('rows_mean'), '.1f')} / "
                f"{_f(r.get('rows_max'))} | {_mib(mem)} ({_f(r.get('distinct_tables'))} / "
                f"{_f(r.get('instants'))}) | {_f(on.get('median_us'), '.0f')} / "
                f"{_f(on.get('p95_us'), '.0f')} | {_f(r.get('mean_inter_sampling'))} | "
                f"{_f(sw.get('coverage_median'))} / {_f(sw.get('coverage_p10'))} / "
                f"{_f(sw.get('coverage_min'))} ({_f(sw.get('rays'))}) |")
    lh = res.get("long_horizon")
    if lh and "skipped" not in lh:
        lines += ["", "## Long horizon (#11)", "",
                  f"Example 1 (time-invariant) at N = {lh['N']:,}; load average after this "
                  f"section: {_load_str(load.get('long_horizon'))}.", "",
                  "| N | compute_tube [s] | distinct set objects / sets | controller set-up "
                  "max_hold = 20 [s] | distinct tables / instants | table rows | tables "
                  "[MiB] | decide [us] |", "|---|---|---|---|---|---|---|---|",
                  f"| {lh['N']:,} | {lh['tube_s']:.3g} | {lh['distinct_sets']} / {lh['sets']:,} "
                  f"| {lh['controller_s']:.3g} | {lh['distinct_tables']} / {lh['instants']:,} | "
                  f"{lh['table_rows']} | {_mib(lh['tables_bytes'])} | "
                  f"{1e6 * lh['decide_s']:.0f} |"]
    ex = res.get("export")
    if ex:
        lines += ["", "## C export (#13)", ""]
        if "skipped" in ex:
            lines.append(f"Skipped: {ex['skipped']}")
        else:
            st = ex["settings"]
            lines += [f"`benchmarks/bench_export.py` (C built with {ex['cflags']}); load average "
                      f"after this section: {_load_str(load.get('export'))}. C: median over "
                      f"{st['n_states']} states in X*_0 of a timing loop of {st['reps']} calls "
                      f"inside C; Python: `controller.decide` (solver `exact`), best of 3 x 20 "
                      f"calls on {st['py_states']} of the same states, same run. Batch: "
                      "`hold_batch` over the grid points inside X*_0. Sizes: `size` of the "
                      "object files (tables are .rodata).", "",
                      "| example | n_x | n_u | N | rows (k=0) | C decide median / p90 [us] | "
                      "Python exact [us] | speed-up | batch M(x) [M states/s] | code [B] | "
                      "data [B] |", "|---|---|---|---|---|---|---|---|---|---|---|"]
            for r in ex["rows"]:
                if "error" in r:
                    lines.append(f"| {r['example']} | error: {r['error'][:120]} ||||||||||")
                    continue
                lines.append(
                    f"| {r['example']} | {r['nx']} | {r['nu']} | {r['N']} | {r['rows_k0']} | "
                    f"{1e6 * r['c_decide_median_s']:.3f} / {1e6 * r['c_decide_p90_s']:.3f} | "
                    f"{1e6 * r['python_decide_median_s']:.1f} | {r['speedup']:.0f} x | "
                    f"{r['hold_batch_states_per_s'] / 1e6:.2f} ({r['grid_states']:,} states) "
                    f"| {r['code_bytes']:,} | {r['data_bytes']:,} |")
    pe = res.get("peers")
    if pe:
        lines += ["", "## Peer geometry libraries (#16)", ""]
        if "skipped" in pe:
            lines.append(f"Skipped: {pe['skipped']}")
        else:
            lines += [f"`benchmarks/bench_peers.py`, dims {pe['dims']}, {pe['repeats']} "
                      f"repeats; peers: " + ", ".join(f"{k} {v}" for k, v in pe["peers"].items())
                      + f"; load average after this section: {_load_str(load.get('peers'))}.",
                      "", "```", pe["table"].rstrip(), "```"]
    return lines


# ---------------------------------------------------------------------------- suite
#: Every section of the suite, in the order they run.
SECTIONS = ("offline", "online", "scaling", "campaign", "inner", "inner_scaling", "export",
            "long_horizon", "peers")


def _load_average() -> list[float] | None:
    try:
        return [float(x) for x in os.getloadavg()]
    except (AttributeError, OSError):  # not available on this platform
        return None


def run_suite(*, quick: bool = False, out: Path = Path("bench-out"),
              sections: Sequence[str] | None = None, n20: bool | None = None) -> Path:
    """Run the benchmark suite and write ``out/bench.json`` and ``out/bench.md``.

    Parameters
    ----------
    quick : bool
        Small sizes for CI smoke tests (under a minute on 2 cores); the full suite takes
        20-30 minutes.
    out : Path
        Output directory (created). Nothing is written elsewhere: scratch files (campaign
        runs, exported C sources) go to ``out/tmp`` and are removed at the end.
    sections : sequence of str, optional
        Subset of :data:`SECTIONS`; default all. ``online`` needs ``offline`` (it reuses
        its tubes) and adds it when missing.
    n20 : bool, optional
        Also run the inner tube of n_x = 20, N = 20 (about 10 minutes). Default: the
        environment variable ``SELFTRIG_BENCH_N20`` (``1`` to opt in), else False.

    Returns
    -------
    Path
        The path of ``bench.json``.

    Notes
    -----
    Figures only: no target is asserted; each target row says met or missed. The load
    average (``os.getloadavg``) is recorded at the start and at the end of each section,
    since the machine may be shared.
    """
    t0 = time.perf_counter()
    wanted = set(sections or SECTIONS)
    unknown = wanted - set(SECTIONS)
    if unknown:
        from selftrig.errors import InvalidInputError

        raise InvalidInputError(f"`sections` must be a subset of {SECTIONS}; got "
                                f"{sorted(unknown)}")
    if "online" in wanted:
        wanted.add("offline")
    if n20 is None:
        n20 = os.environ.get("SELFTRIG_BENCH_N20", "") == "1"
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    scratch = out / "tmp"
    scratch.mkdir(exist_ok=True)
    res: dict[str, Any] = {"quick": quick, "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
                           "machine": machine_info(), "online": {}, "offline": {},
                           "scaling": {"rows": [], "seed": _SEED, "per_config_budget_s": 0.0,
                                       "target_config_budget_s": 0.0,
                                       **{k: {"power_law_in_N": [], "exponential_in_nx": []}
                                          for k in ("fit_offline_s", "fit_facets_mean",
                                                    "fit_tables_bytes")}},
                           "notes": [], "load": {"start": _load_average()}, "n20": n20}
    cases: dict[str, OnlineCase] = {}

    def done(section: str) -> None:
        res["load"][section] = _load_average()
        log.info("bench: %s done at %.0f s (load %s)", section, time.perf_counter() - t0,
                 res["load"][section])

    def guarded(name: str, run: Callable[[], Any]) -> Any:
        """Run one section; a failure is logged and recorded, the other sections still run."""
        try:
            return run()
        except Exception as exc:
            log.exception("bench: section %s failed", name)
            res["notes"].append(f"section {name} failed: {type(exc).__name__}: "
                                f"{' '.join(str(exc).split())[:300]}")
            return None
        finally:
            done(name)

    def campaign() -> dict[str, Any]:
        with tempfile.TemporaryDirectory(prefix="campaign-", dir=scratch) as tmp:
            return bench_campaign(quick=quick, workdir=Path(tmp))

    try:
        if "offline" in wanted:
            got = guarded("offline", lambda: bench_offline(quick=quick))
            if got is not None:
                res["offline"], cases = got
                if "skipped" in res["offline"]["example3"]:
                    res["notes"].append("Example 3 skipped: "
                                        + res["offline"]["example3"]["skipped"])
        if "online" in wanted and cases:
            res["online"] = guarded("online", lambda: bench_online(cases, quick=quick)) or {}
            res["notes"].append("RSTMPC is a reconstruction of Brunner et al. (see docs); it "
                                "applies to time-invariant systems only (skipped on Example 2).")
        if "scaling" in wanted:
            res["scaling"] = guarded("scaling", lambda: bench_scaling(
                quick=quick, total_budget=15.0 if quick else 330.0)) or res["scaling"]
        if "campaign" in wanted:
            got = guarded("campaign", campaign)
            if got is not None:
                res["campaign"] = got
        issue11: list[tuple[str, Callable[[], dict[str, Any]]]] = [
            ("inner", lambda: bench_inner(quick=quick)),
            ("inner_scaling", lambda: bench_inner_scaling(quick=quick, n20=n20)),
            ("export", lambda: bench_export(quick=quick, workdir=scratch)),
            ("long_horizon", lambda: bench_long_horizon(quick=quick)),
            ("peers", lambda: bench_peers(quick=quick))]
        for name, run in issue11:
            if name in wanted:
                res[name] = guarded(name, run) or {"skipped": "section failed (see Notes)"}
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    res["seconds"] = time.perf_counter() - t0
    res["targets"] = _target_rows(res, quick)
    path = write_json(out / "bench.json", res)
    (out / "bench.md").write_text(render_markdown(res))
    log.info("bench summary\n%s", summary_table(res))
    return path
