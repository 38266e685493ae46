"""Per-call overhead of the optimisation layer (figures, not assertions).

Run: ``python benchmarks/bench_optim.py [--repeats R] [--batch K]``.

For each LP size (n variables, m inequality rows) it times, per call,

* ``solve_lp(backend="highspy")`` (fresh model each call),
* ``solve_lp(backend="scipy")`` (``scipy.optimize.milp``),
* ``LPModel.minimize`` (constraints loaded once, a new objective each call: warm start),
* ``LPModel.minimize_many`` (per objective, one batch of K objectives),
* ``LPModel`` construction,

and ``solve_qp`` for a few sizes. Each figure is the median over R repeats of (time of K
calls) / K, so timer resolution and one-off hiccups do not dominate. Objectives cycle through
K random directions, as in support-function evaluation.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from selftrig.optim import LPModel, solve_lp, solve_qp

SIZES = [(2, 4), (5, 20), (20, 100)]


def _polytope(rng: np.random.Generator, n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    A = rng.normal(size=(m, n))
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    return A, rng.uniform(0.5, 1.5, size=m)


def per_call(fn: Callable[[int], object], batch: int, repeats: int) -> float:
    """Median over ``repeats`` of the mean time of ``batch`` calls ``fn(i)``, in microseconds."""
    for i in range(min(batch, 20)):  # warm caches, thread-local solver, imports
        fn(i)
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for i in range(batch):
            fn(i)
        samples.append((time.perf_counter() - t0) / batch)
    return float(np.median(samples)) * 1e6


def lp_row(rng: np.random.Generator, n: int, m: int, K: int, R: int) -> str:
    """Time one LP size; return the formatted table row."""
    bounds = (-10.0, 10.0)  # keeps every random LP bounded
    A, b = _polytope(rng, n, m)
    C = rng.normal(size=(K, n))
    t_hs = per_call(lambda i: solve_lp(C[i % K], A, b, bounds=bounds), K, R)
    t_sp = per_call(lambda i: solve_lp(C[i % K], A, b, bounds=bounds, backend="scipy"),
                    max(K // 5, 5), R)
    model = LPModel(A, b, bounds=bounds)
    t_model = per_call(lambda i: model.minimize(C[i % K]), K, R)
    t_many = per_call(lambda i: model.minimize_many(C), 1, R) / K
    t_build = per_call(lambda i: LPModel(A, b, bounds=bounds), max(K // 5, 5), R)
    return (f"{n:>3} {m:>4} | {t_hs:9.1f} {t_sp:9.1f} {t_model:9.1f} {t_many:10.1f} "
            f"{t_build:8.1f} | {t_sp / t_hs:8.1f} {t_hs / t_model:8.1f}")


def qp_row(rng: np.random.Generator, n: int, m: int, K: int, R: int) -> str:
    """Time solve_qp for one size; return the formatted table row."""
    A, b = _polytope(rng, n, m)
    M = rng.normal(size=(n, n))
    H = M @ M.T + np.eye(n)
    C = rng.normal(size=(K, n))
    t_qp = per_call(lambda i: solve_qp(H, C[i % K], A, b), K, R)
    t_lp = per_call(lambda i: solve_lp(C[i % K], A, b), K, R)
    return f"{n:>3} {m:>4} | {t_qp:9.1f} {t_qp / t_lp:9.1f}"


def main() -> None:
    """Print the LP and QP tables."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--batch", type=int, default=100)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    K, R = args.batch, args.repeats
    header = (f"{'n':>3} {'m':>4} | {'highspy':>9} {'scipy':>9} {'model.min':>9} "
              f"{'model.many':>10} {'build':>8} | {'scipy/hs':>8} {'hs/model':>8}")
    print("LP per-call time [us], median of", R, "repeats x", K, "calls")
    print(header)
    print("-" * len(header))
    for n, m in SIZES:
        print(lp_row(rng, n, m, K, R), flush=True)
    print()
    print("QP per-call time [us] (solve_qp, highspy; ratio to solve_lp on the same data)")
    print(f"{'n':>3} {'m':>4} | {'solve_qp':>9} {'qp/lp':>9}")
    for n, m in SIZES:
        print(qp_row(rng, n, m, K, R), flush=True)


if __name__ == "__main__":
    main()
