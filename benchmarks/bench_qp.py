"""Per-solve time of the QP backends on the RSTMPC QPs of Example 1, with a cross-check.

Example 1 of the seed paper (erratum B = [0.5; 1]): A = [[1, 1], [0, 1]], |x1| <= 20,
|x2| <= 8, |u| <= 4.5, |w_i| <= 0.25, Q = I, R = 0.1, M_max = 4, horizon N (default 10),
Omega = 1.5 x the outer epsilon-mRPI set of A + B K (s = 7; an RPI set, verified by the
controller's constructor). The QPs P_1..P_4 are evaluated at states drawn uniformly from X
(a mix of feasible and infeasible problems) and at the states of closed-loop runs.

Backends compared on identical data (H, f, G, h):

* ``daqp-adapter`` : selftrig.baselines.qp.ParametricQP(backend="daqp") (what RSTMPC uses:
  one-shot daqp.solve plus the adapter's validation and status translation)
* ``daqp-raw``     : daqp.solve called directly
* ``daqp-Model``   : daqp.Model set up once, then update(f, bupper) + solve per call
* ``highs-hot``    : ParametricQP(backend="highspy") (one Highs per QP, data changed)
* ``highs-optim``  : selftrig.optim.solve_qp (new model per call, the library's generic path)

Each timing is the best of ``--repeat`` passes over all states (mean per solve within a
pass), which filters out interference from other processes on a shared machine.

Run:  python benchmarks/bench_qp.py [--horizon 10] [--states 300] [--mode zoh|sequence]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "baselines"))

import daqp
from baselines_example1 import W_VERTICES, X0, A, B, Q, R, U, W, X, lqr_gain, mrpi_outer

from selftrig.baselines import RobustSelfTriggeredMPC
from selftrig.baselines.qp import ParametricQP
from selftrig.errors import InfeasibleProblemError
from selftrig.optim import Status, solve_qp


def _states(ctrl: RobustSelfTriggeredMPC, omega, n: int, rng: np.random.Generator):  # type: ignore[no-untyped-def]
    pts = [rng.uniform([-20, -8], [20, 8]) for _ in range(n)]
    for _ in range(5):
        x, k = X0.copy(), 0
        while not omega.contains(x) and k < 60:
            pts.append(x.copy())
            d = ctrl.decide(k, x)
            for u in d.inputs:
                x = A @ x + B @ u + W_VERTICES[rng.integers(4)]
            k = d.next_sample
    return np.array(pts)


def _timed(fn, data, repeat):  # type: ignore[no-untyped-def]
    """Best-of-``repeat`` mean seconds per call, and the (status, value) of each call."""
    fn(*data[0])  # warm-up / set-up outside the timing
    best, out = np.inf, []
    for _ in range(repeat):
        t = time.perf_counter()
        out = [fn(f, h) for f, h in data]
        best = min(best, (time.perf_counter() - t) / len(data))
    return best, out


def _bench_one(H, G, data, repeat):  # type: ignore[no-untyped-def]
    """Time every backend on the same list of (f, h) and return (times, results)."""
    dq = ParametricQP(H, G, backend="daqp")
    hq = ParametricQP(H, G, backend="highspy")
    ninf = np.full(G.shape[0], -1e30)
    model = daqp.Model()
    model.setup(H, data[0][0], G, data[0][1], ninf)

    def adapter(f, h):  # type: ignore[no-untyped-def]
        r = dq.solve(f, h)
        return r.status, r.fun

    def raw(f, h):  # type: ignore[no-untyped-def]
        _x, fval, flag, _ = daqp.solve(H, f, G, h, ninf)
        return (Status.OPTIMAL if flag == 1 else Status.INFEASIBLE), fval

    def with_model(f, h):  # type: ignore[no-untyped-def]
        model.update(f=f, bupper=h, blower=ninf)
        _x, fval, flag, _ = model.solve()
        return (Status.OPTIMAL if flag == 1 else Status.INFEASIBLE), fval

    def highs_hot(f, h):  # type: ignore[no-untyped-def]
        r = hq.solve(f, h)
        return r.status, r.fun

    def highs_optim(f, h):  # type: ignore[no-untyped-def]
        r = solve_qp(H, f, G, h)
        return r.status, r.fun

    slow = max(1, repeat // 3)
    runs = {"daqp-adapter": (adapter, repeat), "daqp-raw": (raw, repeat),
            "daqp-Model": (with_model, repeat), "highs-hot": (highs_hot, slow),
            "highs-optim": (highs_optim, slow)}
    times, res = {}, {}
    for name, (fn, rep) in runs.items():
        times[name], res[name] = _timed(fn, data, rep)
    return times, res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizon", type=int, default=10)
    ap.add_argument("--states", type=int, default=300)
    ap.add_argument("--mode", choices=["zoh", "sequence"], default="zoh")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    K, P = lqr_gain()
    omega = mrpi_outer(A + B @ K, s=7, scale=1.5)
    ctrl = RobustSelfTriggeredMPC(A, B, X=X, U=U, W=W, terminal=omega, Q=Q, R=R,
                                  horizon=args.horizon, K=K, P=P, input_mode=args.mode)
    xs = _states(ctrl, omega, args.states, rng)
    print(f"Example 1, N={args.horizon}, mode={args.mode}, {len(xs)} states x 4 QPs")
    names = ("daqp-adapter", "daqp-raw", "daqp-Model", "highs-hot", "highs-optim")
    print(f"{'M':>2} {'n':>3} {'m':>4} {'feas':>5} | " + " ".join(f"{b:>13}" for b in names)
          + " | max rel|dV| status-mismatch")
    for M, cand in ctrl._cands.items():
        data = [(cand.F @ x, cand.c - cand.S @ x - ctrl.backoff) for x in xs]
        times, res = _bench_one(cand.qp.H, cand.qp.G, data, args.repeat)
        ref = res["highs-optim"]
        dv, mismatch = 0.0, 0
        for name in names[:-1]:
            for (sa, fa), (sb, fb) in zip(res[name], ref, strict=True):
                if (sa is Status.OPTIMAL) != (sb is Status.OPTIMAL):
                    mismatch += 1
                elif sa is Status.OPTIMAL:
                    dv = max(dv, abs(fa - fb) / max(1.0, abs(fb)))
        feas = sum(sb is Status.OPTIMAL for sb, _ in ref)
        print(f"{M:>2} {cand.qp.n:>3} {cand.qp.m:>4} {feas:>5} | " + " ".join(
            f"{1e6 * times[b]:>10.1f} us" for b in names) + f" | {dv:.1e} {mismatch}")
    best = np.inf
    for _ in range(args.repeat):
        t = time.perf_counter()
        for x in xs:
            try:
                ctrl.decide(0, x)
            except InfeasibleProblemError:  # infeasible states are part of the sample
                continue
        best = min(best, (time.perf_counter() - t) / len(xs))
    print(f"decide() incl. rule A and checks: {1e6 * best:.1f} us per call ({ctrl.qp_solver})")


if __name__ == "__main__":
    main()
