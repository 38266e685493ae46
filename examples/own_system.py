"""Define a 2-D system in Python, compute its target tube and run Algorithm 1 in closed loop.

The same problem as ``examples/own_problem.toml`` (see ``examples/from_toml.py``). Run::

    python examples/own_system.py            # figure written to a temporary directory
    python examples/own_system.py out_dir    # ... or into out_dir
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # headless: the figure is written to a file, never shown

import matplotlib.pyplot as plt
import numpy as np

from selftrig import Polytope, Problem, SelfTriggeredController, compute_tube, simulate
from selftrig.simulation import Uniform


def build() -> Problem:
    """Double integrator with sampling time 0.5: x_{k+1} = A x_k + B u_k + w_k."""
    A = np.array([[1.0, 0.5], [0.0, 1.0]])
    B = np.array([[0.125], [0.5]])
    X = Polytope.box([-5.0, -2.0], [5.0, 2.0])    # state constraints X_k
    U = Polytope.box([-1.0], [1.0])               # input constraints U_k
    W = Polytope.box([-0.02, -0.02], [0.02, 0.02])  # disturbance set W_k
    target = Polytope.box([-0.5, -0.5], [0.5, 0.5])  # X_N
    return Problem.time_invariant(A, B, U=U, W=W, X=X, terminal=target, horizon=8,
                                  x0=[2.0, 0.0], name="own-system")


def fill(ax: plt.Axes, P: Polytope, **kwargs: Any) -> None:
    """Draw a bounded 2-D polytope from its vertices (ordered by angle)."""
    V = P.vertices()
    c = V.mean(axis=0)
    V = V[np.argsort(np.arctan2(V[:, 1] - c[1], V[:, 0] - c[0]))]
    ax.fill(V[:, 0], V[:, 1], **kwargs)


def main(out_dir: Path) -> Path:
    """Compute the tube, simulate 5 runs, plot; return the figure path."""
    problem = build()
    tube = compute_tube(problem)                   # X*_0 .. X*_N (Lemma 4.1)
    print("facets of X*_k:", [s.facets for s in tube.stats])
    assert tube.sets[0].contains(problem.x0), "x0 must lie in X*_0"

    ctrl = SelfTriggeredController(tube, solver="exact", input_rule="least-cost")
    d = ctrl.decide(0, problem.x0)
    print(f"k = 0: u = {d.u}, hold M_0 = {d.hold}, next sample at k = {d.next_sample}")

    # five closed-loop runs, each with its own seeded disturbance stream (uniform on W)
    records = [simulate(ctrl, problem, Uniform(), seed) for seed in range(5)]
    for seed, r in enumerate(records):
        assert not r.failed and not r.violations, (r.cause, r.violations)
        print(f"seed {seed}: sampled at {r.sampling_instants}, cost {r.cost:.2f}")

    fig, ax = plt.subplots(figsize=(5, 3.5))
    fill(ax, problem.X[0], facecolor="0.9", edgecolor="k", label="X")
    fill(ax, tube.sets[0], facecolor="tab:green", alpha=0.4, label="X*_0")
    fill(ax, problem.X[problem.N], facecolor="tab:red", alpha=0.6, label="target X_N")
    for r in records:
        ax.plot(r.states[:, 0], r.states[:, 1], "-", color="tab:blue", lw=0.8)
        s = r.states[r.sampling_instants]
        ax.plot(s[:, 0], s[:, 1], "o", color="tab:blue", ms=3)
    ax.legend(fontsize=7)
    ax.set_title("Algorithm 1: trajectories, dots = sampling instants", fontsize=9)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "own_system.png"
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    print(f"figure: {path}")
    return path


if __name__ == "__main__":
    if len(sys.argv) > 1:
        main(Path(sys.argv[1]))
    else:
        with tempfile.TemporaryDirectory() as tmp:
            main(Path(tmp))
