"""Drawing polytopes with matplotlib (2-D polygons, 3-D hull faces).

Every function takes ``ax`` and returns the artist it added (python-control style); none
calls ``plt.show()``. Unbounded sets are clipped: to ``bbox`` when given, otherwise to the
current axis limits of ``ax``, so the drawing shows exactly ``P ∩ box`` (the part of the set
inside the visible window). Lower-dimensional sets are drawn as what they are: a segment
as a line, a point as a marker; the empty set draws nothing and returns ``None``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig.errors import DimensionMismatchError
from selftrig.sets import Polytope

__all__ = ["plot_polytope", "plot_polytope_3d", "plot_polytopes"]


def _clip(P: Polytope, ax: Any, bbox: ArrayLike | None, dim: int) -> Polytope:
    """Return P itself if bounded, else P ∩ bbox (or the axis limits)."""
    if P.is_bounded():
        return P
    if bbox is None:
        lims = [ax.get_xlim(), ax.get_ylim()] + ([ax.get_zlim()] if dim == 3 else [])
        box = np.array(lims, dtype=float).T
    else:
        box = np.asarray(bbox, dtype=float).reshape(2, dim)
    return P & Polytope.box(box[0], box[1])


def _ordered_polygon(V: NDArray[np.float64]) -> NDArray[np.float64]:
    c = V.mean(axis=0)
    ang = np.arctan2(V[:, 1] - c[1], V[:, 0] - c[0])
    return V[np.argsort(ang)]


def plot_polytope(P: Polytope, ax: Any, *, facecolor: Any = "C0", edgecolor: Any = "k",
                  alpha: float = 0.4, label: str | None = None,
                  bbox: ArrayLike | None = None, **kw: Any) -> Any:
    """Draw a 2-D polytope on ``ax`` and return the artist (``None`` if empty).

    Parameters
    ----------
    P : Polytope of dimension 2
        The set to draw (may be empty, lower-dimensional or unbounded).
    ax : matplotlib Axes
        The axes to draw on.
    facecolor, edgecolor, alpha, label
        Passed to the polygon (or line / marker for degenerate sets).
    bbox : array_like, shape (2, 2), optional
        ``[[xmin, ymin], [xmax, ymax]]`` for clipping an unbounded set; defaults to the
        current axis limits.
    **kw
        Further keyword arguments of ``matplotlib.patches.Polygon``.

    Notes
    -----
    Cost: one vertex enumeration (cached on P). Returns a ``Polygon`` patch, or a
    ``Line2D`` for segments and points.
    """
    if P.dim != 2:
        raise DimensionMismatchError(f"`P` must have dimension 2; got {P.dim}")
    if P.is_empty():
        return None
    Q = _clip(P, ax, bbox, 2)
    if Q.is_empty():
        return None
    V = Q.vertices()
    if V.shape[0] == 1:
        (art,) = ax.plot(V[:, 0], V[:, 1], marker="o", linestyle="none", color=edgecolor,
                         label=label)
        return art
    width = Q.chebyshev_ball()[1]
    if V.shape[0] == 2 or width <= 1e-12:
        d = V - V.mean(axis=0)
        u = np.linalg.svd(d)[2][0]
        t = d @ u
        ends = V[[int(np.argmin(t)), int(np.argmax(t))]]
        (art,) = ax.plot(ends[:, 0], ends[:, 1], color=edgecolor, label=label)
        return art
    from matplotlib.patches import Polygon

    patch = Polygon(_ordered_polygon(V), closed=True, facecolor=facecolor,
                    edgecolor=edgecolor, alpha=alpha, label=label, **kw)
    ax.add_patch(patch)
    ax.update_datalim(V)
    ax.autoscale_view()
    return patch


def plot_polytope_3d(P: Polytope, ax: Any, *, facecolor: Any = "C0", edgecolor: Any = "k",
                     alpha: float = 0.3, label: str | None = None,
                     bbox: ArrayLike | None = None, **kw: Any) -> Any:
    """Draw a full-dimensional 3-D polytope as a ``Poly3DCollection`` of its hull faces.

    ``ax`` must be a 3-D axes (``projection="3d"``). Returns ``None`` for the empty set.
    Lower-dimensional sets are drawn through their convex hull in their own plane
    (points and segments as a ``Line3D``). Unbounded sets are clipped as in
    :func:`plot_polytope` (``bbox`` of shape (2, 3)).

    Parameters
    ----------
    P : Polytope of dimension 3
        The set to draw.
    ax : mpl_toolkits.mplot3d.Axes3D
        A 3-D axes.
    facecolor, edgecolor, alpha, label
        Passed to the ``Poly3DCollection`` (``edgecolor`` also colours a point or segment).
    bbox : array_like, shape (2, 3), optional
        ``[[xmin, ymin, zmin], [xmax, ymax, zmax]]`` for clipping an unbounded set.
    **kw
        Further keyword arguments of ``Poly3DCollection``.

    Returns
    -------
    Poly3DCollection, Line3D or None
        The artist, None for the empty set.

    Raises
    ------
    DimensionMismatchError
        If ``P`` is not 3-D.
    """
    if P.dim != 3:
        raise DimensionMismatchError(f"`P` must have dimension 3; got {P.dim}")
    if P.is_empty():
        return None
    Q = _clip(P, ax, bbox, 3)
    if Q.is_empty():
        return None
    V = Q.vertices()
    if V.shape[0] <= 2:
        (art,) = ax.plot(V[:, 0], V[:, 1], V[:, 2], marker="o", color=edgecolor, label=label)
        return art
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    faces = []
    Qm = Q.minimal()
    for a, b in zip(Qm.A, Qm.b, strict=True):
        F = V[np.abs(V @ a - b) <= 1e-7 * (1 + abs(b))]
        if F.shape[0] < 3:
            continue
        # order the face's vertices by angle in its plane
        c = F.mean(axis=0)
        u = np.linalg.svd(F - c)[2][:2]
        z = (F - c) @ u.T
        faces.append(F[np.argsort(np.arctan2(z[:, 1], z[:, 0]))])
    coll = Poly3DCollection(faces, facecolor=facecolor, edgecolor=edgecolor, alpha=alpha,
                            label=label, **kw)
    ax.add_collection3d(coll)
    ax.auto_scale_xyz(V[:, 0], V[:, 1], V[:, 2], had_data=True)
    return coll


def plot_polytopes(sets: Sequence[Polytope], ax: Any, *, cmap: Any = "viridis",
                   alpha: float = 0.4, labels: Sequence[str] | None = None,
                   bbox: ArrayLike | None = None, **kw: Any) -> list[Any]:
    """Draw a sequence of 2-D (or 3-D) polytopes with colours taken from ``cmap``.

    Returns the list of artists (``None`` entries for empty sets), in input order.

    Parameters
    ----------
    sets : sequence of Polytope
        Sets of dimension 2 or 3 (each drawn by :func:`plot_polytope` or
        :func:`plot_polytope_3d`), e.g. a tube X*_0..X*_N.
    ax : matplotlib Axes
        The axes (3-D for 3-D sets).
    cmap : str or matplotlib colormap, default "viridis"
        Set i gets the colour ``cmap(i / (len(sets) - 1))``.
    alpha : float, default 0.4
        Face transparency.
    labels : sequence of str, optional
        One legend label per set.
    bbox : array_like, optional
        Clipping box of unbounded sets, as in :func:`plot_polytope`.
    **kw
        Further keyword arguments of the patches.

    Returns
    -------
    list
        The artists, in input order.
    """
    import matplotlib as mpl

    cm = mpl.colormaps[cmap] if isinstance(cmap, str) else cmap
    k = len(sets)
    out = []
    for i, P in enumerate(sets):
        color = cm(i / max(k - 1, 1))
        label = None if labels is None else labels[i]
        fn = plot_polytope_3d if P.dim == 3 else plot_polytope
        out.append(fn(P, ax, facecolor=color, alpha=alpha, label=label, bbox=bbox, **kw))
    return out
