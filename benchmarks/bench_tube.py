"""Benchmark of compute_tube (Lemma 4.1): facets per step and seconds.

Runs Examples 1 and 2 of the paper (Example 1 with the compact test target box ±2, since
the mRPI terminal set comes from selftrig.invariant; Example 2 with the runnable terminal
box ±0.1) and seeded random stabilisable systems, then prints tables and a power-law fit
seconds ~ c N^a per (n_x, n_u).

Usage::

    python benchmarks/bench_tube.py            # default grid (a few minutes)
    python benchmarks/bench_tube.py --quick    # N in {10}, n_x <= 4
    python benchmarks/bench_tube.py --full     # N in {10, 25, 50}, n_x 2..6, n_u 1..3
    # A/B against another source tree (e.g. the session-2 code), interleaved, one child
    # process per run, sets compared by mutual inclusion:
    mkdir -p /tmp/old_s2 && git archive 1d483a3 src benchmarks | tar -x -C /tmp/old_s2
    python benchmarks/bench_tube.py --ab /tmp/old_s2/src --configs 4x1x10,4x2x10 --rounds 2
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_suite import random_problem

from selftrig.errors import EmptySetError
from selftrig.reachability import compute_tube
from selftrig.sets import Polytope
from selftrig.systems import Problem

SEED = 20240611


def example1(N: int = 10) -> Problem:
    """Example 1 (erratum B = [0.5; 1]) with terminal box ±2."""
    return Problem.time_invariant(
        np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.5], [1.0]]),
        U=Polytope.box([-4.5], [4.5]), W=Polytope.box([-0.25, -0.25], [0.25, 0.25]),
        X=Polytope.box([-20.0, -8.0], [20.0, 8.0]),
        terminal=Polytope.box([-2.0, -2.0], [2.0, 2.0]), horizon=N, x0=[10.0, 6.0])


def example2(h: float = 0.1) -> Problem:
    """Example 2 with terminal box ±h (h = 0.01 as printed is infeasible)."""
    A1 = np.array([[1.0, 1.0], [0.0, 1.0]])
    A2 = np.array([[1.0, 0.0], [1.0, 0.0]])
    B = np.array([[1.0], [0.5]])
    return Problem(A=(A1,) * 6 + (A2,) * 4, B=(B,) * 10,
                   U=(Polytope.box([-1.0], [1.0]),) * 6 + (Polytope.box([-0.2], [0.2]),) * 4,
                   W=(Polytope.box([-0.03, -0.03], [0.03, 0.03]),) * 10,
                   X=(Polytope.box([-10.0, -2.0], [10.0, 2.0]),) * 10
                   + (Polytope.box([-h, -h], [h, h]),), x0=[10.0, -2.0])


def run(problem: Problem) -> tuple[float, list[int], list[float], str]:
    """Return (total seconds, facets per step, seconds per step, status)."""
    t0 = time.perf_counter()
    try:
        tube = compute_tube(problem)
    except EmptySetError as exc:
        return time.perf_counter() - t0, [], [], f"empty@{exc.step}"
    total = time.perf_counter() - t0
    return total, [s.facets for s in tube.stats], [s.seconds for s in tube.stats], "ok"


def _child(nx: int, nu: int, N: int, seed: int, out: mp.Queue) -> None:  # type: ignore[type-arg]
    out.put(run(random_problem(nx, nu, N, seed)))


def run_capped(nx: int, nu: int, N: int, seed: int, budget: float
               ) -> tuple[float, list[int], list[float], str]:
    """Run one random case in a child process, killed after ``budget`` seconds."""
    q: mp.Queue = mp.Queue()  # type: ignore[type-arg]
    proc = mp.Process(target=_child, args=(nx, nu, N, seed, q))
    t0 = time.perf_counter()
    proc.start()
    proc.join(budget)
    if proc.is_alive():
        proc.terminate()
        proc.join()
        return time.perf_counter() - t0, [], [], f">{budget:.0f}s"
    if proc.exitcode != 0:  # e.g. a MemoryError inside the sets layer
        return time.perf_counter() - t0, [], [], f"crash{proc.exitcode}"
    return q.get(timeout=10)


def per_step_table(name: str, problem: Problem) -> None:
    """Print facets and seconds of every step of one problem."""
    total, facets, secs, status = run(problem)
    print(f"\n{name}: N = {problem.N}, total {total:.3f} s ({status})")
    print(f"{'k':>3} {'facets':>7} {'seconds':>9}")
    for k, (f, s) in enumerate(zip(facets, secs, strict=True)):
        print(f"{k:>3} {f:>7} {s:>9.4f}")


#: the child of an A/B run: the source tree first on sys.path, then one exact tube
_AB_CHILD = r"""
import json, os, pickle, sys, time
src, bench, nx, nu, N, out = sys.argv[1:7]
sys.path.insert(0, src)
try:  # the session-2 tree kept random_problem inside the package
    from selftrig.experiments.benchmarks import random_problem
except ImportError:
    sys.path.insert(1, bench)
    from bench_suite import random_problem
from selftrig.reachability import compute_tube
pb = random_problem(int(nx), int(nu), int(N), 20240611)
t0, c0 = time.perf_counter(), time.process_time()
tube = compute_tube(pb)
wall, cpu = time.perf_counter() - t0, time.process_time() - c0
with open(out, "wb") as f:
    pickle.dump([(s.A, s.b) for s in tube.sets], f)
print(json.dumps({"wall": wall, "cpu": cpu, "load": os.getloadavg()[0],
                  "facets": [int(s.facets) for s in tube.stats],
                  "seconds": [round(float(s.seconds), 3) for s in tube.stats],
                  "projection": [s.projection for s in tube.stats]}))
"""


def _ab_run(src: str, config: tuple[int, int, int], out: Path, timeout: float
            ) -> dict[str, object]:
    """One exact tube of ``random_problem(*config, SEED)`` with the tree ``src`` (child)."""
    bench = str(Path(__file__).resolve().parent)
    env = {**os.environ, "PYTHONPATH": ""}
    try:
        res = subprocess.run([sys.executable, "-c", _AB_CHILD, src, bench,
                              *map(str, config), str(out)], capture_output=True, text=True,
                             timeout=timeout, env=env, check=False)
    except subprocess.TimeoutExpired:
        return {"status": f">{timeout:.0f} s"}
    if res.returncode != 0:
        return {"status": f"error: {res.stderr.strip().splitlines()[-1:]}"}
    rec: dict[str, object] = json.loads(res.stdout.strip().splitlines()[-1])
    rec["status"] = "ok"
    return rec


def _inclusion(a: Path, b: Path) -> float:
    """Largest relative excess of either tube's sets over the other's (mutual inclusion)."""
    with open(a, "rb") as f:
        sa = pickle.load(f)
    with open(b, "rb") as f:
        sb = pickle.load(f)
    worst = 0.0
    for (A1, b1), (A2, b2) in zip(sa, sb, strict=True):
        P, R = Polytope(A1, b1), Polytope(A2, b2)
        for X, Y in ((P, R), (R, P)):
            e = (X.support(Y.A) - Y.b) / (1.0 + np.abs(Y.b))
            worst = max(worst, float(np.max(e)))
    return worst


def ab_compare(other: str, configs: list[tuple[int, int, int]], rounds: int,
               timeout: float) -> None:
    """Print exact-tube CPU/wall of this tree vs ``other`` per config, interleaved A/B B/A.

    Each run is a fresh child process (no cached facts), the two trees alternate (A/B,
    then B/A in the next round) so that a change of load hits both; the sets of the last
    runs are compared by mutual inclusion (largest relative excess, 1e-8 = the margin).
    """
    here = str(Path(__file__).resolve().parents[1] / "src")
    trees = {"this": here, "other": other}
    print(f"A/B: this = {here}, other = {other}; {rounds} rounds, timeout {timeout:.0f} s")
    print(f"{'config':>8} {'round':>5} {'tree':>6} {'status':>8} {'cpu s':>7} {'wall s':>7} "
          f"{'load':>5}  facets per step (k = 0..N)")
    with tempfile.TemporaryDirectory() as tmp:
        for nx, nu, N in configs:
            name = f"{nx}x{nu}x{N}"
            cpu: dict[str, list[float]] = {"this": [], "other": []}
            for r in range(rounds):
                order = ("this", "other") if r % 2 == 0 else ("other", "this")
                for tree in order:
                    rec = _ab_run(trees[tree], (nx, nu, N), Path(tmp) / f"{tree}.pkl",
                                  timeout)
                    if rec["status"] != "ok":
                        print(f"{name:>8} {r:>5} {tree:>6} {rec['status']!s:>8}", flush=True)
                        continue
                    cpu[tree].append(float(rec["cpu"]))  # type: ignore[arg-type]
                    print(f"{name:>8} {r:>5} {tree:>6} {'ok':>8} {rec['cpu']:>7.2f} "
                          f"{rec['wall']:>7.2f} {rec['load']:>5.1f}  {rec['facets']}",
                          flush=True)
            if cpu["this"] and cpu["other"]:
                exc = _inclusion(Path(tmp) / "this.pkl", Path(tmp) / "other.pkl")
                ratio = float(np.median(cpu["this"]) / np.median(cpu["other"]))
                print(f"{name:>8}: median CPU this / other = {ratio:.2f}; sets agree to "
                      f"{exc:.2e} (relative excess, mutual inclusion)", flush=True)


def main() -> None:
    """Run the benchmark grid and print the tables."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ab", metavar="SRC", help="A/B against the source tree SRC (its src/)")
    ap.add_argument("--configs", default="4x1x10,4x2x10,4x3x10",
                    help="with --ab: nx x nu x N, comma-separated")
    ap.add_argument("--rounds", type=int, default=2, help="with --ab: rounds (A/B, B/A)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true")
    g.add_argument("--full", action="store_true")
    ap.add_argument("--budget", type=float, default=60.0,
                    help="seconds per random case before it is killed (default 60)")
    args = ap.parse_args()
    if args.ab:
        configs = [tuple(int(v) for v in c.split("x")) for c in args.configs.split(",")]
        ab_compare(args.ab, configs, args.rounds, max(args.budget, 600.0))  # type: ignore[arg-type]
        return
    per_step_table("Example 1 (terminal box ±2)", example1())
    per_step_table("Example 2 (runnable, terminal box ±0.1)", example2())
    if args.quick:
        grid_nx, grid_N = [2, 3, 4], [10]
    elif args.full:
        grid_nx, grid_N = [2, 3, 4, 5, 6], [10, 25, 50]
    else:
        grid_nx, grid_N = [2, 3, 4, 5, 6], [10, 25]
    rows = []
    print(f"\nRandom stabilisable systems (seed {SEED} + 1000 nx + 100 nu + N; "
          f"budget {args.budget:.0f} s per case)")
    print(f"{'nx':>3} {'nu':>3} {'N':>3} {'status':>9} {'total s':>9} {'s/step':>8} "
          f"{'facets mean':>11} {'max':>5} {'X*_0':>5}")
    for nx in grid_nx:
        for nu in (1, 2, 3):
            if nu >= nx:
                continue
            timed_out = False
            for N in grid_N:
                if timed_out:  # a longer horizon of a case that hit the budget: skip
                    print(f"{nx:>3} {nu:>3} {N:>3} {'skipped':>9}", flush=True)
                    continue
                seed = SEED + 1000 * nx + 100 * nu + N
                total, facets, _, status = run_capped(nx, nu, N, seed, args.budget)
                timed_out = status.startswith((">", "crash"))
                fm = float(np.mean(facets[:-1])) if facets else float("nan")
                fx = max(facets) if facets else 0
                f0 = facets[0] if facets else 0
                rows.append((nx, nu, N, status, total, fm))
                print(f"{nx:>3} {nu:>3} {N:>3} {status:>9} {total:>9.3f} {total / N:>8.4f} "
                      f"{fm:>11.1f} {fx:>5} {f0:>5}", flush=True)
    print("\nGrowth: seconds ~ c N^a per (nx, nu) (least squares in log-log; ok runs only)")
    print(f"{'nx':>3} {'nu':>3} {'a':>6} {'c':>9}")
    for nx in grid_nx:
        for nu in (1, 2, 3):
            pts = [(N, t) for (x, u, N, st, t, _) in rows if x == nx and u == nu and st == "ok"]
            if len(pts) >= 2:
                a, logc = np.polyfit(np.log([p[0] for p in pts]), np.log([p[1] for p in pts]), 1)
                print(f"{nx:>3} {nu:>3} {a:>6.2f} {np.exp(logc):>9.4f}")
    print("\nMean facets per step by nx (ok runs):")
    for nx in grid_nx:
        f = [fm for (x, _, _, st, _, fm) in rows if x == nx and st == "ok"]
        if f:
            print(f"  nx = {nx}: {np.mean(f):.1f}")


if __name__ == "__main__":
    main()
