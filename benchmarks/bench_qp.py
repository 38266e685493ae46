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

import daqp  # noqa: E402
from baselines_example1 import A, B, Q, R, U, W, W_VERTICES, X, X0, lqr_gain, mrpi_outer  # noqa: E402

from selftrig.baselines import RobustSelfTriggeredMPC  # noqa: E402
from selftrig.baselines.qp import ParametricQP  # noqa: E402
from selftrig.optim import Status, solve_qp  # noqa: E402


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
        H, G = cand.qp.H, cand.qp.G
        data = [(cand.F @ x, cand.c - cand.S @ x - ctrl.backoff) for x in xs]
        dq = ParametricQP(H, G, backend="daqp")
        hq = ParametricQP(H, G, backend="highspy")
        res: dict[str, list] = {}
        times: dict[str, float] = {}

        def run(name, fn, repeat=args.repeat):  # type: ignore[no-untyped-def]
            fn(*data[0])  # warm-up / set-up outside the timing
            best = np.inf
            for _ in range(repeat):
                t = time.perf_counter()
                out = [fn(f, h) for f, h in data]
                best = min(best, (time.perf_counter() - t) / len(data))
            times[name] = best
            res[name] = out

        run("daqp-adapter", lambda f, h: dq.solve(f, h))
        ninf = np.full(G.shape[0], -1e30)

        def raw(f, h):  # type: ignore[no-untyped-def]
            x, fval, flag, _ = daqp.solve(H, f, G, h, ninf)
            return (Status.OPTIMAL if flag == 1 else Status.INFEASIBLE, fval)

        model = daqp.Model()
        model.setup(H, data[0][0], G, data[0][1], ninf)

        def with_model(f, h):  # type: ignore[no-untyped-def]
            model.update(f=f, bupper=h, blower=ninf)
            x, fval, flag, _ = model.solve()
            return (Status.OPTIMAL if flag == 1 else Status.INFEASIBLE, fval)

        run("daqp-raw", raw)
        run("daqp-Model", with_model)
        run("highs-hot", lambda f, h: hq.solve(f, h), max(1, args.repeat // 3))
        run("highs-optim", lambda f, h: solve_qp(H, f, G, h), max(1, args.repeat // 3))
        ref = res["highs-optim"]
        dv, mismatch = 0.0, 0
        for name in names[:-1]:
            for a, b in zip(res[name], ref, strict=True):
                sa = a[0] if isinstance(a, tuple) else a.status
                fa = a[1] if isinstance(a, tuple) else a.fun
                if (sa is Status.OPTIMAL) != (b.status is Status.OPTIMAL):
                    mismatch += 1
                elif sa is Status.OPTIMAL:
                    dv = max(dv, abs(fa - b.fun) / max(1.0, abs(b.fun)))
        feas = sum(r.status is Status.OPTIMAL for r in ref)
        print(f"{M:>2} {dq.n:>3} {dq.m:>4} {feas:>5} | " + " ".join(
            f"{1e6 * times[b]:>10.1f} us" for b in names)
            + f" | {dv:.1e} {mismatch}")
    best = np.inf
    for _ in range(args.repeat):
        t = time.perf_counter()
        for x in xs:
            try:
                ctrl.decide(0, x)
            except Exception:  # noqa: BLE001, S112 - infeasible states are part of the sample
                continue
        best = min(best, (time.perf_counter() - t) / len(xs))
    print(f"decide() incl. rule A and checks: {1e6 * best:.1f} us per call ({ctrl.qp_solver})")


if __name__ == "__main__":
    main()
