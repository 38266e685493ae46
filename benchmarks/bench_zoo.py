"""Redundancy removal and vertex enumeration over the canonical zoo (issue #16).

Usage: ``python benchmarks/bench_zoo.py [--rounds 200] [--redundant 12] [--seed 0]
[--profile NAME] [--no-random] [--tube-sets]``.

The zoo is ``tests/sets/conftest.py``'s ``ZOO`` (boxes, a simplex, a thin rotated
rectangle, a 1e-6 slab, a point, segments in V- and H-form, the empty set, a half-plane,
a strip; each with hand-derived vertices and minimal row counts), imported from the
source tree so that the benchmark and the tests share one definition. Every member is
timed twice: as given, and with ``--redundant`` seeded redundant rows added (a row of the
set loosened by 0.05-1.0, and random directions with offsets above the support), which is
what redundancy removal is for. Each call builds the polytope afresh from arrays
(nothing cached between calls); rounds interleave the routes.

Routes (median microseconds over the rounds):
- ``minimal()`` (selftrig) against the plain LP route: one ``scipy.optimize.linprog``
  per row (HiGHS), ``max a_i x`` subject to the other kept rows, the row dropped when the
  maximum is at most ``b_i + 1e-9`` (what tulip's ``reduce`` does, without its
  preliminary steps);
- ``vertices()`` (selftrig, proven complete) against raw cdd (unchecked) on the compact
  members.

Every result is checked: the kept row count against the member's hand-derived range
(``min_rows``), the vertex set against the hand-derived one (1e-7), and the plain route's
row count against selftrig's. A second table times ``vertices()`` of seeded random
H-sets (n = 2..5: 8-64 random rows around the origin plus a box, and the facets of a
random hull, whose vertices are degenerate) against raw cdd, each checked against cdd's
vertex set. ``--tube-sets`` adds the sets of two exact tubes (3x2x10, 4x2x10: degenerate
vertices, nearly parallel rows; raw cdd fails on some). Figures, not assertions.
``--profile NAME`` runs cProfile over selftrig's ``minimal()`` and ``vertices()`` of the
members whose name contains NAME.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog

from selftrig.sets import Polytope

Arr = NDArray[np.float64]
ROOT = Path(__file__).resolve().parents[1]


def load_zoo() -> list[Any]:
    """The zoo of ``tests/sets/conftest.py`` (one definition for tests and benchmark)."""
    sys.path.insert(0, str(ROOT / "tests" / "sets"))
    try:
        from conftest import ZOO
    finally:
        sys.path.pop(0)
    return list(ZOO)


def with_redundant(P: Polytope, k: int, rng: np.random.Generator) -> tuple[Arr, Arr]:
    """The rows of P plus k redundant ones (loosened copies and random supports + slack)."""
    A, b = np.array(P.A), np.array(P.b)
    if k == 0 or A.shape[0] == 0:
        return A, b
    n = A.shape[1]
    rows, rhs = [], []
    for j in range(k):
        if j % 2 == 0:  # a row of the set, loosened
            i = int(rng.integers(A.shape[0]))
            rows.append(A[i])
            rhs.append(b[i] + rng.uniform(0.05, 1.0))
        else:  # a random direction above the support (only where the support is finite)
            d = rng.normal(size=n)
            d /= np.linalg.norm(d)
            try:
                h = float(P.support(d[None, :])[0])
            except Exception:  # an unbounded or empty member: skip
                continue
            if np.isfinite(h):
                rows.append(d)
                rhs.append(h + rng.uniform(0.05, 1.0))
    if not rows:
        return A, b
    p = rng.permutation(A.shape[0] + len(rows))
    return np.vstack([A, rows])[p], np.concatenate([b, rhs])[p]


def plain_minimal(A: Arr, b: Arr) -> int:
    """Rows kept by one linprog per row over the other kept rows (-1: the LP failed)."""
    keep = np.ones(A.shape[0], dtype=bool)
    for i in range(A.shape[0]):
        keep[i] = False
        idx = np.flatnonzero(keep)
        if idx.size == 0:  # no other row: the objective is unbounded
            keep[i] = True
            continue
        res = linprog(-A[i], A_ub=A[idx], b_ub=b[idx], bounds=[(None, None)] * A.shape[1],
                      method="highs")
        if res.status == 3 or (res.status == 0 and -res.fun > b[i] + 1e-9):
            keep[i] = True  # unbounded or binding: irredundant
        elif res.status not in (0, 3):
            if res.status == 2:  # the others are infeasible: the set is empty
                return 0
            return -1
    return int(keep.sum())


def cdd_vertices(A: Arr, b: Arr) -> Arr:
    """Raw cdd vertices, no verification (pytope's route)."""
    import cdd

    mat = cdd.matrix_from_array(np.hstack([b[:, None], -A]).tolist(),
                                rep_type=cdd.RepType.INEQUALITY)
    gen = np.array(cdd.copy_generators(cdd.polyhedron_from_matrix(mat)).array, dtype=float)
    if gen.size == 0:
        return np.zeros((0, A.shape[1]))
    pts = gen[gen[:, 0] == 1.0]
    return np.asarray(pts[:, 1:])


def same_points(P: Arr, Q: Arr, tol: float = 1e-7) -> bool:
    """The same point sets (any order, as many), each within tol of the other's."""
    if P.shape[0] != Q.shape[0]:
        return False
    if P.shape[0] == 0:
        return True
    D = np.abs(P[:, None, :] - Q[None, :, :]).max(axis=2)
    return bool(D.min(axis=1).max() <= tol and D.min(axis=0).max() <= tol)


def median_us(fn: Callable[[], Any], rounds: int) -> float:
    """Median wall time in microseconds (one warm-up call first)."""
    fn()
    ts = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts) * 1e6


def _print_head(head: str) -> None:
    """A table's column line and its rule."""
    print(head)
    print("-" * len(head))


def run(rounds: int, k_redundant: int, seed: int) -> None:
    """Print the table."""
    rng = np.random.default_rng(seed)
    print(f"load (1/5/15 min) at start: {os.getloadavg()}; rounds {rounds}, "
          f"{k_redundant} redundant rows in the '+r' variants, seed {seed}")
    head = (f"{'member':<18} {'rows':>5} {'min':>7} {'plain':>6} {'minimal us':>11} "
            f"{'plain us':>9} {'ratio':>6} {'vertices us':>12} {'cdd us':>8} {'ratio':>6}  check")
    _print_head(head)
    for z in load_zoo():
        base = z.make()
        for tag, k in (("", 0), ("+r", k_redundant)):
            A, b = with_redundant(base, k, rng)
            if A.shape[0] == 0:
                continue
            kept = Polytope(A, b).minimal()
            rows = kept.n_constraints if not kept.is_empty() else 0
            lo, hi = z.min_rows if z.min_rows is not None else (0, 0)
            ok = (z.empty and rows == 0) or (lo <= rows <= hi)
            plain_rows = plain_minimal(A, b)
            t_min = median_us(lambda A=A, b=b: Polytope(A, b).minimal(), rounds)
            t_plain = median_us(lambda A=A, b=b: plain_minimal(A, b), max(5, rounds // 20))
            cells = [f"{z.name + tag:<18} {A.shape[0]:>5} {rows:>7} {plain_rows:>6} "
                     f"{t_min:>11.1f} {t_plain:>9.1f} {t_min / t_plain:>6.2f}"]
            if z.compact:
                V = np.asarray(Polytope(A, b).vertices())
                vok = z.vertices is None or same_points(V, z.vertices)
                ok = ok and vok
                t_v = median_us(lambda A=A, b=b: Polytope(A, b).vertices(), rounds)
                try:
                    t_c = median_us(lambda A=A, b=b: cdd_vertices(A, b), rounds)
                    cells.append(f" {t_v:>12.1f} {t_c:>8.1f} {t_v / t_c:>6.2f}")
                except ImportError:
                    cells.append(f" {t_v:>12.1f} {'-':>8} {'-':>6}")
            else:
                cells.append(f" {'-':>12} {'-':>8} {'-':>6}")
            cells.append("  ok" if ok else "  WRONG")
            print("".join(cells))
    print(f"load at end: {os.getloadavg()}")
    print("rows: given; min: kept by minimal(); plain: kept by the linprog route; ratio: "
          "selftrig / plain (minimal) or / raw cdd (vertices); check: kept rows within the "
          "member's hand-derived range and vertices equal to the hand-derived ones")


def profile(name: str, k_redundant: int, seed: int) -> None:
    """cProfile selftrig's minimal() and vertices() on the matching members."""
    rng = np.random.default_rng(seed)
    cases = []
    for z in load_zoo():
        if name in z.name:
            cases.append((z, *with_redundant(z.make(), k_redundant, rng)))
    pr = cProfile.Profile()
    pr.enable()
    for _ in range(200):
        for z, A, b in cases:
            Polytope(A, b).minimal()
            if z.compact:
                Polytope(A, b).vertices()
    pr.disable()
    pstats.Stats(pr).sort_stats("tottime").print_stats(25)


def random_set(rng: np.random.Generator, n: int, m: int, degenerate: bool) -> tuple[Arr, Arr]:
    """m random unit rows (offsets 0.5-1.5, many redundant) and the box [-2, 2]^n; with
    ``degenerate``, the facets of the hull of 3n random points instead (every vertex on
    more than n facets: the walk declines, the other routes answer)."""
    if degenerate:
        P = Polytope.from_vertices(rng.normal(size=(3 * n, n)))
        return np.array(P.A), np.array(P.b)
    A = rng.normal(size=(m, n))
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    A = np.vstack([A, np.eye(n), -np.eye(n)])
    b = np.concatenate([rng.uniform(0.5, 1.5, size=m), 2.0 * np.ones(2 * n)])
    return A, b


def run_random(rounds: int, seed: int, dims: tuple[int, ...] = (2, 3, 4, 5)) -> None:
    """``vertices()`` of seeded random H-sets (n = 2..5, 8-64 random rows plus a box; and
    hull facets) against raw cdd, each result checked against cdd's vertex set."""
    rng = np.random.default_rng(seed)
    print(f"\nrandom sets: load {os.getloadavg()}; rounds {max(3, rounds // 10)}, seed {seed}")
    _print_head(f"{'set':<22} {'rows':>5} {'vertices':>8} {'vertices us':>12} {'cdd us':>9} "
                f"{'ratio':>6}  check")
    for n in dims:
        for m, degenerate in ((8, False), (16, False), (32, False), (64, False), (0, True)):
            A, b = random_set(rng, n, m, degenerate)
            V = np.asarray(Polytope(A, b).vertices())
            try:
                C = cdd_vertices(A, b)
            except ImportError:
                print("cdd missing: the random table needs pycddlib")
                return
            ok = same_points(V, C, 1e-7)
            r = max(3, rounds // 10)
            t_v = median_us(lambda A=A, b=b: Polytope(A, b).vertices(), r)
            t_c = median_us(lambda A=A, b=b: cdd_vertices(A, b), r)
            name = f"{n}-D hull facets" if degenerate else f"{n}-D {m} random + box"
            print(f"{name:<22} {A.shape[0]:>5} {V.shape[0]:>8} {t_v:>12.1f} {t_c:>9.1f} "
                  f"{t_v / t_c:>6.2f}  {'ok' if ok else 'WRONG'}")


def run_tube_sets(seed: int = 20240611, configs: tuple[tuple[int, int, int], ...] = (
        (3, 2, 10), (4, 2, 10))) -> None:
    """``vertices()`` of the sets of exact tubes (``bench_suite.random_problem``) against
    raw cdd: degenerate sets with nearly parallel rows, where raw cdd may fail."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_suite import random_problem

    from selftrig.reachability import compute_tube

    print(f"\ntube sets: load {os.getloadavg()}; exact tubes of random_problem(n_x, n_u, N, "
          f"{seed}), each X*_k rebuilt from its rows")
    _print_head(f"{'set':<16} {'rows':>5} {'vertices':>8} {'vertices us':>12} {'cdd us':>9} "
                f"{'ratio':>6}  check")
    for nx, nu, N in configs:
        tube = compute_tube(random_problem(nx, nu, N, seed))
        for k, S in enumerate(tube.sets):
            A, b = np.array(S.A), np.array(S.b)
            V = np.asarray(Polytope(A, b).vertices())
            t_v = median_us(lambda A=A, b=b: Polytope(A, b).vertices(), 5)
            try:
                C = cdd_vertices(A, b)
                t_c = median_us(lambda A=A, b=b: cdd_vertices(A, b), 5)
                cells = f"{t_c:>9.1f} {t_v / t_c:>6.2f}  " + (
                    "ok" if same_points(V, C, 1e-7) else "differs")
            except RuntimeError as exc:  # cdd's "numerical inconsistency"
                cells = f"{'failed':>9} {'-':>6}  cdd: {str(exc).split('.')[0][:40]}"
            print(f"{f'{nx}x{nu}x{N} X*_{k}':<16} {A.shape[0]:>5} {V.shape[0]:>8} "
                  f"{t_v:>12.1f} {cells}")


def main() -> None:
    """Parse the arguments and run."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=200)
    ap.add_argument("--redundant", type=int, default=12)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--profile", metavar="NAME")
    ap.add_argument("--no-random", action="store_true", help="skip the random-sets table")
    ap.add_argument("--tube-sets", action="store_true",
                    help="also time vertices() of the sets of two exact tubes")
    args = ap.parse_args()
    if args.profile is not None:
        profile(args.profile, args.redundant, args.seed)
    else:
        run(args.rounds, args.redundant, args.seed)
        if not args.no_random:
            run_random(args.rounds, args.seed)
        if args.tube_sets:
            run_tube_sets()


if __name__ == "__main__":
    main()
