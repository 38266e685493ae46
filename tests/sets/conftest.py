"""The canonical zoo of polytopes (STYLE B6): every operation is parametrised over it.

Each case carries facts derived by hand (not by the library): emptiness, boundedness,
the vertex set, volume and Chebyshev radius, so the tests compare against independent truth.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest
from numpy.typing import NDArray

from selftrig.sets import Polytope


def _rot(theta: float) -> NDArray[np.float64]:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def _box_vertices(lo: list[float], hi: list[float]) -> NDArray[np.float64]:
    n = len(lo)
    grid = np.array(np.meshgrid(*[[lo[i], hi[i]] for i in range(n)], indexing="ij"))
    return np.unique(grid.reshape(n, -1).T, axis=0)


@dataclass(frozen=True)
class ZooCase:
    """One member of the zoo with its hand-derived facts."""

    name: str
    make: Callable[[], Polytope]
    dim: int
    empty: bool = False
    bounded: bool = True
    vertices: NDArray[np.float64] | None = None
    volume: float | None = None
    cheb_radius: float | None = None
    min_rows: tuple[int, int] | None = None  # (lowest, highest) size of a minimal H-rep

    @property
    def compact(self) -> bool:
        """Whether the case is non-empty and bounded."""
        return self.bounded and not self.empty


_R = _rot(0.4)
_THIN = np.array([[-1.0, -0.01], [1.0, -0.01], [1.0, 0.01], [-1.0, 0.01]]) @ _R.T
_SIMPLEX_R = 1.0 / (2.0 + np.sqrt(2.0))

ZOO: list[ZooCase] = [
    ZooCase("box2", lambda: Polytope.box([-1.0, -2.0], [1.0, 2.0]), 2,
            vertices=_box_vertices([-1, -2], [1, 2]), volume=8.0, cheb_radius=1.0,
            min_rows=(4, 4)),
    ZooCase("simplex2", lambda: Polytope([[-1, 0], [0, -1], [1, 1]], [0, 0, 1]), 2,
            vertices=np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]), volume=0.5,
            cheb_radius=_SIMPLEX_R, min_rows=(3, 3)),
    ZooCase("thin_rotated", lambda: Polytope(
        np.vstack([_R.T, -_R.T]), np.array([1.0, 0.01, 1.0, 0.01])), 2,
        vertices=_THIN, volume=0.04, cheb_radius=0.01, min_rows=(4, 4)),
    ZooCase("box3", lambda: Polytope.box([0, 0, 0], [1, 2, 3]), 3,
            vertices=_box_vertices([0, 0, 0], [1, 2, 3]), volume=6.0, cheb_radius=0.5,
            min_rows=(6, 6)),
    ZooCase("box5", lambda: Polytope(np.vstack([np.eye(5), -np.eye(5)]), np.ones(10)), 5,
            vertices=_box_vertices([-1] * 5, [1] * 5), volume=32.0, cheb_radius=1.0,
            min_rows=(10, 10)),
    ZooCase("slab", lambda: Polytope([[1, 0], [-1, 0], [0, 1], [0, -1]],
                                     [1.0, 0.0, 1e-6, 0.0]), 2,
            vertices=np.array([[0, 0], [1, 0], [0, 1e-6], [1, 1e-6]]), volume=1e-6,
            cheb_radius=5e-7, min_rows=(4, 4)),
    ZooCase("singleton", lambda: Polytope.point([0.5, -0.5]), 2,
            vertices=np.array([[0.5, -0.5]]), volume=0.0, cheb_radius=0.0, min_rows=(3, 4)),
    ZooCase("segment", lambda: Polytope.from_vertices([[0.0, 0.0], [1.0, 2.0]]), 2,
            vertices=np.array([[0.0, 0.0], [1.0, 2.0]]), volume=0.0, cheb_radius=0.0,
            min_rows=(3, 4)),
    ZooCase("segment_h", lambda: Polytope([[1, -1], [-1, 1], [1, 0], [-1, 0], [1, 1]],
                                          [0, 0, 2, 0, 10]), 2,
            vertices=np.array([[0.0, 0.0], [2.0, 2.0]]), volume=0.0, cheb_radius=0.0,
            min_rows=(3, 4)),
    ZooCase("empty", lambda: Polytope([[1, 0], [-1, 0]], [0.0, -1.0]), 2, empty=True,
            vertices=np.zeros((0, 2)), volume=0.0),
    ZooCase("half_plane", lambda: Polytope([[1, 1]], [1.0]), 2, bounded=False,
            cheb_radius=np.inf, min_rows=(1, 1)),
    ZooCase("strip", lambda: Polytope([[1, 0], [-1, 0]], [1.0, 1.0]), 2, bounded=False,
            cheb_radius=1.0, min_rows=(2, 2)),
]


@pytest.fixture(params=ZOO, ids=[z.name for z in ZOO])
def zoo(request: pytest.FixtureRequest) -> ZooCase:
    """Every member of the zoo."""
    return request.param  # type: ignore[no-any-return]


@pytest.fixture(params=[z for z in ZOO if z.compact], ids=[z.name for z in ZOO if z.compact])
def compact_zoo(request: pytest.FixtureRequest) -> ZooCase:
    """The non-empty bounded members of the zoo."""
    return request.param  # type: ignore[no-any-return]
