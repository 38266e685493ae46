"""Run the benchmark suite of issue #8 (the same as ``selftrig bench``).

Usage::

    python benchmarks/run_suite.py [--quick] [--out DIR] [--n20] [--sections S ...]

Writes ``DIR/bench.json`` (machine-readable; typed records of
:mod:`bench_suite.records`) and ``DIR/bench.md`` (the Markdown table that BENCHMARKS.md
holds). The suite is the package ``benchmarks/bench_suite`` of the source tree; it is not
installed with selftrig, and ``selftrig bench`` imports it from a source checkout.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

from bench_suite import SECTIONS, run_suite, summary_table


def main() -> None:
    """Parse the arguments and run the suite."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes (CI smoke test)")
    ap.add_argument("--out", type=Path, default=Path("bench-out"))
    ap.add_argument("--n20", action="store_true",
                    help="also the inner tube of n_x = 20, N = 20 (about 10 minutes)")
    ap.add_argument("--sections", nargs="+", choices=SECTIONS, help="subset of the sections")
    args = ap.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    path = run_suite(quick=args.quick, out=args.out, sections=args.sections, n20=args.n20)
    print(summary_table(json.loads(path.read_text())))
    print(f"benchmarks: {path}")


if __name__ == "__main__":
    main()
