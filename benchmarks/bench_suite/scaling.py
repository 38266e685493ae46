"""Scaling section: seeded random systems over (n_x, n_u, N), each in a child process."""

from __future__ import annotations

import dataclasses
import logging
import multiprocessing as mp
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from selftrig.errors import EmptySetError

from ._util import (
    _CHILD_MEMORY_LIMIT,
    _MAX_SCALING_STATES,
    _SEED,
    _interior_start,
    _profile_exact,
    _stop_process,
    _time_decisions,
    _traced_peak,
    precomputed_bytes,
    random_problem,
)
from .records import Growth, GrowthInN, GrowthInNx, ScalingRow, ScalingSection, from_json

log = logging.getLogger("selftrig.bench")  # shown by the CLI's logging set-up


#: Full scaling grid of the issue: n_x, n_u, N.
SCALING_GRID = {"nx": (2, 4, 6, 8), "nu": (1, 2, 3), "N": (10, 50, 200)}

#: The grid of quick mode.
_QUICK_GRID = {"nx": (2, 4), "nu": (1, 2), "N": (10,)}


#: The configuration that carries the scaling targets.
_TARGET_CONFIG = (6, 2, 50)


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
                   "facets_per_step": facets,
                   **dataclasses.asdict(precomputed_bytes(ctrl))})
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
        msg: dict[str, Any] = {"status": "online", "online": dataclasses.asdict(timing.solve),
                               "online_infeasible": timing.infeasible_states,
                               "mean_hold": mean_hold}
        if (timing.solve.median_us or 0.0) > 1000.0:
            msg["online_profile"] = [dataclasses.asdict(r) for r in
                                     _profile_exact(ctrl, states[:10], 1).top[:6]]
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


def _run_config(nx: int, nu: int, N: int, budget: float) -> ScalingRow:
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
    return from_json(ScalingRow, row)


def _fit_growth(rows: Sequence[ScalingRow], key: str) -> Growth:
    """Fit ``key ~ c N^a`` per (n_x, n_u) and ``key ~ c g^{n_x}`` per (n_u, N) (ok rows)."""
    ok = [(r, v) for r in rows if (v := getattr(r, key)) is not None and v > 0
          and r.status in ("ok", "timeout (online)")]
    in_N: list[GrowthInN] = []
    for nx in sorted({r.nx for r, _ in ok}):
        for nu in sorted({r.nu for r, _ in ok}):
            pts = sorted((r.N, v) for r, v in ok if r.nx == nx and r.nu == nu)
            if len(pts) >= 2:
                a, logc = np.polyfit(np.log([p[0] for p in pts]), np.log([p[1] for p in pts]), 1)
                in_N.append(GrowthInN(nx=nx, nu=nu, exponent_N=float(a),
                                      c=float(np.exp(logc)), points=len(pts)))
    in_nx: list[GrowthInNx] = []
    for nu in sorted({r.nu for r, _ in ok}):
        for N in sorted({r.N for r, _ in ok}):
            pts = sorted((r.nx, v) for r, v in ok if r.nu == nu and r.N == N)
            if len(pts) >= 2:
                g, _ = np.polyfit([p[0] for p in pts], np.log([p[1] for p in pts]), 1)
                in_nx.append(GrowthInNx(nu=nu, N=N, factor_per_state=float(np.exp(g)),
                                        points=len(pts)))
    return Growth(power_law_in_N=in_N, exponential_in_nx=in_nx)


def bench_scaling(*, quick: bool, total_budget: float) -> ScalingSection:
    """Random systems over the grid, each configuration with its own time budget.

    A configuration is not started when one with the same n_u and n_x, N no larger failed
    (timeout, out of memory, error), since it could only be slower, or when the section's
    total budget is spent; such rows say why. More inputs are not assumed slower: the
    seeded systems differ per (n_x, n_u), and the 4-D ones with one input have 15x the
    facets of those with two or three (4x1x10: 523 facets per step, 4x2x10: 32).

    Parameters
    ----------
    quick : bool
        The small grid and 8 s per configuration (else the full grid, 40 s, 90 s for the
        target configuration n_x = 6, n_u = 2, N = 50).
    total_budget : float
        Seconds for the whole section; later configurations are skipped once spent.

    Returns
    -------
    ScalingSection
        One row per configuration (sorted by n_x, n_u, N) and the growth fits.
    """
    grid = _QUICK_GRID if quick else SCALING_GRID
    per_config = 8.0 if quick else 40.0
    t_start = time.perf_counter()
    rows: list[ScalingRow] = []
    timed_out: set[tuple[int, int, int]] = set()
    configs = [(nx, nu, N) for nx in grid["nx"] for nu in grid["nu"] for N in grid["N"]]
    if not quick and _TARGET_CONFIG in configs:  # the target row first, with a larger budget
        configs.remove(_TARGET_CONFIG)
        configs.insert(0, _TARGET_CONFIG)
    for nx, nu, N in configs:
        dominated = [c for c in timed_out if c[0] <= nx and c[1] == nu and c[2] <= N]
        spent = time.perf_counter() - t_start
        if dominated:
            c = min(dominated)
            rows.append(ScalingRow(nx=nx, nu=nu, N=N, status="skipped (n_x={}, n_u={}, "
                                   "N={} failed)".format(*c)))
            continue
        if spent >= total_budget:
            rows.append(ScalingRow(nx=nx, nu=nu, N=N,
                                   status="skipped (scaling section budget spent)"))
            continue
        budget = 90.0 if (nx, nu, N) == _TARGET_CONFIG else per_config
        budget = min(budget, max(5.0, total_budget - spent))
        row = _run_config(nx, nu, N, budget)
        log.info("scaling nx=%d nu=%d N=%d: %s (%.1f s)", nx, nu, N, row.status,
                 row.wall_s)
        if not row.status.startswith(("ok", "empty")):
            timed_out.add((nx, nu, N))
        rows.append(row)
    rows.sort(key=lambda r: (r.nx, r.nu, r.N))
    return ScalingSection(rows=rows, seed=_SEED, per_config_budget_s=per_config,
                          target_config_budget_s=90.0,
                          fit_offline_s=_fit_growth(rows, "offline_s"),
                          fit_facets_mean=_fit_growth(rows, "facets_mean"),
                          fit_tables_bytes=_fit_growth(rows, "tables_bytes"),
                          seconds=time.perf_counter() - t_start)
