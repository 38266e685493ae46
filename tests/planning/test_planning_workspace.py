"""Tests of the workspace decomposition (selftrig.planning.workspace)."""

import numpy as np
import pytest

from selftrig.errors import DimensionMismatchError, InfeasibleProblemError, InvalidInputError
from selftrig.planning import Workspace
from selftrig.sets import Polytope

EX3 = dict(bounds=[[0, 3], [0, 3]],
           obstacles=[[[0.9, 1.3], [1.7, 3.0]], [[1.8, 2.2], [0.0, 1.5]]], margin=0.1)


def _ws(**kw):
    return Workspace(**{**EX3, **kw})


@pytest.mark.parametrize("geometry", [
    EX3,
    dict(bounds=[[0, 4], [0, 2]], obstacles=[[[1, 1.5], [0.5, 1.5]], [[2.5, 3], [-1, 0.7]],
                                             [[2.6, 3.4], [1.2, 1.6]]], margin=0.05),
    dict(bounds=[[0, 1], [0, 1], [0, 1]], obstacles=[[[0.3, 0.6], [0.2, 0.5], [0.0, 1.0]]],
         margin=0.1),
])
def test_cells_cover_exactly_the_safe_region(geometry):
    """Sampled points: is_safe == inside some free cell (union of cells = safe region)."""
    ws = Workspace(**geometry)
    rng = np.random.default_rng(0)
    B = np.asarray(geometry["bounds"], float)
    X = rng.uniform(B[:, 0] - 0.1, B[:, 1] + 0.1, size=(6000, B.shape[0]))
    in_cell = ws.cells_containing(X).any(axis=1)
    assert np.array_equal(np.asarray(ws.is_safe(X)), in_cell)
    assert in_cell.mean() > 0.15  # the sample really exercises both outcomes
    assert (~in_cell).mean() > 0.05
    # points on cell faces and corners (boundary handling of closed sets)
    C = ws.cell_bounds()
    axes = [np.unique(np.concatenate([C[:, i, :].ravel(), C[:, i, :].mean(axis=1)]))
            for i in range(B.shape[0])]
    G = np.array(np.meshgrid(*axes)).reshape(B.shape[0], -1).T
    assert np.array_equal(np.asarray(ws.is_safe(G)), ws.cells_containing(G).any(axis=1))


def test_cells_are_maximal_and_safe():
    """Every cell is free (its vertices and centre are safe) and cannot be enlarged."""
    ws = _ws()
    C = ws.cell_bounds()
    assert C.shape == (5, 2, 2)
    for c in C:
        corners = np.array(np.meshgrid(*c)).reshape(2, -1).T
        assert np.all(ws.is_safe(np.vstack([corners, c.mean(axis=1)])))
        for axis in range(2):
            for side, step in ((0, -1e-3), (1, 1e-3)):
                probe = c.mean(axis=1)
                probe[axis] = c[axis, side] + step
                grown = c.copy()
                grown[axis, side] += step
                pts = np.array(np.meshgrid(*[np.linspace(*g, 25) for g in grown])).reshape(2, -1).T
                assert not np.all(ws.is_safe(pts))


def test_cell_graph_and_path_of_example3():
    """The example-3 cells form a chain and the path from x0 to target 1 follows it."""
    ws = _ws()
    assert ws.cell_graph() == {0: (1,), 1: (0, 2), 2: (1, 3), 3: (2, 4), 4: (3,)}
    path = ws.shortest_cell_path([0.15, 2.0], [2.75, 2.45])
    assert path[0] == 0 and path[-1] in (3, 4) and len(path) == 4


def test_boundary_handling():
    """Closed safe region: margin-distant points are safe, deeper points are not."""
    ws = _ws()
    assert ws.is_safe([0.1 + 1e-12, 2.0]) and not ws.is_safe([0.1 - 1e-9, 2.0])
    assert ws.is_safe([0.79, 2.0]) and not ws.is_safe([0.81, 2.0])
    # rounding goes towards safety: the exact boundary of a grown obstacle is not relied on
    assert ws.penetration([0.8, 2.0]) <= 1e-15
    assert ws.penetration([1.1, 2.0]) == pytest.approx(0.3)


def test_disconnected_and_invalid_inputs():
    """Typed errors for a wall-to-wall obstacle, unsafe points and bad data."""
    ws = Workspace([[0, 3], [0, 1]], [[[1, 1.2], [-1, 2]]], 0.1)
    with pytest.raises(InfeasibleProblemError, match="disconnected"):
        ws.shortest_cell_path([0.5, 0.5], [2.5, 0.5])
    with pytest.raises(InvalidInputError, match="a_point"):
        ws.shortest_cell_path([1.1, 0.5], [2.5, 0.5])
    with pytest.raises(InvalidInputError, match="margin"):
        Workspace([[0, 1], [0, 1]], [], 0.6)
    with pytest.raises(InvalidInputError, match="bounds"):
        Workspace([[1, 0], [0, 1]], [], 0.1)
    with pytest.raises(DimensionMismatchError, match="obstacles"):
        Workspace([[0, 1], [0, 1]], [[[0, 1]]], 0.1)
    assert ws.cells_including(Polytope.box([0.2, 0.2], [0.4, 0.4])) == [0]
