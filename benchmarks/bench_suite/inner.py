"""Inner-tube sections (#11): conservatism, scaling where exact fails, long horizon."""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from selftrig.errors import EmptySetError, InfeasibleProblemError, SelfTrigError

from ._util import (
    _INNER_SEED,
    _MAX_SCALING_STATES,
    _SEED,
    _in_child,
    _interior_start,
    _tables_bytes,
    _time_decisions,
    _with_horizon,
    invariant_box_problem,
    precomputed_bytes,
    random_problem,
)
from .records import (
    ClosedLoopStats,
    ConservatismRow,
    InnerScalingRow,
    InnerScalingSection,
    InnerSection,
    LongHorizon,
    Sandwich,
)

log = logging.getLogger("selftrig.bench")  # shown by the CLI's logging set-up


#: Rays of the radial coverage (seeded, uniform on the sphere).
_RAYS = 1000


def _ray_lengths(P: Any, c: NDArray[np.float64], D: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distance from ``c`` (inside P) to the boundary of the H-polytope P along each row of D."""
    ad = D @ P.A.T
    slack = np.maximum(P.b - P.A @ c, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(ad > 1e-14, slack[None, :] / np.where(ad > 1e-14, ad, 1.0), np.inf)
    return np.asarray(t.min(axis=1))


def _directions(n: int, rays: int, seed: int = _INNER_SEED) -> NDArray[np.float64]:
    D = np.random.default_rng([seed, n]).normal(size=(rays, n))
    return np.asarray(D / np.linalg.norm(D, axis=1, keepdims=True))


def radial_coverage(inner: Any, outer: Any, rays: int = _RAYS) -> NDArray[np.float64]:
    """Ray-length ratios inner/outer from the Chebyshev centre of ``inner`` (inner ⊆ outer).

    The centre of the inner set lies in both sets, so every ratio is in [0, 1] (1: no loss
    along that ray). ``rays`` seeded directions, uniform on the sphere.
    """
    c, _ = inner.chebyshev_ball()
    D = _directions(inner.dim, rays)
    return np.asarray(_ray_lengths(inner, c, D) / _ray_lengths(outer, c, D))


def lifted_outer(pb: Any, k: int) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                          NDArray[np.float64]]:
    """An outer bound of X*_k: ``{x : exists U, Mx x + Mu U <= m}`` (rows Mx, Mu, m).

    For x in X*_k the robust policy, run with the disturbance fixed at the Chebyshev
    centre w̄_j of W_j, gives an open-loop sequence u_k..u_{N-1} with u_j in U_j and
    ``A_j x_j + B_j u_j in X_{j+1} ⊖ W_j`` along the trajectory ``x_{j+1} = A_j x_j + B_j
    u_j + w̄_j`` (eq. (2): the successor set lies in X*_{j+1} ⊆ X_{j+1}); the lifted set of
    those constraints projects onto a superset of X*_k (direction: outer). Its support
    and ray lengths are LPs in the lifted space; the projection itself is never formed.
    """
    nx, nu, N = pb.nx, pb.nu, pb.N
    steps = N - k
    Phi = np.eye(nx)
    Gam = np.zeros((nx, steps * nu))
    off = np.zeros(nx)
    Mx, Mu, m = [pb.X[k].A], [np.zeros((pb.X[k].A.shape[0], steps * nu))], [pb.X[k].b]
    for j in range(k, N):
        i = j - k
        E = pb.U[j].A
        row = np.zeros((E.shape[0], steps * nu))
        row[:, i * nu:(i + 1) * nu] = E
        Mx.append(np.zeros((E.shape[0], nx)))
        Mu.append(row)
        m.append(pb.U[j].b)
        # x_{j+1} - w̄_j = A_j x_j + B_j u_j must lie in X_{j+1} ⊖ W_j
        wbar, _ = pb.W[j].chebyshev_ball()
        Gnext = pb.A[j] @ Gam
        Gnext[:, i * nu:(i + 1) * nu] += pb.B[j]
        Phi_n, off_n = pb.A[j] @ Phi, pb.A[j] @ off
        F, f = pb.X[j + 1].A, pb.X[j + 1].b
        f_t = f - np.asarray(pb.W[j].support(F), dtype=float)
        Mx.append(F @ Phi_n)
        Mu.append(F @ Gnext)
        m.append(f_t - F @ off_n)
        Phi, Gam, off = Phi_n, Gnext, off_n + wbar
    return np.vstack(Mx), np.vstack(Mu), np.concatenate(m)


def outer_ray_lengths(lifted: tuple[NDArray[np.float64], ...], c: NDArray[np.float64],
                      D: NDArray[np.float64]) -> NDArray[np.float64]:
    """Largest t with ``c + t d`` in the outer bound of :func:`lifted_outer` (one LP per d)."""
    from scipy.optimize import linprog

    Mx, Mu, m = lifted
    rhs = m - Mx @ c
    nU = Mu.shape[1]
    cost = np.zeros(1 + nU)
    cost[0] = -1.0
    out = np.full(D.shape[0], np.nan)
    bounds = [(0.0, None)] + [(None, None)] * nU
    for i, d in enumerate(D):
        res = linprog(cost, A_ub=np.hstack([(Mx @ d)[:, None], Mu]), b_ub=rhs, bounds=bounds,
                      method="highs")
        if res.status == 0:
            out[i] = res.x[0]
        elif res.status == 3:  # unbounded ray: the outer bound is not compact along d
            out[i] = np.inf
    return out


def _closed_loop(tube: Any, pb: Any, *, x0: NDArray[np.float64], seeds: Sequence[int],
                 model: Any, stop: str = "horizon", terminal: Any = None,
                 Q: Any = None, R: Any = None) -> ClosedLoopStats:
    """Closed-loop runs of Algorithm 1 (exact solver) on ``tube`` with seeded disturbances.

    The same ``seeds`` give the same disturbance sequences for every tube (the generator
    draws one w per step whatever the controller does), so exact and inner are compared
    on common random numbers.
    """
    from selftrig.control import SelfTriggeredController
    from selftrig.simulation import simulate

    ctrl = SelfTriggeredController(tube, solver="exact")
    steps = samplings = 0
    costs: list[float] = []
    failed = 0
    for s in seeds:
        rec = simulate(ctrl, pb, model, np.random.default_rng([_INNER_SEED, s]), x0=x0,
                       stop=stop, terminal=terminal, Q=Q, R=R)  # type: ignore[arg-type]
        failed += int(rec.failed)
        steps += int(rec.inputs.shape[0])
        samplings += len(rec.sampling_instants)
        costs.append(float(rec.cost))
    return ClosedLoopStats(runs=len(seeds), failed=failed, steps=steps, samplings=samplings,
                           mean_inter_sampling=steps / max(1, samplings),
                           samplings_per_run=samplings / max(1, len(seeds)),
                           cost_mean=float(np.mean(costs)) if costs else None)


def _minimal_horizon(pb: Any, method: str, n_max: int,
                     complexity: int | None = None) -> int | None:
    """Smallest N <= n_max with x0 in the first set of the tube of horizon N (time-invariant)."""
    from selftrig.reachability import compute_tube

    for N in range(1, n_max + 1):
        try:
            tube = compute_tube(_with_horizon(pb, N), method=method,  # type: ignore[arg-type]
                                complexity=complexity)
        except (EmptySetError, InfeasibleProblemError):
            continue
        if bool(tube.sets[0].contains(pb.x0)):
            return N
    return None


def _conservatism_case(name: str, pb: Any, *, x0: NDArray[np.float64] | None, seeds: int,
                       model: Any, stop: str = "horizon", terminal: Any = None, Q: Any = None,
                       R: Any = None, horizon_search: bool = False, outer_rays: int = 0,
                       complexity: int | None = None) -> ConservatismRow:
    """Exact against inner on one problem: sets (volume, coverage) and closed loop."""
    from selftrig.reachability import compute_tube

    row: dict[str, Any] = {"name": name, "nx": pb.nx, "nu": pb.nu, "N": pb.N,
                           "complexity": complexity}
    t0 = time.perf_counter()
    exact = compute_tube(pb)
    row["exact_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    try:
        inner = compute_tube(pb, method="inner", complexity=complexity)
    except (EmptySetError, InfeasibleProblemError) as exc:
        row["inner_s"] = time.perf_counter() - t0
        row["status"] = f"inner failed: {type(exc).__name__}: {' '.join(str(exc).split())[:160]}"
        return ConservatismRow(**row)
    row["inner_s"] = time.perf_counter() - t0
    try:
        ratios = [inner.sets[k].volume() / exact.sets[k].volume() for k in range(pb.N + 1)]
    except SelfTrigError as exc:  # volume() enumerates vertices; report, keep the rest
        row["volume_error"] = f"{type(exc).__name__}: {' '.join(str(exc).split())[:160]}"
        ratios = [math.nan]
    cov = radial_coverage(inner.sets[0], exact.sets[0])
    row.update({"status": "ok" if "volume_error" not in row else
                f"ok, volume failed ({row['volume_error']})",
                "volume_ratio_0": ratios[0], "volume_ratio_min": min(ratios),
                "coverage_median": float(np.median(cov)), "coverage_min": float(cov.min()),
                "rows_exact_0": int(exact.sets[0].n_constraints),
                "rows_inner_0": int(inner.sets[0].n_constraints)})
    if outer_rays:  # how loose the lifted outer bound of the scaling sandwich is, here
        c, _ = inner.sets[0].chebyshev_ball()
        D = _directions(pb.nx, outer_rays)
        o = outer_ray_lengths(lifted_outer(pb, 0), c, D)
        row["outer_rays"] = outer_rays
        row["sandwich_inner_median"] = float(np.nanmedian(_ray_lengths(inner.sets[0], c, D) / o))
        row["exact_over_outer_median"] = float(np.nanmedian(
            _ray_lengths(exact.sets[0], c, D) / o))
    if x0 is None:  # random systems: start inside Y_0 ⊆ X*_0, so both loops are feasible
        x0 = _interior_start(inner.sets[0], np.random.default_rng([_INNER_SEED, pb.nx, 3]))
    row["x0_in_inner"] = bool(inner.sets[0].contains(x0))
    if not row["x0_in_inner"]:
        # the problem's x0 is lost by Y_0: compare both tubes from the point of the segment
        # [c, x0] (c the Chebyshev centre of Y_0) 95 % of the way to the boundary of Y_0
        c, _ = inner.sets[0].chebyshev_ball()
        d = np.asarray(x0, dtype=float) - c
        t = float(_ray_lengths(inner.sets[0], c, (d / np.linalg.norm(d))[None, :])[0])
        x0 = c + 0.95 * t * d / np.linalg.norm(d)
        row["x0_used"] = x0.tolist()
    if seeds:
        kw = {"x0": x0, "seeds": range(seeds), "model": model, "stop": stop,
              "terminal": terminal, "Q": Q, "R": R}
        row["closed_loop"] = {"exact": _closed_loop(exact, pb, **kw),
                              "inner": _closed_loop(inner, pb, **kw)}
        e, i = (row["closed_loop"][m].mean_inter_sampling for m in ("exact", "inner"))
        row["inter_sampling_ratio"] = i / e if e else None
    if horizon_search and pb.is_time_invariant and pb.x0 is not None:
        row["minimal_horizon"] = {m: _minimal_horizon(pb, m, 3 * pb.N, complexity) for m in
                                  ("exact", "inner")}
    return ConservatismRow(**row)


def bench_inner(*, quick: bool) -> InnerSection:
    """The inner-tube conservatism table of issue #11 (where the exact tube finishes).

    Examples 1 (scenario, and the box-terminal variant of ``benchmarks/bench_inner.py``) and
    2, and seeded random systems with n_x = 2, 3, 4 (``random_problem`` and
    ``invariant_box_problem``): vol(Y_0)/vol(X*_0), radial coverage of X*_0 by Y_0 from the
    Chebyshev centre of Y_0 in 1,000 seeded directions, and Algorithm 1 (exact solver) on
    both tubes on the same disturbance sequences: mean inter-sampling time, samplings per
    run, cost J. Each random system runs in a child process with a time budget.

    Parameters
    ----------
    quick : bool
        Fewer seeds, rays and random systems, and no minimal-horizon search.

    Returns
    -------
    InnerSection
        One row per problem and the medians over the random systems.
    """
    from selftrig.experiments.common import disturbance_model
    from selftrig.scenarios import build_problem, load
    from selftrig.sets import Polytope

    t_start = time.perf_counter()
    seeds = 5 if quick else 50
    outer_rays = 50 if quick else 200
    rows: list[ConservatismRow] = []
    for name in ("example1", "example2"):
        built = build_problem(load(name))
        stop = built.scenario.simulation.get("stop", "horizon")
        pb = built.problem
        variants: list[tuple[str, Any, int | None]] = [(name, pb, None)]
        if name == "example1":
            # the scenario's terminal set is an epsilon-mRPI with 28 facets; the variant of
            # benchmarks/bench_inner.py (terminal box ±2) and twice the default complexity
            # show what the default inner method does with a simpler X_N / more rows
            box = _with_horizon(pb, pb.N, name="example1-box2")
            box = dataclasses.replace(box, X=(*box.X[:-1], Polytope.box([-2.0, -2.0],
                                                                        [2.0, 2.0])))
            variants += [("example1 (complexity 16)", pb, 16),
                         ("example1 (terminal box ±2)", box, None)]
        for label, problem, m in variants:
            rows.append(_conservatism_case(
                label, problem, x0=pb.x0, seeds=seeds, model=disturbance_model(built),
                stop=stop, terminal=problem.X[-1] if stop == "terminal" else None,
                Q=built.scenario.Q, R=built.scenario.R, horizon_search=not quick,
                outer_rays=outer_rays, complexity=m))
    configs: list[tuple[str, int, int, int, int]] = []
    n_seeds = 2 if quick else 4
    for nx in ((2,) if quick else (2, 3, 4)):
        nu = 2 if nx == 4 else 1
        for s in range(n_seeds):
            configs.append(("random", nx, nu, 10, s))
            configs.append(("invbox", nx, nu, 10, s))
    budget = 20.0 if quick else 120.0
    for kind, nx, nu, N, s in configs:
        got, wall = _in_child(_conservatism_child, ((kind, nx, nu, N, s), 3 if quick else 20,
                                                    outer_rays), budget)
        fields: dict[str, Any] = {"nx": nx, "nu": nu, "N": N, "kind": kind, "seed": s,
                                  "wall_s": wall}
        if isinstance(got, ConservatismRow):
            rows.append(dataclasses.replace(got, **fields))
        else:  # timeout, crash, error: the status says which
            rows.append(ConservatismRow(name=f"{kind} n_x={nx} n_u={nu} N={N} seed {s}",
                                        status=str(got), **fields))
    ok = [r for r in rows if r.status == "ok"]
    rand = [r for r in ok if r.kind is not None and r.volume_ratio_0 is not None
            and not math.isnan(r.volume_ratio_0)]
    by_kind = {k: float(np.median([r.volume_ratio_0 for r in rand if r.kind == k]))
               for k in sorted({str(r.kind) for r in rand})}
    return InnerSection(
        rows=rows, seeds=seeds, rays=_RAYS, outer_rays=outer_rays,
        median_volume_ratio_by_kind=by_kind,
        median_volume_ratio_random=float(np.median([r.volume_ratio_0 for r in rand]))
        if rand else None,
        random_systems=len([r for r in rows if r.kind is not None]),
        random_ok=len(rand), seconds=time.perf_counter() - t_start)


def _conservatism_child(config: tuple[str, int, int, int, int], seeds: int,
                        outer_rays: int) -> ConservatismRow:
    """One random system of :func:`bench_inner` (run in a child process)."""
    kind, nx, nu, N, s = config
    from selftrig.simulation.disturbances import disturbance_from_name

    make = random_problem if kind == "random" else invariant_box_problem
    pb = make(nx, nu, N, _INNER_SEED + s)
    try:
        return _conservatism_case(f"{kind} n_x={nx} n_u={nu} N={N} seed {s}", pb, x0=None,
                                  seeds=seeds, model=disturbance_from_name("uniform"),
                                  outer_rays=outer_rays)
    except EmptySetError as exc:
        return ConservatismRow(name=f"{kind} n_x={nx} n_u={nu} N={N} seed {s}",
                               status=f"exact tube empty (k={exc.step})")


#: Inner scaling configurations: (kind, n_x, n_u, N, budget seconds, mode).
_INNER_SCALING = (("random", 6, 2, 50, 240.0, "quick"), ("invbox", 6, 2, 50, 240.0, "full"),
                  ("random", 10, 3, 50, 600.0, "full"), ("invbox", 10, 3, 50, 600.0, "full"),
                  ("invbox", 20, 3, 20, 1500.0, "n20"))


def _inner_scaling_child(kind: str, nx: int, nu: int, N: int, rays: int) -> InnerScalingRow:
    """Inner tube + controller of one system: times, rows, memory, online, sandwich."""
    from selftrig.control import SelfTriggeredController
    from selftrig.reachability import compute_tube
    from selftrig.simulation import simulate
    from selftrig.simulation.disturbances import disturbance_from_name

    make = random_problem if kind == "random" else invariant_box_problem
    pb = make(nx, nu, N, _SEED if kind == "random" else _INNER_SEED)
    row: dict[str, Any] = {"kind": kind, "nx": nx, "nu": nu, "N": N}
    t0 = time.perf_counter()
    try:
        tube = compute_tube(pb, method="inner")
    except (EmptySetError, InfeasibleProblemError) as exc:
        return InnerScalingRow(**row, status="inner chain empty: "
                               f"{' '.join(str(exc).split())[:160]}",
                               tube_s=time.perf_counter() - t0)
    t_tube = time.perf_counter() - t0
    t0 = time.perf_counter()
    ctrl = SelfTriggeredController(tube, solver="exact")
    t_ctrl = time.perf_counter() - t0
    rows = [int(P.n_constraints) for P in tube.sets]
    step_s = [float(s.seconds) for s in tube.stats]
    row.update({"status": "ok", "tube_s": t_tube, "controller_s": t_ctrl,
                "offline_s": t_tube + t_ctrl, "rows_mean": float(np.mean(rows)),
                "rows_max": max(rows), "step_s_median": float(np.median(step_s))
                if step_s else t_tube / N, "step_s_max": max(step_s) if step_s else None,
                "tube_bytes": precomputed_bytes(ctrl).tube_bytes,
                **dataclasses.asdict(_tables_bytes(ctrl))})
    rng = np.random.default_rng([_INNER_SEED, nx, nu, N])
    states: list[tuple[int, NDArray[np.float64]]] = []
    steps = 0
    for run in range(2):
        x0 = _interior_start(tube.sets[0], rng)
        rec = simulate(ctrl, pb, disturbance_from_name("uniform"),
                       np.random.default_rng([_INNER_SEED, run]), x0=x0, stop="horizon")
        steps += int(rec.inputs.shape[0])
        states += [(int(k), rec.states[k]) for k in rec.sampling_instants if k < N]
    row["mean_inter_sampling"] = steps / max(1, len(states))
    if len(states) > _MAX_SCALING_STATES:
        pick = np.linspace(0, len(states) - 1, _MAX_SCALING_STATES).round().astype(int)
        states = [states[i] for i in pick]
    row["online"] = _time_decisions(ctrl, states, 3).solve
    if rays:
        c, _ = tube.sets[0].chebyshev_ball()
        D = _directions(nx, rays)
        t0 = time.perf_counter()
        outer = outer_ray_lengths(lifted_outer(pb, 0), c, D)
        cov = _ray_lengths(tube.sets[0], c, D) / outer
        row["sandwich"] = Sandwich(rays=rays, coverage_median=float(np.nanmedian(cov)),
                                   coverage_min=float(np.nanmin(cov)),
                                   coverage_p10=float(np.nanpercentile(cov, 10)),
                                   failed_lps=int(np.isnan(cov).sum()),
                                   seconds=time.perf_counter() - t0)
    return InnerScalingRow(**row)


def bench_inner_scaling(*, quick: bool, n20: bool = False) -> InnerScalingSection:
    """The inner-tube scaling table of issue #11 (systems where the exact tube does not finish).

    Per configuration, in a child process with a budget: inner tube seconds (target: n_x = 6,
    n_u = 2, N = 50 within 60 s; n_x = 10, n_u = 3, N = 50 within 5 min), controller set-up,
    rows per set, time per step, precomputed bytes (shared tables counted once), online
    ``exact`` decision time (median over the sampling states of 2 closed-loop runs, target
    1 ms at n_x = 10), and the sandwich Y_0 ⊆ X*_0 ⊆ O_0 with O_0 the lifted outer bound of
    :func:`lifted_outer`: the radial coverage ray(Y_0) / ray(O_0) is a lower bound on the
    coverage of X*_0 by Y_0.

    Parameters
    ----------
    quick : bool
        Only the quick configuration (random n_x = 6), 50 rays.
    n20 : bool
        Also the n_x = 20, N = 20 configuration (about 10 minutes).

    Returns
    -------
    InnerScalingSection
        One row per configuration (skipped ones say why).
    """
    t_start = time.perf_counter()
    rows: list[InnerScalingRow] = []
    for kind, nx, nu, N, budget, mode in _INNER_SCALING:
        if (mode == "full" and quick) or (mode == "n20" and not n20):
            status = "skipped (" + ("full mode only" if mode == "full" else
                                    "opt-in: run_suite(n20=True) or "
                                    "SELFTRIG_BENCH_N20=1") + ")"
            rows.append(InnerScalingRow(kind=kind, nx=nx, nu=nu, N=N, status=status,
                                        budget_s=budget))
            continue
        rays = 0 if mode == "n20" else (50 if quick else _RAYS)
        got, wall = _in_child(_inner_scaling_child, (kind, nx, nu, N, rays), budget)
        if isinstance(got, InnerScalingRow):
            row = dataclasses.replace(got, budget_s=budget, wall_s=wall)
        else:  # timeout, crash, error
            row = InnerScalingRow(kind=kind, nx=nx, nu=nu, N=N, status=str(got),
                                  budget_s=budget, wall_s=wall)
        log.info("inner scaling %s nx=%d nu=%d N=%d: %s (%.1f s)", kind, nx, nu, N,
                 row.status, wall)
        rows.append(row)
    return InnerScalingSection(rows=rows, seconds=time.perf_counter() - t_start)


def bench_long_horizon(*, quick: bool) -> LongHorizon:
    """Example 1 (time-invariant) at N = 100,000: tube seconds, distinct sets, max_hold set-up.

    A time-invariant tube converges (X*_k = X*_{k+1} from some k on) and the tube keeps
    one object per distinct set; the controller with ``max_hold = 20`` keeps one table
    per distinct window. Quick mode: N = 10,000.

    Parameters
    ----------
    quick : bool
        N = 10,000 instead of 100,000.

    Returns
    -------
    LongHorizon
        Tube and controller seconds, distinct sets and tables, time per decision.
    """
    from selftrig.control import SelfTriggeredController
    from selftrig.reachability import compute_tube
    from selftrig.scenarios import build_problem, load

    N = 10_000 if quick else 100_000
    pb = _with_horizon(build_problem(load("example1")).problem, N, name=f"example1-N{N}")
    t0 = time.perf_counter()
    tube = compute_tube(pb)
    t_tube = time.perf_counter() - t0
    t0 = time.perf_counter()
    ctrl = SelfTriggeredController(tube, solver="exact", max_hold=20)
    t_ctrl = time.perf_counter() - t0
    t0 = time.perf_counter()
    for k in (0, N // 2, N - 25):
        ctrl.decide(k, np.asarray(pb.x0, dtype=float))
    t_dec = (time.perf_counter() - t0) / 3
    return LongHorizon(N=N, tube_s=t_tube, distinct_sets=len({id(P) for P in tube.sets}),
                       sets=len(tube.sets), controller_s=t_ctrl, max_hold=20,
                       decide_s=t_dec, **dataclasses.asdict(_tables_bytes(ctrl)))

