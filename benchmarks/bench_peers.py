"""Side-by-side geometry benchmark against peer libraries (issue #16), with correctness checks.

Usage: ``python benchmarks/bench_peers.py [--repeats 7] [--dims 2 3 4 5] [--seed 0]
[--ops NAME ...] [--threads] [--rounds 8] [--campaign 200] [--no-table]``
(``pip install selftrig[bench]`` installs the BSD-licensed tulip-control ``polytope``;
rows of a missing peer say "missing"). ``--ops`` keeps the operations whose name contains
one of the given substrings (e.g. ``--ops pontryagin --repeats 301`` for a steadier ratio).
``--threads`` compares default BLAS threads with one thread while a spinning process keeps
a core busy (``--rounds`` subprocess pairs; it also reports the cost of entering
``single_blas()`` and the native thread counts of both processes); ``--campaign RUNS``
times a 2-worker Example 1 campaign with and without the BLAS cap of ``selftrig.campaign``
(both print lines ready for BENCHMARKS.md).

Every operation runs on the same seeded inputs for every route, built fresh from arrays in
each repetition (no cached vertices or flags leak between calls). Routes:

* ``selftrig`` -- the public API (``Polytope``; the backward reachable set through the
  tube's own step functions);
* ``polytope`` -- tulip-control ``polytope`` 0.2.5 where it has the operation;
* ``cdd`` / ``plain`` -- reference routes written here in a few lines: cdd's double
  description (what ``pytope`` does for vertices) and the "plain vertex route" (vertices
  by cdd or given, pairwise sums / images, one scipy ``ConvexHull``).

Each result is checked by an independent LP check: its support values in 24 seeded
directions are compared with ``scipy.optimize.linprog`` on the *defining* data (e.g.
``h_P + h_Q`` for a Minkowski sum, the lifted (x, u) system for a backward reachable set).
A wrong result is reported as ``wrong`` and gets no time. Each result's shape is recorded
(H: rows and irredundant rows, counted with scipy LPs; V: points and extreme points), and
the "same output" column says whether selftrig and the fastest peer return equally minimal
representations (qhull's triangulated facets repeat rows; the legend under the table says
what each route computes and checks). The ratio is selftrig's median
over the fastest correct peer that returns the same representation ("H" or "V"); all
numbers of one table come from one run, so only the ratios are comparable across machines.
The routes of one operation are timed round-robin (one call of each per round), so a
change of machine load hits them alike; ``--clock cpu`` times process CPU time instead of
wall time, which does not count time spent descheduled on a shared machine.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import io
import logging
import statistics
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

from selftrig.sets import Polytope
from selftrig.tolerance import DEFAULT_TOL

Arr = NDArray[np.float64]

#: relative error of a support value above which a result is "wrong"
CHECK_TOL = 1e-6


@dataclass(frozen=True)
class RouteResult:
    """One route of one operation: median milliseconds (None unless correct) and status."""

    route: str
    representation: str
    median_ms: float | None
    status: str  # "ok", "wrong", "failed: ...", "missing", "n/a"
    max_error: float | None = None
    shape: str = ""  # e.g. "H 70/37": rows / irredundant rows; "V 12"; see :func:`describe`
    minimal: bool | None = None  # H: no redundant row; V: every point extreme


@dataclass(frozen=True)
class OperationResult:
    """All routes of one operation at one dimension, and selftrig's ratio."""

    operation: str
    n: int
    representation: str
    routes: tuple[RouteResult, ...]
    ratio: float | None = None  # selftrig / fastest correct peer of the same representation
    fastest_peer: str | None = None

    @property
    def same_output(self) -> str:
        """``"yes"`` when the fastest peer's result is as minimal as selftrig's, else why not."""
        by = {r.route: r for r in self.routes}
        mine, peer = by.get("selftrig"), by.get(self.fastest_peer or "")
        if mine is None or peer is None or mine.minimal is None or peer.minimal is None:
            return "?"
        if mine.minimal == peer.minimal:
            return "yes"
        return f"no: {'selftrig' if not mine.minimal else peer.route} not minimal"


@dataclass(frozen=True)
class PeerBenchmark:
    """The whole table (one run)."""

    results: tuple[OperationResult, ...]
    repeats: int
    seed: int
    peers: dict[str, str] = field(default_factory=dict)  # name -> version or "missing"

    def table(self) -> str:
        """The results as a fixed-width text table, with the legend of the routes."""
        routes = sorted({r.route for o in self.results for r in o.routes} - {"selftrig"})
        cols = ["selftrig", *routes]
        head = f"{'operation':<34}{'n':>3}{'rep':>5}" + "".join(f"{c:>13}" for c in cols)
        head += f"{'ratio':>9}  {'fastest peer':<13}{'shape selftrig / peer':<26}same output"
        lines = [head, "-" * len(head)]
        for o in self.results:
            by = {r.route: r for r in o.routes}
            cells = []
            for c in cols:
                r = by.get(c)
                if r is None:
                    cells.append("")
                elif r.median_ms is not None:
                    cells.append(f"{r.median_ms:.3f}")
                else:
                    cells.append(r.status.split(":")[0])
            ratio = f"{o.ratio:.2f}" if o.ratio is not None else "-"
            mine, peer = by.get("selftrig"), by.get(o.fastest_peer or "")
            shapes = f"{mine.shape if mine else ''} / {peer.shape if peer else ''}"
            lines.append(f"{o.operation:<34}{o.n:>3}{o.representation:>5}"
                         + "".join(f"{c:>13}" for c in cells)
                         + f"{ratio:>9}  {o.fastest_peer or '':<13}{shapes:<26}"
                         + (o.same_output if o.fastest_peer else ""))
        lines.append(f"times: median ms of {self.repeats} rounds, routes interleaved, each "
                     "after one untimed warm-up call (fast routes: median of a burst of 5); "
                     "ratio = selftrig / fastest correct peer with the same representation "
                     "(H or V)")
        lines.extend(LEGEND)
        return "\n".join(lines)


#: what each route computes (printed under the table): the ratio compares like with like
#: only where the "same output" column says yes
LEGEND = (
    "shape: H <rows>/<irredundant rows> (scipy LPs, one row at a time; '?' above 400 rows) "
    "or V <points>/<extreme points>; minimal = rows == irredundant (V: points == extreme)",
    "routes: selftrig returns verified results (vertex lists proven complete, supports "
    "proven by LP duality or LPs, hull offsets rounded outward); cdd/plain return cdd's "
    "floating-point double description and qhull's output unchecked; polytope = "
    "tulip-control polytope",
    "  vertex enumeration: all V; selftrig's list is proven complete, cdd's is not checked",
    "  minkowski sum / linear image (plain): qhull's facets as returned -- triangulated, so "
    "a non-simplicial facet of the sum appears once per simplex (repeated rows, not "
    "minimal); selftrig merges them (minimal H)",
    "  linear image (invertible M): selftrig returns {y : A M^-1 y <= b} (the rows of P, "
    "as minimal as P: here the facets of a hull, so minimal); plain: hull of the mapped "
    "cdd vertices",
    "  pontryagin difference: both return (A_P, b_P - h_Q(A_P)), the same rows, not "
    "minimal; plain takes h_Q from unchecked cdd vertices, selftrig proves each value",
    "  intersection + minimal, backward reachable set: polytope reduces to a minimal H; "
    "selftrig's backward reachable set is the tube step's H (not necessarily minimal)",
    "'wrong' = support values off by more than 1e-6 (relative) in 24 seeded directions; "
    "'failed' = the route raised; neither gets a time",
)


# ---------------------------------------------------------------------- inputs
def random_vertices(rng: np.random.Generator, n: int, k: int) -> Arr:
    """k points on a stretched, rotated sphere (all of them vertices of their hull)."""
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    U = rng.normal(size=(k, n))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    return np.asarray((U * rng.uniform(0.5, 2.0, size=n)) @ Q.T, dtype=np.float64)


def hrep(V: Arr) -> tuple[Arr, Arr]:
    """Facet rows of conv(V) (unit normals; one scipy hull; deduplicated by selftrig)."""
    P = Polytope.from_vertices(V)
    return np.array(P.A), np.array(P.b)


# ---------------------------------------------------------------------- checks
def lp_support(A: Arr, b: Arr, D: Arr, *, free: int = 0) -> Arr:
    """max d'x over {A x <= b} with scipy's HiGHS (extra variables ``free`` appended)."""
    out = np.empty(D.shape[0])
    for i, d in enumerate(D):
        c = -np.concatenate([d, np.zeros(free)])
        res = linprog(c, A_ub=A, b_ub=b, bounds=(None, None), method="highs")
        if res.status == 3:
            out[i] = np.inf
        elif res.status != 0:
            raise RuntimeError(f"check LP failed: {res.message}")
        else:
            out[i] = -res.fun
    return out


def support_of(result: Any, rep: str, D: Arr) -> Arr:
    """Support values of a route's result: LPs on its rows ("H") or a max ("V")."""
    if rep == "V":
        V = np.asarray(result, dtype=np.float64)
        return np.asarray((D @ V.T).max(axis=1))
    A, b = result
    return lp_support(np.asarray(A, dtype=np.float64), np.asarray(b, dtype=np.float64), D)


def check(result: Any, rep: str, truth: Arr, D: Arr) -> tuple[bool, float]:
    """Whether the result's supports match the true ones; the largest relative error."""
    try:
        h = support_of(result, rep, D)
    except (RuntimeError, ValueError) as exc:  # an unusable result (e.g. None)
        raise ValueError(f"unusable result: {exc}") from exc
    err = float(np.max(np.abs(h - truth) / (1.0 + np.abs(truth))))
    return bool(err <= CHECK_TOL), err


#: H results above this many rows are not tested row by row for redundancy
DESCRIBE_MAX_ROWS = 400


def _irredundant(A: Arr, b: Arr) -> int:
    """Number of rows left after removing redundant rows one at a time (scipy LPs)."""
    keep = list(range(A.shape[0]))
    for i in range(A.shape[0]):
        rest = [j for j in keep if j != i]
        if not rest:
            continue
        # max a_i'x over the other rows with a_i'x <= b_i + 1: redundant if <= b_i
        Ai = np.vstack([A[rest], A[i]])
        bi = np.concatenate([b[rest], [b[i] + 1.0]])
        res = linprog(-A[i], A_ub=Ai, b_ub=bi, bounds=(None, None), method="highs")
        if res.status == 0 and -res.fun <= b[i] + 1e-9 * (1.0 + abs(b[i])):
            keep = rest
    return len(keep)


def describe(result: Any, rep: str) -> tuple[str, bool | None]:
    """A route's output shape ("H rows/irredundant" or "V points/extreme") and minimality."""
    if rep == "V":
        V = np.asarray(result, dtype=np.float64)
        k = V.shape[0]
        try:
            ext = len(ConvexHull(V).vertices) if k > V.shape[1] else k
        except Exception:  # flat point sets: not counted
            return f"V {k}/?", None
        return f"V {k}/{ext}", ext == k
    A, b = (np.asarray(x, dtype=np.float64) for x in result)
    m = A.shape[0]
    if m > DESCRIBE_MAX_ROWS:
        return f"H {m}/?", None
    irr = _irredundant(A / np.linalg.norm(A, axis=1, keepdims=True),
                       b / np.linalg.norm(A, axis=1))
    return f"H {m}/{irr}", irr == m


#: the clock of every timing: wall time by default; ``--clock cpu`` (process CPU time) is
#: steadier on a loaded machine (descheduled time is not counted)
CLOCK: list[Callable[[], float]] = [time.perf_counter]


def timed(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    """Median milliseconds of ``repeats`` calls and the last result."""
    out = []
    res = None
    clock = CLOCK[0]
    for _ in range(repeats):
        t0 = clock()
        res = fn()
        out.append(clock() - t0)
    return 1e3 * statistics.median(out), res


#: routes whose warm-up call took less than this (seconds) are timed BURST times per round
BURST_BELOW = 2e-3
BURST = 5


def timed_interleaved(fns: list[Callable[[], Any]], repeats: int
                      ) -> list[tuple[float, Any] | BaseException]:
    """Median milliseconds of each function, called round-robin (one call each per round).

    Interleaving makes a change of machine load hit every route alike, so the ratios of
    one table stay comparable on a shared machine. Each timed call follows one untimed
    call of the same route, and a route faster than ``BURST_BELOW`` is timed ``BURST``
    times in a row (the round's sample is their median), with the garbage collector off
    (as ``timeit`` does). Measured in session 6 on 3-D vertex enumeration (selftrig / cdd,
    us): alone 87 / 128; timed once right after tulip's call or a 60 ms busy loop, even
    after a warm-up call, 135 / 147; after a ``gc.collect()``, 137 / 147 (so no forced
    collection between rounds). A route that raises is reported by its exception and
    dropped from later rounds.
    """
    times: list[list[float]] = [[] for _ in fns]
    last: list[Any] = [None] * len(fns)
    err: list[BaseException | None] = [None] * len(fns)
    clock = CLOCK[0]
    for _ in range(repeats):
        for i, fn in enumerate(fns):
            if err[i] is not None:
                continue
            try:
                w0 = clock()
                fn()  # warm-up: same state of the caches for every route
                burst = BURST if clock() - w0 < BURST_BELOW else 1
                gc.disable()  # as timeit does: no collection of another route's garbage
                try:
                    got = []
                    for _ in range(burst):
                        t0 = clock()
                        last[i] = fn()
                        got.append(clock() - t0)
                finally:
                    gc.enable()
                times[i].append(statistics.median(got))
            except Exception as exc:  # a peer's failure is a table entry, not a crash
                err[i] = exc
    out: list[tuple[float, Any] | BaseException] = []
    for i in range(len(fns)):
        e = err[i]
        out.append(e if e is not None else (1e3 * statistics.median(times[i]), last[i]))
    return out


# ---------------------------------------------------------------------- peers
def _load_tulip() -> Any:
    # polytope logs a warning about cvxopt at import; it then uses scipy's linprog
    logging.getLogger("polytope").setLevel(logging.ERROR)
    try:
        with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import polytope as pc
    except ImportError:
        return None
    return pc


def _load_cdd() -> Any:
    try:
        import cdd
    except ImportError:
        return None
    return cdd


def cdd_vertices(cdd: Any, A: Arr, b: Arr) -> Arr:
    """Vertices by cdd's double description (pytope's route), no verification."""
    mat = cdd.matrix_from_array(np.hstack([b[:, None], -A]).tolist(),
                                rep_type=cdd.RepType.INEQUALITY)
    gen = np.array(cdd.copy_generators(cdd.polyhedron_from_matrix(mat)).array, dtype=float)
    return np.asarray(gen[:, 1:] / gen[:, :1])


def hull_rows(S: Arr) -> tuple[Arr, Arr]:
    """One scipy hull: the plain vertex route's H-representation."""
    h = ConvexHull(S)
    return h.equations[:, :-1], -h.equations[:, -1]


def _h(P: Polytope) -> tuple[Arr, Arr]:
    return np.array(P.A), np.array(P.b)


def _tulip_h(p: Any) -> tuple[Arr, Arr]:
    return np.asarray(p.A, dtype=float), np.asarray(p.b, dtype=float).ravel()


# ---------------------------------------------------------------------- operations
Route = tuple[str, Callable[[], Any]]


Op = tuple[str, str, list[Route], Callable[[Arr], Arr], int]


def _operations(n: int, rng: np.random.Generator, tulip: Any, cdd: Any) -> list[Op]:
    """(name, representation, routes, truth(D), output dim) for each operation at dim n."""
    VP = random_vertices(rng, n, 12)
    VQ = 0.3 * random_vertices(rng, n, 6)
    AP, bP = hrep(VP)
    AQ, bQ = hrep(VQ)
    shift = 0.1 * rng.normal(size=n)
    A2, b2 = AP, bP + AP @ shift
    M = rng.normal(size=(n, n))
    Ms = rng.normal(size=(n - 1, n)) if n > 2 else rng.normal(size=(1, n))
    PV, QV = Polytope.from_vertices(VP), Polytope.from_vertices(VQ)
    ops: list[Op] = []

    def true_P(D: Arr) -> Arr:
        return lp_support(AP, bP, D)

    def true_Q(D: Arr) -> Arr:
        return lp_support(AQ, bQ, D)

    # vertex enumeration of a 12-vertex polytope given by its facets
    r: list[Route] = [("selftrig", lambda: np.array(Polytope(AP, bP).vertices()))]
    if tulip is not None:
        r.append(("polytope", lambda: tulip.extreme(tulip.Polytope(AP, bP))))
    if cdd is not None:
        r.append(("cdd", lambda: cdd_vertices(cdd, AP, bP)))
    ops.append(("vertex enumeration (12 vertices)", "V", r, true_P, n))

    # Minkowski sum, H-only operands: selftrig returns H (pytope would return V only)
    r = [("selftrig", lambda: _h(Polytope(AP, bP) + Polytope(AQ, bQ)))]
    if cdd is not None:
        def plain_sum_h() -> tuple[Arr, Arr]:
            V1, V2 = cdd_vertices(cdd, AP, bP), cdd_vertices(cdd, AQ, bQ)
            return hull_rows((V1[:, None, :] + V2[None, :, :]).reshape(-1, n))
        r.append(("plain", plain_sum_h))
    ops.append(("minkowski sum (H operands)", "H", r, lambda D: true_P(D) + true_Q(D), n))

    # Minkowski sum, vertices known: within 2x of pairwise sums + one hull (target)
    r = [("selftrig", lambda: _h(PV + QV)),
         ("plain", lambda: hull_rows((VP[:, None, :] + VQ[None, :, :]).reshape(-1, n)))]
    ops.append(("minkowski sum (V known)", "H", r, lambda D: true_P(D) + true_Q(D), n))

    # linear images
    r = [("selftrig", lambda: _h(M @ Polytope(AP, bP)))]
    if cdd is not None:
        r.append(("plain", lambda: hull_rows(cdd_vertices(cdd, AP, bP) @ M.T)))
    ops.append(("linear image (invertible M)", "H", r, lambda D: true_P(D @ M), n))
    if Ms.shape[0] >= 2:
        r = [("selftrig", lambda: _h(Ms @ Polytope(AP, bP)))]
        if cdd is not None:
            r.append(("plain", lambda: hull_rows(cdd_vertices(cdd, AP, bP) @ Ms.T)))
        ops.append((f"linear image ({Ms.shape[0]}x{n} M)", "H", r,
                    lambda D: true_P(D @ Ms), Ms.shape[0]))

    # intersection + minimal H-representation
    Ai, bi = np.vstack([AP, A2]), np.concatenate([bP, b2])
    r = [("selftrig", lambda: _h((Polytope(AP, bP) & Polytope(A2, b2)).minimal()))]
    if tulip is not None:
        r.append(("polytope", lambda: _tulip_h(tulip.reduce(
            tulip.Polytope(AP, bP).intersect(tulip.Polytope(A2, b2))))))
    ops.append(("intersection + minimal", "H", r, lambda D: lp_support(Ai, bi, D), n))

    # Pontryagin difference P ⊖ Q (Q given by facets); tulip has none
    hQ = lp_support(AQ, bQ, AP)
    r = [("selftrig", lambda: _h(Polytope(AP, bP).pontryagin_difference(Polytope(AQ, bQ))))]
    if cdd is not None:
        r.append(("plain", lambda: (AP, bP - (AP @ cdd_vertices(cdd, AQ, bQ).T).max(axis=1))))
    ops.append(("pontryagin difference", "H", r, lambda D: lp_support(AP, bP - hQ, D), n))
    return ops


_PRESET_NAMES = ("backward reachable set (Ex. 1)", "backward reachable set (3 states)")


def _presets(tulip: Any) -> list[tuple[str, int, list[Route], Callable[[Arr], Arr]]]:
    """One backward reachable set of Example 1 and of a seeded random 3-state system."""
    from selftrig.reachability._step import predecessor, robust_target
    from selftrig.scenarios import load
    from selftrig.scenarios.build import build_problem

    out = []
    prob = build_problem(load("example1")).problem
    cases: list[tuple[str, Arr, Arr, Polytope, Polytope, Polytope, Polytope]] = [
        ("backward reachable set (Ex. 1)", np.asarray(prob.A[-1]), np.asarray(prob.B[-1]),
         prob.X[-1], prob.U[-1], prob.W[-1], prob.X[-2])]
    rng = np.random.default_rng(3)
    A3 = np.eye(3) + 0.3 * rng.normal(size=(3, 3))
    B3 = rng.normal(size=(3, 1))
    T3 = Polytope.from_vertices(random_vertices(rng, 3, 16))
    cases.append(("backward reachable set (3 states)", A3, B3, Polytope(T3.A, T3.b),
                  Polytope.box([-1.0], [1.0]), Polytope.box(-0.05 * np.ones(3),
                                                            0.05 * np.ones(3)),
                  Polytope.box(-3 * np.ones(3), 3 * np.ones(3))))
    for name, A, B, target, U, W, X in cases:
        nx, nu = B.shape
        F, f = np.array(target.A), np.array(target.b)
        E, e = np.array(U.A), np.array(U.b)
        G, g = np.array(X.A), np.array(X.b)
        Wv = np.array(W.vertices())
        hW = (F @ Wv.T).max(axis=1)
        Al = np.vstack([np.hstack([F @ A, F @ B]), np.hstack([np.zeros((E.shape[0], nx)), E]),
                        np.hstack([G, np.zeros((G.shape[0], nu))])])
        bl = np.concatenate([f - hW, e, g])

        def sel(F=F, f=f, A=A, B=B, E=E, e=e, G=G, g=g, Wv=Wv) -> tuple[Arr, Arr]:
            Q = robust_target(Polytope(F, f), Polytope.from_vertices(Wv), k=0, tol=DEFAULT_TOL)
            P = predecessor(Q, A, B, Polytope(E, e), within=Polytope(G, g), tol=DEFAULT_TOL)
            return _h(P)

        r: list[Route] = [("selftrig", sel)]
        if tulip is not None:
            def tul(Al=Al, bl=bl, nx=nx) -> tuple[Arr, Arr]:
                p = tulip.projection(tulip.Polytope(Al, bl), list(range(1, nx + 1)))
                return _tulip_h(tulip.reduce(p))
            r.append(("polytope", tul))

        def truth(D: Arr, Al=Al, bl=bl, nu=nu) -> Arr:
            return lp_support(Al, bl, D, free=nu)

        out.append((name, nx, r, truth))
    return out


def _run_op(name: str, n: int, p: int, rep: str, routes: list[Route],
            truth: Callable[[Arr], Arr], repeats: int, rng: np.random.Generator
            ) -> OperationResult:
    D = rng.normal(size=(24, p))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    h_true = truth(D)
    res: list[RouteResult] = []
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        measured = timed_interleaved([fn for _, fn in routes], repeats)
    for (route, _), m in zip(routes, measured, strict=True):
        try:
            if isinstance(m, BaseException):
                raise m
            ms, out = m
            ok, err = check(out, rep, h_true, D)
        except Exception as exc:  # a peer's failure is a table entry, not a crash
            res.append(RouteResult(route, rep, None, f"failed: {type(exc).__name__}: {exc}"))
            continue
        shape, minimal = describe(out, rep)
        res.append(RouteResult(route, rep, ms if ok else None, "ok" if ok else "wrong", err,
                               shape, minimal))
    mine = next(r for r in res if r.route == "selftrig")
    peers = [r for r in res if r.route != "selftrig" and r.median_ms is not None]
    ratio = fastest = None
    if peers and mine.median_ms is not None:
        best = min(peers, key=lambda r: r.median_ms or np.inf)
        ratio, fastest = mine.median_ms / (best.median_ms or np.inf), best.route
    return OperationResult(name, n, rep, tuple(res), ratio, fastest)


def run_peer_benchmark(dims: tuple[int, ...] = (2, 3, 4, 5), repeats: int = 7,
                       seed: int = 0, ops: tuple[str, ...] = ()) -> PeerBenchmark:
    """Run every operation on every route; return typed results (see :class:`PeerBenchmark`).

    Peers that are not installed are reported in ``peers`` as "missing" and left out.
    ``ops`` (substrings of operation names) keeps only the matching rows, e.g. to time
    one operation with many repeats (``--ops pontryagin --repeats 301``).
    """
    def wanted(name: str) -> bool:
        return not ops or any(o in name for o in ops)

    tulip, cdd = _load_tulip(), _load_cdd()
    peers = {"polytope": getattr(tulip, "__version__", "?") if tulip else "missing",
             "cdd": getattr(cdd, "__version__", "installed") if cdd else "missing"}
    results: list[OperationResult] = []
    for n in dims:
        rng = np.random.default_rng(seed + 1000 * n)
        for name, rep, routes, truth, p in _operations(n, rng, tulip, cdd):
            if wanted(name):
                results.append(_run_op(name, n, p, rep, routes, truth, repeats, rng))
    rng = np.random.default_rng(seed)
    try:
        presets = _presets(tulip) if not ops or any(wanted(n) for n in _PRESET_NAMES) else []
    except ImportError as exc:  # the reachability layer is mid-edit: keep the geometry rows
        logging.getLogger(__name__).warning("backward reachable rows skipped: %s", exc)
        presets = []
    for name, nx, routes, truth in presets:
        if wanted(name):
            results.append(_run_op(name, nx, nx, "H", routes, truth, repeats, rng))
    return PeerBenchmark(tuple(results), repeats, seed, peers)


_THREAD_PROBE = """
import os, statistics, sys, time
import numpy as np
from selftrig.sets import Polytope
from selftrig.sets._hv import _blas_libs, single_blas
from selftrig.reachability import compute_tube
from selftrig.scenarios import load
from selftrig.scenarios.build import build_problem
prob = build_problem(load("example1")).problem
rng = np.random.default_rng(0)
def pts(n, k):
    U = rng.normal(size=(k, n)); return U / np.linalg.norm(U, axis=1, keepdims=True)
P, Q = Polytope.from_vertices(pts(4, 40)), Polytope.from_vertices(0.3 * pts(4, 20))
fns = [lambda: compute_tube(prob), lambda: P + Q]
reps = [{r}, {r2}]
for f in fns:  # warm-up: imports, caches, first-call costs are not timed
    f()
times = [[] for _ in fns]
for i in range(max(reps)):  # round-robin inside the process too
    for j, f in enumerate(fns):
        if i < reps[j]:
            t0 = time.perf_counter(); f(); times[j].append(time.perf_counter() - t0)
entry = []
for _ in range(200):  # what compute_tube's one single_blas() scope costs to enter and leave
    t0 = time.perf_counter()
    with single_blas():
        pass
    entry.append(time.perf_counter() - t0)
threads = max([c.get_num_threads() for c in _blas_libs()] or [0])
tasks = len(os.listdir("/proc/self/task")) if os.path.isdir("/proc/self/task") else 0
print(*[1e3 * statistics.median(t) for t in times], threads, 1e6 * statistics.median(entry),
      tasks)
"""

_SPIN = "while True: pass"


def _spinner() -> Any:
    """A process that keeps one core busy (a real spinning interpreter, not a sleep)."""
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-c", _SPIN])
    time.sleep(0.2)  # let it start spinning before the first timed round
    if proc.poll() is not None:
        raise RuntimeError("the busy-core process exited at once")
    return proc


def _blas_env(threads: int | None) -> dict[str, str]:
    """This process's environment with the BLAS thread variables at their default (None)
    or set to ``threads``."""
    import os

    from selftrig.campaign._executors import BLAS_THREAD_VARS

    env = dict(os.environ)
    for var in BLAS_THREAD_VARS:
        env.pop(var, None)
        if threads is not None:
            env[var] = str(threads)
    return env


@dataclass(frozen=True)
class ThreadCheck:
    """compute_tube (Example 1) and a 4-D Minkowski sum, default BLAS threads vs one thread.

    Measured in subprocesses (the BLAS thread count is fixed when numpy loads) while a
    spinning process keeps one core busy. Rounds alternate A B / B A so that a drift of
    the machine load hits both settings alike; each subprocess warms up, then times its
    calls round-robin and reports medians; the fields are medians over the rounds and
    ``ratio_*`` = default / one-thread (<= 1: default threads do not hurt).
    """

    tube_ms_default: float
    tube_ms_one: float
    sum_ms_default: float
    sum_ms_one: float
    entry_us: float  # one entry and exit of single_blas() (default threads)
    tasks_default: int = 0  # native threads of the default-setting process after the calls
    tasks_one: int = 0  # ... and of the one-thread process (BLAS workers are the difference)
    rounds: int = 0
    default_threads: int = 0  # BLAS threads the default-setting subprocess had
    tube_ratios: tuple[float, ...] = ()  # per round, default / one
    sum_ratios: tuple[float, ...] = ()

    @property
    def ratio_tube(self) -> float:
        """Default-threads time over one-thread time for compute_tube."""
        return self.tube_ms_default / self.tube_ms_one

    @property
    def ratio_sum(self) -> float:
        """Default-threads time over one-thread time for the Minkowski sum."""
        return self.sum_ms_default / self.sum_ms_one

    def lines(self) -> list[str]:
        """The result as printable lines (for BENCHMARKS.md)."""
        def span(r: tuple[float, ...]) -> str:
            return f"{min(r):.2f}-{max(r):.2f}" if r else "-"
        return [
            f"BLAS threads, one core busy (spinning process), {self.rounds} rounds A/B B/A; "
            f"default = {self.default_threads} BLAS threads",
            f"  compute_tube(example1): default {self.tube_ms_default:.1f} ms, one thread "
            f"{self.tube_ms_one:.1f} ms, ratio {self.ratio_tube:.2f} (rounds "
            f"{span(self.tube_ratios)}); compute_tube runs in one single_blas() scope, "
            f"{self.entry_us:.1f} us to enter and leave; native threads {self.tasks_default} "
            f"(default) vs {self.tasks_one} (one thread)",
            f"  4-D minkowski sum (40 + 20 vertices): default {self.sum_ms_default:.2f} ms, "
            f"one thread {self.sum_ms_one:.2f} ms, ratio {self.ratio_sum:.2f} (rounds "
            f"{span(self.sum_ratios)})",
        ]


def run_thread_check(rounds: int = 8, repeats: int = 3) -> ThreadCheck:
    """Measure :class:`ThreadCheck` (subprocesses; BLAS thread count set by environment).

    Parameters
    ----------
    rounds : int
        Pairs of subprocesses (default threads, one thread), in alternating order.
    repeats : int
        compute_tube calls per subprocess (the Minkowski sum gets 10x as many).

    Returns
    -------
    ThreadCheck
        Medians over the rounds and the per-round ratios.
    """
    import subprocess
    import sys

    code = _THREAD_PROBE.replace("{r}", str(repeats)).replace("{r2}", str(10 * repeats))
    envs = {"default": _blas_env(None), "one": _blas_env(1)}
    res: dict[str, list[list[float]]] = {"default": [], "one": []}
    busy = _spinner()
    try:
        for k in range(rounds):
            for key in (("default", "one") if k % 2 == 0 else ("one", "default")):
                out = subprocess.run([sys.executable, "-c", code], env=envs[key], check=True,
                                     capture_output=True, text=True).stdout.split()
                res[key].append([float(x) for x in out])
    finally:
        busy.kill()
        busy.wait()

    def med(key: str, i: int) -> float:
        return statistics.median(x[i] for x in res[key])

    d, o = res["default"], res["one"]
    return ThreadCheck(med("default", 0), med("one", 0), med("default", 1), med("one", 1),
                       med("default", 3), tasks_default=int(d[0][4]), tasks_one=int(o[0][4]),
                       rounds=rounds, default_threads=int(d[0][2]),
                       tube_ratios=tuple(a[0] / b[0] for a, b in zip(d, o, strict=True)),
                       sum_ratios=tuple(a[1] / b[1] for a, b in zip(d, o, strict=True)))


_CAMPAIGN_PROBE = """
import json, sys, tempfile, time
from pathlib import Path
capped = sys.argv[1] == "capped"
runs = int(sys.argv[2])
import selftrig.campaign.runner as runner
from selftrig.campaign._executors import available_cores
if not capped:  # every worker keeps the default BLAS thread count (one per core)
    runner.blas_threads_per_worker = lambda workers, cores=None: available_cores()
from selftrig.campaign import CampaignSpec, expand_grid, run_campaign
from selftrig.experiments.campaigns import problem_worker
from selftrig.scenarios import load, scenario_path
path = str(scenario_path("example1").resolve())
sc = load(path)
jobs = expand_grid(seeds=range(runs), initial_states=list(sc.x0)[:1],
                   disturbance_models=["uniform"], axes={"method": ["algorithm1-exact"]},
                   constants={"problem": path, "variant": None})
with tempfile.TemporaryDirectory() as tmp:
    out = Path(tmp) / "runs.jsonl"
    t0 = time.perf_counter()
    run_campaign(CampaignSpec(jobs=tuple(jobs), name="example1"), problem_worker, out,
                 workers=2, progress=False)
    wall = time.perf_counter() - t0
    meta = json.loads(Path(str(out) + ".meta.json").read_text())
runs_meta = meta.get("runs") or [meta.get("run", {})]
info = runs_meta[-1] if isinstance(runs_meta, list) else runs_meta
print(wall, info.get("blas_threads_per_worker"), available_cores())
"""


@dataclass(frozen=True)
class CampaignCheck:
    """Wall time of a 2-worker campaign on Example 1 with the BLAS cap and without it.

    ``capped``: the runner's ``blas_threads_per_worker`` (cores // workers) in each
    worker's BLAS variables; ``uncapped``: the variables at the default (one thread per
    core in every worker, so workers x threads = 2 x cores). Subprocess pairs in
    alternating order; medians over the rounds.
    """

    runs: int
    workers: int
    cores: int
    capped_s: float
    uncapped_s: float
    threads_capped: int
    threads_uncapped: int
    rounds: int
    ratios: tuple[float, ...] = ()  # per round, uncapped / capped

    def lines(self) -> list[str]:
        """The result as printable lines (for BENCHMARKS.md)."""
        span = f"{min(self.ratios):.2f}-{max(self.ratios):.2f}" if self.ratios else "-"
        return [
            f"campaign example1, {self.runs} runs of algorithm1-exact, {self.workers} workers "
            f"on {self.cores} cores, {self.rounds} rounds A/B B/A:",
            f"  capped   ({self.workers} x {self.threads_capped} BLAS threads = "
            f"{self.workers * self.threads_capped} <= {self.cores} cores): "
            f"{self.capped_s:.1f} s",
            f"  uncapped ({self.workers} x {self.threads_uncapped} BLAS threads = "
            f"{self.workers * self.threads_uncapped}): {self.uncapped_s:.1f} s; ratio "
            f"uncapped / capped {self.uncapped_s / self.capped_s:.2f} (rounds {span})",
        ]


def run_campaign_check(runs: int = 200, rounds: int = 2) -> CampaignCheck:
    """Measure :class:`CampaignCheck` (one subprocess per campaign, 2 local workers).

    Parameters
    ----------
    runs : int
        Jobs per campaign (seeds of one method, one initial state).
    rounds : int
        Pairs of campaigns (capped, uncapped) in alternating order.

    Returns
    -------
    CampaignCheck
        Medians over the rounds.
    """
    import subprocess
    import sys

    env = _blas_env(None)
    res: dict[str, list[tuple[float, int, int]]] = {"capped": [], "uncapped": []}
    for k in range(rounds):
        for key in (("capped", "uncapped") if k % 2 == 0 else ("uncapped", "capped")):
            out = subprocess.run([sys.executable, "-c", _CAMPAIGN_PROBE, key, str(runs)],
                                 env=env, check=True, capture_output=True, text=True)
            wall, threads, cores = out.stdout.split()[-3:]
            res[key].append((float(wall), int(threads) if threads != "None" else 0,
                             int(cores)))
    cap, unc = res["capped"], res["uncapped"]
    return CampaignCheck(runs=runs, workers=2, cores=cap[0][2],
                         capped_s=statistics.median(x[0] for x in cap),
                         uncapped_s=statistics.median(x[0] for x in unc),
                         threads_capped=cap[0][1], threads_uncapped=unc[0][1], rounds=rounds,
                         ratios=tuple(u[0] / c[0] for u, c in zip(unc, cap, strict=True)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--dims", type=int, nargs="+", default=[2, 3, 4, 5])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", action="store_true",
                    help="also compare default BLAS threads with one thread (subprocesses, "
                         "one core kept busy)")
    ap.add_argument("--campaign", type=int, default=0, metavar="RUNS",
                    help="also time a 2-worker Example 1 campaign of RUNS runs with and "
                         "without the BLAS cap (e.g. 200)")
    ap.add_argument("--rounds", type=int, default=8,
                    help="subprocess pairs (A/B, B/A) of the --threads check (default 8)")
    ap.add_argument("--ops", nargs="+", default=[], metavar="NAME",
                    help="only the operations whose name contains one of these substrings")
    ap.add_argument("--no-table", action="store_true", help="skip the peer table")
    ap.add_argument("--clock", choices=["wall", "cpu"], default="wall",
                    help="wall time (default) or process CPU time (steadier under load)")
    args = ap.parse_args()
    if args.clock == "cpu":
        CLOCK[0] = time.process_time
    if args.threads:
        print("\n".join(run_thread_check(args.rounds).lines()), flush=True)
    if args.campaign:
        print("\n".join(run_campaign_check(args.campaign).lines()), flush=True)
    if args.no_table:
        return
    bench = run_peer_benchmark(tuple(args.dims), args.repeats, args.seed, tuple(args.ops))
    for name, ver in bench.peers.items():
        if ver == "missing":
            hint = " (pip install selftrig[bench])" if name == "polytope" else ""
            print(f"peer {name}: not installed, its rows are skipped{hint}")
    print(bench.table())


if __name__ == "__main__":
    main()
