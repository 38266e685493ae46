"""The benchmark suite behind ``selftrig bench`` (figures, not assertions; issue #8).

It lives in the source tree (``benchmarks/bench_suite/``), not in the installed package:
``selftrig bench`` finds it next to the package's source checkout, through
``SELFTRIG_BENCH_DIR`` or ``--suite PATH`` (:func:`selftrig.experiments.commands.load_suite`);
``python benchmarks/run_suite.py`` runs it directly. Each section returns a typed record
of :mod:`bench_suite.records`; :func:`bench_suite.records.to_json` is the one
serialisation to ``bench.json``.

Sections (each writes its part of ``bench.json``; ``bench.md`` renders all of them):

* **online** -- time per sampling instant of Algorithm 1 with the ``exact``, ``exact-milp``
  and ``paper-milp`` solvers and of the RSTMPC baseline, all on the *same* states: the
  states at which Algorithm 1 (exact) sampled in closed-loop runs of the examples. Each
  state is decided ``repeats`` times and the per-state median is kept, then median / p95 /
  max over states; the ratios between solvers come from this one run.
* **offline** -- terminal set, minimal-horizon search, target tube (Lemma 4.1) and the
  controller's precomputed tables (:class:`selftrig.control.TriggerTables`, the "tube bank"
  of the online solver) of every example, plus the epsilon-mRPI and the maximal RPI set of
  Example 1: seconds (best of ``repeats`` without tracing) and the tracemalloc peak (one
  separate traced run, because tracing slows Python code down).
* **scaling** -- seeded random stabilisable systems over (n_x, n_u, N): offline seconds,
  facets per step, online time per sample, memory. Every configuration runs in a child
  process with a time budget and is reported as ``timeout`` instead of hanging.
* **campaign** -- Monte-Carlo throughput of Example 1 (all methods of its comparison) with
  1 and 2 local workers.
* **inner** (#11) -- certified inner tubes (``compute_tube(problem, method="inner")``)
  against the exact tube where it finishes (Examples 1-2, seeded random systems with
  n_x = 2, 3, 4): volume ratio, radial coverage, and Algorithm 1 on both tubes on the same
  disturbance sequences (mean inter-sampling time, samplings, cost J), minimal horizons.
* **inner_scaling** (#11) -- inner tubes where the exact tube does not finish (n_x = 6, 10;
  n_x = 20 opt-in): offline time, rows, memory, online time, and a sandwich between Y_0
  and a lifted outer bound of X*_0 (:func:`lifted_outer`).
* **export** (#13) -- the exported C decision against the Python ``exact`` path
  (``benchmarks/bench_export.py`` of the source tree).
* **long_horizon** (#11) -- Example 1 at N = 100,000 with ``max_hold = 20``.
* **peers** (#16) -- ``benchmarks/bench_peers.py`` of the source tree when importable.

Nothing here asserts a target: every target row reports the measured value, the target
and whether it was met. Memory figures count Python and NumPy allocations (tracemalloc);
memory allocated inside HiGHS (C++) is not traced, so they are lower bounds.
"""

from ._util import invariant_box_problem, machine_info, random_problem
from .campaign import bench_campaign
from .inner import (
    bench_inner,
    bench_inner_scaling,
    bench_long_horizon,
    lifted_outer,
    outer_ray_lengths,
    radial_coverage,
)
from .offline import bench_offline
from .online import OnlineCase, bench_online
from .records import SuiteResult, from_json, to_json, write_bench_json
from .repo import bench_export, bench_peers
from .report import TARGETS, render_markdown, summary_table
from .scaling import SCALING_GRID, bench_scaling
from .suite import SECTIONS, run_suite

__all__ = ["SCALING_GRID", "SECTIONS", "TARGETS", "OnlineCase", "SuiteResult",
           "bench_campaign", "bench_export", "bench_inner", "bench_inner_scaling",
           "bench_long_horizon", "bench_offline", "bench_online", "bench_peers",
           "bench_scaling", "from_json", "invariant_box_problem", "lifted_outer",
           "machine_info", "outer_ray_lengths", "radial_coverage", "random_problem",
           "render_markdown", "run_suite", "summary_table", "to_json", "write_bench_json"]
