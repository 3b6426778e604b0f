"""Friction cones and their pyramids, drawn from the edges they are given.

What lives here: :func:`cone_section`, the level set ``f3 = level`` of the cone spanned
by a set of edges (a convex polygon); drawing primitives for a 3-D axes
(:func:`draw_friction_cone`, the exact circular cone, and :func:`draw_pyramid`, the cone
spanned by given edges); and two titled, labelled figures with legends,
:func:`plot_friction_cones` (3-D) and :func:`plot_cone_sections` (the level sets as
polygons inside the circle of the exact cone).

What does not live here: the edges themselves. Every function takes edges as input,
typically the student's own ``pyramid_edges`` or ``soft_finger_edges``, and draws them as
they are, so a mistake shows in the figure. Everything is in contact-frame coordinates
``(f1, f2, f3)``: f3 along the inward normal. Soft-finger edges (4 rows) are drawn by
their force part, the first three rows.
"""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d import Axes3D
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection
from numpy.typing import ArrayLike

from graspkit.plotting.scene import set_equal_axes
from graspkit.validation import as_float_array

__all__ = [
    "cone_section",
    "draw_friction_cone",
    "draw_pyramid",
    "plot_friction_cones",
    "plot_cone_sections",
]

_COLORS = ("tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink")
_MIN_F3 = 1e-12  # an edge with a smaller normal part never reaches a level set f3 > 0


def _edges(edges: object, name: str = "edges") -> np.ndarray:
    """Return the force part (3 x m) of 3 x m or 4 x m edges, or raise naming ``name``."""
    array = as_float_array(edges, name)
    if array.ndim != 2 or array.shape[0] not in (3, 4) or array.shape[1] == 0:
        raise ValueError(
            f"{name}: expected edges as the columns of a 3 x m or 4 x m array, "
            f"got shape {array.shape}"
        )
    return array[:3]


def _non_negative(value: object, name: str) -> float:
    number = as_float_array(value, name)
    if number.ndim != 0 or number < 0:
        raise ValueError(f"{name}: expected a non-negative number, got {np.ravel(number).tolist()}")
    return float(number)


def _positive(value: object, name: str) -> float:
    number = _non_negative(value, name)
    if number == 0:
        raise ValueError(f"{name}: expected a positive number, got 0.0")
    return number


def _hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points, counter-clockwise (Andrew's monotone chain).

    Degenerate input is kept: one point, or the two ends of a segment.
    """
    unique = np.unique(np.round(points, 12), axis=0)
    if len(unique) <= 2:
        return unique

    def half(sequence: np.ndarray) -> list[np.ndarray]:
        chain: list[np.ndarray] = []
        for point in sequence:
            while len(chain) >= 2:
                (ax, ay), (bx, by) = chain[-2], chain[-1]
                if (bx - ax) * (point[1] - ay) - (by - ay) * (point[0] - ax) > 1e-15:
                    break
                chain.pop()
            chain.append(point)
        return chain

    lower, upper = half(unique), half(unique[::-1])
    hull = np.array(lower[:-1] + upper[:-1])
    return hull if len(hull) else unique[:1]


def cone_section(edges: ArrayLike, level: float = 1.0) -> np.ndarray:
    """Return the level set ``f3 = level`` of the cone spanned by ``edges``, as a polygon.

    Every non-negative combination of the edges with normal part ``level`` projects onto
    the convex hull of the scaled tips ``level * (f1, f2) / f3``; edges with ``f3 <= 0``
    never reach the level set and are left out.

    Parameters
    ----------
    edges : array_like, shape (3, m) or (4, m)
        The edges as columns (soft-finger edges: the first three rows are used).
    level : float, optional
        The normal force ``f3`` of the section, positive.

    Returns
    -------
    numpy.ndarray, shape (k, 2)
        The polygon's vertices ``(f1, f2)``, counter-clockwise; shape (0, 2) when no edge
        has ``f3 > 0``.

    Raises
    ------
    ValueError
        If ``edges`` is not a 3 x m or 4 x m array or ``level`` is not positive.

    Examples
    --------
    >>> square = [[1, 0, -1, 0], [0, 1, 0, -1], [1, 1, 1, 1]]
    >>> cone_section(square).round(6).tolist()
    [[-1.0, 0.0], [0.0, -1.0], [1.0, 0.0], [0.0, 1.0]]
    >>> cone_section([[1, 2], [0, 0], [1, 2]], level=2.0).tolist()  # two edges, one ray
    [[2.0, 0.0]]
    """
    force = _edges(edges)
    level = _positive(level, "level")
    reaching = force[2] > _MIN_F3
    tips = (level * force[:2, reaching] / force[2, reaching]).T
    if len(tips) == 0:
        return np.zeros((0, 2))
    return _hull(tips) + 0.0


def _check_3d(ax: object) -> Axes3D:
    if not isinstance(ax, Axes3D):
        raise TypeError(f"ax: expected a 3-D axes (projection='3d'), got {type(ax).__name__}")
    return ax


def draw_friction_cone(
    ax: Axes3D,
    mu: float,
    *,
    height: float = 1.0,
    color: str = "tab:blue",
    alpha: float = 0.2,
    label: str = "exact cone",
) -> Poly3DCollection:
    """Draw the exact cone ``sqrt(f1^2 + f2^2) <= mu f3`` up to ``f3 = height``.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.Axes3D
        The axes to draw on.
    mu : float
        The friction coefficient, non-negative.
    height : float, optional
        The largest normal force drawn.
    color, alpha, label : optional
        Surface colour, opacity and legend label.

    Returns
    -------
    mpl_toolkits.mplot3d.art3d.Poly3DCollection
        The cone's surface.
    """
    _check_3d(ax)
    mu = _non_negative(mu, "mu")
    height = _positive(height, "height")
    angle, f3 = np.meshgrid(np.linspace(0, 2 * np.pi, 61), np.linspace(0, height, 2))
    surface = ax.plot_surface(
        mu * f3 * np.cos(angle),
        mu * f3 * np.sin(angle),
        f3,
        color=color,
        alpha=alpha,
        linewidth=0,
        label=label,
    )
    return surface


def draw_pyramid(
    ax: Axes3D,
    edges: ArrayLike,
    *,
    height: float = 1.0,
    color: str = "tab:orange",
    label: str = "pyramid",
) -> tuple[Poly3DCollection, Line3DCollection]:
    """Draw the cone spanned by ``edges`` up to ``f3 = height``: its faces and its edges.

    The faces join the apex to consecutive vertices of :func:`cone_section`; each edge
    with ``f3 > 0`` is drawn as a line from the apex to where it meets ``f3 = height``.

    Returns
    -------
    faces : Poly3DCollection
        The translucent side faces (legend label ``label``).
    lines : Line3DCollection
        The edges.
    """
    _check_3d(ax)
    force = _edges(edges)
    height = _positive(height, "height")
    section = cone_section(force, level=height)
    apex = np.zeros(3)
    rim = [np.array([x, y, height]) for x, y in section]
    triangles = [[apex, rim[i], rim[(i + 1) % len(rim)]] for i in range(len(rim))]
    faces = Poly3DCollection(
        triangles, facecolor=color, edgecolor=color, alpha=0.25, linewidth=0.5, label=label
    )
    ax.add_collection3d(faces)
    reaching = force[:, force[2] > _MIN_F3]
    tips = (height * reaching / reaching[2]).T
    lines = Line3DCollection([[apex, tip] for tip in tips], colors=color, linewidths=1.5)
    ax.add_collection3d(lines)
    if len(tips):
        points = np.vstack([tips, apex])
        ax.auto_scale_xyz(points[:, 0], points[:, 1], points[:, 2], had_data=True)
    return faces, lines


def _pyramids(pyramids: Mapping[str, ArrayLike]) -> dict[str, np.ndarray]:
    if not isinstance(pyramids, Mapping):
        raise TypeError(
            f"pyramids: expected a mapping of labels to edges, got {type(pyramids).__name__}"
        )
    return {str(label): _edges(edges, f"pyramids[{label!r}]") for label, edges in pyramids.items()}


def plot_friction_cones(
    mu: float,
    pyramids: Mapping[str, ArrayLike] | None = None,
    *,
    height: float = 1.0,
    title: str = "Friction cone and pyramids",
    ax: Axes3D | None = None,
) -> tuple[Figure, Axes3D]:
    """Draw the exact cone of ``mu`` and, for each labelled set of edges, its pyramid (3-D).

    Parameters
    ----------
    mu : float
        The friction coefficient of the exact cone.
    pyramids : mapping of str to array_like, optional
        Legend label to edges (3 x m or 4 x m), e.g. ``{"n = 4": pyramid_edges(mu, 4)}``.
    height : float, optional
        The normal force up to which everything is drawn.
    title : str, optional
        The figure title.
    ax : mpl_toolkits.mplot3d.Axes3D, optional
        Axes to draw on; a new figure is made when omitted.

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : mpl_toolkits.mplot3d.Axes3D

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> square = [[0.5, 0, -0.5, 0], [0, 0.5, 0, -0.5], [1, 1, 1, 1]]
    >>> fig, ax = plot_friction_cones(0.5, {"square": square}, title="A square pyramid")
    >>> ax.get_title(), [t.get_text() for t in ax.get_legend().get_texts()]
    ('A square pyramid', ['exact cone', 'square'])
    >>> plt.close(fig)
    """
    drawn = _pyramids(pyramids or {})
    if ax is None:
        fig = plt.figure()
        ax = fig.add_subplot(projection="3d")
    else:
        fig = _check_3d(ax).figure
    draw_friction_cone(ax, mu, height=height)
    for i, (label, edges) in enumerate(drawn.items()):
        draw_pyramid(ax, edges, height=height, color=_COLORS[i % len(_COLORS)], label=label)
    ax.set_title(title)
    ax.set_xlabel("$f_1$ (tangential)")
    ax.set_ylabel("$f_2$ (tangential)")
    ax.set_zlabel("$f_3$ (normal)")
    ax.legend(loc="upper left")
    set_equal_axes(ax)
    return fig, ax


def plot_cone_sections(
    mu: float,
    pyramids: Mapping[str, ArrayLike] | None = None,
    *,
    level: float = 1.0,
    title: str = "Level sets of the friction cone and its pyramids",
    ax: Axes | None = None,
) -> tuple[Figure, Axes]:
    """Draw the level set ``f3 = level``: the exact cone's circle and each pyramid's polygon.

    The tips of the edges (scaled to ``f3 = level``) are marked, so edges that are not on
    the circle, or repeated, show as they are.

    Parameters
    ----------
    mu : float
        The friction coefficient: the circle has radius ``mu * level``.
    pyramids : mapping of str to array_like, optional
        Legend label to edges (3 x m or 4 x m).
    level : float, optional
        The normal force of the section.
    title : str, optional
        The figure title.
    ax : matplotlib Axes, optional
        Axes to draw on; a new figure is made when omitted.

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> square = [[0.5, 0, -0.5, 0], [0, 0.5, 0, -0.5], [1, 1, 1, 1]]
    >>> fig, ax = plot_cone_sections(0.5, {"square": square})
    >>> [t.get_text() for t in ax.get_legend().get_texts()]
    ['exact cone', 'square']
    >>> plt.close(fig)
    """
    mu = _non_negative(mu, "mu")
    level = _positive(level, "level")
    drawn = _pyramids(pyramids or {})
    if ax is None:
        fig, ax = plt.subplots(figsize=(5, 5))
    else:
        fig = ax.figure
    angle = np.linspace(0, 2 * np.pi, 361)
    radius = mu * level
    ax.plot(radius * np.cos(angle), radius * np.sin(angle), color="tab:blue", label="exact cone")
    for i, (label, edges) in enumerate(drawn.items()):
        color = _COLORS[i % len(_COLORS)]
        polygon = cone_section(edges, level=level)
        closed = np.vstack([polygon, polygon[:1]]) if len(polygon) else polygon
        ax.plot(closed[:, 0], closed[:, 1], color=color, label=label)
        reaching = edges[:, edges[2] > _MIN_F3]
        tips = level * reaching[:2] / reaching[2]
        ax.plot(tips[0], tips[1], marker="o", linestyle="none", color=color, markersize=4)
    ax.set(title=title, xlabel="$f_1$ (tangential)", ylabel="$f_2$ (tangential)")
    ax.set_aspect("equal")
    ax.legend(loc="upper right")
    return fig, ax
