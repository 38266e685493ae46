"""The state-space map: the hold M(x) Algorithm 1 picks at k = 0 over a grid of X*_0."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from selftrig.errors import InfeasibleProblemError

__all__ = ["StateSpaceMap", "compute_map", "figure_map"]


@dataclass
class StateSpaceMap:
    """Holds M(x) on a grid (NaN outside X*_0 and at refused boundary points)."""

    xs: NDArray[np.float64]
    ys: NDArray[np.float64]
    hold: NDArray[np.float64]
    refused: int

    @property
    def n_points(self) -> int:
        """Grid points with a decision."""
        return int(np.isfinite(self.hold).sum())

    def describe(self) -> str:
        """One line: the range of M(x) and the points counted."""
        M = self.hold[np.isfinite(self.hold)]
        text = (f"M(x) over {M.size} grid points of X*_0: min {M.min():.0f}, median "
                f"{np.median(M):.0f}, max {M.max():.0f}")
        if self.refused:
            text += f" ({self.refused} boundary points refused by the inward rounding)"
        return text

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form (NaN as None)."""
        return {"x": self.xs.tolist(), "y": self.ys.tolist(), "refused": self.refused,
                "hold": [[None if not np.isfinite(v) else int(v) for v in row]
                         for row in self.hold]}


def compute_map(tube: Any, grid: int, *, solver: str = "exact") -> StateSpaceMap:
    """Evaluate the hold of Algorithm 1 at k = 0 on a ``grid`` x ``grid`` box around X*_0.

    Notes
    -----
    Cost: one online decision per grid point inside X*_0 (microseconds each with the
    exact solver). Points on the boundary may be refused, because the controller rounds
    toward safety (inward); their cells stay blank and are counted in ``refused``.
    """
    from selftrig.control import SelfTriggeredController

    ctrl = SelfTriggeredController(tube, solver=solver)
    S0 = tube.sets[0]
    lo = -S0.support(-np.eye(2))
    hi = S0.support(np.eye(2))
    xs = np.linspace(lo[0], hi[0], grid)
    ys = np.linspace(lo[1], hi[1], grid)
    M = np.full((grid, grid), np.nan)
    refused = 0
    for j, y in enumerate(ys):
        for i, x in enumerate(xs):
            p = np.array([x, y])
            if S0.violation(p) <= 0:
                try:
                    M[j, i] = ctrl.decide(0, p).hold
                except InfeasibleProblemError:
                    refused += 1
    return StateSpaceMap(xs, ys, M, refused)


def figure_map(smap: StateSpaceMap, tube: Any, out_dir: Path, *, title: str) -> list[Path]:
    """Draw the heat map with the boundary of X*_0; save PNG and SVG."""
    import matplotlib.pyplot as plt

    from selftrig.experiments.common import save_figure
    from selftrig.plotting.sets import plot_polytope
    from selftrig.plotting.trajectories import plot_heatmap

    fig, ax = plt.subplots(figsize=(6, 4.6))
    plot_heatmap(smap.xs, smap.ys, smap.hold, ax, label="hold M(x) at k = 0")
    plot_polytope(tube.sets[0], ax, facecolor="none", edgecolor="w")
    ax.set_title(f"{title}: inter-sampling time chosen by Algorithm 1 over X*_0", fontsize=9)
    return save_figure(fig, out_dir, "state_space_map")
