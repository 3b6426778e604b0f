"""3-D scenes of a grasp: the object, contact frames, forces and torques, as given.

What lives here: drawing primitives for a matplotlib 3-D axes (:func:`draw_box`,
:func:`draw_frame`, :func:`draw_force`, :func:`draw_torque`), :func:`set_equal_axes`, and
:func:`plot_grasp_scene`, which puts them together in a titled, labelled figure with a
legend.

What does not live here: computing frames, wrenches or contact forces. Every function
draws exactly what it is given (the student's own results, right or wrong): a frame with
a reflected or skewed ``R`` is drawn as it is, so the figure shows the mistake.

Colours: frame axes x, y, z are red, green, blue; forces are magenta single-headed
arrows; torques are orange double-headed arrows (the axis by the right-hand rule).

Arrows (the kit's one convention, ``docs/conventions.md``): a force arrow **starts at its
point of application** and points along the force **applied to the object**, so a finger
pressing on a face is an arrow from the contact point into the object; a torque arrow
starts at the point it is drawn at.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d import Axes3D
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection
from numpy.typing import ArrayLike

from graspkit.shapes import FACES, Box
from graspkit.validation import as_float_array, as_matrix, as_vector

__all__ = [
    "draw_box",
    "draw_frame",
    "draw_force",
    "draw_torque",
    "set_equal_axes",
    "plot_grasp_scene",
]

FRAME_COLORS = ("red", "green", "blue")
FORCE_COLOR = "magenta"
TORQUE_COLOR = "darkorange"
_HEAD = 0.15  # arrow head length as a fraction of the arrow


def _vector3(value: object, name: str) -> np.ndarray:
    """Return a 3-vector; a 3 x 1 column or 1 x 3 row (e.g. a sympy Matrix) is flattened."""
    array = as_float_array(value, name)
    if array.shape in ((3, 1), (1, 3)):
        array = array.ravel()
    return as_vector(array, name, size=3)


def _positive(value: object, name: str) -> float:
    number = as_float_array(value, name)
    if number.ndim != 0 or number <= 0:
        raise ValueError(f"{name}: expected a positive number, got {np.ravel(number).tolist()}")
    return float(number)


def _check_3d(ax: object) -> Axes3D:
    if not isinstance(ax, Axes3D):
        raise TypeError(f"ax: expected a 3-D axes (projection='3d'), got {type(ax).__name__}")
    return ax


def _arrow(ax: Axes3D, tail: np.ndarray, vector: np.ndarray, **style: object) -> Line3DCollection:
    """Draw one arrow and widen the data limits to hold its tip (quiver does not)."""
    arrow = ax.quiver(*tail, *vector, arrow_length_ratio=_HEAD, **style)
    ends = np.array([tail, tail + vector])
    ax.auto_scale_xyz(ends[:, 0], ends[:, 1], ends[:, 2], had_data=True)
    return arrow


def draw_box(
    ax: Axes3D, box: Box, *, color: str = "tab:gray", alpha: float = 0.15, label: str = "object"
) -> Poly3DCollection:
    """Draw ``box`` as six translucent faces with dark edges.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.Axes3D
        The axes to draw on.
    box : Box
        The object, in the object frame.
    color : str, optional
        Face colour.
    alpha : float, optional
        Face opacity.
    label : str, optional
        Legend label.

    Returns
    -------
    mpl_toolkits.mplot3d.art3d.Poly3DCollection
    """
    _check_3d(ax)
    if not isinstance(box, Box):
        raise TypeError(f"box: expected a graspkit.shapes.Box, got {type(box).__name__}")
    faces = Poly3DCollection(
        [box.face_vertices(face) for face in FACES],
        facecolor=color,
        edgecolor="black",
        linewidth=0.8,
        alpha=alpha,
        label=label,
    )
    ax.add_collection3d(faces)
    corners = box.vertices()
    ax.auto_scale_xyz(corners[:, 0], corners[:, 1], corners[:, 2], had_data=True)
    return faces


def draw_frame(
    ax: Axes3D, R: ArrayLike, p: ArrayLike, length: float = 1.0, label: str | None = None
) -> list[Line3DCollection]:
    """Draw the frame ``(R, p)``: its x, y, z axes as red, green, blue arrows from ``p``.

    ``R`` is drawn as given (its columns are the arrows), even if it is not a rotation.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.Axes3D
        The axes to draw on.
    R : array_like, shape (3, 3)
        The frame's axes as columns.
    p : array_like, shape (3,)
        The frame's origin.
    length : float, optional
        The length of a unit axis arrow.
    label : str, optional
        Text written next to the origin, e.g. ``"C1"``.

    Returns
    -------
    list of Line3DCollection
        The x, y and z arrows (legend labels ``"x axis"``, ``"y axis"``, ``"z axis"``).
    """
    _check_3d(ax)
    R = as_matrix(R, "R", shape=(3, 3))
    p = _vector3(p, "p")
    length = _positive(length, "length")
    arrows = [
        _arrow(ax, p, length * R[:, i], color=color, label=f"{name} axis")
        for i, (name, color) in enumerate(zip("xyz", FRAME_COLORS, strict=True))
    ]
    if label is not None:
        ax.text(*(p - 0.15 * length * R.sum(axis=1)), str(label), color="black")
    return arrows


def draw_force(
    ax: Axes3D,
    point: ArrayLike,
    force: ArrayLike,
    *,
    scale: float = 1.0,
    color: str = FORCE_COLOR,
    label: str = "force",
) -> Line3DCollection:
    """Draw ``force`` as an arrow from ``point`` to ``point + scale * force``.

    ``force`` is the force applied to the object at ``point``: the arrow starts at the
    point of application and its head shows the direction the object is pushed.

    Returns
    -------
    Line3DCollection
        The arrow.
    """
    _check_3d(ax)
    point = _vector3(point, "point")
    force = _vector3(force, "force")
    return _arrow(ax, point, _positive(scale, "scale") * force, color=color, label=label)


def draw_torque(
    ax: Axes3D,
    point: ArrayLike,
    torque: ArrayLike,
    *,
    scale: float = 1.0,
    color: str = TORQUE_COLOR,
    label: str = "torque",
) -> list[Line3DCollection]:
    """Draw ``torque`` as a double-headed arrow from ``point`` along ``scale * torque``.

    Returns
    -------
    list of Line3DCollection
        The arrow and its second head.
    """
    _check_3d(ax)
    point = _vector3(point, "point")
    vector = _positive(scale, "scale") * _vector3(torque, "torque")
    first = _arrow(ax, point, vector, color=color, label=label, linewidth=2)
    # a shorter arrow with the same head length puts a second head just behind the first
    second = ax.quiver(
        *point, *(0.85 * vector), arrow_length_ratio=_HEAD / 0.85, color=color, linewidth=2
    )
    return [first, second]


def set_equal_axes(ax: Axes3D) -> None:
    """Give the three axes the same scale: a cube around the current data limits."""
    _check_3d(ax)
    limits = np.array([ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()])
    centre = limits.mean(axis=1)
    radius = max(float(np.max(limits[:, 1] - limits[:, 0])) / 2, 1e-9)
    ax.set_xlim3d(centre[0] - radius, centre[0] + radius)
    ax.set_ylim3d(centre[1] - radius, centre[1] + radius)
    ax.set_zlim3d(centre[2] - radius, centre[2] + radius)
    ax.set_box_aspect((1, 1, 1))


def _items(entries: Sequence[Sequence[object]], name: str, sizes: tuple[int, ...]) -> list:
    items = list(entries)
    for i, item in enumerate(items):
        if not isinstance(item, tuple | list) or len(item) not in sizes:
            expected = "(R, p) or (R, p, label)" if name == "frames" else "a pair (point, vector)"
            raise ValueError(f"{name}[{i}]: expected {expected}, got {item!r}")
    return items


def plot_grasp_scene(
    box: Box | None = None,
    *,
    frames: Sequence[Sequence[object]] = (),
    forces: Sequence[Sequence[object]] = (),
    torques: Sequence[Sequence[object]] = (),
    title: str = "Grasp scene",
    frame_length: float | None = None,
    force_scale: float = 1.0,
    ax: Axes3D | None = None,
) -> tuple[Figure, Axes3D]:
    """Draw a grasp: the object, contact frames, forces and torques, in the object frame.

    Parameters
    ----------
    box : Box, optional
        The object.
    frames : sequence of (R, p) or (R, p, label), optional
        Frames to draw, e.g. the contact frames ``(R_oc, p_oc)``.
    forces : sequence of (point, force), optional
        Forces applied to the object, each drawn as an arrow that starts at its point of
        application and points along the force.
    torques : sequence of (point, torque), optional
        Torques, each drawn from its point.
    title : str, optional
        The figure title.
    frame_length : float, optional
        Length of the frame arrows; half the box's smallest half extent by default.
    force_scale : float, optional
        Drawing scale of forces and torques (length per unit of force or torque).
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
    >>> from graspkit.shapes import Box
    >>> fig, ax = plot_grasp_scene(
    ...     Box.cube(1.0),
    ...     frames=[(np.eye(3), [0, 0, -1], "C1")],
    ...     forces=[([0, 0, -1], [0, 0, 1])],
    ...     title="One finger below the cube",
    ... )
    >>> ax.get_title()
    'One finger below the cube'
    >>> [text.get_text() for text in ax.get_legend().get_texts()]
    ['object', 'x axis', 'y axis', 'z axis', 'force']
    >>> plt.close(fig)
    """
    frames = _items(frames, "frames", (2, 3))
    forces = _items(forces, "forces", (2,))
    torques = _items(torques, "torques", (2,))
    if ax is None:
        fig = plt.figure()
        ax = fig.add_subplot(projection="3d")
    else:
        fig = _check_3d(ax).figure
    if box is not None:
        draw_box(ax, box)
    if frame_length is None:
        frame_length = 0.5 * min(box.half_extents) if box is not None else 1.0
    for R, p, *label in frames:
        draw_frame(ax, R, p, length=frame_length, label=label[0] if label else None)
    for point, force in forces:
        draw_force(ax, point, force, scale=force_scale)
    for point, torque in torques:
        draw_torque(ax, point, torque, scale=force_scale)
    ax.set_title(title)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))  # one entry per label, in first-drawn order
    if unique:
        ax.legend(unique.values(), unique.keys(), loc="upper left")
    set_equal_axes(ax)
    return fig, ax
