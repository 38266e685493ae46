"""Free space of a box workspace with box obstacles, decomposed into convex cells.

Example 3 of the paper asks for collision avoidance "with the obstacles and the boundaries
of the workspace" at a safe distance. With the infinity norm this is exact set algebra on
boxes:

    safe = (workspace shrunk by margin)  minus  the interiors of (obstacle_i grown by margin)

that is, ``{x in [lo + m, hi - m] : ||x - o||_inf >= m for every point o of every
obstacle}``. The safe region is closed: a point at distance exactly ``margin`` from an
obstacle (on the boundary of a grown box) is safe.

The decomposition (:meth:`Workspace.free_cells`) is the set of *maximal* axis-aligned boxes
of the grid spanned by all wall and grown-obstacle coordinates; maximal boxes overlap,
which gives the planner room to switch from one cell to the next.
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_points, as_vector
from selftrig.errors import DimensionMismatchError, InfeasibleProblemError, InvalidInputError
from selftrig.sets import Polytope

__all__ = ["Workspace"]


def _intervals(value: ArrayLike, name: str, dim: int | None = None) -> NDArray[np.float64]:
    """Return ``value`` as a (dim, 2) array of per-axis intervals [lo, hi] with lo < hi."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"`{name}` must be numeric intervals [[lo, hi], ...]; got "
                                f"{type(value).__name__}") from exc
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise DimensionMismatchError(
            f"`{name}` must have shape (dim, 2) (one [lo, hi] per axis); got {arr.shape}")
    if dim is not None and arr.shape[0] != dim:
        raise DimensionMismatchError(f"`{name}` must have {dim} intervals; got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"`{name}` contains NaN or inf")
    if np.any(arr[:, 0] >= arr[:, 1]):
        i = int(np.argmax(arr[:, 0] >= arr[:, 1]))
        raise InvalidInputError(f"`{name}` axis {i} is empty or degenerate: lo = {arr[i, 0]} "
                                f">= hi = {arr[i, 1]}")
    return arr


@dataclass(frozen=True)
class _Box:
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]


class Workspace:
    """A box workspace with closed box obstacles and an infinity-norm safe distance.

    Parameters
    ----------
    bounds : array_like, shape (n, 2)
        The workspace ``[lo_1, hi_1] x ... x [lo_n, hi_n]``.
    obstacles : sequence of array_like, each shape (n, 2)
        Closed boxes (obstacles may touch or cross the walls; they are clipped).
    margin : float
        The safe distance (>= 0) to obstacles and walls, in the infinity norm: walls move
        inwards and obstacles grow by ``margin`` in every coordinate.
    names : sequence of str, optional
        Obstacle labels for figures and messages (default ``O1, O2, ...``).

    Notes
    -----
    Boundary handling: the safe region is closed (see the module docstring). Grown
    obstacle coordinates are rounded *outwards* and the shrunk walls *inwards* by one
    floating-point ulp (``numpy.nextafter``), so floating-point rounding never makes the
    computed safe region larger than the exact one. :meth:`is_safe` and the cells use the
    same rounded numbers, with no further tolerance, so they agree exactly.
    Measure-zero pieces of the safe region (a seam where two grown obstacles touch
    exactly) belong to :meth:`is_safe` but to no cell; no robot can use them robustly.
    """

    def __init__(self, bounds: ArrayLike, obstacles: Sequence[ArrayLike] = (),
                 margin: float = 0.0, *, names: Sequence[str] | None = None) -> None:
        B = _intervals(bounds, "bounds")
        n = B.shape[0]
        margin = float(margin)
        if not np.isfinite(margin) or margin < 0:
            raise InvalidInputError(f"`margin` must be a finite number >= 0; got {margin!r}")
        obs = [_intervals(o, f"obstacles[{i}]", n) for i, o in enumerate(obstacles)]
        if names is None:
            names = [f"O{i + 1}" for i in range(len(obs))]
        if len(names) != len(obs):
            raise DimensionMismatchError(
                f"`names` must have one entry per obstacle ({len(obs)}); got {len(names)}")
        self.dim = n
        self.bounds = B
        self.margin = margin
        self.obstacles = tuple(obs)
        self.names = tuple(str(s) for s in names)
        lo = np.nextafter(B[:, 0] + margin, np.inf)
        hi = np.nextafter(B[:, 1] - margin, -np.inf)
        if np.any(lo >= hi):
            raise InvalidInputError(
                f"`margin` = {margin} leaves no free space: the workspace shrunk by the margin "
                "is empty or degenerate")
        self._safe_box = _Box(lo, hi)
        grown = []
        for o in obs:
            glo = np.nextafter(o[:, 0] - margin, -np.inf)
            ghi = np.nextafter(o[:, 1] + margin, np.inf)
            # not clipped to the shrunk box: an obstacle touching a wall must not leave a
            # zero-width "safe" seam along that wall
            if np.all(np.maximum(glo, lo) < np.minimum(ghi, hi)):
                grown.append(_Box(glo, ghi))
        self._grown = tuple(grown)
        self._cells: tuple[_Box, ...] | None = None

    # ------------------------------------------------------------------ geometry
    @property
    def safe_box(self) -> Polytope:
        """The workspace shrunk by the margin (the bounding box of the safe region)."""
        return Polytope.box(self._safe_box.lo, self._safe_box.hi)

    def grown_obstacles(self) -> list[Polytope]:
        """The obstacles grown by the margin, clipped to the workspace bounds (for display)."""
        B = self.bounds
        return [Polytope.box(np.maximum(g.lo, B[:, 0]), np.minimum(g.hi, B[:, 1]))
                for g in self._grown]

    def penetration(self, points: ArrayLike) -> float | NDArray[np.float64]:
        """Return how far each point lies inside the unsafe set (<= 0 means safe).

        The value is the larger of (a) the infinity-norm distance beyond the shrunk walls
        and (b) the depth inside the open interior of a grown obstacle (the smallest
        distance to that box's boundary). Points on a boundary give 0.

        Parameters
        ----------
        points : array_like, shape (n,) or (m, n)
            One point, or one per row.

        Returns
        -------
        float or ndarray of shape (m,)
            The penetration depth of each point (infinity norm).
        """
        X, single = as_points(points, "points", self.dim)
        lo, hi = self._safe_box.lo, self._safe_box.hi
        out = np.max(np.maximum(lo - X, X - hi), axis=1)
        for g in self._grown:
            depth = np.min(np.minimum(X - g.lo, g.hi - X), axis=1)
            out = np.maximum(out, depth)
        return float(out[0]) if single else out

    def is_safe(self, points: ArrayLike) -> bool | NDArray[np.bool_]:
        """Return exact membership in the (non-convex, closed) safe region.

        Vectorised: ``points`` of shape (n,) gives a bool, (m, n) a bool array. No
        tolerance: a point is safe iff it is inside the shrunk walls (boundary included)
        and outside the open interior of every grown obstacle.

        Parameters
        ----------
        points : array_like, shape (n,) or (m, n)
            One point, or one per row.

        Returns
        -------
        bool or ndarray of bool, shape (m,)
            ``penetration(points) <= 0``.
        """
        p = self.penetration(points)
        if isinstance(p, float):
            return p <= 0.0
        return np.asarray(p <= 0.0)

    # ------------------------------------------------------------------ cells
    def _grid(self) -> list[NDArray[np.float64]]:
        lo, hi = self._safe_box.lo, self._safe_box.hi
        axes = []
        for i in range(self.dim):
            c = [lo[i], hi[i]]
            for g in self._grown:
                c += [g.lo[i], g.hi[i]]
            axes.append(np.unique(np.clip(np.asarray(c), lo[i], hi[i])))
        return axes

    def _compute_cells(self) -> tuple[_Box, ...]:
        axes = self._grid()
        shape = tuple(len(a) - 1 for a in axes)
        free = np.ones(shape, dtype=bool)
        for idx in itertools.product(*(range(s) for s in shape)):
            centre = np.array([(axes[i][j] + axes[i][j + 1]) / 2 for i, j in enumerate(idx)])
            # grid-aligned: a closed grid cell meets an open obstacle iff its centre does
            for g in self._grown:
                if np.all(centre > g.lo) and np.all(centre < g.hi):
                    free[idx] = False
                    break
        ranges = [[(a, b) for a in range(s) for b in range(a, s)] for s in shape]
        cand: list[tuple[tuple[int, int], ...]] = []
        for r in itertools.product(*ranges):
            if np.all(free[tuple(slice(a, b + 1) for a, b in r)]):
                cand.append(r)
        keep: list[tuple[tuple[int, int], ...]] = []
        cset = set(cand)
        for r in cand:
            maximal = True
            for i, (a, b) in enumerate(r):
                for grown in ((a - 1, b), (a, b + 1)):
                    if grown[0] >= 0 and grown[1] < shape[i]:
                        rr = (*r[:i], grown, *r[i + 1:])
                        if rr in cset:
                            maximal = False
                            break
                if not maximal:
                    break
            if maximal:
                keep.append(r)
        # order cells by their lower corner (then upper), for reproducible indices
        boxes = [_Box(np.array([axes[i][a] for i, (a, _) in enumerate(r)]),
                      np.array([axes[i][b + 1] for i, (_, b) in enumerate(r)])) for r in keep]
        boxes.sort(key=lambda bx: (*bx.lo.tolist(), *bx.hi.tolist()))
        return tuple(boxes)

    def _boxes(self) -> tuple[_Box, ...]:
        if self._cells is None:
            self._cells = self._compute_cells()
        return self._cells

    def free_cells(self) -> list[Polytope]:
        """Return the maximal free boxes; their union is the safe region (up to seams).

        Notes
        -----
        Grid of all wall and grown-obstacle coordinates (``g_i`` lines on axis i), free
        grid cells found from their centres, then every all-free index box that cannot be
        extended by one grid slab in any of the 2n directions is kept. Cost
        ``O(prod_i g_i^2)`` box tests (tiny for a handful of obstacles); cached.
        Exact: no approximation beyond the outward rounding of the class Notes.
        """
        return [Polytope.box(b.lo, b.hi) for b in self._boxes()]

    def cell_bounds(self) -> NDArray[np.float64]:
        """Return the cells as an array of shape (n_cells, dim, 2) of [lo, hi] intervals."""
        return np.array([np.stack([b.lo, b.hi], axis=1) for b in self._boxes()])

    def cells_containing(self, points: ArrayLike) -> NDArray[np.bool_]:
        """Return the (m, n_cells) matrix of closed-cell membership (no tolerance).

        Parameters
        ----------
        points : array_like, shape (n,) or (m, n)
            One point, or one per row.

        Returns
        -------
        ndarray of bool, shape (m, n_cells)
            Entry ``[i, c]`` is True when point i lies in free cell c (boundary included).
        """
        X, _ = as_points(points, "points", self.dim)
        C = self.cell_bounds()
        lo, hi = C[:, :, 0], C[:, :, 1]
        return np.asarray(np.all((X[:, None, :] >= lo[None]) & (X[:, None, :] <= hi[None]),
                                 axis=2))

    def cell_graph(self) -> dict[int, tuple[int, ...]]:
        """Return the adjacency lists: cells are adjacent iff they overlap with interior."""
        C = self.cell_bounds()
        n = C.shape[0]
        adj: dict[int, list[int]] = {i: [] for i in range(n)}
        for i, j in itertools.combinations(range(n), 2):
            lo = np.maximum(C[i, :, 0], C[j, :, 0])
            hi = np.minimum(C[i, :, 1], C[j, :, 1])
            if np.all(lo < hi):
                adj[i].append(j)
                adj[j].append(i)
        return {i: tuple(v) for i, v in adj.items()}

    def cell_path(self, start_cells: Sequence[int], goal_cells: Sequence[int]) -> list[int]:
        """Return a shortest path (fewest cells) from any start cell to any goal cell.

        Breadth-first search over :meth:`cell_graph`; ties go to the lowest indices (the
        search visits neighbours in increasing order), so the result is deterministic.

        Parameters
        ----------
        start_cells, goal_cells : sequence of int
            Non-empty sets of cell indices (of :meth:`free_cells`).

        Returns
        -------
        list of int
            The cells of the path, from a start cell to a goal cell.

        Raises
        ------
        InvalidInputError
            If either set is empty.
        InfeasibleProblemError
            If the safe region is disconnected between them.
        """
        start = sorted(set(int(c) for c in start_cells))
        goal = set(int(c) for c in goal_cells)
        if not start or not goal:
            raise InvalidInputError("`start_cells` and `goal_cells` must be non-empty")
        adj = self.cell_graph()
        parent: dict[int, int | None] = {c: None for c in start}
        queue = deque(start)
        while queue:
            c = queue.popleft()
            if c in goal:
                path = [c]
                while (p := parent[path[-1]]) is not None:
                    path.append(p)
                return path[::-1]
            for nb in sorted(adj[c]):
                if nb not in parent:
                    parent[nb] = c
                    queue.append(nb)
        raise InfeasibleProblemError(
            f"no path of overlapping free cells joins cells {start} to cells {sorted(goal)}: "
            "the safe region is disconnected between them")

    def shortest_cell_path(self, a_point: ArrayLike, b_point: ArrayLike) -> list[int]:
        """Return a shortest cell path from a cell containing ``a_point`` to one with ``b_point``.

        Parameters
        ----------
        a_point, b_point : array_like, shape (n,)
            The start and goal points (both must be safe).

        Returns
        -------
        list of int
            The cell indices of the path (see :meth:`cell_path`).

        Raises
        ------
        InvalidInputError
            If a point is not in any cell (not safe).
        InfeasibleProblemError
            If no chain of overlapping cells joins them.
        """
        a = as_vector(a_point, "a_point", size=self.dim)
        b = as_vector(b_point, "b_point", size=self.dim)
        M = self.cells_containing(np.vstack([a, b]))
        for name, row, p in (("a_point", M[0], a), ("b_point", M[1], b)):
            if not row.any():
                raise InvalidInputError(f"`{name}` = {p.tolist()} is not in the safe region "
                                        "(no free cell contains it)")
        return self.cell_path(np.flatnonzero(M[0]).tolist(), np.flatnonzero(M[1]).tolist())

    def cells_including(self, region: Polytope) -> list[int]:
        """Return the indices of the cells that contain the whole convex ``region``.

        Parameters
        ----------
        region : Polytope
            A compact convex set of the workspace's dimension (tested by its vertices).

        Returns
        -------
        list of int
            Indices of the free cells containing ``region``, increasing.

        Raises
        ------
        InvalidInputError
            If ``region`` is not a Polytope of the workspace's dimension.
        """
        if not isinstance(region, Polytope) or region.dim != self.dim:
            raise InvalidInputError(f"`region` must be a Polytope of dimension {self.dim}")
        V = region.vertices()
        M = self.cells_containing(V)
        return np.flatnonzero(np.all(M, axis=0)).tolist()

    def __repr__(self) -> str:
        return (f"Workspace(dim={self.dim}, obstacles={len(self.obstacles)}, "
                f"margin={self.margin})")
