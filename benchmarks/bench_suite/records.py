"""Typed records of the benchmark suite and their one serialisation to ``bench.json``.

Every section returns a dataclass (or :class:`Skipped`); :func:`to_json` turns a record
into the JSON document (strict JSON through :mod:`selftrig._json`: ``inf``/``nan`` are
the strings ``"inf"``/``"nan"``), :func:`from_json` reads such a document back into the
records (what the Markdown renderer and the target rows of a saved ``bench.json`` use).

Optional fields declared with ``metadata=ABSENT`` are left out of the document when ``None``
(a figure that was not measured on that path, e.g. the offline seconds of a configuration
that timed out), so ``"offline_s" in row`` keeps meaning "measured"; the other fields are
always written (``null`` when ``None``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from selftrig import _json

__all__ = [
    "ABSENT",
    "CampaignRun",
    "CampaignSection",
    "ClosedLoopStats",
    "ConservatismRow",
    "DecisionTiming",
    "Example3Case",
    "Example3Offline",
    "ExportRow",
    "ExportSection",
    "Growth",
    "GrowthInN",
    "GrowthInNx",
    "InnerScalingRow",
    "InnerScalingSection",
    "InnerSection",
    "InvariantSets",
    "LongHorizon",
    "Machine",
    "MaximalRpiResult",
    "MrpiResult",
    "OfflineExample",
    "OfflineSection",
    "OnlineExample",
    "PeersSection",
    "Precomputed",
    "Profile",
    "ProfileRow",
    "Sandwich",
    "ScalingRow",
    "ScalingSection",
    "Skipped",
    "SolveStats",
    "SuiteResult",
    "TablesBytes",
    "TargetRow",
    "TubeStep",
    "from_json",
    "revive",
    "to_json",
    "write_bench_json",
]

R = TypeVar("R")

_ABSENT = "absent_if_none"


#: ``field(default=None, metadata=ABSENT)``: an optional figure :func:`to_json` omits when None.
ABSENT = types.MappingProxyType({_ABSENT: True})


# ---------------------------------------------------------------------------- shared
@dataclass
class Skipped:
    """A section or example that did not run, and why (``{"skipped": reason}``)."""

    skipped: str


@dataclass
class SolveStats:
    """Median / p95 / max over states of per-state medians, in microseconds."""

    n: int
    median_us: float | None
    p95_us: float | None
    max_us: float | None


@dataclass
class DecisionTiming:
    """Decision times of one controller on a set of states (online section, scaling)."""

    states: int
    infeasible_states: int
    repeats: int
    solve: SolveStats  # Decision.solve_time
    wall: SolveStats  # the whole decide() call
    constructor_s: float | None = field(default=None, metadata=ABSENT)


@dataclass
class ProfileRow:
    """One function of a cProfile run of ``decide``."""

    function: str
    calls_per_decide: float
    tottime_share: float


@dataclass
class Profile:
    """Where the time of ``decide`` goes (top functions by own time)."""

    top: list[ProfileRow]
    function_calls_per_decide: float


@dataclass
class Precomputed:
    """Bytes of the tube arrays and of the step tables a controller keeps, rows of tables."""

    tube_bytes: int
    tables_bytes: int
    table_rows: int


@dataclass
class TablesBytes:
    """Step tables of a controller, each shared table object counted once."""

    tables_bytes: int
    table_rows: int
    distinct_tables: int
    instants: int


@dataclass
class Machine:
    """Where the suite ran."""

    cpu: str
    cores: int | None
    affinity: int | None
    platform: str
    python: str
    versions: dict[str, str | None]
    highs: str | None


@dataclass
class TargetRow:
    """One target of issues #8 / #11: measured value, threshold, met or missed."""

    key: str
    target: str
    measured: float | None
    threshold: float
    unit: str
    status: str  # "met", "missed" or "not measured"
    note: str


# ---------------------------------------------------------------------------- online
@dataclass
class OnlineExample:
    """Online section of one example: every solver on the same closed-loop states."""

    states_from: str
    n_states: int
    methods: dict[str, DecisionTiming | Skipped]
    ratios_vs_exact: dict[str, float | None]
    exact_by_input_rule_median_us: dict[str, float | None]
    numpy_matvec_floor_us: float
    exact_profile: Profile


# ---------------------------------------------------------------------------- offline
@dataclass
class OfflineExample:
    """Offline phase of Example 1 or 2 (seconds: best of the repeats; peaks: traced run)."""

    horizon: int
    nx: int
    nu: int
    build_s: float
    build_info: dict[str, Any]
    tube_s: float
    facets: list[int]
    tables_s: float
    controller_exact_s: float
    controller_paper_milp_s: float
    controller_exact_milp_s: float
    tube_plus_precompute_s: float
    precomputed: Precomputed
    peak_tube_bytes: int
    peak_controller_exact_bytes: int


@dataclass
class MrpiResult:
    """The epsilon-mRPI set of Example 1's A + B K."""

    epsilon: float
    s: int
    seconds: float
    facets: int
    peak_bytes: int


@dataclass
class MaximalRpiResult:
    """The maximal RPI set of Example 1's A + B K."""

    iterations: int
    seconds: float
    facets: int
    peak_bytes: int


@dataclass
class InvariantSets:
    """Invariant sets of Example 1."""

    mrpi: MrpiResult
    maximal_rpi: MaximalRpiResult


@dataclass
class Example3Case:
    """Task compilation and controller tables of one Algorithm 1 case of Example 3."""

    horizon: int
    compile_s: float
    controller_exact_s: float
    tube_plus_precompute_s: float
    plans_tested: int
    steps_computed: int
    facets: list[int]
    precomputed: Precomputed
    peak_compile_bytes: int


@dataclass
class Example3Offline:
    """Example 3: every case, and the figures of the slowest one at the top level."""

    cases: dict[str, Example3Case]
    horizon: int
    tube_plus_precompute_s: float
    facets: list[int]
    precomputed: Precomputed
    controller_exact_s: float
    tube_s: float


@dataclass
class OfflineSection:
    """The offline section (absent entries: not run)."""

    example1: OfflineExample | Skipped | None = field(default=None, metadata=ABSENT)
    example2: OfflineExample | Skipped | None = field(default=None, metadata=ABSENT)
    invariant_example1: InvariantSets | None = field(default=None, metadata=ABSENT)
    example3: Example3Offline | Skipped | None = field(default=None, metadata=ABSENT)


# ---------------------------------------------------------------------------- scaling
@dataclass
class TubeStep:
    """One finished backward step reported by a scaling child before its deadline."""

    k: int
    facets: int
    seconds: float


@dataclass
class ScalingRow:
    """One (n_x, n_u, N) configuration of the scaling grid (child process with a budget)."""

    nx: int
    nu: int
    N: int
    status: str
    budget_s: float | None = field(default=None, metadata=ABSENT)
    tube_s: float | None = field(default=None, metadata=ABSENT)
    precompute_s: float | None = field(default=None, metadata=ABSENT)
    offline_s: float | None = field(default=None, metadata=ABSENT)
    facets_mean: float | None = field(default=None, metadata=ABSENT)
    facets_max: int | None = field(default=None, metadata=ABSENT)
    facets_X0: int | None = field(default=None, metadata=ABSENT)
    facets_per_step: list[int] | None = field(default=None, metadata=ABSENT)
    tube_bytes: int | None = field(default=None, metadata=ABSENT)
    tables_bytes: int | None = field(default=None, metadata=ABSENT)
    table_rows: int | None = field(default=None, metadata=ABSENT)
    online: SolveStats | None = field(default=None, metadata=ABSENT)
    online_infeasible: int | None = field(default=None, metadata=ABSENT)
    mean_hold: float | None = field(default=None, metadata=ABSENT)
    online_profile: list[ProfileRow] | None = field(default=None, metadata=ABSENT)
    offline_peak_bytes: int | None = None  # written as null when not traced
    tube_steps_done: int | None = field(default=None, metadata=ABSENT)
    tube_last_step: TubeStep | None = field(default=None, metadata=ABSENT)
    tube_partial_facets: list[int] | None = field(default=None, metadata=ABSENT)
    tube_partial_seconds: list[float] | None = field(default=None, metadata=ABSENT)
    wall_s: float | None = field(default=None, metadata=ABSENT)


@dataclass
class GrowthInN:
    """``value ~ c N^exponent_N`` for one (n_x, n_u)."""

    nx: int
    nu: int
    exponent_N: float
    c: float
    points: int


@dataclass
class GrowthInNx:
    """``value ~ c factor_per_state^{n_x}`` for one (n_u, N)."""

    nu: int
    N: int
    factor_per_state: float
    points: int


@dataclass
class Growth:
    """Least-squares growth fits of one figure over the ok rows."""

    power_law_in_N: list[GrowthInN] = field(default_factory=list)
    exponential_in_nx: list[GrowthInNx] = field(default_factory=list)


@dataclass
class ScalingSection:
    """The scaling grid of random stabilisable systems."""

    rows: list[ScalingRow]
    seed: int
    per_config_budget_s: float
    target_config_budget_s: float
    fit_offline_s: Growth
    fit_facets_mean: Growth
    fit_tables_bytes: Growth
    seconds: float | None = field(default=None, metadata=ABSENT)


# ---------------------------------------------------------------------------- campaign
@dataclass
class CampaignRun:
    """Monte-Carlo throughput with one number of workers."""

    workers: int
    runs_per_method: int
    jobs: int
    seconds: float
    jobs_per_s: float
    runs_per_s: float
    ok: bool
    violations: int
    failures: int


@dataclass
class CampaignSection:
    """Campaign throughput of Example 1 (every method of its comparison)."""

    methods: list[str]
    runs: list[CampaignRun]


# ---------------------------------------------------------------------------- inner (#11)
@dataclass
class ClosedLoopStats:
    """Algorithm 1 (exact solver) on one tube over seeded disturbance sequences."""

    runs: int
    failed: int
    steps: int
    samplings: int
    mean_inter_sampling: float
    samplings_per_run: float
    cost_mean: float | None


@dataclass
class ConservatismRow:
    """Exact against inner tube on one problem (the conservatism table of issue #11)."""

    name: str
    status: str
    nx: int | None = field(default=None, metadata=ABSENT)
    nu: int | None = field(default=None, metadata=ABSENT)
    N: int | None = field(default=None, metadata=ABSENT)
    complexity: int | None = None  # always written (null: the default complexity)
    exact_s: float | None = field(default=None, metadata=ABSENT)
    inner_s: float | None = field(default=None, metadata=ABSENT)
    volume_error: str | None = field(default=None, metadata=ABSENT)
    volume_ratio_0: float | None = field(default=None, metadata=ABSENT)
    volume_ratio_min: float | None = field(default=None, metadata=ABSENT)
    coverage_median: float | None = field(default=None, metadata=ABSENT)
    coverage_min: float | None = field(default=None, metadata=ABSENT)
    rows_exact_0: int | None = field(default=None, metadata=ABSENT)
    rows_inner_0: int | None = field(default=None, metadata=ABSENT)
    outer_rays: int | None = field(default=None, metadata=ABSENT)
    sandwich_inner_median: float | None = field(default=None, metadata=ABSENT)
    exact_over_outer_median: float | None = field(default=None, metadata=ABSENT)
    x0_in_inner: bool | None = field(default=None, metadata=ABSENT)
    x0_used: list[float] | None = field(default=None, metadata=ABSENT)
    closed_loop: dict[str, ClosedLoopStats] | None = field(default=None, metadata=ABSENT)
    inter_sampling_ratio: float | None = field(default=None, metadata=ABSENT)
    minimal_horizon: dict[str, int | None] | None = field(default=None, metadata=ABSENT)
    kind: str | None = field(default=None, metadata=ABSENT)  # random systems: "random" or "invbox"
    seed: int | None = field(default=None, metadata=ABSENT)
    wall_s: float | None = field(default=None, metadata=ABSENT)


@dataclass
class InnerSection:
    """The conservatism section (where the exact tube finishes)."""

    rows: list[ConservatismRow]
    seeds: int
    rays: int
    outer_rays: int
    median_volume_ratio_by_kind: dict[str, float]
    median_volume_ratio_random: float | None
    random_systems: int
    random_ok: int
    seconds: float


@dataclass
class Sandwich:
    """Radial coverage ray(Y_0) / ray(O_0) against the lifted outer bound O_0."""

    rays: int
    coverage_median: float
    coverage_min: float
    coverage_p10: float
    failed_lps: int
    seconds: float


@dataclass
class InnerScalingRow:
    """Inner tube + controller of one system where the exact tube does not finish."""

    kind: str
    nx: int
    nu: int
    N: int
    status: str
    budget_s: float | None = field(default=None, metadata=ABSENT)
    tube_s: float | None = field(default=None, metadata=ABSENT)
    controller_s: float | None = field(default=None, metadata=ABSENT)
    offline_s: float | None = field(default=None, metadata=ABSENT)
    rows_mean: float | None = field(default=None, metadata=ABSENT)
    rows_max: int | None = field(default=None, metadata=ABSENT)
    step_s_median: float | None = field(default=None, metadata=ABSENT)
    step_s_max: float | None = field(default=None, metadata=ABSENT)
    tube_bytes: int | None = field(default=None, metadata=ABSENT)
    tables_bytes: int | None = field(default=None, metadata=ABSENT)
    table_rows: int | None = field(default=None, metadata=ABSENT)
    distinct_tables: int | None = field(default=None, metadata=ABSENT)
    instants: int | None = field(default=None, metadata=ABSENT)
    mean_inter_sampling: float | None = field(default=None, metadata=ABSENT)
    online: SolveStats | None = field(default=None, metadata=ABSENT)
    sandwich: Sandwich | None = field(default=None, metadata=ABSENT)
    wall_s: float | None = field(default=None, metadata=ABSENT)


@dataclass
class InnerScalingSection:
    """The inner-tube scaling table."""

    rows: list[InnerScalingRow]
    seconds: float


@dataclass
class LongHorizon:
    """Example 1 at a long horizon with ``max_hold``."""

    N: int
    tube_s: float
    distinct_sets: int
    sets: int
    controller_s: float
    max_hold: int
    decide_s: float
    tables_bytes: int
    table_rows: int
    distinct_tables: int
    instants: int


# ---------------------------------------------------------------------------- repo benchmarks
@dataclass
class ExportRow:
    """The exported C decision against the Python ``exact`` path on one example."""

    example: str
    error: str | None = field(default=None, metadata=ABSENT)
    nu: int | None = field(default=None, metadata=ABSENT)
    nx: int | None = field(default=None, metadata=ABSENT)
    N: int | None = field(default=None, metadata=ABSENT)
    rows_k0: int | None = field(default=None, metadata=ABSENT)
    c_decide_median_s: float | None = field(default=None, metadata=ABSENT)
    c_decide_p90_s: float | None = field(default=None, metadata=ABSENT)
    python_decide_median_s: float | None = field(default=None, metadata=ABSENT)
    speedup: float | None = field(default=None, metadata=ABSENT)
    hold_batch_states_per_s: float | None = field(default=None, metadata=ABSENT)
    grid_states: int | None = field(default=None, metadata=ABSENT)
    grid_outside: int | None = field(default=None, metadata=ABSENT)
    code_bytes: int | None = field(default=None, metadata=ABSENT)
    data_bytes: int | None = field(default=None, metadata=ABSENT)


@dataclass
class ExportSection:
    """The C export section (``benchmarks/bench_export.py``)."""

    rows: list[ExportRow]
    settings: dict[str, int]
    cflags: str
    seconds: float


@dataclass
class PeersSection:
    """The peer geometry table (``benchmarks/bench_peers.py``)."""

    dims: list[int]
    repeats: int
    peers: dict[str, str]
    table: str
    seconds: float


# ---------------------------------------------------------------------------- the suite
@dataclass
class SuiteResult:
    """Everything one run of the suite measured (the content of ``bench.json``)."""

    quick: bool
    date: str
    machine: Machine
    n20: bool
    online: dict[str, OnlineExample] = field(default_factory=dict)
    offline: OfflineSection = field(default_factory=OfflineSection)
    scaling: ScalingSection | None = None
    campaign: CampaignSection | None = field(default=None, metadata=ABSENT)
    inner: InnerSection | Skipped | None = field(default=None, metadata=ABSENT)
    inner_scaling: InnerScalingSection | Skipped | None = field(default=None, metadata=ABSENT)
    export: ExportSection | Skipped | None = field(default=None, metadata=ABSENT)
    long_horizon: LongHorizon | Skipped | None = field(default=None, metadata=ABSENT)
    peers: PeersSection | Skipped | None = field(default=None, metadata=ABSENT)
    notes: list[str] = field(default_factory=list)
    load: dict[str, list[float] | None] = field(default_factory=dict)
    seconds: float = 0.0
    targets: list[TargetRow] = field(default_factory=list)


# ---------------------------------------------------------------------------- (de)serialise
def _plain(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out = {}
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if value is None and f.metadata.get(_ABSENT):
                continue
            out[f.name] = _plain(value)
        return out
    if isinstance(obj, Mapping):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    return obj


def to_json(record: Any) -> Any:
    """The JSON document of a record (or of dicts and lists holding records).

    Parameters
    ----------
    record : object
        A record of this module, or a mapping / list containing records.

    Returns
    -------
    object
        Plain JSON types: dataclasses become objects (fields declared with ``metadata=ABSENT``
        are left out when ``None``), then the package's JSON policy
        (:func:`selftrig._json.to_jsonable`) maps numpy values and non-finite floats.
    """
    return _json.to_jsonable(_plain(record))


def write_bench_json(path: Path, result: SuiteResult) -> Path:
    """Write ``result`` to ``path`` as indented strict JSON (the one writer of bench.json).

    Parameters
    ----------
    path : Path
        The file to write (parent directories are created).
    result : SuiteResult
        The suite's result.

    Returns
    -------
    Path
        ``path``.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(to_json(result), indent=2, allow_nan=False) + "\n")
    return path


_NON_FINITE = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}


def revive(doc: Any) -> Any:
    """Undo the JSON policy's mapping of non-finite floats (``"inf"`` -> ``inf``, ...).

    Parameters
    ----------
    doc : object
        A JSON document read from ``bench.json``.

    Returns
    -------
    object
        The same document with the strings ``"inf"``, ``"-inf"``, ``"nan"`` as floats.
    """
    if isinstance(doc, str):
        return _NON_FINITE.get(doc, doc)
    if isinstance(doc, Mapping):
        return {k: revive(v) for k, v in doc.items()}
    if isinstance(doc, list):
        return [revive(v) for v in doc]
    return doc


def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls, globalns=globals())


def _convert(tp: Any, value: Any, where: str) -> Any:
    if value is None or tp is Any:
        return value
    origin = typing.get_origin(tp)
    if origin in (types.UnionType, typing.Union):
        options = [a for a in typing.get_args(tp) if a is not type(None)]
        classes = [a for a in options if dataclasses.is_dataclass(a)]
        if isinstance(value, Mapping) and classes:
            if Skipped in classes and "skipped" in value:
                return _convert(Skipped, value, where)
            last: Exception | None = None
            for c in classes:
                if c is Skipped:
                    continue
                try:
                    return _convert(c, value, where)
                except (TypeError, KeyError) as exc:
                    last = exc
            raise TypeError(f"{where}: matches none of {classes}: {last}")
        return value
    if origin is list:
        (item,) = typing.get_args(tp)
        return [_convert(item, v, f"{where}[{i}]") for i, v in enumerate(value)]
    if origin is dict:
        _, item = typing.get_args(tp)
        return {k: _convert(item, v, f"{where}[{k!r}]") for k, v in value.items()}
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        if not isinstance(value, Mapping):
            if isinstance(value, tp):
                return value
            raise TypeError(f"{where}: expected an object for {tp.__name__}, got "
                            f"{type(value).__name__}")
        hints = _hints(tp)
        names = {f.name for f in dataclasses.fields(tp)}
        unknown = set(value) - names
        if unknown:
            raise TypeError(f"{where}: {tp.__name__} has no field(s) {sorted(unknown)}")
        return tp(**{k: _convert(hints[k], v, f"{where}.{k}") for k, v in value.items()})
    return value


def from_json(cls: type[R], doc: Mapping[str, Any]) -> R:
    """Build the record ``cls`` from its JSON document (nested records included).

    Parameters
    ----------
    cls : type
        A record class of this module.
    doc : Mapping
        Its document (:func:`to_json` output, ``bench.json`` content, or a child
        process's message); non-finite strings are revived first (:func:`revive`).

    Returns
    -------
    cls
        The record.

    Raises
    ------
    TypeError
        If a key is not a field of its record or a required field is missing.
    """
    out: R = _convert(cls, revive(dict(doc)), cls.__name__)
    return out
