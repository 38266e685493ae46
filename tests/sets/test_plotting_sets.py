"""Tests of selftrig.plotting.sets with the headless Agg backend."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon

from selftrig.errors import DimensionMismatchError
from selftrig.plotting import plot_polytope, plot_polytope_3d, plot_polytopes
from selftrig.sets import Polytope


@pytest.fixture
def ax():
    """A fresh 2-D axes, closed afterwards."""
    fig, a = plt.subplots()
    yield a
    plt.close(fig)


def test_polygon(ax) -> None:
    """A 2-D box becomes a Polygon patch with its 4 vertices, label kept."""
    art = plot_polytope(Polytope.box([0, 0], [1, 2]), ax, label="box")
    assert isinstance(art, Polygon)
    xy = art.get_xy()
    assert {tuple(p) for p in np.round(xy[:4], 9)} == {(0, 0), (1, 0), (1, 2), (0, 2)}
    assert art.get_label() == "box"


def test_degenerate_and_empty(ax) -> None:
    """Segments draw as lines, points as markers, the empty set returns None."""
    seg = plot_polytope(Polytope.from_vertices([[0, 0], [1, 1]]), ax)
    assert isinstance(seg, Line2D) and len(seg.get_xdata()) == 2
    pt = plot_polytope(Polytope.point([0.5, 0.5]), ax)
    assert isinstance(pt, Line2D) and pt.get_marker() == "o"
    assert plot_polytope(Polytope.empty(2), ax) is None


def test_unbounded_clipped(ax) -> None:
    """A half-plane is clipped to the bbox (or the axis limits)."""
    H = Polytope([[1.0, 0.0]], [0.0])
    art = plot_polytope(H, ax, bbox=[[-2, -1], [2, 1]])
    xy = art.get_xy()
    assert xy[:, 0].min() == pytest.approx(-2) and xy[:, 0].max() == pytest.approx(0)
    ax.set_xlim(-5, 5)
    ax.set_ylim(-5, 5)
    art2 = plot_polytope(H, ax)
    assert art2.get_xy()[:, 1].max() == pytest.approx(5)


def test_many_and_3d() -> None:
    """plot_polytopes returns one artist per set; 3-D boxes have 6 faces."""
    fig, ax = plt.subplots()
    arts = plot_polytopes([Polytope.box([0, 0], [1, 1]), Polytope.empty(2),
                           Polytope.box([1, 1], [2, 3])], ax, cmap="viridis")
    assert arts[1] is None and isinstance(arts[0], Polygon)
    assert arts[0].get_facecolor() != arts[2].get_facecolor()
    plt.close(fig)
    fig = plt.figure()
    ax3 = fig.add_subplot(projection="3d")
    coll = plot_polytope_3d(Polytope.box([0, 0, 0], [1, 2, 3]), ax3)
    fig.canvas.draw()
    assert len(coll.get_paths()) == 6
    with pytest.raises(DimensionMismatchError, match="dimension 3"):
        plot_polytope_3d(Polytope.box([0, 0], [1, 1]), ax3)
    fig.canvas.draw()
    plt.close(fig)
