"""Sections that run other benchmarks of the source tree (C export, peer libraries)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from .records import ExportRow, ExportSection, PeersSection, Skipped, from_json


def _repo_benchmark(name: str) -> Any:
    """Import ``benchmarks/<name>.py`` next to this package (None when not present)."""
    import importlib.util
    import sys

    bench_dir = Path(__file__).resolve().parents[1]
    root = bench_dir.parent
    path = bench_dir / f"{name}.py"
    if not path.is_file():
        return None
    if str(root) not in sys.path:  # bench_export imports tests.export.conftest
        sys.path.insert(0, str(root))
    mod_name = f"_selftrig_bench_{name}"
    if mod_name in sys.modules:
        return sys.modules[mod_name]
    spec = importlib.util.spec_from_file_location(mod_name, path)
    if spec is None or spec.loader is None:
        return None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[mod_name] = mod  # dataclasses look their module up while the body runs
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        del sys.modules[mod_name]
        raise
    return mod


def bench_export(*, quick: bool, workdir: Path | None = None) -> ExportSection | Skipped:
    """C export of issue #13 through ``benchmarks/bench_export.py`` (same run, same states).

    C decision time per call against the Python ``exact`` path, batch M(x) throughput, code
    and data size, Examples 1-3 (quick: Example 1, small sizes). Skipped with the reason
    when the source tree, the exporter or a C compiler is missing.

    Parameters
    ----------
    quick : bool
        Example 1 only, small sizes.
    workdir : Path, optional
        Scratch directory for the generated C sources and objects.

    Returns
    -------
    ExportSection or Skipped
        One row per example, or why the section did not run.
    """
    try:
        mod = _repo_benchmark("bench_export")
    except Exception as exc:  # an import error of a file being written: skip visibly
        return Skipped(f"benchmarks/bench_export.py failed to import: {type(exc).__name__}:"
                       f" {' '.join(str(exc).split())[:200]}")
    if mod is None:
        return Skipped("benchmarks/bench_export.py not found (not a source checkout)")
    if mod.find_c_compiler() is None:
        return Skipped("no C compiler found")
    kw = (dict(n_states=100, reps=100, grid=20_000, py_states=20) if quick else
          dict(n_states=2000, reps=1000, grid=4_000_000, py_states=300))
    rows: list[ExportRow] = []
    t0 = time.perf_counter()
    try:
        ctrls = mod._controllers()
    except Exception as exc:
        return Skipped(f"controllers of bench_export failed: {type(exc).__name__}: "
                       f"{' '.join(str(exc).split())[:200]}")
    for name, ctrl in ctrls.items():
        if quick and name != "example1":
            continue
        try:
            rows.append(from_json(ExportRow, mod.bench(name, ctrl, workdir=workdir, **kw)))
        except Exception as exc:  # reported per example
            rows.append(ExportRow(example=name, error=f"{type(exc).__name__}: "
                                                      f"{' '.join(str(exc).split())[:200]}"))
    return ExportSection(rows=rows, settings=kw, cflags="-O2", seconds=time.perf_counter() - t0)


def bench_peers(*, quick: bool) -> PeersSection | Skipped:
    """Peer geometry table through ``benchmarks/bench_peers.py`` when present and importable.

    Parameters
    ----------
    quick : bool
        Dimension 2 only, 3 repeats (else dimensions 2-5, 7 repeats).

    Returns
    -------
    PeersSection or Skipped
        The peers' versions and the text table, or why the section did not run.
    """
    try:
        mod = _repo_benchmark("bench_peers")
    except Exception as exc:
        return Skipped(f"benchmarks/bench_peers.py failed to import: {type(exc).__name__}: "
                       f"{' '.join(str(exc).split())[:200]}")
    if mod is None or not hasattr(mod, "run_peer_benchmark"):
        return Skipped("benchmarks/bench_peers.py not found or without run_peer_benchmark")
    dims, repeats = ((2,), 3) if quick else ((2, 3, 4, 5), 7)
    t0 = time.perf_counter()
    try:
        res = mod.run_peer_benchmark(dims, repeats, 0)
        table = res.table()
    except Exception as exc:
        return Skipped(f"run_peer_benchmark failed: {type(exc).__name__}: "
                       f"{' '.join(str(exc).split())[:200]}")
    return PeersSection(dims=list(dims), repeats=repeats, peers=dict(res.peers), table=table,
                        seconds=time.perf_counter() - t0)

