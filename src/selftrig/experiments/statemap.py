"""The state-space map: the hold M(x) Algorithm 1 picks at k = 0 over a grid of X*_0."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from selftrig.errors import InfeasibleProblemError
from selftrig.experiments.progress import plural
from selftrig.sets import Polytope

__all__ = ["StateSpaceMap", "compute_map", "figure_map", "slice_of"]


@dataclass
class StateSpaceMap:
    """Holds M(x) on a grid (NaN outside X*_0 and at refused boundary points).

    ``plane`` are the two state coordinates of the grid (0-based); the others are fixed
    at ``point`` (a 2-D slice of X*_0 when n_x > 2).
    """

    xs: NDArray[np.float64]
    ys: NDArray[np.float64]
    hold: NDArray[np.float64]
    refused: int
    plane: tuple[int, int] = (0, 1)
    point: NDArray[np.float64] | None = None

    @property
    def n_points(self) -> int:
        """Grid points with a decision."""
        return int(np.isfinite(self.hold).sum())

    def slice_text(self) -> str:
        """The fixed coordinates of the slice, e.g. ``x3 = 0.5`` ('' for n_x = 2)."""
        if self.point is None or self.point.size <= 2:
            return ""
        return ", ".join(f"x{k + 1} = {self.point[k]:.4g}" for k in range(self.point.size)
                         if k not in self.plane)

    def describe(self) -> str:
        """One line: the range of M(x) and the points counted."""
        M = self.hold[np.isfinite(self.hold)]
        where = "X*_0" if not self.slice_text() else f"the slice of X*_0 at {self.slice_text()}"
        if M.size == 0:
            return f"M(x): no grid point of {where}"
        text = (f"M(x) over {plural(M.size, 'grid point')} of {where}: min {M.min():.0f}, "
                f"median {np.median(M):.0f}, max {M.max():.0f}")
        if self.refused:
            text += (f" ({plural(self.refused, 'boundary point')} refused by the inward "
                     "rounding)")
        return text

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form (NaN as None)."""
        out: dict[str, Any] = {
            "x": self.xs.tolist(), "y": self.ys.tolist(), "refused": self.refused,
            "plane": [self.plane[0] + 1, self.plane[1] + 1],
            "hold": [[None if not np.isfinite(v) else int(v) for v in row]
                     for row in self.hold]}
        if self.point is not None and self.point.size > 2:
            out["slice_at"] = self.point.tolist()
        return out


def slice_of(S: Polytope, plane: tuple[int, int], point: NDArray[np.float64]) -> Polytope:
    """The 2-D slice ``{y : x = E y + t in S}`` with ``x_plane = y``, ``x_other = point``."""
    nx = S.dim
    E = np.zeros((nx, 2))
    E[plane[0], 0] = E[plane[1], 1] = 1.0
    t = np.asarray(point, dtype=float).copy()
    t[list(plane)] = 0.0
    return S.preimage(E, t)


def compute_map(tube: Any, grid: int, *, solver: str = "exact",
                plane: tuple[int, int] = (0, 1),
                point: NDArray[np.float64] | None = None,
                options: Mapping[str, Any] | None = None) -> StateSpaceMap:
    """Evaluate the hold of Algorithm 1 at k = 0 on a ``grid`` x ``grid`` box around X*_0.

    For n_x > 2 the grid covers the 2-D slice of X*_0 through ``point`` spanned by the
    coordinates ``plane``; the other coordinates stay at ``point``. ``options`` are further
    controller arguments (the problem file's ``hold_rule``, ``beta``, ``max_hold``).

    Notes
    -----
    Cost: one online decision per grid point inside X*_0 (microseconds each with the
    exact solver). Points on the boundary may be refused, because the controller rounds
    toward safety (inward); their cells stay blank and are counted in ``refused``.
    """
    from selftrig.control import SelfTriggeredController

    ctrl = SelfTriggeredController(tube, solver=solver, **dict(options or {}))
    S0 = tube.sets[0]
    nx = S0.dim
    base = np.zeros(nx) if point is None else np.asarray(point, dtype=float)
    S2 = S0 if nx == 2 and plane == (0, 1) else slice_of(S0, plane, base)
    M = np.full((grid, grid), np.nan)
    if S2.is_empty():
        return StateSpaceMap(np.zeros(grid), np.zeros(grid), M, 0, plane, base)
    lo = -S2.support(-np.eye(2))
    hi = S2.support(np.eye(2))
    xs = np.linspace(lo[0], hi[0], grid)
    ys = np.linspace(lo[1], hi[1], grid)
    refused = 0
    for j, y in enumerate(ys):
        for i, x in enumerate(xs):
            p = base.copy()
            p[plane[0]], p[plane[1]] = x, y
            if S0.violation(p) <= 0:
                try:
                    M[j, i] = ctrl.decide(0, p).hold
                except InfeasibleProblemError:
                    refused += 1
    return StateSpaceMap(xs, ys, M, refused, plane, base)


def figure_map(smap: StateSpaceMap, tube: Any, out_dir: Path, *, title: str,
               name: str = "state_space_map") -> list[Path]:
    """Draw the heat map with the boundary of X*_0 (or of its slice); save PNG and SVG."""
    import matplotlib.pyplot as plt

    from selftrig.experiments.common import save_figure
    from selftrig.plotting.sets import plot_polytope
    from selftrig.plotting.trajectories import plot_heatmap

    fig, ax = plt.subplots(figsize=(6, 4.6))
    plot_heatmap(smap.xs, smap.ys, smap.hold, ax, label="hold M(x) at k = 0")
    S0 = tube.sets[0]
    base = smap.point if smap.point is not None else np.zeros(S0.dim)
    S2 = S0 if S0.dim == 2 and smap.plane == (0, 1) else slice_of(S0, smap.plane, base)
    if not S2.is_empty():
        plot_polytope(S2, ax, facecolor="none", edgecolor="w")
    ax.set_xlabel(f"x{smap.plane[0] + 1}")
    ax.set_ylabel(f"x{smap.plane[1] + 1}")
    ax.set_title(f"{title}: inter-sampling time chosen by Algorithm 1 over X*_0", fontsize=9)
    return save_figure(fig, out_dir, name)
