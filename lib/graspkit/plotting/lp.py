"""Drawing a linear program in two variables: feasible polygon, level lines, a point.

The point drawn is whatever the caller passes (typically the student's own
``solve_lp`` result); this module solves nothing.
"""

from __future__ import annotations

import itertools

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from graspkit.validation import as_matrix, as_vector

__all__ = ["feasible_polygon", "plot_lp_2d"]


def feasible_polygon(A: object, b: object, tol: float = 1e-9) -> np.ndarray:
    """Vertices of the bounded polygon ``{x in R^2 : A x <= b}``, counter-clockwise.

    Parameters
    ----------
    A : array_like, shape (m, 2)
    b : array_like, shape (m,)
    tol : float
        Slack allowed when deciding that an intersection point is feasible.

    Returns
    -------
    numpy.ndarray, shape (k, 2)
        The vertices; empty (shape (0, 2)) when the polygon is empty.

    Examples
    --------
    >>> square = feasible_polygon([[1, 0], [-1, 0], [0, 1], [0, -1]], [1, 0, 1, 0])
    >>> square.round(6).tolist()
    [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    """
    A = as_matrix(A, "A", shape=(None, 2))
    b = as_vector(b, "b", size=A.shape[0])
    points = []
    for i, j in itertools.combinations(range(A.shape[0]), 2):
        pair = A[[i, j]]
        if abs(np.linalg.det(pair)) < 1e-12:
            continue
        point = np.linalg.solve(pair, b[[i, j]])
        if np.all(A @ point <= b + tol * (1 + np.abs(b))):
            points.append(point)
    if not points:
        return np.zeros((0, 2))
    points = np.unique(np.round(points, 12), axis=0)
    centre = points.mean(axis=0)
    angles = np.arctan2(points[:, 1] - centre[1], points[:, 0] - centre[0])
    return points[np.argsort(angles)]


def plot_lp_2d(
    c: object,
    A: object,
    b: object,
    x: object | None = None,
    bounds: tuple[float, float, float, float] | None = None,
    ax: Axes | None = None,
    title: str = "A linear program in two variables",
) -> tuple[Figure, Axes]:
    """Draw ``min c^T x s.t. A x <= b`` in the plane, with the point ``x`` if given.

    Parameters
    ----------
    c : array_like, shape (2,)
        The cost vector; its level lines ``c^T x = const`` are drawn dashed.
    A, b : array_like, shapes (m, 2) and (m,)
        The inequality constraints. An unbounded region is cut to ``bounds``.
    x : array_like, shape (2,), optional
        A point to mark, e.g. your solver's answer.
    bounds : (xmin, xmax, ymin, ymax), optional
        The window; by default a margin around the polygon (or around ``x``).
    ax : matplotlib Axes, optional
        Where to draw; a new figure is made when omitted.
    title : str
        The figure title.

    Returns
    -------
    (Figure, Axes)

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> fig, ax = plot_lp_2d([-1, -1], [[1, 0], [0, 1], [-1, 0], [0, -1]], [1, 1, 0, 0], x=[1, 1])
    >>> ax.get_title()
    'A linear program in two variables'
    """
    c = as_vector(c, "c", size=2)
    A = as_matrix(A, "A", shape=(None, 2))
    b = as_vector(b, "b", size=A.shape[0])
    point = None if x is None else as_vector(x, "x", size=2)
    if bounds is None:
        bounds = _default_bounds(feasible_polygon(A, b), point)
    xmin, xmax, ymin, ymax = bounds
    window_A = np.vstack([A, [[1, 0], [-1, 0], [0, 1], [0, -1]]])
    window_b = np.concatenate([b, [xmax, -xmin, ymax, -ymin]])
    polygon = feasible_polygon(window_A, window_b)

    if ax is None:
        fig, ax = plt.subplots(figsize=(5, 5))
    else:
        fig = ax.figure
    grid_x, grid_y = np.meshgrid(np.linspace(xmin, xmax, 200), np.linspace(ymin, ymax, 200))
    levels = ax.contour(
        grid_x,
        grid_y,
        c[0] * grid_x + c[1] * grid_y,
        levels=8,
        colors="grey",
        linestyles="dashed",
        linewidths=0.8,
    )
    ax.clabel(levels, fontsize=7)
    if len(polygon):
        ax.fill(polygon[:, 0], polygon[:, 1], color="tab:blue", alpha=0.25, label="feasible set")
    if point is not None:
        ax.plot(
            *point,
            marker="*",
            markersize=14,
            color="tab:red",
            linestyle="none",
            label="x (your answer)",
        )
    ax.plot([], [], color="grey", linestyle="dashed", label=r"level lines of $c^T x$")
    ax.set(xlim=(xmin, xmax), ylim=(ymin, ymax), xlabel="$x_1$", ylabel="$x_2$", title=title)
    ax.set_aspect("equal")
    ax.legend(loc="best")
    return fig, ax


def _default_bounds(
    polygon: np.ndarray, point: np.ndarray | None
) -> tuple[float, float, float, float]:
    """A window around the polygon and the point, with a margin."""
    pts = [polygon] + ([point[None, :]] if point is not None else [])
    pts = np.vstack(pts) if any(len(p) for p in pts) else np.zeros((1, 2))
    low, high = pts.min(axis=0), pts.max(axis=0)
    margin = 0.2 * max(float(np.max(high - low)), 1.0)
    return (low[0] - margin, high[0] + margin, low[1] - margin, high[1] + margin)
