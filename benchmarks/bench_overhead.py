"""Fixed costs of small polytope operations (n = 2, 3), A/B against an older tree (issue #16).

Usage: ``python benchmarks/bench_overhead.py [--rounds 2000] [--dims 2 3] [--ops NAME ...]
[--old DIR] [--seed 0] [--clock wall|cpu] [--profile NAME]``.

The inputs are those of ``bench_peers.py`` (same seeds: P has the facets of 12 points on a
stretched, rotated sphere, Q of 6 points scaled by 0.3, ``default_rng(seed + 1000 n)``),
given as arrays, so every call builds its polytopes afresh (nothing cached between calls).
Each round calls every route of one operation once (round-robin, so a change of load hits
them alike; the order rotates from round to round): ``new`` (the running ``selftrig``),
``old`` (``--old DIR``: a directory holding an older ``selftrig`` package, e.g.
``git archive HEAD src | tar -x -C /tmp/old`` then ``--old /tmp/old/src``) and the plain
peer route of ``bench_peers.py`` where there is one (raw cdd vertices; cdd vertices and
one product; cdd vertices and one scipy hull). Printed per operation: the median over
rounds of the per-round ratios new/peer, old/peer and new/old, the median times in
microseconds, and the machine load. ``--profile NAME`` runs cProfile over the new route of
the first operation matching NAME instead (top 25 by internal time). Figures, not
assertions.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_peers import cdd_vertices, hrep, hull_rows, random_vertices
from bench_vertex_cdd import _old_polytope

import selftrig.sets._hv as new_hv
from selftrig.sets import Polytope

Fn = Callable[[], Any]


def _operations(n: int, seed: int, Old: Any, old_hv: Any, cdd: Any
                ) -> list[tuple[str, Fn, Fn | None, Fn | None]]:
    """(name, new route, old route or None, peer route or None) for each operation at n."""
    rng = np.random.default_rng(seed + 1000 * n)
    VP = random_vertices(rng, n, 12)
    VQ = 0.3 * random_vertices(rng, n, 6)
    AP, bP = hrep(VP)
    AQ, bQ = hrep(VQ)
    rng.normal(size=n)  # bench_peers' shift: keeps M and Ms the same as there
    M = rng.normal(size=(n, n))
    Ms = rng.normal(size=(n - 1, n)) if n > 2 else rng.normal(size=(1, n))
    Op = Old

    def opt(fn: Fn) -> Fn | None:
        return fn if Op is not None else None

    ops: list[tuple[str, Fn, Fn | None, Fn | None]] = [
        ("constructor Polytope(A, b)", lambda: Polytope(AP, bP),
         opt(lambda: Op(AP, bP)), None),
        ("vertices (12 vertices)", lambda: Polytope(AP, bP).vertices(),
         opt(lambda: Op(AP, bP).vertices()), lambda: cdd_vertices(cdd, AP, bP)),
        ("pontryagin difference", lambda: Polytope(AP, bP).pontryagin_difference(
            Polytope(AQ, bQ)).b,
         opt(lambda: Op(AP, bP).pontryagin_difference(Op(AQ, bQ)).b),
         lambda: bP - (AP @ cdd_vertices(cdd, AQ, bQ).T).max(axis=1)),
        ("minkowski sum (H operands)", lambda: (Polytope(AP, bP) + Polytope(AQ, bQ)).b,
         opt(lambda: (Op(AP, bP) + Op(AQ, bQ)).b),
         lambda: hull_rows((cdd_vertices(cdd, AP, bP)[:, None, :]
                            + cdd_vertices(cdd, AQ, bQ)[None, :, :]).reshape(-1, n))),
        ("linear image (invertible M)", lambda: (M @ Polytope(AP, bP)).b,
         opt(lambda: (M @ Op(AP, bP)).b),
         lambda: hull_rows(cdd_vertices(cdd, AP, bP) @ M.T)),
    ]
    if Ms.shape[0] >= 2:
        ops.append((f"linear image ({n - 1}x{n} M)", lambda: (Ms @ Polytope(AP, bP)).b,
                    opt(lambda: (Ms @ Op(AP, bP)).b),
                    lambda: hull_rows(cdd_vertices(cdd, AP, bP) @ Ms.T)))
    if n == 2:
        ops.append(("_hv.polygon_of_halfplanes", lambda: new_hv.polygon_of_halfplanes(AP, bP),
                    opt(lambda: old_hv.polygon_of_halfplanes(AP, bP)), None))
        V1, V2 = Polytope(AP, bP).vertices(), Polytope(AQ, bQ).vertices()
        ops.append(("_hv.polygon_sum", lambda: new_hv.polygon_sum(AP, V1, AQ, V2),
                    opt(lambda: old_hv.polygon_sum(AP, V1, AQ, V2)), None))
    return ops


def _median_ratio(a: list[float], b: list[float]) -> float:
    return statistics.median(x / y for x, y in zip(a, b, strict=True))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=2000)
    ap.add_argument("--dims", type=int, nargs="+", default=[2, 3])
    ap.add_argument("--ops", nargs="*", default=None, help="substrings of operation names")
    ap.add_argument("--old", default=None, help="directory with an older selftrig package")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--clock", choices=["wall", "cpu"], default="wall")
    ap.add_argument("--profile", default=None, help="cProfile the new route of this op")
    args = ap.parse_args()
    import cdd

    clock = time.perf_counter if args.clock == "wall" else time.process_time
    Old = _old_polytope(args.old) if args.old else None
    old_hv = None if Old is None else _old_polytope.keep["selftrig.sets._hv"]  # type: ignore[attr-defined]
    if args.profile:
        for n in args.dims:
            for name, fn, _, _ in _operations(n, args.seed, Old, old_hv, cdd):
                if args.profile in name:
                    prof = cProfile.Profile()
                    prof.runcall(lambda: [fn() for _ in range(args.rounds)])  # noqa: B023
                    print(f"n={n} {name}: {args.rounds} calls")
                    pstats.Stats(prof).sort_stats("tottime").print_stats(25)
                    return
        return
    print(f"load (1/5/15 min) at start: {os.getloadavg()}")
    print(f"{'operation':<30}{'n':>2}{'new/peer':>9}{'old/peer':>9}{'new/old':>8}"
          f"{'new us':>9}{'old us':>9}{'peer us':>9}")
    for n in args.dims:
        for name, new, old, peer in _operations(n, args.seed, Old, old_hv, cdd):
            if args.ops and not any(s in name for s in args.ops):
                continue
            routes = [f for f in (new, old, peer) if f is not None]
            per: list[list[float]] = [[] for _ in routes]
            for f in routes:  # warm-up (imports, lru caches of row subsets)
                f()
            k = len(routes)
            for r in range(args.rounds):
                # rotate the order every round: the first call of a round pays more cache
                # misses (measured up to 1.2x on identical code)
                for j in range(k):
                    i = (r + j) % k
                    f = routes[i]
                    t0 = clock()
                    f()
                    per[i].append(clock() - t0)
            t_new = per[0]
            t_old = per[1] if old is not None else None
            t_peer = per[-1] if peer is not None else None

            def cell(x: float | None, w: int) -> str:
                return f"{x:{w}.2f}" if x is not None else f"{'-':>{w}}"

            print(f"{name:<30}{n:>2}"
                  f"{cell(_median_ratio(t_new, t_peer) if t_peer else None, 9)}"
                  f"{cell(_median_ratio(t_old, t_peer) if t_old and t_peer else None, 9)}"
                  f"{cell(_median_ratio(t_new, t_old) if t_old else None, 8)}"
                  f"{cell(1e6 * statistics.median(t_new), 9)}"
                  f"{cell(1e6 * statistics.median(t_old) if t_old else None, 9)}"
                  f"{cell(1e6 * statistics.median(t_peer) if t_peer else None, 9)}")
    print(f"load (1/5/15 min) at end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
