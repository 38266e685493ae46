"""Online solve time per sampling instant of each P^1 solver, Example 1 (figures, not assertions).

Run: ``python benchmarks/bench_online.py [--runs R] [--repeats K] [--rule RULE] [--terminal T]``.
Multi-input case: ``python benchmarks/bench_online.py --multi-input [--repeats K] [--rule RULE]``
(Example 3, n_u = 2, and a random n_x = 4, n_u = 2, N = 50 system: small dense kernel vs the
HiGHS binary search vs exact-milp on the same states; see :func:`multi_input`).

Example 1 (erratum 1: B = [0.5; 1]): |x1| <= 20, |x2| <= 8, |u| <= 4.5, W = box ±0.25,
terminal set Ω = ε-minimal RPI set of A + BK (LQR, Q = I, R = 0.1) or a box, horizon the
minimal one from x0 = [10, 6] (Remark 3.2). The states are those visited at the sampling
instants of ``R`` closed-loop runs of Algorithm 1 (exact solver, uniform disturbances). Every
solver is timed on the *same* states, ``K`` times each; the figure per decision is
``Decision.solve_time`` (perf_counter around the online work only: membership check, b(x),
solver, input rule, exact verification, certificate). Reported: median, p95, max in
microseconds, and the ratios of the medians, all from the same run.
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

from selftrig.control import SelfTriggeredController
from selftrig.sets import Polytope
from selftrig.systems import Problem

A = np.array([[1.0, 1.0], [0.0, 1.0]])
B = np.array([[0.5], [1.0]])
X = Polytope.box([-20.0, -8.0], [20.0, 8.0])
U = Polytope.box([-4.5], [4.5])
W = Polytope.box([-0.25, -0.25], [0.25, 0.25])
X0 = np.array([10.0, 6.0])


def terminal_set(kind: str) -> tuple[Polytope, str]:
    """Ω (minimal RPI of the LQR loop) or a fallback box."""
    if kind == "rpi":
        from selftrig.invariant import minimal_rpi
        from selftrig.systems.lqr import lqr

        K = lqr(A, B, np.eye(2), 0.1).K
        return minimal_rpi(A + B @ K, W, 1e-3).set.minimal(), "minimal RPI of A+BK (eps=1e-3)"
    return Polytope.box([-2.0, -2.0], [2.0, 2.0]), "box |x_i| <= 2"


def build_tube(term: Polytope, horizon: int | None = None):  # type: ignore[no-untyped-def]
    """The tube of the minimal horizon from X0 (or of ``horizon``; N = 10 as a fallback)."""
    from selftrig.reachability import compute_tube, minimal_horizon_tube

    if horizon is not None:
        pb = Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=term, horizon=horizon, x0=X0)
        return compute_tube(pb)
    try:
        return minimal_horizon_tube(A, B, U=U, W=W, X=X, terminal=term, x0=X0, max_horizon=60)
    except Exception:  # pragma: no cover - a benchmark, report and continue with N = 10
        pb = Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=term, horizon=10, x0=X0)
        return compute_tube(pb)


def visited_states(tube, runs: int, seed: int) -> list[tuple[int, np.ndarray]]:  # type: ignore[no-untyped-def]
    """(k_i, x_{k_i}) at the sampling instants of closed-loop runs of Algorithm 1."""
    ctrl = SelfTriggeredController(tube, solver="exact")
    pb = tube.problem
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(runs):
        k, x = 0, X0.copy()
        while k < pb.N:
            d = ctrl.decide(k, x)
            out.append((k, x.copy()))
            for u in d.inputs:
                x = pb.A[k] @ x + pb.B[k] @ u + rng.uniform(-0.25, 0.25, 2)
                k += 1
    return out


def time_solver(ctrl: SelfTriggeredController, states, repeats: int):  # type: ignore[no-untyped-def]
    """Per-decision solve times (s) and the holds, over ``repeats`` passes of ``states``."""
    for k, x in states[:5]:  # warm-up: thread-local HiGHS, caches
        ctrl.decide(k, x)
    times, holds = [], []
    for _ in range(repeats):
        for k, x in states:
            d = ctrl.decide(k, x)
            times.append(d.solve_time)
            holds.append(d.hold)
    return np.asarray(times), holds[: len(states)]


def _multi_input_cases(seed: int):  # type: ignore[no-untyped-def]
    """(name, tube, problem, states): Example 3 closed loop; random 4x2 closed loop + samples."""
    from selftrig.experiments.benchmarks import _interior_start, random_problem

    from selftrig.planning import load_example
    from selftrig.reachability import compute_tube
    from selftrig.scenarios import load
    from selftrig.simulation import simulate
    from selftrig.simulation.disturbances import disturbance_from_name

    pp = load_example(load("example3"))
    case = next(c for c in pp.cases if c.method == "algorithm1")
    comp = pp.compile(case.W)
    pb = random_problem(4, 2, 50, 20240611)
    rand_tube = compute_tube(pb)
    rng = np.random.default_rng(seed)
    for name, tube, prob, x0 in (("example3", comp.tube, comp.problem, None),
                                 ("random nx=4 nu=2 N=50", rand_tube, pb,
                                  _interior_start(rand_tube.sets[0], rng))):
        ctrl = SelfTriggeredController(tube, solver="exact")
        states: list[tuple[int, np.ndarray]] = []
        for run in range(2):
            rec = simulate(ctrl, prob, disturbance_from_name("uniform"),
                           np.random.default_rng([seed, run]), x0=x0)
            states += [(int(k), rec.states[k].copy()) for k in rec.sampling_instants
                       if k < prob.N]
        for k in rng.integers(0, prob.N, 40):  # plus random points of X*_k
            V = tube.sets[int(k)].vertices()
            states.append((int(k), rng.dirichlet(np.ones(V.shape[0])) @ V))
        yield name, tube, states


def multi_input(repeats: int, rule: str, seed: int) -> None:
    """Time the multi-input solvers on the same states; print median/p95 and hold mismatches."""
    from selftrig.errors import InfeasibleProblemError

    for name, tube, states in _multi_input_cases(seed):
        configs = [("exact (small kernel)", "exact", {}),
                   ("exact (HiGHS LP)", "exact", {"small_kernel": False}),
                   ("exact-milp", "exact-milp", {})]
        print(f"\n{name}: {len(states)} states, {repeats} passes, input rule {rule!r}")
        print(f"{'solver':<22}{'median us':>11}{'p95 us':>10}{'max us':>10}{'mean hold':>11}"
              f"{'fallbacks':>11}")
        holds: dict[str, list[int]] = {}
        for label, solver, kw in configs:
            ctrl = SelfTriggeredController(tube, solver=solver, input_rule=rule, **kw)
            per_state, hs, fb = [], [], 0
            for k, x in states:
                ts = []
                try:
                    for _ in range(repeats):
                        d = ctrl.decide(k, x)
                        ts.append(d.solve_time)
                except InfeasibleProblemError:
                    hs.append(-1)
                    continue
                fb += "small_kernel" in d.info
                per_state.append(np.median(ts))
                hs.append(d.hold)
            us = np.asarray(per_state) * 1e6
            holds[label] = hs
            valid = [h for h in hs if h >= 0]
            print(f"{label:<22}{np.median(us):>11.1f}{np.percentile(us, 95):>10.1f}"
                  f"{us.max():>10.1f}{np.mean(valid):>11.2f}{fb:>11d}")
        ref = holds["exact (small kernel)"]
        for label in ("exact (HiGHS LP)", "exact-milp"):
            diff = sum(a != b for a, b in zip(ref, holds[label], strict=True))
            print(f"hold of {label} differs from the small kernel on {diff} of {len(ref)} states")


def main() -> None:
    """Run the benchmark and print a table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--rule", default="least-cost")
    ap.add_argument("--terminal", choices=["rpi", "box"], default="rpi")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--horizon", type=int, default=None,
                    help="fixed horizon N instead of the minimal one (longer holds, larger MILPs)")
    ap.add_argument("--multi-input", action="store_true",
                    help="time the n_u = 2 cases (Example 3, random 4x2) instead of Example 1")
    args = ap.parse_args()
    if args.multi_input:
        multi_input(args.repeats, args.rule, args.seed)
        return

    term, label = terminal_set(args.terminal)
    t0 = time.perf_counter()
    tube = build_tube(term, args.horizon)
    t_tube = time.perf_counter() - t0
    states = visited_states(tube, args.runs, args.seed)
    print(f"python {platform.python_version()} on {platform.machine()}; terminal: {label}")
    print(f"horizon N = {tube.problem.N}, facets per X*_k = "
          f"{[s.n_constraints for s in tube.sets]}, tube {t_tube:.2f} s")
    print(f"{len(states)} sampling instants from {args.runs} closed-loop runs; "
          f"{args.repeats} passes; input rule {args.rule!r}")
    configs = [("exact", {}), ("exact (LP path)", {"scalar_closed_form": False}),
               ("exact-milp", {}), ("paper-milp", {})]
    results = {}
    for name, kw in configs:
        solver = name.split()[0]
        t0 = time.perf_counter()
        ctrl = SelfTriggeredController(tube, solver=solver, input_rule=args.rule, **kw)
        t_off = time.perf_counter() - t0
        times, holds = time_solver(ctrl, states, args.repeats)
        results[name] = (times, holds, t_off)
    ref = np.median(results["exact"][0])
    print(f"\n{'solver':<18}{'offline s':>10}{'median us':>11}{'p95 us':>9}{'max us':>9}"
          f"{'x exact':>9}{'mean hold':>10}")
    for name, (times, holds, t_off) in results.items():
        us = times * 1e6
        print(f"{name:<18}{t_off:>10.2f}{np.median(us):>11.1f}{np.percentile(us, 95):>9.1f}"
              f"{us.max():>9.1f}{np.median(times) / ref:>9.1f}{np.mean(holds):>10.2f}")
    h_exact = results["exact"][1]
    for name in ("exact (LP path)", "exact-milp", "paper-milp"):
        h = results[name][1]
        if name == "paper-milp":
            worse = sum(a > b for a, b in zip(h, h_exact, strict=True))
            print(f"paper-milp hold > exact on {worse} states; < exact on "
                  f"{sum(a < b for a, b in zip(h, h_exact, strict=True))}")
        else:
            diff = sum(a != b for a, b in zip(h, h_exact, strict=True))
            print(f"{name}: hold differs from exact on {diff} of {len(h)} states")


if __name__ == "__main__":
    main()
