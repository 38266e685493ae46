"""Benchmark of the exported C decision (issue #13) against the Python ``exact`` path.

For Examples 1-3 (Example 3: case 1 of the planner, two inputs):

* C time per ``NAME_decide`` call: a timing loop inside C (``clock_gettime``), compiled
  separately from the library sources with ``-O2``; each state is decided ``REPS`` times
  in a row, the per-call time is the median over the states;
* Python time per ``controller.decide`` call (timeit, same states, same run);
* ``NAME_hold_batch`` throughput over the points of a grid that lie in ``X*_0``
  (states/s; the outside ones would exit early);
* code size (text of ``NAME.o``) and data size (``NAME_data.o``, text + data: the tables
  are ``static const`` and go to .rodata, which ``size`` counts as text).

Run: ``python benchmarks/bench_export.py [--quick] [--json out.json]``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import timeit
from pathlib import Path
from typing import Any

import numpy as np

from selftrig.export import export_c
from selftrig.export.build import CFLAGS, find_c_compiler

BENCH_C = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "@P@.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    /* argv: states file (k as double, then NX doubles per state), n, reps, grid file, ng */
    FILE *f = fopen(argv[1], "rb");
    int n = atoi(argv[2]), reps = atoi(argv[3]), ng = atoi(argv[5]);
    double *buf = malloc(sizeof(double) * (size_t)n * (@PU@_NX + 1));
    double *per = malloc(sizeof(double) * (size_t)n);
    double *grid = malloc(sizeof(double) * (size_t)ng * @PU@_NX);
    int *holds = malloc(sizeof(int) * (size_t)ng);
    double u[@PU@_NU], t0, t1, sink = 0.0;
    int i, r, h, bad;
    if (fread(buf, sizeof(double), (size_t)n * (@PU@_NX + 1), f) == 0) return 2;
    fclose(f);
    f = fopen(argv[4], "rb");
    if (fread(grid, sizeof(double), (size_t)ng * @PU@_NX, f) == 0) return 2;
    fclose(f);
    for (i = 0; i < n; ++i) {
        int k = (int)buf[i * (@PU@_NX + 1)];
        const double *x = buf + i * (@PU@_NX + 1) + 1;
        t0 = now();
        for (r = 0; r < reps; ++r) {
            @P@_decide(k, x, u, &h);
            sink += u[0];
        }
        t1 = now();
        per[i] = (t1 - t0) / reps;
    }
    qsort(per, (size_t)n, sizeof(double), cmp);
    {   /* chunks of 2000 states, best of 7 passes each (the machine is shared: a pass
         * that was preempted is not counted), summed over the chunks */
        double total = 0.0;
        int c0;
        bad = 0;
        for (c0 = 0; c0 < ng; c0 += 2000) {
            int len = ng - c0 < 2000 ? ng - c0 : 2000, b = 0;
            double best = 1e300;
            for (r = 0; r < 7; ++r) {
                t0 = now();
                b = @P@_hold_batch(0, len, grid + (size_t)c0 * @PU@_NX, holds + c0);
                t1 = now();
                if (t1 - t0 < best) best = t1 - t0;
            }
            bad += b;
            total += best;
        }
        printf("%.6e %.6e %.6e %d %g\n", per[n / 2], (double)ng / total, per[(n * 9) / 10],
               bad, sink);
    }
    return 0;
}
"""


def _controllers() -> dict[str, Any]:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from tests.export.conftest import example3_controller, example_controller

    return {"example1": example_controller("example1"),
            "example2": example_controller("example2"),
            "example3": example3_controller()}


def _sizes(cc: str, d: Path, prefix: str) -> tuple[int, int]:
    out = []
    for name in (prefix, f"{prefix}_data"):
        obj = d / f"{name}.o"
        subprocess.run([cc, *CFLAGS, "-c", str(d / f"{name}.c"), "-o", str(obj)], check=True)
        res = subprocess.run(["size", str(obj)], capture_output=True, text=True, check=True)
        text, data = res.stdout.splitlines()[1].split()[:2]
        out.append(int(text) + int(data))
    return out[0], out[1]


def bench(name: str, ctrl: Any, *, n_states: int, reps: int, grid: int,
          py_states: int, cflags: tuple[str, ...] = ("-O2",),
          workdir: Path | None = None) -> dict[str, Any]:
    """Measure one example; returns the figures (seconds, states/s, bytes).

    The exported sources and the timing build go to a temporary directory (under
    ``workdir`` when given), removed afterwards.
    """
    from tests.export.conftest import sample_in

    cc = find_c_compiler()
    if cc is None:
        raise SystemExit("no C compiler found")
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory(dir=workdir) as tmp:
        d = Path(tmp)
        prefix = "bx"
        export_c(ctrl, d, prefix)
        (d / "bench.c").write_text(BENCH_C.replace("@PU@", prefix.upper())
                                   .replace("@P@", prefix))
        exe = d / "bench"
        subprocess.run([cc, "-std=c99", *cflags, str(d / "bench.c"), str(d / f"{prefix}.c"),
                        str(d / f"{prefix}_data.c"), "-o", str(exe)], check=True)
        S0 = ctrl.sets[0]
        X0 = sample_in(S0, n_states, rng)
        states = np.hstack([np.zeros((n_states, 1)), X0])
        sfile = d / "states.bin"
        states.astype(np.float64).tofile(sfile)
        V = S0.vertices()
        lo, hi = V.min(axis=0), V.max(axis=0)
        g = round(grid ** (1.0 / ctrl.problem.nx))
        axes = [np.linspace(lo[i], hi[i], g) for i in range(ctrl.problem.nx)]
        G = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, ctrl.problem.nx)
        G = G[np.all(S0.b >= G @ S0.A.T, axis=1)]  # the map of M(x) over X*_0 (no early exits)
        gfile = d / "grid.bin"
        np.ascontiguousarray(G, dtype=np.float64).tofile(gfile)
        res = subprocess.run([str(exe), str(sfile), str(n_states), str(reps), str(gfile),
                              str(G.shape[0])], capture_output=True, text=True, check=True)
        med, rate, p90, bad, _ = res.stdout.split()
        code, data = _sizes(cc, d, prefix)
    py = []
    for x in X0[:py_states]:
        t = timeit.Timer(lambda x=x: ctrl.decide(0, x)).repeat(repeat=3, number=20)
        py.append(min(t) / 20)
    return {"example": name, "nu": ctrl.problem.nu, "nx": ctrl.problem.nx, "N": ctrl.problem.N,
            "rows_k0": int(ctrl.tables.tables[0].b_exact.size),
            "c_decide_median_s": float(med), "c_decide_p90_s": float(p90),
            "python_decide_median_s": float(np.median(py)),
            "speedup": float(np.median(py)) / float(med),
            "hold_batch_states_per_s": float(rate), "grid_states": int(G.shape[0]),
            "grid_outside": int(bad), "code_bytes": code, "data_bytes": data}


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print one line per example (and JSON with --json)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--cflags", default="-O2", help="flags of the timing build (default -O2)")
    ap.add_argument("--only", action="append", help="example name (repeatable)")
    args = ap.parse_args(argv)
    kw = (dict(n_states=200, reps=200, grid=250_000, py_states=50) if args.quick else
          dict(n_states=2000, reps=1000, grid=4_000_000, py_states=300))
    rows = []
    for name, ctrl in _controllers().items():
        if args.only and name not in args.only:
            continue
        r = bench(name, ctrl, cflags=tuple(args.cflags.split()), **kw)
        r["cflags"] = args.cflags
        rows.append(r)
        print(f"{name}: nu={r['nu']} N={r['N']} rows(k=0)={r['rows_k0']}  "
              f"C decide {r['c_decide_median_s'] * 1e6:.3f} us (p90 "
              f"{r['c_decide_p90_s'] * 1e6:.3f})  Python {r['python_decide_median_s'] * 1e6:.1f}"
              f" us  x{r['speedup']:.0f}  batch {r['hold_batch_states_per_s'] / 1e6:.1f} M/s "
              f"({r['grid_states']} grid states, {r['grid_outside']} outside X*_0)  "
              f"code {r['code_bytes']} B  data {r['data_bytes']} B")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
