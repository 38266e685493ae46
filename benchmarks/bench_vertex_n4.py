"""``_vertex4.vertices_4d`` against raw cdd and the current ``Polytope(A, b).vertices()`` (#16).

Usage: ``python benchmarks/bench_vertex_n4.py [--rounds 300] [--dims 4 5] [--seed 0]
[--cases 3] [--clock wall|cpu]``.

Same inputs as ``bench_vertex_cdd.py`` (the facets of the hull of 12 points on a
stretched, rotated sphere, ``default_rng(seed + 1000 n + 7919 case)``). Each round calls
once, in turn: the raw cdd call of ``bench_peers.cdd_vertices`` (no verification), the
current ``Polytope(A, b).vertices()`` (a new object each time: nothing cached), the same
with ``vertices_4d`` hooked in front of ``_hv._vertices_small_nd`` (what the lead's hook
would do; patched here only for the measurement, restored afterwards), and
``vertices_4d`` alone (under one BLAS thread, as inside ``_vertices_small_nd``). Printed
per dimension: the median over rounds of the per-round ratios to cdd (a change of load
hits both sides of a ratio alike), the median times, whether the route proved the list
(``ok``: cases out of all) and the machine load. Figures, not assertions.
"""

from __future__ import annotations

import argparse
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
from bench_vertex_cdd import round_robin

from selftrig.sets import Polytope, _hv
from selftrig.sets._vertex4 import vertices_4d
from selftrig.tolerance import DEFAULT_TOL


def _hooked(original: Callable[..., Any]) -> Callable[..., Any]:
    """``_vertices_small_nd`` with ``vertices_4d`` tried first for 3 <= n <= 6."""
    @_hv.blas1
    def small_nd(A: Any, b: Any, tol: Any) -> Any:
        m, n = A.shape
        if 3 <= n <= 6 and m > n:
            V = vertices_4d(A, b, tol)
            if V is not None:
                return V
        return original(A, b, tol)
    return small_nd


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=300)
    ap.add_argument("--dims", type=int, nargs="+", default=[4, 5])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cases", type=int, default=3)
    ap.add_argument("--clock", choices=["wall", "cpu"], default="wall")
    args = ap.parse_args()
    import cdd

    clock = time.perf_counter if args.clock == "wall" else time.process_time
    original = _hv._vertices_small_nd
    hooked = _hooked(original)

    def with_hook(A: Any, b: Any) -> Any:
        _hv._vertices_small_nd = hooked  # type: ignore[assignment]
        try:
            return Polytope(A, b).vertices()
        finally:
            _hv._vertices_small_nd = original  # type: ignore[assignment]

    def alone(A: Any, b: Any) -> Any:
        with _hv.single_blas():
            return vertices_4d(A, b, DEFAULT_TOL)

    print(f"load (1/5/15 min) at start: {os.getloadavg()}")
    print(f"{'n':>2} {'rows':>5} {'ok':>5} {'hook/cdd':>9} {'cur/cdd':>8} {'v4/cdd':>7} "
          f"{'hook ms':>8} {'cur ms':>7} {'cdd ms':>7}")
    for n in args.dims:
        rh, rc, ra, th, tc, td, rows = [], [], [], [], [], [], []
        proved = 0
        for case in range(args.cases):
            rng = np.random.default_rng(args.seed + 1000 * n + 7919 * case)
            A, b = hrep(random_vertices(rng, n, 12))
            rows.append(A.shape[0])
            V4 = alone(A, b)
            proved += V4 is not None
            k_cdd = np.unique(np.round(cdd_vertices(cdd, A, b), 9), axis=0).shape[0]
            if V4 is not None and V4.shape[0] != k_cdd:
                print(f"  n={n} case {case}: {V4.shape[0]} vertices vs cdd {k_cdd}")
            routes: list[Callable[[], Any]] = [
                lambda: cdd_vertices(cdd, A, b),  # noqa: B023
                lambda: Polytope(A, b).vertices(),  # noqa: B023
                lambda: with_hook(A, b),  # noqa: B023
                lambda: alone(A, b),  # noqa: B023
            ]
            per = round_robin(routes, args.rounds, clock)
            rc.append(statistics.median(a / c for a, c in zip(per[1], per[0], strict=True)))
            rh.append(statistics.median(a / c for a, c in zip(per[2], per[0], strict=True)))
            ra.append(statistics.median(a / c for a, c in zip(per[3], per[0], strict=True)))
            td.append(1e3 * statistics.median(per[0]))
            tc.append(1e3 * statistics.median(per[1]))
            th.append(1e3 * statistics.median(per[2]))
            print(f"   case {case}: rows {A.shape[0]}, hook/cdd {rh[-1]:.2f}, cur/cdd "
                  f"{rc[-1]:.2f}, v4/cdd {ra[-1]:.2f}, proved {V4 is not None}")
        med = statistics.median
        print(f"{n:>2} {med(rows):>5.0f} {proved:>2}/{args.cases:<2} {med(rh):9.2f} "
              f"{med(rc):8.2f} {med(ra):7.2f} {med(th):8.3f} {med(tc):7.3f} {med(td):7.3f}")
    print(f"load (1/5/15 min) at end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
