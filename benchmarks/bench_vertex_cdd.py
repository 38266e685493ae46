"""Vertex enumeration of a fresh ``Polytope(A, b)`` against raw cdd, round-robin (issue #16).

Usage: ``python benchmarks/bench_vertex_cdd.py [--rounds 300] [--dims 2 3 4 5] [--seed 0]
[--cases 1] [--clock wall|cpu] [--old PATH]``.

The input is the one of ``bench_peers.py``'s "vertex enumeration (12 vertices)" row: the
facets of the hull of 12 points on a stretched, rotated sphere, given as arrays (same
seeds: ``default_rng(seed + 1000 n)``). ``--cases K`` adds K - 1 further seeded inputs per
dimension (the figure is then the median over the cases). Each round calls once, in turn,
``Polytope(A, b).vertices()`` (a new object each time: nothing cached), the same in the
old code (``--old``: a directory holding an older ``selftrig`` package, imported under
another name; optional) and the raw cdd call of ``bench_peers.cdd_vertices`` (no
verification). Printed: per dimension the median over rounds of the per-round ratio
selftrig / cdd (and old / cdd), which a change of load hits alike, the median times, and
the machine load. Figures, not assertions.
"""

from __future__ import annotations

import argparse
import importlib
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_peers import cdd_vertices, hrep, random_vertices

from selftrig.sets import Polytope


def _old_polytope(path: str) -> Any:
    """``Polytope`` of an older source tree (``path``/selftrig), imported as a fresh package.

    The running ``selftrig`` modules are swapped out of ``sys.modules`` while the old tree
    is imported and swapped back afterwards, so the two versions live side by side.
    """
    saved = {k: v for k, v in sys.modules.items() if k == "selftrig" or k.startswith("selftrig.")}
    for k in saved:
        del sys.modules[k]
    sys.path.insert(0, path)
    try:
        mod = importlib.import_module("selftrig.sets")
        old = mod.Polytope
        old_mods = {k: v for k, v in sys.modules.items()
                    if k == "selftrig" or k.startswith("selftrig.")}
    finally:
        sys.path.remove(path)
        for k in list(sys.modules):
            if k == "selftrig" or k.startswith("selftrig."):
                del sys.modules[k]
        sys.modules.update(saved)
    _old_polytope.keep = old_mods  # type: ignore[attr-defined]
    return old


def round_robin(routes: list[Callable[[], Any]], rounds: int, clock: Callable[[], float]
                ) -> list[list[float]]:
    """Seconds of each route per round, the routes called in turn once per round."""
    per: list[list[float]] = [[] for _ in routes]
    for _ in range(rounds):
        for i, fn in enumerate(routes):
            t0 = clock()
            fn()
            per[i].append(clock() - t0)
    return per


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=300)
    ap.add_argument("--dims", type=int, nargs="+", default=[2, 3, 4, 5])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cases", type=int, default=1)
    ap.add_argument("--clock", choices=["wall", "cpu"], default="wall")
    ap.add_argument("--old", default=None, help="directory with an older selftrig package")
    args = ap.parse_args()
    import cdd

    clock = time.perf_counter if args.clock == "wall" else time.process_time
    Old = _old_polytope(args.old) if args.old else None
    print(f"load (1/5/15 min) at start: {os.getloadavg()}")
    head = f"{'n':>2} {'facets':>6} {'new/cdd':>8} {'old/cdd':>8} {'new ms':>8} {'cdd ms':>8}"
    print(head)
    for n in args.dims:
        rn, ro, tn, tc = [], [], [], []
        nf = []
        for case in range(args.cases):
            rng = np.random.default_rng(args.seed + 1000 * n + 7919 * case)
            A, b = hrep(random_vertices(rng, n, 12))
            nf.append(A.shape[0])
            routes: list[Callable[[], Any]] = [lambda: Polytope(A, b).vertices(),  # noqa: B023
                                               lambda: cdd_vertices(cdd, A, b)]  # noqa: B023
            if Old is not None:
                routes.append(lambda: Old(A, b).vertices())  # noqa: B023
            k_new = Polytope(A, b).vertices().shape[0]
            k_cdd = np.unique(np.round(cdd_vertices(cdd, A, b), 9), axis=0).shape[0]
            if k_new != k_cdd:
                print(f"  n={n} case {case}: {k_new} vertices vs cdd {k_cdd}")
            per = round_robin(routes, args.rounds, clock)
            r_new = [a / c for a, c in zip(per[0], per[1], strict=True)]
            rn.append(statistics.median(r_new))
            if Old is not None:
                ro.append(statistics.median(a / c for a, c in zip(per[2], per[1], strict=True)))
            tn.append(1e3 * statistics.median(per[0]))
            tc.append(1e3 * statistics.median(per[1]))
        old = f"{statistics.median(ro):8.2f}" if ro else f"{'-':>8}"
        print(f"{n:>2} {statistics.median(nf):>6.0f} {statistics.median(rn):8.2f} {old} "
              f"{statistics.median(tn):8.3f} {statistics.median(tc):8.3f}")
    print(f"load (1/5/15 min) at end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
