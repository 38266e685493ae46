"""What each CLI command does (the CLI only parses arguments and calls these)."""

from __future__ import annotations

import json
import logging
import re
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from selftrig import _json
from selftrig.errors import (
    EmptySetError,
    InfeasibleProblemError,
    InvalidInputError,
    ProblemFileError,
)
from selftrig.experiments.common import (
    compute_offline,
    make_controller,
    method_problem,
    write_json,
)
from selftrig.experiments.comparison import ComparisonResult, run_comparison
from selftrig.experiments.progress import plural
from selftrig.scenarios import BuiltProblem, build_problem, load, scenario_path
from selftrig.scenarios.methods import parse_method

__all__ = ["bench", "campaign", "check_problem", "find_suite", "load_suite", "reproduce",
           "run_problem", "state_space_map"]

log = logging.getLogger("selftrig")


def _emit(text: str) -> None:
    sys.stdout.write(text.rstrip("\n") + "\n")
    sys.stdout.flush()


def _report_comparison(res: ComparisonResult, title: str) -> None:
    _emit(f"\n== {title}")
    notes = list(res.scenario.notes)
    if any(not name.startswith("algorithm1") for name in res.records):
        from selftrig.baselines import RECONSTRUCTION_NOTE

        # once, next to every comparison with the MPC baselines (replaces a file's own note)
        notes = [n for n in notes if "reconstruction" not in n.lower()] + [RECONSTRUCTION_NOTE]
    for note in notes:
        _emit(f"note: {note}")
    _emit(f"horizon N = {res.results['horizon']}, runs = {res.results['runs']}, "
          f"seed = {res.results['seed']}, disturbance = {res.results['disturbance'].get('name')}")
    _emit(res.table)
    _emit(f"results: {res.out_dir / 'results.json'}")


def reproduce(target: str, *, out: Path, runs: int | None, seed: int | None,
              as_printed: bool = False, progress: bool = False,
              example1: Mapping[str, Any] | None = None) -> int:
    """Reproduce one example or all of them (and the HTML report for ``all``).

    Parameters
    ----------
    target : {"example1", "example2", "example3", "all"}
        Which example of the paper.
    out : Path
        Output directory (results JSON, figures, ``report.html`` for ``all``).
    runs : int or None
        Monte-Carlo runs per method (``--runs``); None: the scenario file's
        ``simulation.runs``.
    seed : int or None
        Base seed (``--seed``); None: the file's ``simulation.seed``.
    as_printed : bool, default False
        Example 2 only: run the data as printed in the paper, which fails with the
        diagnosis of why (exit code 1).
    progress : bool, default False
        Show progress of the long phases (tube, controller set-up, runs).
    example1 : mapping, optional
        Extra keyword arguments of :func:`selftrig.experiments.paper.example1`
        (``pareto_runs``, ``workers``, ``forever_runs``, ``forever_steps``: the
        ``--pareto-runs``, ``--workers``, ``--forever-runs``, ``--forever-steps`` flags;
        None values are dropped).

    Returns
    -------
    int
        The exit code: 0 when every run was safe and succeeded, else 1.

    Raises
    ------
    ProblemFileError
        ``as_printed`` with a target other than ``example2``.
    """
    from selftrig.experiments import paper

    if as_printed:
        if target != "example2":
            raise ProblemFileError("--as-printed applies to example2 only")
        paper.example2_as_printed()  # raises the diagnosis (EmptySetError -> exit 1)
        return 1
    results: dict[str, Any] = {}
    ok = True
    t0 = time.perf_counter()
    if target in ("example1", "all"):
        extra = {k: v for k, v in (example1 or {}).items() if v is not None}
        r1 = paper.example1(out, runs=runs, seed=seed, progress=progress, **extra)
        _report_comparison(r1, "Example 1: Algorithm 1 vs RSTMPC (reconstructed baseline)")
        results["example1"] = r1
        ok &= r1.ok
    if target in ("example2", "all"):
        r2 = paper.example2(out, runs=runs, seed=seed, progress=progress)
        _report_comparison(r2, "Example 2: time-varying system, singular A_k (runnable variant)")
        _emit(f"printed data: {r2.results['as_printed_diagnosis']}")
        dist = r2.results["control_updates_distribution"]
        _emit("control updates per run (count: runs): "
              + ", ".join(f"{k}: {v}" for k, v in dist.items()))
        results["example2"] = r2
        ok &= r2.ok
    if target in ("example3", "all"):
        from selftrig.experiments import example3

        r3 = example3.run(out, seed=seed, progress=progress)
        _emit("\n== Example 3: robot motion planning with temporal tasks")
        _emit(r3.summary_text())
        results["example3"] = r3
        ok &= r3.ok
    if target == "all":
        from selftrig.experiments.report import write_report

        path = write_report(results, out, seconds=time.perf_counter() - t0)
        _emit(f"\nreport: {path}")
    if not ok:
        log.error("some runs failed or violated constraints; see the tables above")
    return 0 if ok else 1


def _load(problem: str, variant: str | None, tube: Mapping[str, Any] | None = None) -> Any:
    path = scenario_path(problem)
    if not path.exists():
        raise ProblemFileError(f"problem file not found: {problem}")
    return load(problem, variant=variant).with_tube(**(tube or {}))


def _needs_x0(built: BuiltProblem, what: str) -> None:
    if built.problem.x0 is None:
        raise ProblemFileError(f"{built.scenario.source}: missing `initial.x0` (or "
                               f"`initial.states`): {what} starts the closed loop from it")


def validate_for_commands(built: BuiltProblem) -> None:
    """Raise ProblemFileError for anything ``run`` or ``campaign`` would trip over later.

    Every method of ``comparison.methods`` must apply to the system and the file must give
    an initial state; ``check`` calls this before the (possibly long) tube computation.
    """
    for name in built.scenario.methods:
        why = method_problem(parse_method(name), built)
        if why is not None:
            raise ProblemFileError(f"{built.scenario.source}: {why}")
    _needs_x0(built, "`run` and `campaign`")


def run_problem(problem: str, *, variant: str | None, out: Path, runs: int | None,
                seed: int | None, progress: bool = False,
                tube: Mapping[str, Any] | None = None, plane: tuple[int, int] | None = None,
                report: bool = True) -> int:
    """Run the comparison of a problem file, print its table and write ``out/report.html``.

    Parameters
    ----------
    problem : str
        A problem file path or a shipped scenario name (``"example1"``).
    variant : str or None
        A ``[variants.NAME]`` of the file to apply (``--variant``), None for the base file.
    out : Path
        Output directory.
    runs : int or None
        Monte-Carlo runs per method; None: the file's ``simulation.runs``.
    seed : int or None
        Base seed; None: the file's ``simulation.seed``.
    progress : bool, default False
        Show progress of the long phases (tube, controller set-up, runs).
    tube : mapping, optional
        ``[tube]`` overrides from the CLI flags (``--tube-method``, ``--complexity``,
        ``--budget-seconds``, ``--budget-facets``); None values are ignored.
    plane : (int, int), optional
        The two state coordinates (0-based) of the report's projections (``--plane``,
        1-based on the command line); default (0, 1).
    report : bool, default True
        Write ``out/report.html``.

    Returns
    -------
    int
        The exit code: 0 when every run was safe and succeeded, else 1.

    Raises
    ------
    ProblemFileError
        A malformed file, a method that does not apply to the system, or no initial state.
    InvalidInputError
        A bad ``plane``.
    """
    scenario = _load(problem, variant, tube)
    built = build_problem(scenario)
    validate_for_commands(built)
    if plane is not None:
        check_plane(plane, built.problem.nx)
    res = run_comparison(scenario, out=out, runs=runs, seed=seed, progress=progress,
                         built=built)
    _report_comparison(res, f"{scenario.name}: {scenario.description}")
    if report:
        from selftrig.experiments.problem_report import write_problem_report

        path = write_problem_report(res, out, plane=plane or (0, 1))
        _emit(f"report: {path}")
    return 0 if res.ok else 1


def check_plane(plane: tuple[int, int], nx: int) -> None:
    """Raise InvalidInputError unless ``plane`` is two distinct state indices (0-based)."""
    i, j = plane
    if i == j or not (0 <= i < nx and 0 <= j < nx):
        raise InvalidInputError(f"--plane {i + 1},{j + 1}: needs two different state indices "
                                f"between 1 and n_x = {nx}")


def check_problem(problem: str, *, variant: str | None, as_json: bool = False,
                  tube: Mapping[str, Any] | None = None, progress: bool = False) -> int:
    """Validate a problem file for every command, compute the tube and check x0.

    Exit code 2 (a ProblemFileError) for anything ``run``, ``campaign`` or ``map`` would
    reject later: a method that does not apply to the system, a missing initial state.
    Exit code 1 when the tube is empty or an initial state is outside X*_0.

    Parameters
    ----------
    problem : str
        A problem file path or a shipped scenario name (``"example1"``).
    variant : str or None
        A ``[variants.NAME]`` of the file to apply (``--variant``), None for the base file.
    as_json : bool, default False
        Print the report as JSON (``--json``) instead of text.
    tube : mapping, optional
        ``[tube]`` overrides from the CLI flags (``--tube-method``, ``--complexity``,
        ``--budget-seconds``, ``--budget-facets``); None values are ignored.
    progress : bool, default False
        Show progress of the long phases (tube, controller set-up, runs).

    Returns
    -------
    int
        The exit code: 0 (valid and feasible) or 1 (not feasible).

    Raises
    ------
    ProblemFileError
        Anything the other commands would reject (exit code 2 in the CLI).
    """
    scenario = _load(problem, variant, tube)
    report: dict[str, Any] = {"scenario": scenario.name, "valid": True}
    try:
        built = build_problem(scenario)
        validate_for_commands(built)
        off = compute_offline(built, progress=progress, check_initial=False)
        for i, x in enumerate(scenario.x0):
            _check_state(off, x, i, len(scenario.x0))
        _set_up_baselines(scenario.methods, off)
    except (EmptySetError, InfeasibleProblemError) as exc:
        report.update({"feasible": False, "reason": " ".join(str(exc).split())})
        if as_json:
            _emit(_json.dumps(report, indent=2))
        else:
            _emit(f"{scenario.name}: valid problem file; NOT feasible: {report['reason']}")
        return 1
    report.update({"feasible": True, **off.summary()})
    report["inner_from"] = off.tube.inner_from
    report["switch_reason"] = off.tube.switch_reason
    x0 = built.problem.x0
    S0 = off.tube.sets[0]
    if x0 is not None:
        # 0.0 - v: no "-0" in the output
        report["x0_margin"] = 0.0 - float(S0.violation(x0))
        report["x0_margin_meaning"] = MARGIN_MEANING
    report["commands"] = {"run": "ok", "campaign": "ok",
                          "map": "ok" if built.problem.nx == 2 else
                          f"n_x = {built.problem.nx}: pass --plane i,j (a 2-D slice)"}
    if as_json:
        _emit(_json.dumps(report, indent=2))
        return 0
    pb = built.problem
    _emit(f"{scenario.name}: valid problem file; horizon N = {pb.N}, n_x = {pb.nx}, "
          f"n_u = {pb.nu}; target tube computed in {off.seconds:.3f} s")
    _emit("facets per step: " + ", ".join(f"X*_{s['k']}={s['facets']}"
                                           for s in report["tube_steps"]))
    methods = sorted({s["method"] for s in report["tube_steps"] if "method" in s})
    if methods and methods != ["exact"]:
        _emit("method per step: " + ", ".join(f"X*_{s['k']}={s.get('method', '?')}"
                                               for s in report["tube_steps"]))
    if off.tube.inner_from is not None and off.tube.switch_reason:
        _emit(f"inner sets from X*_{off.tube.inner_from} down: {off.tube.switch_reason}")
    if x0 is not None:
        _emit(f"x0 = {np.array2string(x0, precision=4)} is in X*_0 "
              f"(distance to the nearest facet of X*_0: {report['x0_margin']:.4g} in "
              "state units)")
    if len(scenario.x0) > 1:
        _emit(f"all {plural(len(scenario.x0), 'initial state')} of `initial.states` are in "
              "X*_0")
    baselines = any(parse_method(m).family != "algorithm1" for m in scenario.methods)
    _emit(f"methods: {', '.join(scenario.methods)} (all apply to this system"
          + ("; the MPC baselines were set up)" if baselines else ")"))
    if pb.nx != 2:
        _emit(f"map: n_x = {pb.nx}; `selftrig map` needs a 2-D slice: --plane i,j")
    return 0


def _set_up_baselines(methods: Sequence[str], off: Any) -> None:
    """Set up each MPC baseline of ``methods`` as ``run`` will (its terminal-set checks:
    RPI, inside X, K Ω inside U); a failure is the ProblemFileError ``run`` would raise.
    Algorithm 1's methods need only the tube, which ``check`` has computed."""
    for name in methods:
        spec = parse_method(name)
        if spec.family != "algorithm1":
            make_controller(spec, off)


#: what the x0 margin of ``check`` measures
MARGIN_MEANING = ("min_i (b_i - a_i' x0) over the unit-norm rows of X*_0: the distance from "
                  "x0 to the nearest facet hyperplane of X*_0, in the units of the state "
                  "(> 0 inside)")


def _check_state(off: Any, x: Any, i: int, n: int) -> None:
    viol = float(off.tube.sets[0].violation(x))
    if viol > 0.0:  # exact, toward safety (as check_x0)
        which = "x0" if n == 1 else f"initial.states[{i}]"
        raise InfeasibleProblemError(
            f"{which} = {np.array2string(np.asarray(x), precision=4)} is outside X*_0: the "
            f"target tube is not reachable from it (largest constraint violation {viol:.4g}: "
            "how far x0 lies beyond a facet of X*_0, unit-norm rows, in state units)",
            margin=-viol)


def campaign(problem: str, *, variant: str | None, out: Path, runs: int, seed: int,
             methods: Sequence[str] | None, disturbances: Sequence[str] | None, workers: int,
             scheduler: str | None, resume: bool, progress: bool,
             tube: Mapping[str, Any] | None = None) -> int:
    """Run a Monte-Carlo campaign (one JSON-lines record per run; resumable).

    Parameters
    ----------
    problem : str
        A problem file path or a shipped scenario name (``"example1"``).
    variant : str or None
        A ``[variants.NAME]`` of the file to apply (``--variant``), None for the base file.
    out : Path
        Output directory (``runs.jsonl``, manifest, figures).
    runs : int
        Runs per method, disturbance model and initial state (seeds
        ``seed..seed + runs - 1``).
    seed : int
        The first seed.
    methods : sequence of str or None
        Method names (``--method``); None: the file's ``comparison.methods``.
    disturbances : sequence of str or None
        Disturbance model names; None: the file's ``simulation.disturbance``.
    workers : int
        Worker processes (1: in-process).
    scheduler : str or None
        Address of a dask scheduler, None for local workers.
    resume : bool
        Continue the campaign whose records are in ``out`` (``--resume``).
    progress : bool
        Show progress with an ETA.
    tube : mapping, optional
        ``[tube]`` overrides from the CLI flags (``--tube-method``, ``--complexity``,
        ``--budget-seconds``, ``--budget-facets``); None values are ignored.

    Returns
    -------
    int
        The exit code: 0 when every run was safe and succeeded, else 1.

    Raises
    ------
    InvalidInputError
        ``out`` already holds records and ``resume`` is False.
    ProblemFileError
        A method that does not apply to the system, or no initial state.
    CampaignMismatchError
        With ``resume``, if ``out`` holds a campaign of other data.
    CampaignInterrupted
        On SIGINT/SIGTERM, after the finished records are written.
    """
    from selftrig.experiments.campaigns import run_problem_campaign

    records = out / "runs.jsonl"
    if not resume and records.exists() and records.stat().st_size > 0:
        raise InvalidInputError(f"{out} already holds campaign records ({records}); pass "
                                "--resume to continue that campaign, or choose another --out")
    scenario = _load(problem, variant, tube)
    built = build_problem(scenario)
    for name in methods or scenario.methods:
        why = method_problem(parse_method(name, "--method"), built)
        if why is not None:
            raise ProblemFileError(f"{scenario.source}: {why}")
    _needs_x0(built, "`campaign`")
    if tube and any(v is not None for v in tube.values()):
        # the workers read the problem from a file: give them one with the flags' [tube]
        out.mkdir(parents=True, exist_ok=True)
        derived = out / "problem.toml"
        derived.write_text(toml_text(dict(scenario.raw)))
        log.info("campaign: the problem with the --tube-method/--complexity/--budget-* flags "
                 "applied is %s", derived)
        problem, variant = str(derived), None  # the variant is applied in it
    summary = run_problem_campaign(problem, variant=variant, out=out, runs=runs, seed=seed,
                                   methods=methods, disturbances=disturbances, workers=workers,
                                   scheduler=scheduler, resume=resume, progress=progress)
    _emit(summary["table"])
    _emit(f"records: {summary['records_path']}")
    if summary["figures"]:
        _emit(f"figure: {summary['figures'][0]}")
    return 0 if summary["ok"] else 1


def state_space_map(problem: str, *, variant: str | None, grid: int, out: Path,
                    plane: tuple[int, int] | None = None, at: Sequence[float] | None = None,
                    tube: Mapping[str, Any] | None = None, progress: bool = False) -> int:
    """Heat map of the hold M(x) Algorithm 1 would pick at k = 0 over a grid of X*_0.

    For n_x > 2, over the 2-D slice of X*_0 through ``at`` (default x0) spanned by the
    state coordinates ``plane`` (0-based).

    Parameters
    ----------
    problem : str
        A problem file path or a shipped scenario name (``"example1"``).
    variant : str or None
        A ``[variants.NAME]`` of the file to apply (``--variant``), None for the base file.
    grid : int
        Grid points per axis (``--grid``).
    out : Path
        Output directory (figure and ``state_space_map.json`` under ``out/<name>``).
    plane : (int, int), optional
        The two state coordinates (0-based) of the slice; required when n_x > 2.
    at : sequence of float, optional
        A full state fixing the other coordinates of the slice (default x0; the origin
        for n_x = 2).
    tube : mapping, optional
        ``[tube]`` overrides from the CLI flags (``--tube-method``, ``--complexity``,
        ``--budget-seconds``, ``--budget-facets``); None values are ignored.
    progress : bool, default False
        Show progress of the long phases (tube, controller set-up, runs).

    Returns
    -------
    int
        The exit code: 0, or 1 when no grid point lies strictly inside X*_0.

    Raises
    ------
    InvalidInputError
        n_x > 2 without ``plane``, a bad ``plane`` or ``at``.
    """
    from selftrig.experiments.statemap import compute_map, figure_map

    scenario = _load(problem, variant, tube)
    built = build_problem(scenario)
    nx = built.problem.nx
    if plane is None:
        if nx != 2:
            raise InvalidInputError(
                f"{scenario.source}: the state-space map is 2-D and this system has n_x = "
                f"{nx} states: choose a slice with --plane i,j (1-based state indices; the "
                "other states are fixed at x0, or at --at)")
        plane = (0, 1)
    check_plane(plane, nx)
    point = _slice_point(built, at, plane)
    off = compute_offline(built, progress=progress, check_initial=False)  # x0 may be outside
    hold_options = {key: value for key, value in built.controller_options().items()
                    if key in ("hold_rule", "beta", "max_hold", "tail")}
    smap = compute_map(off.tube, grid, plane=plane, point=point, options=hold_options)
    out_dir = out / scenario.name
    title = scenario.name if nx == 2 else f"{scenario.name}, slice {smap.slice_text()}"
    paths = figure_map(smap, off.tube, out_dir, title=title)
    write_json(out_dir / "state_space_map.json", smap.to_dict())
    if smap.n_points == 0:
        _emit(f"{scenario.name}: no grid point strictly inside X*_0; use a finer --grid")
        return 1
    _emit(f"{scenario.name}: {smap.describe()}; figure {paths[0]}")
    return 0


def _slice_point(built: BuiltProblem, at: Sequence[float] | None,
                 plane: tuple[int, int]) -> Any:
    nx = built.problem.nx
    if at is not None:
        if len(at) != nx:
            raise InvalidInputError(f"--at needs {nx} comma-separated numbers (a full state; "
                                    f"the plane coordinates are ignored); got {len(at)}")
        return np.asarray(at, dtype=float)
    if nx == 2:
        return np.zeros(2)
    if built.problem.x0 is None:
        raise ProblemFileError(f"{built.scenario.source}: missing `initial.x0`: the slice "
                               f"--plane {plane[0] + 1},{plane[1] + 1} fixes the other states at "
                               "x0 (or pass --at)")
    return np.asarray(built.problem.x0, dtype=float)


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def toml_text(data: Mapping[str, Any]) -> str:
    """TOML text of parsed problem-file data (one ``key = value`` line per top-level key).

    Tables are written inline (TOML 1.0), which covers everything ``tomllib`` produces
    from a problem file (tables, arrays, strings, numbers, booleans). The text is read
    back and compared, so a value that does not survive the round trip is an error, not
    a silently different problem.
    """
    import tomllib

    def key(k: str) -> str:
        return k if _BARE_KEY.match(k) else json.dumps(k)

    def value(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, int | float):
            return repr(float(v)) if isinstance(v, float) else str(v)
        if isinstance(v, str):
            return json.dumps(v, ensure_ascii=False)
        if isinstance(v, Mapping):
            return "{ " + ", ".join(f"{key(k)} = {value(x)}" for k, x in v.items()) + " }"
        if isinstance(v, list | tuple):
            return "[" + ", ".join(value(x) for x in v) + "]"
        raise InvalidInputError(f"cannot write {type(v).__name__} to TOML")

    text = "".join(f"{key(k)} = {value(v)}\n" for k, v in data.items())
    if tomllib.loads(text) != dict(data):
        raise InvalidInputError("the derived problem file does not read back the same")
    return text


#: Environment variable naming the ``benchmarks/`` directory of a source checkout.
SUITE_ENV = "SELFTRIG_BENCH_DIR"
#: Where the suite is, for an installation without a source checkout.
SUITE_SOURCE = "the selftrig source repository (its `benchmarks/` directory, next to `src/`)"


def find_suite(path: Path | None = None) -> Path:
    """Locate the ``benchmarks/`` directory that holds the suite package ``bench_suite``.

    The suite is not part of the installed package (it imports the repository's other
    benchmarks and test helpers); it is found, in this order, at ``path`` (``--suite``),
    at ``$SELFTRIG_BENCH_DIR``, or next to the package in its source checkout
    (``src/selftrig/../../benchmarks``, the editable install of the README).

    Parameters
    ----------
    path : Path, optional
        The ``benchmarks/`` directory (or the ``bench_suite`` package directory itself).

    Returns
    -------
    Path
        The directory that contains ``bench_suite/__init__.py``.

    Raises
    ------
    InvalidInputError
        If no such directory is found (exit code 2), naming where to get the suite.
    """
    import os

    import selftrig

    if path is not None:
        candidates, how = [Path(path)], f"--suite {path}"
    elif os.environ.get(SUITE_ENV):
        candidates, how = [Path(os.environ[SUITE_ENV])], f"${SUITE_ENV} = {os.environ[SUITE_ENV]}"
    else:
        root = Path(selftrig.__file__).resolve().parents[2]
        candidates, how = [root / "benchmarks"], f"no source checkout around {root}"
    for c in candidates:
        if (c / "bench_suite" / "__init__.py").is_file():
            return c.resolve()
        if c.name == "bench_suite" and (c / "__init__.py").is_file():
            return c.parent.resolve()
    raise InvalidInputError(
        f"benchmark suite not found ({how}): `selftrig bench` runs the `benchmarks/` directory "
        f"of a source checkout; get it from {SUITE_SOURCE}, install with `pip install -e .`, "
        f"or pass --suite PATH/benchmarks")


def load_suite(path: Path | None = None) -> Any:
    """Import the suite package ``bench_suite`` from :func:`find_suite`'s directory.

    The directory is put on ``sys.path`` (first), so the suite's child processes and its
    pickled records find the same modules.

    Parameters
    ----------
    path : Path, optional
        As for :func:`find_suite`.

    Returns
    -------
    module
        The ``bench_suite`` package (``run_suite``, ``summary_table``, ``SECTIONS``, ...).

    Raises
    ------
    InvalidInputError
        If the suite is not found, or another ``bench_suite`` is already imported.
    """
    import importlib

    where = find_suite(path)
    loaded = sys.modules.get("bench_suite")
    if loaded is not None:
        if Path(loaded.__file__ or "").resolve().parent.parent != where:
            raise InvalidInputError(f"a different bench_suite is already imported "
                                    f"({loaded.__file__}); cannot load the one in {where}")
        return loaded
    if str(where) not in sys.path:
        sys.path.insert(0, str(where))
    return importlib.import_module("bench_suite")


def bench(*, quick: bool, out: Path, suite: Path | None = None) -> int:
    """Run the benchmark suite (figures and ratios, not assertions).

    Parameters
    ----------
    quick : bool
        Small sizes (the CI smoke test).
    out : Path
        Directory of ``bench.json`` and ``bench.md`` (nothing is written elsewhere).
    suite : Path, optional
        The ``benchmarks/`` directory of a source checkout (see :func:`find_suite`).

    Returns
    -------
    int
        The exit code (0; a missing suite raises InvalidInputError, exit code 2).

    Raises
    ------
    InvalidInputError
        If the suite is not found.
    """
    mod = load_suite(suite)
    path = mod.run_suite(quick=quick, out=out)
    _emit(mod.summary_table(json.loads(Path(path).read_text())))
    _emit(f"benchmarks: {path}")
    return 0
