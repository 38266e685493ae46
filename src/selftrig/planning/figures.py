"""Figures of Example 3: the workspace (Fig. 3 analogue), stage trajectories over the
sets X*_k and the inputs with their update instants (Figs. 4-5 analogues).

Every function draws on a given matplotlib axis and returns the artists it made
(matplotlib is imported lazily; callers choose the backend, e.g. Agg).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from selftrig.planning import _polygon as pg
from selftrig.planning.cases import CaseResult
from selftrig.planning.tasks import CompiledTasks, Reach
from selftrig.planning.workspace import Workspace
from selftrig.sets import Polytope

__all__ = ["plot_case", "plot_inputs", "plot_stage", "plot_workspace"]


def _patch(P: Polytope, ax: Any, **kw: Any) -> Any:
    from matplotlib.patches import Polygon

    V = pg.from_polytope(P)
    if V.shape[0] == 0:
        return None
    return ax.add_patch(Polygon(V, closed=True, **kw))


def plot_workspace(ws: Workspace, ax: Any, *, regions: dict[str, Polytope] | None = None,
                   x0: Sequence[float] | None = None, show_cells: bool = False) -> list[Any]:
    """Draw walls, obstacles (black), their margin (grey), targets and x0 (Fig. 3)."""
    out: list[Any] = []
    B = ws.bounds
    out.append(_patch(Polytope.box(B[:, 0], B[:, 1]), ax, facecolor="none", edgecolor="k",
                      linewidth=1.5))
    out.append(_patch(ws.safe_box, ax, facecolor="none", edgecolor="0.5", linestyle="--",
                      linewidth=0.8))
    for G in ws.grown_obstacles():
        out.append(_patch(G, ax, facecolor="0.8", edgecolor="0.5", linewidth=0.5))
    for name, box in zip(ws.names, ws.obstacles, strict=True):
        P = Polytope.box(box[:, 0], box[:, 1])
        out.append(_patch(P, ax, facecolor="k", edgecolor="k"))
        c = box.mean(axis=1)
        out.append(ax.text(c[0], c[1], name, color="w", ha="center", va="center", fontsize=8))
    if show_cells:
        for i, C in enumerate(ws.free_cells()):
            out.append(_patch(C, ax, facecolor="none", edgecolor=f"C{i % 10}", linewidth=0.6,
                              linestyle=":"))
    for i, (name, R) in enumerate((regions or {}).items()):
        out.append(_patch(R, ax, facecolor="tab:red" if i == 0 else "tab:green",
                          edgecolor="k", alpha=0.8))
        c, _ = R.chebyshev_ball()
        out.append(ax.annotate(name, c, xytext=(4, 4), textcoords="offset points", fontsize=8))
    if x0 is not None:
        out.append(ax.plot(x0[0], x0[1], "k*", markersize=9)[0])
    ax.set_xlim(B[0, 0] - 0.05, B[0, 1] + 0.05)
    ax.set_ylim(B[1, 0] - 0.05, B[1, 1] + 0.05)
    ax.set_aspect("equal")
    ax.set_xlabel("x1")
    ax.set_ylabel("x2")
    return [a for a in out if a is not None]


def _reach_windows(ct: CompiledTasks) -> list[tuple[int, int]]:
    """Per Reach stage, the instants of its travel (previous stage end .. arrival)."""
    out, prev = [], 0
    for s, w in zip(ct.stages, ct.windows, strict=True):
        if isinstance(s, Reach):
            out.append((prev, w[1]))
        prev = w[1]
    return out


def plot_stage(result: CaseResult, travel: int, ax: Any, *, every: int = 1) -> list[Any]:
    """Draw the X*_k of one travel (alternating yellow / light green) and its trajectory."""
    ws = result.compiled.tube
    k0, k1 = _reach_windows(result.compiled)[travel]
    out: list[Any] = []
    for k in range(k0, k1 + 1, max(1, int(every))):
        out.append(_patch(ws.sets[k], ax, facecolor="gold" if k % 2 else "palegreen",
                          edgecolor="0.4", linewidth=0.3, alpha=0.35))
    X = result.states[k0:k1 + 1]
    out.append(ax.plot(X[:, 0], X[:, 1], "b.-", linewidth=1.0, markersize=3)[0])
    s = [k for k in result.sampling_instants if k0 <= k <= k1]
    out.append(ax.plot(result.states[s, 0], result.states[s, 1], "ro", markersize=4)[0])
    return out


def plot_inputs(result: CaseResult, ax: Any, *, bound: float | None = None) -> list[Any]:
    """Draw u_k (both components, steps) and the update instants (Figs. 4c / 5c)."""
    U = result.inputs
    k = np.arange(U.shape[0] + 1)
    out: list[Any] = []
    for i in range(U.shape[1]):
        u = np.append(U[:, i], U[-1, i])
        out.append(ax.step(k, u, where="post", color=f"C{i}", label=f"u{i + 1}")[0])
        s = [t for t in result.sampling_instants if t < U.shape[0]]
        out.append(ax.plot(s, U[s, i], "o", color=f"C{i}", markersize=4)[0])
    if bound is not None:
        for b in (bound, -bound):
            out.append(ax.axhline(b, color="k", linestyle=":", linewidth=1.0))
    ax.set_xlabel("k")
    ax.set_ylabel("u")
    ax.legend(loc="best", fontsize=8)
    return out


def plot_case(result: CaseResult, ws: Workspace, fig: Any) -> list[Any]:
    """Fill ``fig`` with three panels: stage 1 and the last travel over X*_k, and inputs."""
    axes = fig.subplots(1, 3)
    out: list[Any] = []
    reach = [i + 1 for i, s in enumerate(result.compiled.stages) if isinstance(s, Reach)]
    for ax, t in zip(axes[:2], (0, len(reach) - 1), strict=True):
        out += plot_workspace(ws, ax)
        out += plot_stage(result, t, ax)
        ax.set_title(f"{result.name}: stage {reach[t]} over X*_k")
    U = result.compiled.problem.U[0]
    out += plot_inputs(result, axes[2], bound=float(U.support(np.array([1.0, 0.0]))))
    axes[2].set_title(f"{result.name}: {result.n_updates} control updates")
    return out
