"""Benchmark of the certified inner tubes (issue #11): conservatism, survival, time.

* Conservatism where the exact tube finishes (n_x = 2, 3, 4; Examples 1-2, random
  systems): volume ratio vol(Y_0)/vol(X*_0) and radial coverage from the Chebyshev centre
  of X*_0 in 1,000 seeded directions (ratio of the distance to the boundary of Y_0 and of
  X*_0 along each ray; 1 = no loss).
* Scaling (n_x = 6, 10, 20): survival of the chain to k = 0 and seconds per step, on
  systems that have a known robust control invariant box inside X_N (so the exact tube is
  non-empty at every k and a collapse is the method's loss, not the problem's), and on the
  random systems of ``bench_suite.random_problem`` (exact status
  unknown).

Usage::

    python benchmarks/bench_inner.py            # conservatism + n_x = 6, 10 scaling
    python benchmarks/bench_inner.py --n20      # also n_x = 20, N = 20 (minutes)
    python benchmarks/bench_inner.py --data 0   # the fixed template only (session 2)
    python benchmarks/bench_inner.py --part systems [--nx 2,3] [--kind random] \
        [--complexity M] [--cache DIR]   # the 24 N = 10 systems of `selftrig bench`:
                                         # per-system vol(Y_0)/vol(X*_0), CPU, medians
    git show HEAD:src/selftrig/reachability/inner_tube.py > /tmp/old.py
    python benchmarks/bench_inner.py --part ab --old /tmp/old.py   # CPU A/B, n_x = 2, 3, 4, 6
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from bench_suite import invariant_box_problem, random_problem

from selftrig.errors import EmptySetError, SelfTrigError
from selftrig.reachability import compute_tube
from selftrig.reachability.inner_tube import InnerStep, default_complexity, inner_chain
from selftrig.sets import Polytope
from selftrig.systems import Problem

SEED = 20261215


def example1(N: int = 10) -> Problem:
    """Example 1 (erratum B = [0.5; 1]) with terminal box ±2."""
    return Problem.time_invariant(
        np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.5], [1.0]]),
        U=Polytope.box([-4.5], [4.5]), W=Polytope.box([-0.25, -0.25], [0.25, 0.25]),
        X=Polytope.box([-20.0, -8.0], [20.0, 8.0]),
        terminal=Polytope.box([-2.0, -2.0], [2.0, 2.0]), horizon=N, name="example1")


def example2() -> Problem:
    """The runnable Example 2 of the scenarios package (terminal box ±0.1, singular A_k)."""
    from selftrig.scenarios import build_problem, load

    problem: Problem = build_problem(load("example2")).problem
    return problem


@dataclass(frozen=True)
class Conservatism:
    """Inner against exact on one problem."""

    name: str
    nx: int
    N: int
    complexity: int
    volume_ratio: float        # vol(Y_0) / vol(X*_0)
    min_volume_ratio: float    # min over k
    coverage_median: float     # radial coverage of X*_0 by Y_0, median over rays
    coverage_min: float
    inner_seconds: float
    exact_seconds: float


@dataclass(frozen=True)
class Scaling:
    """Survival and time of one inner chain."""

    name: str
    nx: int
    nu: int
    N: int
    complexity: int
    survived: bool
    reached_k: int             # smallest k whose set was computed (0 if survived)
    seconds: float
    seconds_per_step: float
    cpu_per_step: float        # process CPU seconds per step (robust to a loaded machine)
    rows: int                  # max rows over the sets
    min_rel_slack: float       # min certified slack / (1 + |b|) over steps


def radial_coverage(inner: Polytope, outer: Polytope, rays: int = 1000,
                    seed: int = SEED) -> np.ndarray:
    """Ray-length ratios inner/outer from the Chebyshev centre of ``inner`` (inner ⊆ outer).

    The centre of the inner set lies in both sets, so every ratio is in [0, 1]; 1 means
    no loss along that ray. ``rays`` seeded directions, uniform on the sphere.
    """
    c, _ = inner.chebyshev_ball()
    rng = np.random.default_rng(seed)
    D = rng.normal(size=(rays, outer.dim))
    D /= np.linalg.norm(D, axis=1, keepdims=True)

    def ray(P: Polytope) -> np.ndarray:
        ad = D @ P.A.T
        slack = np.maximum(P.b - P.A @ c, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(ad > 1e-14, slack[None, :] / ad, np.inf)
        return np.asarray(t.min(axis=1))

    return np.asarray(ray(inner) / ray(outer))


def conservatism(problem: Problem, complexity: int | None = None,
                 data: int | None = None) -> Conservatism:
    """Volume ratio and radial coverage of Y_0 against X*_0 (exact tube must finish)."""
    m = default_complexity(problem.nx) if complexity is None else complexity
    t0 = time.perf_counter()
    exact = compute_tube(problem)
    te = time.perf_counter() - t0
    t0 = time.perf_counter()
    chain = inner_chain(problem, complexity=m, data=data)
    ti = time.perf_counter() - t0
    ratios = [chain[k].set.volume() / exact.sets[k].volume() for k in range(problem.N + 1)]
    cov = radial_coverage(chain[0].set, exact.sets[0])
    return Conservatism(problem.name, problem.nx, problem.N, m, ratios[0], min(ratios),
                        float(np.median(cov)), float(cov.min()), ti, te)


def scaling(problem: Problem, complexity: int | None = None,
            data: int | None = None) -> Scaling:
    """Run the inner chain; report survival to k = 0 and the time per step."""
    m = default_complexity(problem.nx) if complexity is None else complexity
    t0, c0 = time.perf_counter(), time.process_time()
    steps: tuple[InnerStep, ...] = ()
    reached = problem.N
    try:
        steps = inner_chain(problem, complexity=m, data=data)
        survived, reached = True, 0
    except EmptySetError as exc:
        survived = False
        reached = (exc.step if exc.step is not None else problem.N) + 1
    except SelfTrigError:
        survived = False
    sec, cpu = time.perf_counter() - t0, time.process_time() - c0
    done = max(problem.N - reached, 1)
    rows = max((s.set.n_constraints for s in steps), default=m)
    slack = min((s.certificate.min_relative_slack for s in steps[:-1]), default=float("nan"))
    return Scaling(problem.name, problem.nx, problem.nu, problem.N, m, survived, reached,
                   sec, sec / done, cpu / done, rows, slack)


def conservatism_grid(data: int | None = None) -> list[Conservatism]:
    """Examples 1 (N = 10, 20) and 2, random and invariant-box systems with n_x = 2, 3, 4."""
    cons = [conservatism(example1(10), data=data), conservatism(example1(20), data=data),
            conservatism(example2(), data=data)]
    for nx in (2, 3):
        for s in range(4):
            for make in (random_problem, invariant_box_problem):
                try:
                    cons.append(conservatism(make(nx, 1, 5, SEED + s), data=data))
                except EmptySetError:
                    continue  # the exact tube itself is empty: nothing to compare
    cons.append(conservatism(invariant_box_problem(4, 2, 3, SEED), data=data))
    return cons


def scaling_grid(n20: bool = False, data: int | None = None) -> list[Scaling]:
    """n_x = 6 (N = 50, two systems), 10 (N = 50) and optionally 20 (N = 20)."""
    scal = [scaling(invariant_box_problem(6, 2, 50, SEED), data=data),
            scaling(random_problem(6, 2, 50, SEED), data=data),
            scaling(invariant_box_problem(10, 3, 50, SEED), data=data)]
    if n20:
        scal.append(scaling(invariant_box_problem(20, 3, 20, SEED), data=data))
    return scal


def bench_systems(nxs: tuple[int, ...] = (2, 3, 4), kinds: tuple[str, ...] = ("random", "invbox"),
                  complexity: int | None = None, cache: str | None = None,
                  seeds: tuple[int, ...] = (0, 1, 2, 3)) -> list[dict[str, object]]:
    """The conservatism systems of ``selftrig bench`` (N = 10), inner via ``compute_tube``.

    ``random_problem`` / ``invariant_box_problem(n_x, n_u, 10, 20261215 + s)`` with
    ``n_u = 2`` for ``n_x = 4`` else 1. Exact volumes (``Polytope.volume``) of X*_0; the exact
    tube's sets are cached in ``cache`` (an ``.npz`` per system) since the 4-D ones take
    minutes. CPU = process seconds of the inner tube alone (robust to a loaded machine).
    """
    out: list[dict[str, object]] = []
    for nx in nxs:
        nu = 2 if nx == 4 else 1
        for s in seeds:
            for kind in kinds:
                make = random_problem if kind == "random" else invariant_box_problem
                pb = make(nx, nu, 10, SEED + s)
                row: dict[str, object] = {"kind": kind, "nx": nx, "seed": s}
                fn = None if cache is None else os.path.join(cache, f"{kind}{nx}_{s}.npz")
                if fn is not None and os.path.exists(fn + ".fail"):
                    row["status"] = "exact failed (cached)"
                    out.append(row)
                    continue
                if fn is not None and os.path.exists(fn):
                    z = np.load(fn)
                    X0 = Polytope(z["A0"], z["b0"])
                    vx = float(z["vols"][0])
                else:
                    try:
                        ex = compute_tube(pb)
                    except Exception as exc:  # qhull errors of the exact path are not ours
                        row["status"] = f"exact failed: {type(exc).__name__}"
                        print(f"{kind:7} nx={nx} s={s} {row['status']}", flush=True)
                        if fn is not None:
                            with open(fn + ".fail", "w") as fh:
                                fh.write(f"{type(exc).__name__}: {exc}"[:300])
                        out.append(row)
                        continue
                    X0, vx = ex.sets[0], ex.sets[0].volume()
                    if fn is not None:
                        d: dict[str, Any] = {f"A{k}": np.asarray(S.A)
                                             for k, S in enumerate(ex.sets)}
                        d.update({f"b{k}": np.asarray(S.b) for k, S in enumerate(ex.sets)})
                        d["vols"] = np.array([S.volume() for S in ex.sets])
                        np.savez(fn, **d)
                c0 = time.process_time()
                try:
                    tube = compute_tube(pb, method="inner", complexity=complexity)
                except SelfTrigError as exc:
                    row["status"] = f"inner failed: {type(exc).__name__}"
                    out.append(row)
                    continue
                cpu = time.process_time() - c0
                Y0 = tube.sets[0]
                cov = radial_coverage(Y0, X0)
                row.update(status="ok", ratio=Y0.volume() / vx, cpu=cpu,
                           rows=max(S.n_constraints for S in tube.sets[:-1]),
                           facets_exact=X0.n_constraints, cov_med=float(np.median(cov)),
                           cov_min=float(cov.min()))
                out.append(row)
                print(f"{kind:7} nx={nx} s={s} ratio {row['ratio']:.3f} cpu {cpu:6.2f} s "
                      f"rows {row['rows']:3d} (X*_0 {X0.n_constraints:3d}) cov "
                      f"{row['cov_med']:.3f}/{row['cov_min']:.3f}", flush=True)
    for name, sel in (("random", ("random",)), ("invbox", ("invbox",)),
                      ("all", ("random", "invbox"))):
        r = [float(x["ratio"]) for x in out if x.get("status") == "ok"  # type: ignore[arg-type]
             and x["kind"] in sel]
        if r:
            print(f"median {name:7} ({len(r):2d}): {np.median(r):.3f}")
    return out


def bench_ab(old_path: str, rounds: int = 1, n6: bool = True) -> None:
    """CPU of ``inner_chain``: another ``inner_tube.py`` (e.g. git HEAD's) against the tree's.

    Interleaved in one process, each side with its own default complexity (ratios are
    robust to a loaded machine, absolute seconds are not). Systems: ``random_problem``
    n_x = 2, 3 (seed 2), ``invariant_box_problem(4, 2, 10, SEED)`` and, with ``n6``,
    ``random_problem(6, 2, 50, 20240611)``. Volumes are not compared here.
    """
    import importlib.util
    import sys

    from selftrig.reachability import inner_tube as new

    spec = importlib.util.spec_from_file_location("inner_tube_old", old_path)
    assert spec is not None and spec.loader is not None
    old = importlib.util.module_from_spec(spec)
    sys.modules["inner_tube_old"] = old  # dataclasses look their module up
    spec.loader.exec_module(old)
    pbs = [("random 2x1 s2", random_problem(2, 1, 10, SEED + 2)),
           ("random 3x1 s2", random_problem(3, 1, 10, SEED + 2)),
           ("invbox 4x2 s0", invariant_box_problem(4, 2, 10, SEED))]
    if n6:
        pbs.append(("random 6x2 N50", random_problem(6, 2, 50, 20240611)))
    for name, pb in pbs:
        cpu: dict[str, list[float]] = {"old": [], "new": []}
        for _ in range(rounds):
            for side, mod in (("old", old), ("new", new)):
                c0 = time.process_time()
                ch = mod.inner_chain(pb)
                cpu[side].append(time.process_time() - c0)
                rows = max(s.set.n_constraints for s in ch[:-1])
                print(f"{name:16} {side}: cpu {cpu[side][-1]:7.2f} s, rows {rows}", flush=True)
        print(f"{name:16} new/old CPU {min(cpu['new']) / min(cpu['old']):.2f} "
              f"(best of {rounds})", flush=True)


def main() -> None:  # pragma: no cover - command line
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n20", action="store_true", help="also n_x = 20, N = 20")
    ap.add_argument("--part", choices=("all", "conservatism", "scaling", "systems", "ab"),
                    default="all")
    ap.add_argument("--data", type=int, default=None,
                    help="data-driven template rounds per step (default: the module's, "
                         "2 for n_x <= 4, 0 above; 0 = the fixed template only)")
    ap.add_argument("--nx", default="2,3,4", help="--part systems: state dimensions")
    ap.add_argument("--kind", default="random,invbox", help="--part systems: kinds")
    ap.add_argument("--seeds", default="0,1,2,3", help="--part systems: seeds")
    ap.add_argument("--complexity", type=int, default=None,
                    help="--part systems: rows per set (default: the module's)")
    ap.add_argument("--cache", default=None, help="--part systems: exact-tube cache directory")
    ap.add_argument("--old", default=None,
                    help="--part ab: path of the other inner_tube.py (e.g. git show HEAD:...)")
    ap.add_argument("--rounds", type=int, default=1, help="--part ab: repetitions")
    args = ap.parse_args()
    if args.part == "ab":
        if args.old is None:
            ap.error("--part ab needs --old PATH")
        bench_ab(args.old, args.rounds)
        return
    if args.part == "systems":
        bench_systems(tuple(int(a) for a in args.nx.split(",")),
                      tuple(args.kind.split(",")), args.complexity, args.cache,
                      tuple(int(a) for a in args.seeds.split(",")))
        return
    cons = conservatism_grid(args.data) if args.part in ("all", "conservatism") else []
    scal = scaling_grid(args.n20, args.data) if args.part in ("all", "scaling") else []
    if cons:
        print(f"{'problem':22} {'nx':>3} {'N':>3} {'m':>3} {'vol Y0/X*0':>10} {'min_k':>6} "
              f"{'cov med':>8} {'cov min':>8} {'inner s':>8} {'exact s':>8}")
        for c in cons:
            print(f"{c.name:22} {c.nx:3d} {c.N:3d} {c.complexity:3d} {c.volume_ratio:10.3f} "
                  f"{c.min_volume_ratio:6.3f} {c.coverage_median:8.3f} {c.coverage_min:8.3f} "
                  f"{c.inner_seconds:8.2f} {c.exact_seconds:8.2f}")
        print(f"median volume ratio: {np.median([c.volume_ratio for c in cons]):.3f}")
    if scal:
        print(f"\n{'problem':16} {'nx':>3} {'nu':>3} {'N':>3} {'m':>3} {'survived':>8} "
              f"{'k':>3} {'s total':>8} {'s/step':>7} {'cpu/st':>7} {'rows':>5} "
              f"{'min slack':>10}")
    for s in scal:
        print(f"{s.name:16} {s.nx:3d} {s.nu:3d} {s.N:3d} {s.complexity:3d} "
              f"{s.survived!s:>8} {s.reached_k:3d} {s.seconds:8.1f} {s.seconds_per_step:7.2f} "
              f"{s.cpu_per_step:7.2f} {s.rows:5d} {s.min_rel_slack:10.2e}")

if __name__ == "__main__":  # pragma: no cover
    main()
