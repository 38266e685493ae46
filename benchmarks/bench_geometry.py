"""Time each polytope operation on random (seeded) polytopes of dimension 2..6.

Usage: ``python benchmarks/bench_geometry.py [--repeats 5] [--dims 2 3 4 5 6] [--clock cpu]``.
Prints one row per operation: the median wall time in milliseconds per dimension.
Figures, not assertions: absolute times depend on the machine and its load.
"""

# ruff: noqa: B023  (every closure is timed inside the iteration that defines it)

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np

from selftrig.sets import Polytope


def random_polytope(rng: np.random.Generator, n: int, k: int) -> Polytope:
    """H-only polytope: the hull of c + R diag(s) u_i (u_i on the sphere), facets only."""
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    U = rng.normal(size=(k, n))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    V = (U * rng.uniform(0.5, 2.0, size=n)) @ Q.T
    P = Polytope.from_vertices(V)
    return Polytope(P.A, P.b)


#: wall time by default; ``--clock cpu`` (process CPU time) is steadier on a loaded machine
CLOCK: list[Callable[[], float]] = [time.perf_counter]


def timed(fn: Callable[[], object], repeats: int) -> float:
    """Median milliseconds of ``repeats`` calls of ``fn``."""
    out = []
    clock = CLOCK[0]
    for _ in range(repeats):
        t0 = clock()
        fn()
        out.append(clock() - t0)
    return 1e3 * statistics.median(out)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--dims", type=int, nargs="+", default=[2, 3, 4, 5, 6])
    ap.add_argument("--points", type=int, default=12, help="points per random polytope")
    ap.add_argument("--clock", choices=["wall", "cpu"], default="wall",
                    help="wall time (default) or process CPU time (steadier under load)")
    args = ap.parse_args()
    if args.clock == "cpu":
        CLOCK[0] = time.process_time
    rows: dict[str, dict[int, float]] = {}
    facets: dict[int, int] = {}
    for n in args.dims:
        rng = np.random.default_rng(1000 + n)
        P = random_polytope(rng, n, args.points)
        W = random_polytope(rng, n, 6).scale(0.05)
        B = np.eye(n)[:, :1]
        U = Polytope.box([-1.0], [1.0])
        D = rng.normal(size=(100, n))
        X = rng.normal(size=(10_000, n))
        M = rng.normal(size=(n, n))
        fresh = lambda: Polytope(P.A, P.b)  # noqa: E731  no cached vertices/flags
        facets[n] = P.minimal().n_constraints
        ops: dict[str, Callable[[], object]] = {
            "support (100 dirs)": lambda: fresh().support(D),
            "contains (1e4 pts)": lambda: P.contains(X),
            "minimal": lambda: fresh().minimal(),
            "vertices qhull": lambda: fresh().vertices("qhull"),
            "vertices cdd": lambda: fresh().vertices("cdd"),
            "pontryagin (H-rep W)": lambda: fresh().pontryagin_difference(Polytope(W.A, W.b)),
            "preimage": lambda: fresh().preimage(M),
            "pre-set: eliminate 1": lambda: fresh().preimage(
                np.hstack([M, B])).intersection(
                Polytope.universe(n).cartesian(U)).eliminate([n]),
            "eliminate 1 coord": lambda: fresh().eliminate([n - 1]),
            "minkowski sum": lambda: fresh() + W,
            "linear image": lambda: M @ fresh(),
            "chebyshev ball": lambda: fresh().chebyshev_ball(),
            "volume": lambda: fresh().volume(),
        }
        for name, fn in ops.items():
            rows.setdefault(name, {})[n] = timed(fn, args.repeats)
    head = f"{'operation [ms, median]':<24}" + "".join(f"{f'n={n}':>10}" for n in args.dims)
    print(head)
    print(f"{'(facets of P)':<24}" + "".join(f"{facets[n]:>10d}" for n in args.dims))
    print("-" * len(head))
    for name, by_dim in rows.items():
        print(f"{name:<24}" + "".join(f"{by_dim[n]:>10.2f}" for n in args.dims))


if __name__ == "__main__":
    main()
