"""Online ``exact`` decision with the fused hold kernel vs the previous one (issue #11).

Run: ``python benchmarks/bench_online_kernel.py [--cases 10x3 6x2 example3] [--repeats 5]
[--random 170] [--rule least-cost] [--rebuild] [--cache DIR]``.

Cases: ``10x3`` = ``random_problem(10, 3, 50, 20240611)`` with ``compute_tube(method="inner")``
(the inner-scaling row of the suite, 40-row sets; the 1 ms target of issue #11), ``6x2`` =
the same with n_x = 6, n_u = 2, ``example3`` = Example 3's exact tube (n_u = 2, N = 140);
optional ``invbox10x3`` = the suite's invariant-box 10 x 3 x 50 system, inner tube (long
holds).

States: the sampling states of 2 closed-loop runs of Algorithm 1 (uniform disturbances,
starts 90 % of the way from the Chebyshev centre of Y_0 to its boundary, as the suite's
inner-scaling section) plus ``--random`` seeded hit-and-run points of Y_k at random k.

Per state, ``--repeats`` decisions of the *old* controller (backend ``SmallHold(fast=False)``:
the kernel bit-identical to ``hold_search_reference``) and of the *new* one (the default
``SmallHold``: ``hold_search_fast`` first) are interleaved in one process; the figure is
``Decision.solve_time`` (the controller's own timer around the online work), per-state
median over the repeats, then median / p95 over the states. The kernels alone are timed
the same way on the same right-hand sides.

Agreement: same hold (and same ``info``), max |u_new - u_old| of the decision inputs, max
|u_fast - u_kernel| of the kernels' points, and the feasibility of every new input checked
independently of the controller's own test: the rows ``hold_conditions(k, x, M)`` (tightened
by the tube margin) must have slack >= -(margin/2)(1 + |b_raw|) (the acceptance allowance).

Tubes take minutes (10x3: ~1-4 min); they are pickled under ``--cache`` (default
``$TMPDIR/selftrig_bench_online_kernel``), keyed by the problem and a hash of the
reachability and sets sources, so a changed tube code rebuilds them (``--rebuild`` forces it).
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import os
import pickle
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_suite._util import (
    _INNER_SEED,
    _SEED,
    _interior_start,
    invariant_box_problem,
    random_problem,
)

from selftrig.control import SelfTriggeredController
from selftrig.control._smalllp import (
    HoldInput,
    hold_search,
    hold_search_fast,
)
from selftrig.control.backends import SmallHold
from selftrig.errors import InfeasibleProblemError

State = tuple[int, NDArray[np.float64]]


def _source_hash() -> str:
    """Hash of the sources that shape a tube (a changed tube code invalidates the cache)."""
    import selftrig

    root = Path(selftrig.__file__).resolve().parent
    h = hashlib.sha256()
    for sub in ("reachability", "sets", "systems"):
        for f in sorted((root / sub).rglob("*.py")):
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _build(case: str) -> tuple[Any, Any]:
    """(tube, problem) of a case, computed now."""
    from selftrig.reachability import compute_tube

    if case == "example3":
        from selftrig import scenarios

        built = scenarios.build_problem(scenarios.load("example3"))
        tube = built.target_tube()
        return tube, tube.problem
    if case.startswith("invbox"):
        nx, nu = (int(c) for c in case.removeprefix("invbox").split("x"))
        pb = invariant_box_problem(nx, nu, 50, _INNER_SEED)
    else:
        nx, nu = (int(c) for c in case.split("x"))
        pb = random_problem(nx, nu, 50, _SEED)
    return compute_tube(pb, method="inner"), pb


def load_tube(case: str, cache: Path, rebuild: bool) -> tuple[Any, Any, float, bool]:
    """(tube, problem, build seconds, from_cache): the cached pickle or a fresh build."""
    cache.mkdir(parents=True, exist_ok=True)
    path = cache / f"tube_{case}_{_source_hash()}.pkl"
    if path.exists() and not rebuild:
        t0 = time.perf_counter()
        with path.open("rb") as f:
            tube, pb = pickle.load(f)
        return tube, pb, time.perf_counter() - t0, True
    t0 = time.perf_counter()
    tube, pb = _build(case)
    sec = time.perf_counter() - t0
    tmp = path.with_suffix(".tmp")
    with tmp.open("wb") as f:
        pickle.dump((tube, pb), f)
    tmp.replace(path)
    return tube, pb, sec, False


def hit_and_run(A: NDArray[np.float64], b: NDArray[np.float64], x: NDArray[np.float64],
                rng: np.random.Generator, n: int, burn: int = 30) -> list[NDArray[np.float64]]:
    """``n`` hit-and-run points of ``{x : A x <= b}`` from the interior point ``x``."""
    out = []
    for i in range(burn + n):
        d = rng.normal(size=x.size)
        d /= np.linalg.norm(d)
        ad, s = A @ d, b - A @ x
        with np.errstate(divide="ignore", invalid="ignore"):
            hi = np.min(np.where(ad > 1e-14, s / ad, np.inf))
            lo = np.max(np.where(ad < -1e-14, s / ad, -np.inf))
        x = x + rng.uniform(lo, hi) * d
        if i >= burn:
            out.append(x.copy())
    return out


def collect_states(tube: Any, pb: Any, ctrl: SelfTriggeredController, n_random: int,
                   seed: int) -> tuple[list[State], int]:
    """(states, number of closed-loop ones): 2 closed-loop runs + random points of Y_k."""
    from selftrig.simulation import simulate
    from selftrig.simulation.disturbances import disturbance_from_name

    rng = np.random.default_rng([seed, pb.nx, pb.nu, pb.N])
    states: list[State] = []
    for run in range(2):
        x0 = _interior_start(tube.sets[0], rng)
        try:
            rec = simulate(ctrl, pb, disturbance_from_name("uniform"),
                           np.random.default_rng([seed, run]), x0=x0, stop="horizon")
        except InfeasibleProblemError:  # a start the controller refuses: random points only
            continue
        states += [(int(k), np.array(rec.states[k], dtype=float))
                   for k in rec.sampling_instants if k < pb.N]
    n_closed = len(states)
    ks = rng.integers(0, pb.N, max(1, n_random // 5))
    for k in ks:
        P = tube.sets[int(k)]
        c, _ = P.chebyshev_ball()
        states += [(int(k), x) for x in hit_and_run(P.A, P.b, c, rng, 5)]
    return states[: n_closed + n_random], n_closed


def _time(fn: Any) -> tuple[float, Any]:
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def _time_kernels(inp: HoldInput, repeats: int, i: int, ko: list[float],
                  kn: list[float]) -> tuple[Any, Any]:
    """Interleaved timings of ``hold_search`` (old) and ``hold_search_fast`` (new)."""
    ro = rn = None
    for r in range(repeats):
        for which in ((0, 1) if (r + i) % 2 == 0 else (1, 0)):
            if which == 0:
                t, ro = _time(lambda: hold_search(inp.A, inp.b, inp.ends, inp.step_of_row,
                                                  inp.u_ref, u_bound=inp.u_bound,
                                                  row_scale=inp.row_scale))
                ko.append(t)
            else:
                t, rn = _time(lambda: hold_search_fast(inp))
                kn.append(t)
    return ro, rn


def _med(fn: Any, repeats: int) -> tuple[float, Any]:
    """Median seconds of ``repeats`` calls of ``fn`` and its last result."""
    ts, out = [], None
    for _ in range(repeats):
        t, out = _time(fn)
        ts.append(t)
    return float(np.median(ts)), out


def _parts(ctrl: SelfTriggeredController, k: int, x: NDArray[np.float64], d: Any,
           repeats: int) -> tuple[float, float, float, float]:
    """Seconds of ``b(x)``, the kernel, the input rule and slack + certificate at (k, x)."""
    from selftrig.control.certify import certify, exact_slack
    from selftrig.control.input_rules import choose_input_small

    plan = ctrl.plans[k]
    tab, sr = plan.table, plan.small
    assert sr is not None
    t_rhs, b = _med(lambda: tab.rhs(x), repeats)
    K = getattr(ctrl.backend, "K", None)
    ref = sr.u_center if K is None else K @ x
    inp = HoldInput(tab.A_u, b, tab.ends, sr.step0, ref, sr.u_bound, sr.row_scale,
                    A_T=plan.small_AT)
    t_ker, res = _med(lambda: hold_search_fast(inp), repeats)
    M = d.hold
    t_in, (u, _) = _med(lambda: choose_input_small(ctrl.input_rule, tab, sr, b, M, x=x,
                                                   cost=plan.cost, K=ctrl.K,
                                                   u_kernel=res.u), repeats)
    uu = d.u if u is None else u
    t_cert, _ = _med(lambda: certify(plan.certificates, k, M, exact_slack(tab, b, M, uu)),
                     repeats)
    return t_rhs, t_ker, t_in, t_cert


def breakdown(ctrl: SelfTriggeredController, states: list[State], repeats: int,
              ) -> dict[str, float]:
    """Median microseconds of the parts of the new decision (each part timed alone).

    ``b(x)`` (``tab.rhs``), the hold kernel (``hold_search_fast``), the input rule
    (``choose_input_small``: DAQP), the exact slack and the certificate; ``glue`` is the
    median decision minus the sum of the parts' medians (validation, membership, the
    acceptance test, ``info``, the Decision record -- ``self_triggered._decide_general``).
    """
    names = ("decide", "rhs", "kernel", "input", "slack+certify")
    rows = []
    for k, x in states:
        try:
            ts = [ctrl.decide(k, x) for _ in range(repeats)]
        except InfeasibleProblemError:
            continue
        rows.append((float(np.median([d.solve_time for d in ts])),
                     *_parts(ctrl, k, x, ts[-1], repeats)))
    if not rows:
        return {}
    med = 1e6 * np.median(np.asarray(rows), axis=0)
    out = {p: float(v) for p, v in zip(names, med, strict=True)}
    out["glue"] = out["decide"] - float(med[1:].sum())
    return out


def independent_check(ctrl: SelfTriggeredController, k: int, x: NDArray[np.float64],
                      d: Any) -> float:
    """Smallest slack + allowance of the decision's input on its hold's tightened rows."""
    A, b = ctrl.hold_conditions(k, x, d.hold)
    tab = ctrl.tables.tables[k]
    e = A.shape[0]
    allow = tab.allowance(e)
    return float(np.min(b - A @ d.u + allow))


def run_case(case: str, args: argparse.Namespace) -> dict[str, Any]:
    """Time and compare the two kernels on one case; print a block, return the figures."""
    tube, pb, t_build, cached = load_tube(case, Path(args.cache), args.rebuild)
    rule = args.rule
    new = SelfTriggeredController(tube, solver="exact", input_rule=rule)
    old = SelfTriggeredController(tube, solver="exact", input_rule=rule)
    assert isinstance(old.backend, SmallHold) and isinstance(new.backend, SmallHold)
    old.backend = SmallHold(old.backend.K, fast=False)
    states, n_closed = collect_states(tube, pb, new, args.random, args.seed)
    rows = [P.n_constraints for P in tube.sets]
    print(f"\n== {case}: n_x={pb.nx} n_u={pb.nu} N={pb.N}, tube {tube.method} "
          f"({'cache' if cached else 'built'} {t_build:.1f} s), rows per set "
          f"median {int(np.median(rows))} max {max(rows)}; {len(states)} states "
          f"({n_closed} closed-loop, {len(states) - n_closed} random in Y_k); rule {rule!r}; "
          f"{args.repeats} repeats interleaved; load {os.getloadavg()[0]:.2f}")
    for c in (old, new):  # warm-up (DAQP import, caches)
        for k, x in states[:5]:
            with contextlib.suppress(InfeasibleProblemError):
                c.decide(k, x)
    t_old, t_new, k_old, k_new = [], [], [], []
    same_hold = same_info = refused = 0
    du_dec = du_ker = 0.0
    worst = np.inf
    for i, (k, x) in enumerate(states):
        so, sn, ko, kn = [], [], [], []
        try:
            for r in range(args.repeats):
                pair = (old, new) if (i + r) % 2 == 0 else (new, old)
                got = {}
                for c in pair:
                    got[id(c)] = c.decide(k, x)
                do, dn = got[id(old)], got[id(new)]
                so.append(do.solve_time)
                sn.append(dn.solve_time)
        except InfeasibleProblemError:
            refused += 1
            continue
        plan = new.plans[k]
        tab, sr = plan.table, plan.small
        assert sr is not None
        b = tab.rhs(x)
        ref = sr.u_center if new.backend.K is None else new.backend.K @ x
        inp = HoldInput(tab.A_u, b, tab.ends, sr.step0, ref, sr.u_bound, sr.row_scale,
                        A_T=plan.small_AT)
        ro, rn = _time_kernels(inp, args.repeats, i, ko, kn)
        t_old.append(np.median(so))
        t_new.append(np.median(sn))
        k_old.append(np.median(ko))
        k_new.append(np.median(kn))
        same_hold += do.hold == dn.hold
        same_info += do.info.keys() == dn.info.keys()
        du_dec = max(du_dec, float(np.abs(do.u - dn.u).max()))
        if ro.u is not None and rn.u is not None and ro.M == rn.M:
            du_ker = max(du_ker, float(np.abs(ro.u - rn.u).max()))
        worst = min(worst, independent_check(new, k, x, dn))
    n = len(t_old)

    def us(a: list[float]) -> tuple[float, float]:
        v = 1e6 * np.asarray(a)
        return float(np.median(v)), float(np.percentile(v, 95))

    out = {"case": case, "states": n, "refused": refused, "decide_old": us(t_old),
           "decide_new": us(t_new), "kernel_old": us(k_old), "kernel_new": us(k_new),
           "ratio_median": float(np.median(np.asarray(t_old) / np.asarray(t_new))),
           "same_hold": same_hold, "same_info": same_info, "max_du_decision": du_dec,
           "max_du_kernel": du_ker, "min_slack_plus_allowance": worst,
           "load_end": os.getloadavg()[0]}
    print(f"{'':<22}{'old median':>12}{'old p95':>10}{'new median':>12}{'new p95':>10}  [us]")
    for label, a, c in (("decide (solve_time)", out["decide_old"], out["decide_new"]),
                        ("hold kernel alone", out["kernel_old"], out["kernel_new"])):
        print(f"{label:<22}{a[0]:>12.1f}{a[1]:>10.1f}{c[0]:>12.1f}{c[1]:>10.1f}")
    print(f"per-state ratio old/new (median) {out['ratio_median']:.2f}; same hold "
          f"{same_hold}/{n}, same info keys {same_info}/{n}, refused states {refused}; "
          f"max |du| decision {du_dec:.2e}, kernel point {du_ker:.2e}; independent check: "
          f"min slack + allowance {worst:.3g} ({'feasible' if worst >= 0 else 'VIOLATED'}); "
          f"load {out['load_end']:.2f}")
    bd = breakdown(new, states, args.repeats)
    out["breakdown_new_us"] = bd
    print("new decision, median parts [us]: " + ", ".join(f"{p} {v:.1f}" for p, v in bd.items()))
    return out


def main() -> None:
    """Parse the options and run the cases."""
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=["10x3", "6x2", "example3"],
                    choices=["10x3", "6x2", "example3", "invbox10x3"])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--random", type=int, default=170, help="random points of Y_k")
    ap.add_argument("--rule", default="least-cost")
    ap.add_argument("--seed", type=int, default=20261225)
    ap.add_argument("--rebuild", action="store_true", help="recompute the cached tubes")
    ap.add_argument("--cache", default=str(Path(tempfile.gettempdir())
                                           / "selftrig_bench_online_kernel"))
    args = ap.parse_args()
    print(f"load average {os.getloadavg()}")
    for case in args.cases:
        run_case(case, args)


if __name__ == "__main__":
    main()
