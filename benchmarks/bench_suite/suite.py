"""Run the sections and write ``bench.json`` (typed records) and ``bench.md``."""

from __future__ import annotations

import logging
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ._util import _SEED, _load_average, machine_info
from .campaign import bench_campaign
from .inner import bench_inner, bench_inner_scaling, bench_long_horizon
from .offline import bench_offline
from .online import OnlineCase, bench_online
from .records import (
    CampaignSection,
    Growth,
    ScalingSection,
    Skipped,
    SuiteResult,
    write_bench_json,
)
from .repo import bench_export, bench_peers
from .report import _target_rows, render_markdown, summary_table
from .scaling import bench_scaling

log = logging.getLogger("selftrig.bench")  # shown by the CLI's logging set-up


#: Every section of the suite, in the order they run.
SECTIONS = ("offline", "online", "scaling", "campaign", "inner", "inner_scaling", "export",
            "long_horizon", "peers")


def run_suite(*, quick: bool = False, out: Path = Path("bench-out"),
              sections: Sequence[str] | None = None, n20: bool | None = None) -> Path:
    """Run the benchmark suite and write ``out/bench.json`` and ``out/bench.md``.

    Parameters
    ----------
    quick : bool
        Small sizes for CI smoke tests (under a minute on 2 cores); the full suite takes
        20-30 minutes.
    out : Path
        Output directory (created). Nothing is written elsewhere: scratch files (campaign
        runs, exported C sources) go to ``out/tmp`` and are removed at the end.
    sections : sequence of str, optional
        Subset of :data:`SECTIONS`; default all. ``online`` needs ``offline`` (it reuses
        its tubes) and adds it when missing.
    n20 : bool, optional
        Also run the inner tube of n_x = 20, N = 20 (about 10 minutes). Default: the
        environment variable ``SELFTRIG_BENCH_N20`` (``1`` to opt in), else False.

    Returns
    -------
    Path
        The path of ``bench.json``.

    Notes
    -----
    Figures only: no target is asserted; each target row says met or missed. The load
    average (``os.getloadavg``) is recorded at the start and at the end of each section,
    since the machine may be shared.
    """
    t0 = time.perf_counter()
    wanted = set(sections or SECTIONS)
    unknown = wanted - set(SECTIONS)
    if unknown:
        from selftrig.errors import InvalidInputError

        raise InvalidInputError(f"`sections` must be a subset of {SECTIONS}; got "
                                f"{sorted(unknown)}")
    if "online" in wanted:
        wanted.add("offline")
    if n20 is None:
        n20 = os.environ.get("SELFTRIG_BENCH_N20", "") == "1"
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    scratch = out / "tmp"
    scratch.mkdir(exist_ok=True)
    res = SuiteResult(quick=quick, date=time.strftime("%Y-%m-%d %H:%M:%S %Z"),
                      machine=machine_info(), n20=n20,
                      scaling=ScalingSection(rows=[], seed=_SEED, per_config_budget_s=0.0,
                                             target_config_budget_s=0.0,
                                             fit_offline_s=Growth(), fit_facets_mean=Growth(),
                                             fit_tables_bytes=Growth()),
                      load={"start": _load_average()})
    cases: dict[str, OnlineCase] = {}

    def done(section: str) -> None:
        res.load[section] = _load_average()
        log.info("bench: %s done at %.0f s (load %s)", section, time.perf_counter() - t0,
                 res.load[section])

    def guarded(name: str, run: Callable[[], Any]) -> Any:
        """Run one section; a failure is logged and recorded, the other sections still run."""
        try:
            return run()
        except Exception as exc:
            log.exception("bench: section %s failed", name)
            res.notes.append(f"section {name} failed: {type(exc).__name__}: "
                             f"{' '.join(str(exc).split())[:300]}")
            return None
        finally:
            done(name)

    def campaign() -> CampaignSection:
        with tempfile.TemporaryDirectory(prefix="campaign-", dir=scratch) as tmp:
            return bench_campaign(quick=quick, workdir=Path(tmp))

    try:
        if "offline" in wanted:
            got = guarded("offline", lambda: bench_offline(quick=quick))
            if got is not None:
                res.offline, cases = got
                if isinstance(res.offline.example3, Skipped):
                    res.notes.append("Example 3 skipped: " + res.offline.example3.skipped)
        if "online" in wanted and cases:
            res.online = guarded("online", lambda: bench_online(cases, quick=quick)) or {}
            res.notes.append("RSTMPC is a reconstruction of Brunner et al. (see docs); it "
                             "applies to time-invariant systems only (skipped on Example 2).")
        if "scaling" in wanted:
            res.scaling = guarded("scaling", lambda: bench_scaling(
                quick=quick, total_budget=15.0 if quick else 330.0)) or res.scaling
        if "campaign" in wanted:
            got = guarded("campaign", campaign)
            if got is not None:
                res.campaign = got
        issue11: list[tuple[str, Callable[[], Any]]] = [
            ("inner", lambda: bench_inner(quick=quick)),
            ("inner_scaling", lambda: bench_inner_scaling(quick=quick, n20=n20)),
            ("export", lambda: bench_export(quick=quick, workdir=scratch)),
            ("long_horizon", lambda: bench_long_horizon(quick=quick)),
            ("peers", lambda: bench_peers(quick=quick))]
        for name, run in issue11:
            if name in wanted:
                setattr(res, name, guarded(name, run) or Skipped("section failed (see Notes)"))
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    res.seconds = time.perf_counter() - t0
    res.targets = _target_rows(res, quick)
    path = write_bench_json(out / "bench.json", res)
    (out / "bench.md").write_text(render_markdown(res))
    log.info("bench summary\n%s", summary_table(res))
    return path
