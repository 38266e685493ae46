"""Plots of closed-loop runs: state trajectories, inputs with sampling instants, trade-offs.

Every function draws onto a given matplotlib axis and returns the artists it made; only the
CLI, the report and examples create figures.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["plot_heatmap", "plot_input_with_samples", "plot_state_trajectories",
           "plot_tradeoff"]


def plot_state_trajectories(states: Sequence[ArrayLike], ax: Any, *, dims: tuple[int, int] = (0, 1),
                            color: str = "tab:blue", alpha: float = 0.35, linewidth: float = 0.8,
                            mark_samples: Sequence[Sequence[int]] | None = None,
                            label: str | None = None) -> list[Any]:
    """Draw 2-D state trajectories (one line per run), optionally marking sampling instants."""
    artists: list[Any] = []
    i, j = dims
    for r, S in enumerate(states):
        X = np.asarray(S, dtype=float)
        (line,) = ax.plot(X[:, i], X[:, j], color=color, alpha=alpha, linewidth=linewidth,
                          label=label if r == 0 else None)
        artists.append(line)
        if mark_samples is not None and r < len(mark_samples):
            idx = [k for k in mark_samples[r] if k < X.shape[0]]
            artists.append(ax.plot(X[idx, i], X[idx, j], "o", color=color, markersize=2.5,
                                   alpha=min(1.0, alpha * 2))[0])
    if states:
        x0 = np.asarray(states[0], dtype=float)[0]
        artists.append(ax.plot(x0[i], x0[j], "k*", markersize=9, label="x0")[0])
    ax.set_xlabel(f"x{i + 1}")
    ax.set_ylabel(f"x{j + 1}")
    return artists


def plot_input_with_samples(inputs: ArrayLike, sampling_instants: Sequence[int], ax: Any, *,
                            lower: ArrayLike | None = None, upper: ArrayLike | None = None,
                            component: int = 0, color: str = "tab:blue",
                            label: str | None = None) -> list[Any]:
    """Draw a piecewise-constant input u_k (steps), its bounds and the sampling instants."""
    U = np.atleast_2d(np.asarray(inputs, dtype=float))
    if U.shape[0] == 1 and U.shape[1] > 1 and np.ndim(inputs) == 1:
        U = U.T
    k = np.arange(U.shape[0] + 1)
    u = np.append(U[:, component], U[-1, component]) if U.shape[0] else np.zeros(1)
    artists: list[Any] = [ax.step(k, u, where="post", color=color, label=label)[0]]
    s = [t for t in sampling_instants if t < U.shape[0]]
    artists.append(ax.plot(s, U[s, component], "o", color=color, markersize=4,
                           label="sampling instants" if label else None)[0])
    for bound in (lower, upper):
        if bound is not None:
            values = np.atleast_1d(np.asarray(bound, dtype=float))
            if values.size == 1 or values.size == U.shape[0]:
                bk = values if values.size > 1 else np.full(U.shape[0], values[0])
                artists.append(ax.step(k, np.append(bk, bk[-1]), where="post", color="k",
                                       linestyle=":", linewidth=1.0)[0])
    ax.set_xlabel("k")
    ax.set_ylabel(f"u{component + 1}" if U.shape[1] > 1 else "u")
    return artists


def plot_tradeoff(points: Sequence[dict[str, Any]], ax: Any) -> list[Any]:
    """Draw mean inter-sampling time against mean cost; ``points`` have x, y, label, group."""
    artists: list[Any] = []
    groups: dict[str, list[dict[str, Any]]] = {}
    for p in points:
        groups.setdefault(str(p.get("group", "")), []).append(p)
    markers = "osD^v<>p*h"
    for gi, (group, pts) in enumerate(groups.items()):
        xs = [p["cost"] for p in pts]
        ys = [p["inter_sampling_time"] for p in pts]
        artists.append(ax.plot(xs, ys, marker=markers[gi % len(markers)], linestyle="-",
                               label=group)[0])
        # coincident points (e.g. several beta giving the same holds) share one label
        labels: dict[tuple[float, float], list[str]] = {}
        for p in pts:
            if p.get("label"):
                key = (round(float(p["cost"]), 6), round(float(p["inter_sampling_time"]), 6))
                labels.setdefault(key, []).append(str(p["label"]))
        for (x, y), names in labels.items():
            artists.append(ax.annotate(", ".join(names), (x, y), textcoords="offset points",
                                       xytext=(4, 4), fontsize=7))
    ax.set_xlabel("mean cost J")
    ax.set_ylabel("mean inter-sampling time")
    ax.grid(True, alpha=0.3)
    return artists


def plot_heatmap(xs: NDArray[np.float64], ys: NDArray[np.float64], values: NDArray[np.float64],
                 ax: Any, *, label: str = "M(x)") -> Any:
    """Draw a heat map of ``values[j, i]`` at (xs[i], ys[j]); NaN cells stay blank."""
    mesh = ax.pcolormesh(xs, ys, np.ma.masked_invalid(values), shading="nearest",
                         cmap="viridis")
    ax.figure.colorbar(mesh, ax=ax, label=label)
    ax.set_xlabel("x1")
    ax.set_ylabel("x2")
    return mesh
