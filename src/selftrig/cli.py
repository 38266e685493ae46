"""The ``selftrig`` command line: parse arguments, call the library, report.

Exit codes: 0 success; 1 the run failed (a constraint violation, a lost feasibility, an
infeasible problem such as an empty backward reachable set or x0 outside X*_0);
2 bad input (malformed problem file, unknown key, wrong shapes, bad flags).
The CLI holds no control logic: it calls :mod:`selftrig.experiments`.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
import traceback
import warnings
from collections.abc import Sequence
from pathlib import Path

from selftrig.errors import (
    DimensionMismatchError,
    EmptySetError,
    InfeasibleProblemError,
    InvalidInputError,
    NotFinitelyDeterminedError,
    ProblemFileError,
    SelfTrigError,
    UnboundedSetError,
)

__all__ = ["main"]

log = logging.getLogger("selftrig")

EXAMPLES = """\
examples:
  selftrig reproduce all --out out              # the paper's three examples + HTML report
  selftrig reproduce example1 --runs 100 --seed 1
  selftrig reproduce example2 --as-printed      # the printed data: diagnosis, exit code 1
  selftrig check my_problem.toml                # validate, compute the tube, feasibility of x0
  selftrig run my_problem.toml --runs 50 --out results
  selftrig campaign my_problem.toml --runs 1000 --workers 2 --out camp
  selftrig campaign my_problem.toml --runs 1000 --scheduler tcp://10.0.0.5:8786 --resume
  selftrig map example1 --grid 41               # heat map of the hold M(x) over X*_0
  selftrig run examples/msd3.toml --plane 1,3   # report.html with projections onto x1, x3
  selftrig map examples/msd3.toml --plane 1,2   # a 2-D slice of X*_0 through x0
  selftrig check my_problem.toml --tube-method auto --budget-seconds 60
  selftrig export-c my_problem.toml --out ctrl --prefix plant   # C99: plant_decide(k, x, u, &hold)
  selftrig bench --quick
"""

BAD_INPUT = (ProblemFileError, InvalidInputError, DimensionMismatchError, UnboundedSetError,
             FileNotFoundError)
RUN_FAILED = (EmptySetError, InfeasibleProblemError, NotFinitelyDeterminedError)


def _common(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("-q", "--quiet", action="store_true", help="only warnings and errors")
    g.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    p.add_argument("--debug", action="store_true",
                   help="debug logging and the traceback of a failed run or internal error")


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer; got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1; got {value}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number; got {text!r}") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0; got {text}")
    return value


def _plane(text: str) -> tuple[int, int]:
    parts = text.replace(" ", "").split(",")
    try:
        i, j = (int(v) for v in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be two 1-based state indices such as 1,3; got {text!r}") from None
    if i < 1 or j < 1 or i == j:
        raise argparse.ArgumentTypeError(
            f"must be two different 1-based state indices such as 1,3; got {text!r}")
    return i - 1, j - 1


def _vector(text: str) -> list[float]:
    try:
        return [float(v) for v in text.replace(" ", "").split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be comma-separated numbers such as 0,0.5,1; got {text!r}") from None


def _tube_flags(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("target tube (override the file's [tube] table)")
    g.add_argument("--tube-method", choices=["exact", "inner", "auto"], default=None,
                   help="exact backward reachable sets, bounded-complexity inner "
                        "approximations, or exact until a budget is hit (auto)")
    g.add_argument("--complexity", type=_positive_int, default=None,
                   help="facets per inner set (inner and auto)")
    g.add_argument("--budget-seconds", type=_positive_float, default=None,
                   help="time budget of the exact tube (seconds)")
    g.add_argument("--budget-facets", type=_positive_int, default=None,
                   help="facet budget per exact set")


def _plane_flag(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--plane", type=_plane, default=None, metavar="I,J",
                   help=f"{what} onto the state coordinates I and J (1-based, e.g. 1,3)")


def _sim_flags(p: argparse.ArgumentParser, *, default_out: str = "out") -> None:
    p.add_argument("--out", type=Path, default=Path(default_out), help="output directory")
    p.add_argument("--runs", type=int, default=None,
                   help="Monte-Carlo runs (default: the scenario's simulation.runs)")
    p.add_argument("--seed", type=int, default=None,
                   help="base seed (default: the scenario's simulation.seed)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of the ``selftrig`` command."""
    parser = argparse.ArgumentParser(
        prog="selftrig",
        description="Robust self-triggered control of constrained, time-varying, uncertain "
                    "linear systems via reachability analysis.",
        epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("reproduce", help="reproduce the paper's examples (figures, tables, report)",
                       epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("target", choices=["example1", "example2", "example3", "all"])
    _sim_flags(p)
    p.add_argument("--as-printed", action="store_true",
                   help="example2: use the data exactly as printed (robustly infeasible)")
    p.add_argument("--pareto-runs", type=int, default=None,
                   help="example1: runs per configuration of the Pareto sweep (default --runs)")
    p.add_argument("--workers", type=int, default=None,
                   help="example1: worker processes of the Pareto sweep (default 1)")
    p.add_argument("--forever-runs", type=int, default=None,
                   help="example1: runs of the run-for-ever variant (default 10; 0: skip)")
    p.add_argument("--forever-steps", type=int, default=None,
                   help="example1: steps per run-for-ever run (default 1000)")
    _common(p)

    p = sub.add_parser("run", help="run the comparison of a problem file; OUT/report.html")
    p.add_argument("problem", help="problem file (TOML) or a shipped scenario name")
    p.add_argument("--variant", default=None, help="a [variants.NAME] of the problem file")
    _sim_flags(p)
    _plane_flag(p, "report: project X*_k and the trajectories (and the map)")
    p.add_argument("--no-report", action="store_true", help="do not write OUT/report.html")
    _tube_flags(p)
    _common(p)

    p = sub.add_parser("check", help="validate a problem file, compute the tube, check x0")
    p.add_argument("problem", help="problem file (TOML) or a shipped scenario name")
    p.add_argument("--variant", default=None, help="a [variants.NAME] of the problem file")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress lines")
    _tube_flags(p)
    _common(p)

    p = sub.add_parser("campaign", help="Monte-Carlo campaign (local processes or Dask)")
    p.add_argument("problem", help="problem file (TOML) or a shipped scenario name")
    p.add_argument("--variant", default=None)
    p.add_argument("--out", type=Path, default=Path("campaign"), help="output directory")
    p.add_argument("--runs", type=int, required=True, help="runs per method and disturbance")
    p.add_argument("--seed", type=int, default=0, help="base seed; run i uses seed + i")
    p.add_argument("--method", action="append", default=None,
                   help="method to run (repeatable; default: the scenario's comparison)")
    p.add_argument("--disturbance", action="append", default=None,
                   choices=["uniform", "vertices", "worst-case", "gaussian"],
                   help="disturbance model (repeatable; default: the scenario's)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, default=1, help="local worker processes")
    g.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:port)")
    p.add_argument("--resume", action="store_true", help="continue an interrupted campaign")
    p.add_argument("--no-progress", action="store_true", help="no progress bar or lines")
    _tube_flags(p)
    _common(p)

    p = sub.add_parser("map", help="heat map of the inter-sampling time M(x) over X*_0")
    p.add_argument("problem", help="problem file (TOML) or a shipped scenario name")
    p.add_argument("--variant", default=None)
    p.add_argument("--grid", type=int, default=41, help="grid points per axis")
    p.add_argument("--out", type=Path, default=Path("out"), help="output directory")
    _plane_flag(p, "for n_x > 2: the 2-D slice of X*_0")
    p.add_argument("--at", type=_vector, default=None, metavar="X1,...,XN",
                   help="the state the slice goes through (default x0; the --plane "
                        "coordinates are ignored)")
    p.add_argument("--no-progress", action="store_true", help="no progress lines")
    _tube_flags(p)
    _common(p)

    p = sub.add_parser("bench", help="run the benchmark suite (figures, not assertions)")
    p.add_argument("--quick", action="store_true", help="small sizes (CI smoke test)")
    p.add_argument("--out", type=Path, default=Path("bench-out"))
    p.add_argument("--suite", type=Path, default=None, metavar="PATH",
                   help="the benchmarks/ directory of a source checkout (default: "
                        "$SELFTRIG_BENCH_DIR, else the checkout this package runs from)")
    _common(p)

    p = sub.add_parser("export-c", help="export the online decision as dependency-free C99")
    p.add_argument("problem", help="problem file (TOML) or a shipped scenario name")
    p.add_argument("--out", type=Path, required=True, help="directory for the C files")
    p.add_argument("--prefix", default="selftrig",
                   help="C identifier prefix: NAME_decide, NAME.h, NAME_data.c (default selftrig)")
    _common(p)

    p = sub.add_parser("list", help="list the shipped scenarios")
    _common(p)
    return parser


class _Readable(logging.Formatter):
    """One readable line per record: debug lines keep their first line, at most 200 chars.

    Library debug messages may carry a solver's or qhull's multi-line dump (an exception
    text); the first line says what happened, ``--debug`` shows everything.
    """

    def __init__(self, *, full: bool) -> None:
        super().__init__("%(message)s")
        self.full = full

    def format(self, record: logging.LogRecord) -> str:
        text = super().format(record)
        if record.levelno >= logging.INFO or self.full:
            return text
        first = text.strip().splitlines()[0] if text.strip() else ""
        if len(first) > 200:
            first = first[:197] + "..."
        short = record.name.removeprefix("selftrig.")
        return f"debug [{short}]: {first}"


class _StepThrottle(logging.Filter):
    """At most one per-step tube line per ``every`` seconds (slow steps always show)."""

    def __init__(self, every: float = 1.0) -> None:
        super().__init__()
        self.every = every
        self.last = -float("inf")

    def filter(self, record: logging.LogRecord) -> bool:
        if record.name != TUBE_LOGGER or record.levelno > logging.INFO or (
                record.levelno == logging.INFO and not str(record.msg).startswith("X*_")):
            return True
        now = time.monotonic()
        if now - self.last < self.every:
            return False
        self.last = now
        return True


#: the logger of compute_tube's per-step lines ("X*_k: facets, seconds")
TUBE_LOGGER = "selftrig.reachability.tube"
#: the logger of the paper-milp set-up's LP (10) step pairs
PRECOMPUTE_LOGGER = "selftrig.control.precompute"


def _configure_logging(args: argparse.Namespace) -> None:
    level = logging.INFO
    debug = getattr(args, "debug", False)
    if getattr(args, "quiet", False):
        level = logging.WARNING
    elif getattr(args, "verbose", False) or debug:
        level = logging.DEBUG
    from selftrig.experiments.progress import StatusAwareHandler

    handler = StatusAwareHandler(sys.stderr)  # lines never run into a terminal status line
    handler.setFormatter(_Readable(full=debug))
    root = logging.getLogger("selftrig")
    root.handlers[:] = [handler]
    root.setLevel(level)
    root.propagate = False
    tube = logging.getLogger(TUBE_LOGGER)
    tube.filters[:] = []
    tube.setLevel(logging.NOTSET)
    # the paper-milp set-up's per-step-pair progress (a status line or periodic lines)
    precompute = logging.getLogger(PRECOMPUTE_LOGGER)
    precompute.setLevel(logging.WARNING if getattr(args, "no_progress", False)
                        else logging.NOTSET)
    if level == logging.INFO and not getattr(args, "no_progress", False):
        # the per-step lines of the tube are its progress: show them (throttled) at INFO
        tube.setLevel(logging.DEBUG)
        tube.addFilter(_StepThrottle())
    elif level == logging.INFO:
        tube.setLevel(logging.WARNING)  # --no-progress: no per-step lines
    tube.addFilter(_promote)


def _promote(record: logging.LogRecord) -> bool:
    """Show a per-step tube line as progress (``tube: X*_3: 12 facets, 0.01 s``)."""
    if record.levelno < logging.INFO:
        record.levelno, record.levelname = logging.INFO, "INFO"
    if record.levelno == logging.INFO and str(record.msg).startswith("X*_"):
        record.msg = f"tube: {record.msg}"
    return True


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _dispatch(args: argparse.Namespace) -> int:
    from selftrig import experiments

    progress = not getattr(args, "no_progress", False) and not getattr(args, "quiet", False)
    tube = {"method": getattr(args, "tube_method", None),
            "complexity": getattr(args, "complexity", None),
            "budget_seconds": getattr(args, "budget_seconds", None),
            "budget_facets": getattr(args, "budget_facets", None)}
    tube = {k: v for k, v in tube.items() if v is not None}  # only the flags given
    if args.command == "reproduce":
        return experiments.reproduce(args.target, out=args.out, runs=args.runs, seed=args.seed,
                                     as_printed=args.as_printed, progress=progress,
                                     example1={"pareto_runs": args.pareto_runs,
                                               "workers": args.workers,
                                               "forever_runs": args.forever_runs,
                                               "forever_steps": args.forever_steps})
    if args.command == "run":
        return experiments.run_problem(args.problem, variant=args.variant, out=args.out,
                                       runs=args.runs, seed=args.seed, progress=progress,
                                       tube=tube, plane=args.plane,
                                       report=not args.no_report)
    if args.command == "check":
        return experiments.check_problem(args.problem, variant=args.variant, as_json=args.json,
                                         tube=tube, progress=progress and not args.json)
    if args.command == "campaign":
        from selftrig.campaign import CampaignInterrupted

        try:
            return experiments.campaign(args.problem, variant=args.variant, out=args.out,
                                        runs=args.runs, seed=args.seed, methods=args.method,
                                        disturbances=args.disturbance, workers=args.workers,
                                        scheduler=args.scheduler, resume=args.resume,
                                        progress=progress, tube=tube)
        except CampaignInterrupted as exc:  # records written, workers stopped: 130 / 143
            sys.stderr.write(f"selftrig: {exc}\n")
            return exc.exit_code
    if args.command == "map":
        return experiments.state_space_map(args.problem, variant=args.variant, grid=args.grid,
                                           out=args.out, plane=args.plane, at=args.at,
                                           tube=tube, progress=progress)
    if args.command == "bench":
        return experiments.bench(quick=args.quick, out=args.out, suite=args.suite)
    if args.command == "export-c":
        from selftrig.export import export_problem_file

        res = export_problem_file(args.problem, args.out, args.prefix)
        for f in res.files.values():
            sys.stdout.write(f"wrote {f}\n")
        return 0
    if args.command == "list":
        from selftrig.scenarios import list_scenarios, load

        for name in list_scenarios():
            sys.stdout.write(f"{name}: {load(name).description}\n")
        return 0
    raise AssertionError(args.command)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``selftrig`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.version:
        from selftrig import __version__

        sys.stdout.write(f"selftrig {__version__}\n")
        return 0
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2
    _configure_logging(args)
    for name in ("runs", "grid", "workers"):
        value = getattr(args, name, None)
        if value is not None and value < 1:
            sys.stderr.write(f"selftrig: error: --{name} must be >= 1; got {value}\n")
            return 2
    try:
        with warnings.catch_warnings():  # restores the previous showwarning on exit
            if not args.debug:
                warnings.showwarning = _one_line_warning
            return _dispatch(args)
    except BAD_INPUT as exc:
        sys.stderr.write(f"selftrig: error: {_one_line(exc)}\n")
        return 2
    except RUN_FAILED as exc:
        sys.stderr.write(f"selftrig: infeasible: {_one_line(exc)}\n")
        return 1
    except SelfTrigError as exc:
        _traceback(args)
        hint = "" if args.debug else " (--debug shows the traceback)"
        sys.stderr.write(f"selftrig: failed: {type(exc).__name__}: {_one_line(exc)}{hint}\n")
        return 1
    except KeyboardInterrupt:
        sys.stderr.write("selftrig: interrupted (results written so far are kept)\n")
        return 130
    except Exception as exc:  # a bug, not bad input: one line, the traceback with --debug
        _traceback(args)
        hint = "" if args.debug else " (run with --debug for the traceback)"
        sys.stderr.write(f"selftrig: internal error: {type(exc).__name__}: {_one_line(exc)}"
                         f"{hint}\n")
        return 1


def _one_line_warning(  # noqa: PLR0917 - the signature of warnings.showwarning
        message: Warning | str, category: type[Warning], filename: str, lineno: int,
        file: object = None, line: str | None = None) -> None:
    """A Python warning as one log line (no file name and source line; --debug has them)."""
    log.warning("warning: %s: %s", category.__name__, " ".join(str(message).split()))


def _traceback(args: argparse.Namespace) -> None:
    if getattr(args, "debug", False):
        traceback.print_exc(file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
