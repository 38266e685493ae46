"""Time one backward step of Lemma 4.1 per projection method, and optionally a full tube.

One step = Q = X*_{k+1} ⊖ W (minimal), the lifted pre-image {(z, u) : A z + B u in Q,
u in U, z in X}, elimination of the n_u inputs, intersection and ``minimal``. The step is
taken from the *second* backward step of ``random_problem`` (X*_{N-1} as the target), the
first one where FM's pairwise products become large.

Usage::

    python benchmarks/bench_projection.py                 # table, n_x = 2..6, n_u = 1..3
    python benchmarks/bench_projection.py --budget 30     # per (config, method) time limit
    python benchmarks/bench_projection.py --tube 6 2 50   # full tube, n_x = 6, n_u = 2, N = 50

Each timing runs in a child process with a wall-clock budget (a method that explodes is
reported as a timeout, not waited for).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import time
from typing import Any

import numpy as np

from selftrig.tolerance import DEFAULT_TOL

METHODS = ("adjacency", "fourier-motzkin", "vertices")


def _second_step(nx: int, nu: int, method: str, conn: Any) -> None:
    from bench_suite import random_problem

    from selftrig.reachability import _step

    pb = random_problem(nx, nu, 50, 20240611)
    t = DEFAULT_TOL
    A, B, U, W, X = pb.A[0], pb.B[0], pb.U[0], pb.W[0], pb.X[0]
    S = pb.X[-1].minimal(t)
    Q = _step.robust_target(S, W, k=1, tol=t)
    S = _step.lifted(Q, A, B, U, X).eliminate(range(nx, nx + nu), t).minimal(t)
    t0 = time.perf_counter()
    Q = _step.robust_target(S, W, k=0, tol=t)
    t1 = time.perf_counter()
    L = _step.lifted(Q, A, B, U, X)
    E = L.eliminate(range(nx, nx + nu), t, method=method)  # type: ignore[arg-type]
    t2 = time.perf_counter()
    R = E.minimal(t)
    t3 = time.perf_counter()
    conn.send({"target": S.n_constraints, "lifted": L.n_constraints,
               "facets": R.n_constraints, "ominus": t1 - t0, "elim": t2 - t1,
               "minimal": t3 - t2, "total": t3 - t0})


def _tube(nx: int, nu: int, N: int, conn: Any) -> None:
    import logging

    from bench_suite import random_problem

    from selftrig.reachability import compute_tube

    class _Fwd(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            if record.msg == "X*_%d: %d facets, %.3f s" and isinstance(record.args, tuple):
                conn.send({"step": record.args})

    log = logging.getLogger("selftrig.reachability")
    log.setLevel(logging.DEBUG)
    log.addHandler(_Fwd())
    t0 = time.perf_counter()
    tube = compute_tube(random_problem(nx, nu, N, 20240611))
    conn.send({"done": time.perf_counter() - t0,
               "facets": [S.n_constraints for S in tube.sets]})


def _run(target: Any, args: tuple[Any, ...], budget: float) -> list[dict[str, Any]]:
    ctx = mp.get_context("spawn")  # fork deadlocks with HiGHS threads
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=target, args=(*args, child), daemon=True)
    proc.start()
    out: list[dict[str, Any]] = []
    deadline = time.perf_counter() + budget
    while time.perf_counter() < deadline and (proc.is_alive() or parent.poll()):
        if parent.poll(0.2):
            out.append(parent.recv())
            if "total" in out[-1] or "done" in out[-1]:
                break
    finished = bool(out) and ("total" in out[-1] or "done" in out[-1])
    proc.join(5.0 if finished else 0.0)
    if proc.is_alive():
        proc.terminate()
        proc.join()
    if not finished:
        out.append({"timeout": budget})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--budget", type=float, default=60.0)
    ap.add_argument("--tube", type=int, nargs=3, metavar=("NX", "NU", "N"))
    ap.add_argument("--nx", type=int, nargs="+", default=[2, 3, 4, 5, 6])
    ap.add_argument("--nu", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--methods", nargs="+", default=list(METHODS))
    a = ap.parse_args()
    if a.tube:
        res = _run(_tube, tuple(a.tube), a.budget)
        for r in res:
            if "step" in r:
                k, f, s = r["step"]
                print(f"X*_{k}: {f} facets, {s:.2f} s", flush=True)
            elif "done" in r:
                print(f"tube done in {r['done']:.2f} s; facets {r['facets']}")
            else:
                print(f"timeout after {r['timeout']:.0f} s")
        return
    print("| n_x | n_u | method | target rows | lifted rows | facets | ⊖W [s] | "
          "eliminate [s] | minimal [s] | step [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for nx in a.nx:
        for nu in a.nu:
            for m in a.methods:
                res = _run(_second_step, (nx, nu, m), a.budget)
                r = res[-1] if res else {"timeout": a.budget}
                if "total" in r:
                    print(f"| {nx} | {nu} | {m} | {r['target']} | {r['lifted']} | "
                          f"{r['facets']} | {r['ominus']:.3f} | {r['elim']:.3f} | "
                          f"{r['minimal']:.3f} | {r['total']:.3f} |", flush=True)
                else:
                    print(f"| {nx} | {nu} | {m} | - | - | - | - | timeout "
                          f"{a.budget:.0f} s | - | - |", flush=True)
    np.set_printoptions()


if __name__ == "__main__":
    main()
