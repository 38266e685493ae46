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
  selftrig bench --quick
"""

BAD_INPUT = (ProblemFileError, InvalidInputError, DimensionMismatchError, UnboundedSetError,
             FileNotFoundError)
RUN_FAILED = (EmptySetError, InfeasibleProblemError, NotFinitelyDeterminedError)


def _common(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("-q", "--quiet", action="store_true", help="only warnings and errors")
    g.add_argument("-v", "--verbose", action="store_true", help="debug logging")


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
    _common(p)

    p = sub.add_parser("run", help="run the comparison of a problem file")
    p.add_argument("problem", help="problem file (TOML) or a shipped scenario name")
    p.add_argument("--variant", default=None, help="a [variants.NAME] of the problem file")
    _sim_flags(p)
    _common(p)

    p = sub.add_parser("check", help="validate a problem file, compute the tube, check x0")
    p.add_argument("problem", help="problem file (TOML) or a shipped scenario name")
    p.add_argument("--variant", default=None, help="a [variants.NAME] of the problem file")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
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
    p.add_argument("--no-progress", action="store_true")
    _common(p)

    p = sub.add_parser("map", help="heat map of the inter-sampling time M(x) over X*_0")
    p.add_argument("problem", help="problem file (TOML) or a shipped scenario name")
    p.add_argument("--variant", default=None)
    p.add_argument("--grid", type=int, default=41, help="grid points per axis")
    p.add_argument("--out", type=Path, default=Path("out"))
    _common(p)

    p = sub.add_parser("bench", help="run the benchmark suite (figures, not assertions)")
    p.add_argument("--quick", action="store_true", help="small sizes (CI smoke test)")
    p.add_argument("--out", type=Path, default=Path("bench-out"))
    _common(p)

    p = sub.add_parser("list", help="list the shipped scenarios")
    _common(p)
    return parser


def _configure_logging(args: argparse.Namespace) -> None:
    level = logging.INFO
    if getattr(args, "quiet", False):
        level = logging.WARNING
    elif getattr(args, "verbose", False):
        level = logging.DEBUG
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    root = logging.getLogger("selftrig")
    root.handlers[:] = [handler]
    root.setLevel(level)
    root.propagate = False


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _dispatch(args: argparse.Namespace) -> int:
    from selftrig import experiments

    progress = not getattr(args, "no_progress", False) and not getattr(args, "quiet", False)
    if args.command == "reproduce":
        return experiments.reproduce(args.target, out=args.out, runs=args.runs, seed=args.seed,
                                     as_printed=args.as_printed, progress=progress)
    if args.command == "run":
        return experiments.run_problem(args.problem, variant=args.variant, out=args.out,
                                       runs=args.runs, seed=args.seed, progress=progress)
    if args.command == "check":
        return experiments.check_problem(args.problem, variant=args.variant, as_json=args.json)
    if args.command == "campaign":
        return experiments.campaign(args.problem, variant=args.variant, out=args.out,
                                    runs=args.runs, seed=args.seed, methods=args.method,
                                    disturbances=args.disturbance, workers=args.workers,
                                    scheduler=args.scheduler, resume=args.resume,
                                    progress=progress)
    if args.command == "map":
        return experiments.state_space_map(args.problem, variant=args.variant, grid=args.grid,
                                           out=args.out)
    if args.command == "bench":
        return experiments.bench(quick=args.quick, out=args.out)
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
        return _dispatch(args)
    except BAD_INPUT as exc:
        sys.stderr.write(f"selftrig: error: {_one_line(exc)}\n")
        return 2
    except RUN_FAILED as exc:
        sys.stderr.write(f"selftrig: infeasible: {_one_line(exc)}\n")
        return 1
    except SelfTrigError as exc:
        sys.stderr.write(f"selftrig: failed: {type(exc).__name__}: {_one_line(exc)}\n")
        return 1
    except KeyboardInterrupt:
        sys.stderr.write("selftrig: interrupted (results written so far are kept)\n")
        return 130
    except Exception as exc:  # a bug, not bad input: one line, the traceback with --verbose
        log.debug("traceback of the internal error", exc_info=True)
        sys.stderr.write(f"selftrig: internal error: {type(exc).__name__}: {_one_line(exc)} "
                         "(run with --verbose for the traceback)\n")
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
