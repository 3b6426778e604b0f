"""Interactive explorers: sliders that redraw a figure of the student's own functions.

What lives here: :class:`Explorer` (ipywidgets sliders, a status line and a figure that
follows them), :func:`cone_explorer` (the exact friction cone against the pyramid that a
given ``pyramid_edges`` spans, as mu, gamma and n change) and :func:`grasp_explorer` (a
two-finger grasp of the cube whose contacts move on two opposite faces and whose normals
tilt about axes of the student's choice, judged by given force-closure tests, with given
minimum-norm contact forces drawn inside their cones).

What does not live here: edges, grasp maps, force-closure tests or contact forces. Each
is a callable that the notebook passes in (the student's own) and that is called with the
slider values. When one raises (``NotImplementedError`` before its exercise is done, a
``ValueError`` for an infeasible problem...) or returns something the figure cannot use,
the figure and the status line say so; nothing is raised into the notebook.

The figure is a plain PNG output, displayed with a display id and replaced in place when
a slider is released, so a notebook executed and saved (or exported to HTML) shows the
figure of the initial slider values even where no kernel runs.

Examples
--------
>>> import matplotlib
>>> matplotlib.use("Agg")
>>> def pyramid_edges(mu, n):
...     raise NotImplementedError
>>> explorer = cone_explorer(pyramid_edges)
>>> sorted(explorer.controls)
['mu', 'n']
>>> print(explorer.message)
pyramid_edges raised NotImplementedError (write it in its exercise first)
>>> explorer.set(mu=0.8)
>>> explorer.values["mu"], explorer.updates
(0.8, 2)
"""

from __future__ import annotations

import dis
import functools
import html
import inspect
import io
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field

import ipywidgets as widgets
import numpy as np
from IPython.display import Image, display
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d import Axes3D
from numpy.typing import ArrayLike

from graspkit.checks import quiet
from graspkit.contacts import contact_frame
from graspkit.plotting.cones import cone_section, plot_cone_sections, plot_friction_cones
from graspkit.plotting.scene import draw_box, draw_force, draw_frame, set_equal_axes
from graspkit.shapes import Box
from graspkit.spatial import rotation_about
from graspkit.validation import as_float_array, as_vector

__all__ = ["Explorer", "cone_explorer", "grasp_explorer", "tilt_axis", "GRAVITY"]

GRAVITY = (0.0, 0.0, -1.0, 0.0, 0.0, 0.0)
"""The default external wrench: the cube's weight, 1 N straight down at its centre."""

_OFF_CIRCLE_RTOL = 1e-6  # a tip farther out than mu (1 + this) lies outside the circle
_SLIDER = {"continuous_update": False, "style": {"description_width": "8em"}}
_FACES = ("-y", "+y")  # the two fingers press on these opposite faces of the cube


class Explorer:
    """Sliders, a status line and a figure redrawn from the sliders' values.

    Parameters
    ----------
    title : str
        The heading above the sliders and the figure's title.
    controls : mapping of str to ipywidgets value widgets
        The sliders; each is passed to ``draw`` as the keyword argument of its name.
    draw : callable
        ``draw(figure, **values) -> list of str``: draws on the cleared ``figure`` and
        returns the status lines (verdicts, or what went wrong).
    figsize : tuple of float, optional
        The figure's size in inches.
    dpi : float, optional
        The resolution of the PNG.

    Attributes
    ----------
    figure : matplotlib.figure.Figure
        The figure (not managed by pyplot, so it never shows twice).
    message : str
        The status lines of the last drawing, joined by newlines.
    png : bytes
        The last drawing as PNG.
    updates : int
        How many times the figure has been drawn.
    widget : ipywidgets.VBox
        The heading, the sliders and the status line.
    """

    def __init__(
        self,
        title: str,
        controls: Mapping[str, widgets.ValueWidget],
        draw: Callable[..., list[str]],
        *,
        figsize: tuple[float, float] = (11.0, 4.8),
        dpi: float = 80,
    ) -> None:
        self.title = title
        self.controls = dict(controls)
        self.figure = Figure(figsize=figsize, dpi=dpi)
        self.status = widgets.HTML()
        heading = widgets.HTML(f"<b>{html.escape(title)}</b>")
        self.widget = widgets.VBox([heading, *self.controls.values(), self.status])
        self.message = ""
        self.png = b""
        self.updates = 0
        self._draw = draw
        self._handle = None
        self._holding = False
        for control in self.controls.values():
            control.observe(self._changed, names="value")
        self.update()

    @property
    def values(self) -> dict[str, object]:
        """The current value of every slider, by name."""
        return {name: control.value for name, control in self.controls.items()}

    def set(self, **values: object) -> None:
        """Move the named sliders (as a student would), then redraw once.

        Raises
        ------
        KeyError
            If a name is not one of :attr:`controls`.
        """
        unknown = sorted(set(values) - set(self.controls))
        if unknown:
            raise KeyError(
                f"values: no slider named {unknown}; the sliders are {list(self.controls)}"
            )
        self._holding = True
        try:
            for name, value in values.items():
                self.controls[name].value = value
        finally:
            self._holding = False
        self.update()

    def _changed(self, change: dict) -> None:
        if not self._holding:
            self.update()

    def update(self) -> None:
        """Redraw the figure from the sliders and refresh the status line and the output."""
        self.figure.clear()
        try:
            lines = list(self._draw(self.figure, **self.values))
        except Exception as error:  # whatever went wrong, the figure says it
            self.figure.clear()
            lines = [f"the figure could not be drawn: {_reason(error)}"]
        self.message = "\n".join(lines)
        self.status.value = "<br>".join(html.escape(line) for line in lines)
        self.figure.suptitle(self.title)
        self.figure.text(0.01, 0.01, self.message, ha="left", va="bottom", fontsize=9)
        self.figure.subplots_adjust(bottom=0.08 + 0.045 * len(lines), top=0.86, wspace=0.3)
        buffer = io.BytesIO()
        self.figure.savefig(buffer, format="png")
        self.png = buffer.getvalue()
        self.updates += 1
        if self._handle is not None:
            self._handle.update(Image(data=self.png))

    def _ipython_display_(self) -> None:
        """Show the sliders, then the figure as a PNG output that later drawings replace."""
        display(self.widget)
        self._handle = display(Image(data=self.png), display_id=True)


def _reason(error: BaseException) -> str:
    text = str(error)
    return f"{type(error).__name__}: {text}" if text else type(error).__name__


def _name_of(name: str, function: Callable, raised: bool = False) -> str:
    """The name to report for ``function``: its own, or ``name``, the explorer's for it.

    A wrapper without a name of its own that ``raised`` reports the function it wraps,
    where the failure comes from: a :func:`functools.partial` its ``func``, a lambda the
    first function its body names (the notebook passes ``lambda G, mu, gamma:
    is_force_closure(G, mu, gamma, N)``, whose errors are ``is_force_closure``'s).
    """
    own = getattr(function, "__name__", "")
    if own.isidentifier():
        return own
    if raised and isinstance(function, functools.partial):
        return _name_of(name, function.func, raised)
    if raised and own == "<lambda>":
        return next(_functions_named_in(function), name)
    return name


def _functions_named_in(function: Callable) -> Iterator[str]:
    """The functions that the body of ``function`` names, in order of appearance."""
    code = function.__code__
    cells = dict(zip(code.co_freevars, function.__closure__ or (), strict=True))
    for instruction in dis.get_instructions(code):
        if instruction.opname == "LOAD_GLOBAL":
            value = function.__globals__.get(instruction.argval)
        elif instruction.opname == "LOAD_DEREF" and instruction.argval in cells:
            value = cells[instruction.argval].cell_contents
        else:
            continue
        if inspect.isfunction(value) or inspect.isbuiltin(value):
            yield instruction.argval


def _call(name: str, function: Callable | None, args: Sequence, expect: Callable):
    """Call a given function quietly: ``(value, None)``, or ``(None, why not)``.

    ``name`` is the explorer's name for the function, reported when the function has
    no name of its own and, if it raised, wraps no named function (see :func:`_name_of`).
    """
    if function is None:
        return None, f"{name}: not given"
    try:
        with quiet(prints=False):
            value = function(*args)
    except NotImplementedError as error:
        hint = f": {error}" if str(error) else " (write it in its exercise first)"
        return None, f"{_name_of(name, function, raised=True)} raised NotImplementedError{hint}"
    except Exception as error:  # a student's function may fail in any way; say how
        return None, f"{_name_of(name, function, raised=True)} raised {_reason(error)}"
    try:
        return expect(value), None
    except (TypeError, ValueError) as error:
        return None, f"{_name_of(name, function)} returned {error}"


def _edges_of(rows: int) -> Callable[[object], np.ndarray]:
    def expect(value: object) -> np.ndarray:
        array = as_float_array(value, "its result")
        if array.ndim != 2 or array.shape[0] != rows or array.shape[1] == 0:
            raise ValueError(
                f"an array of shape {array.shape}; the figure needs the edges as the "
                f"columns of a {rows} x m array"
            )
        return array

    return expect


def _matrix_of(shape: tuple[int, int]) -> Callable[[object], np.ndarray]:
    def expect(value: object) -> np.ndarray:
        array = as_float_array(value, "its result")
        if array.shape != shape:
            raise ValueError(f"shape {array.shape}; expected {shape[0]} x {shape[1]}")
        return array

    return expect


def _vector_of(size: int) -> Callable[[object], np.ndarray]:
    def expect(value: object) -> np.ndarray:
        array = as_float_array(value, "its result")
        if array.size != size:
            raise ValueError(f"shape {array.shape}; expected {size} numbers")
        return array.reshape(size)

    return expect


def _verdict(value: object) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"a {type(value).__name__}; expected True or False")
    return bool(value)


def _yes_no(verdict: bool) -> str:
    return "yes" if verdict else "no"


def _polygon_area(polygon: np.ndarray) -> float:
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * abs(float(x @ np.roll(y, -1) - y @ np.roll(x, -1)))


def _describe_pyramid(edges: np.ndarray, mu: float, n: int) -> str:
    reaching = edges[:, edges[2] > 0]
    count = edges.shape[1]
    if reaching.shape[1] == 0:
        return f"pyramid_edges(mu, {n}): none of its {count} edges has f3 > 0"
    tips = reaching[:2] / reaching[2]
    outside = int(np.sum(np.hypot(*tips) > mu * (1 + _OFF_CIRCLE_RTOL)))
    share = _polygon_area(cone_section(edges)) / (np.pi * mu**2)
    line = f"pyramid_edges(mu, {n}): {count} edges, the section covers {100 * share:.1f}%"
    line += " of the circle"
    if outside:
        line += f"; {outside} of the tips lie outside the circle"
    return line


def _draw_torsion(ax, mu: float, gamma: float, edges: np.ndarray | None) -> str | None:
    """The soft-finger cone at f3 = 1 seen in (|(f1, f2)|, f4): the exact one is a rectangle."""
    rectangle = np.array([[0, -gamma], [mu, -gamma], [mu, gamma], [0, gamma], [0, -gamma]])
    ax.plot(rectangle[:, 0], rectangle[:, 1], color="tab:blue", label="exact cone")
    line = None
    if edges is not None:
        reaching = edges[:, edges[2] > 0]
        tangential = np.hypot(reaching[0], reaching[1]) / reaching[2]
        torsion = reaching[3] / reaching[2]
        ax.plot(tangential, torsion, "o", color="tab:orange", label="your edges")
        if torsion.size:
            line = (
                f"soft_finger_edges(mu, gamma, n): {edges.shape[1]} edges, torsion f4/f3 from "
                f"{torsion.min():.2f} to {torsion.max():.2f} (gamma = {gamma:.2f})"
            )
    span = max(mu, 0.1) * 1.3
    ax.set(
        xlim=(-0.1 * span, span),
        ylim=(-1.5 * max(gamma, 0.05), 1.5 * max(gamma, 0.05)),
        title="Soft finger at $f_3 = 1$",
        xlabel="$|(f_1, f_2)|$ (tangential)",
        ylabel="$f_4$ (torsion)",
    )
    ax.legend(loc="upper left", fontsize=8)
    return line


def cone_explorer(
    pyramid_edges: Callable[[float, int], ArrayLike],
    soft_finger_edges: Callable[[float, float, int], ArrayLike] | None = None,
    *,
    mu: float = 0.5,
    gamma: float = 0.2,
    n: int = 6,
) -> Explorer:
    """Explore the exact friction cone against the pyramid of the given edges.

    Sliders: the friction coefficient ``mu``, the number of edges ``n`` and, when
    ``soft_finger_edges`` is given, the torsion coefficient ``gamma``. The figure shows
    the exact cone and the pyramid spanned by ``pyramid_edges(mu, n)`` in 3-D, their
    level sets at ``f3 = 1`` (the polygon against the circle) and, for a soft finger,
    ``soft_finger_edges(mu, gamma, n)`` against the exact bounds ``|(f1, f2)| <= mu``,
    ``|f4| <= gamma`` at ``f3 = 1``.

    Parameters
    ----------
    pyramid_edges : callable
        ``pyramid_edges(mu, n)`` returning the edges as the columns of a 3 x m array.
    soft_finger_edges : callable, optional
        ``soft_finger_edges(mu, gamma, n)`` returning the edges as columns of a 4 x m array.
    mu, gamma, n : optional
        The sliders' initial values.

    Returns
    -------
    Explorer
        Displayed when it is the last expression of a cell.
    """
    controls: dict[str, widgets.ValueWidget] = {
        "mu": widgets.FloatSlider(
            value=mu, min=0.05, max=1.5, step=0.05, description="mu (friction)", **_SLIDER
        ),
        "n": widgets.IntSlider(value=n, min=3, max=16, description="n (edges)", **_SLIDER),
    }
    if soft_finger_edges is not None:
        controls["gamma"] = widgets.FloatSlider(
            value=gamma, min=0.0, max=0.5, step=0.02, description="gamma (torsion)", **_SLIDER
        )

    def draw(figure: Figure, mu: float, n: int, gamma: float | None = None) -> list[str]:
        panels = 2 if soft_finger_edges is None else 3
        ax3d = figure.add_subplot(1, panels, 1, projection="3d")
        ax2d = figure.add_subplot(1, panels, 2)
        edges, problem = _call("pyramid_edges", pyramid_edges, (mu, n), _edges_of(3))
        pyramids = {} if edges is None else {f"your pyramid, n = {n}": edges}
        plot_friction_cones(mu, pyramids, ax=ax3d, title=f"Cone of mu = {mu:.2f}")
        ax3d.legend(loc="upper left", fontsize=8)
        plot_cone_sections(mu, pyramids, ax=ax2d, title="Level set $f_3 = 1$")
        ax2d.legend(loc="upper right", fontsize=8)
        lines = [problem or _describe_pyramid(edges, mu, n)]
        if soft_finger_edges is not None:
            soft, problem = _call(
                "soft_finger_edges", soft_finger_edges, (mu, gamma, n), _edges_of(4)
            )
            line = _draw_torsion(figure.add_subplot(1, 3, 3), mu, gamma, soft)
            lines.append(problem or line or "soft_finger_edges: no edge has f3 > 0")
        return lines

    return Explorer("The friction cone and its pyramid", controls, draw, figsize=(12.0, 4.8))


def _draw_cone_at(ax: Axes3D, R: np.ndarray, p: np.ndarray, mu: float, height: float) -> None:
    """The exact cone of ``mu`` of the contact frame ``(R, p)``, in the object frame."""
    angle, t = np.meshgrid(np.linspace(0, 2 * np.pi, 41), np.linspace(0, height, 2))
    local = np.stack([mu * t * np.cos(angle), mu * t * np.sin(angle), t])
    world = np.einsum("ij,jab->iab", R, local) + p[:, None, None]
    ax.plot_surface(*world, color="tab:blue", alpha=0.15, linewidth=0, label="friction cone")


def tilt_axis(axis: float) -> np.ndarray:
    """The unit axis in the plane of the y faces at ``axis`` degrees from x towards z.

    Examples
    --------
    >>> tilt_axis(0.0), tilt_axis(90.0).round(12)
    (array([1., 0., 0.]), array([0., 0., 1.]))
    """
    angle = np.radians(axis)
    return np.array([np.cos(angle), 0.0, np.sin(angle)])


def _contact_frames(
    box: Box,
    x1: float,
    z1: float,
    tilt1: float,
    axis1: float,
    x2: float,
    z2: float,
    tilt2: float,
    axis2: float,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The two contact frames: points on the faces -y and +y, normals tilted.

    Each normal is tilted by ``tilt`` degrees about :func:`tilt_axis` of ``axis``.
    """
    frames = []
    placements = ((_FACES[0], x1, z1, tilt1, axis1), (_FACES[1], x2, z2, tilt2, axis2))
    for face, x, z, tilt, axis in placements:
        point = box.surface_point(face, (z, x))  # face coordinates (u, v) = (z, x) on y faces
        normal = rotation_about(tilt_axis(axis), np.radians(tilt)) @ box.inward_normal(face)
        # the x hint keeps the tangent axes turning smoothly with the sliders
        frames.append(contact_frame(point, normal, tangent_hint=[1.0, 0.0, 0.0]))
    return frames


def _draw_forces_bars(ax, forces: np.ndarray | None) -> None:
    labels = ["$f_1$", "$f_2$", "$f_3$", "$f_4$"]
    positions = np.arange(4)
    if forces is not None:
        for i, offset in enumerate((-0.2, 0.2)):
            ax.bar(positions + offset, forces[4 * i : 4 * i + 4], width=0.4, label=f"C{i + 1}")
        ax.legend(loc="upper right", fontsize=8)
    ax.axhline(0.0, color="black", linewidth=0.8)
    ax.set_xticks(positions, labels)
    ax.set(title="Contact forces (contact frames)", xlabel="component", ylabel="force")


def _slider(value: float, low: float, high: float, step: float, description: str):
    return widgets.FloatSlider(
        value=value, min=low, max=high, step=step, description=description, **_SLIDER
    )


def _draw_contacts(ax: Axes3D, box: Box, frames: list, mu: float) -> None:
    """The cube, each contact's frame and exact cone, and the line between the contacts."""
    draw_box(ax, box, label="cube")
    for i, (R, p) in enumerate(frames):
        draw_frame(ax, R, p, length=0.4, label=f"C{i + 1}")
        _draw_cone_at(ax, R, p, mu, height=0.8)
    (_, p1), (_, p2) = frames
    ax.plot(*np.column_stack([p1, p2]), "k--", linewidth=1, label="line between contacts")


def _draw_force_arrows(ax: Axes3D, frames: list, forces, wrench: np.ndarray) -> None:
    """The contact forces (when there are any) and the external force, on one scale."""
    arrows = []
    if forces is not None:
        arrows = [R @ forces[4 * i : 4 * i + 3] for i, (R, _) in enumerate(frames)]
    longest = max([np.linalg.norm(wrench[:3]), *map(np.linalg.norm, arrows)])
    scale = 0.8 / longest if longest > 0 else 1.0
    for (_, p), arrow in zip(frames, arrows, strict=False):
        if np.linalg.norm(arrow) > 0:
            draw_force(ax, p, arrow, scale=scale, label="contact force")
    if np.linalg.norm(wrench[:3]) > 0:
        draw_force(ax, [0, 0, 0], wrench[:3], scale=scale, color="black", label="external force")


def _finish_scene(ax: Axes3D) -> None:
    """Title, axis labels, one legend entry per label, equal axes."""
    ax.set(title="Grasp (arrows scaled)", xlabel="x", ylabel="y", zlabel="z")
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    ax.legend(unique.values(), unique.keys(), loc="upper left", fontsize=7)
    set_equal_axes(ax)


@dataclass(frozen=True)
class _Grasp:
    """The notebook's functions that :func:`grasp_explorer` calls, and how it draws them."""

    grasp_map_of: Callable
    is_force_closure: Callable | None
    two_finger_test: Callable | None
    min_norm_forces: Callable | None
    exact_test: Callable | None
    box: Box = field(default_factory=lambda: Box.cube(1.0))

    def verdicts(self, G, frames: list, mu: float, gamma: float) -> list[str]:
        """One line per force-closure test: its verdict, or why there is none."""
        lines = []
        tests = [("is_force_closure", self.is_force_closure, "the LP test (pyramids)")]
        if self.exact_test is not None:
            tests.append(("exact_test", self.exact_test, "the exact cones"))
        for name, test, label in tests:
            verdict, problem = (None, f"force closure by {label}: needs the grasp map")
            if G is not None:
                verdict, problem = _call(name, test, (G, mu, gamma), _verdict)
            lines.append(problem or f"force closure by {label}: {_yes_no(verdict)}")
        two, problem = _call("two_finger_test", self.two_finger_test, (frames, mu), _verdict)
        lines.append(problem or f"the two-finger condition (sufficient): {_yes_no(two)}")
        return lines

    def forces(self, G, wrench: np.ndarray, mu: float, gamma: float):
        """The minimum-norm contact forces and ``None``, or ``None`` and why there are none."""
        if G is None:
            return None, "minimum-norm contact forces: need the grasp map"
        return _call("min_norm_forces", self.min_norm_forces, (G, wrench, mu, gamma), _vector_of(8))

    def draw(
        self, figure: Figure, mu: float, gamma: float, wrench: np.ndarray, **placement: float
    ) -> list[str]:
        """The grasp scene and the force bars for one setting of the sliders; status lines."""
        frames = _contact_frames(self.box, **placement)
        grid = figure.add_gridspec(1, 2, width_ratios=(1.5, 1.0))
        ax = figure.add_subplot(grid[0], projection="3d")
        bars = figure.add_subplot(grid[1])
        _draw_contacts(ax, self.box, frames, mu)
        G, problem = _call("grasp_map_of", self.grasp_map_of, (frames,), _matrix_of((6, 8)))
        lines = ([problem] if problem else []) + self.verdicts(G, frames, mu, gamma)
        forces, problem = self.forces(G, wrench, mu, gamma)
        _draw_force_arrows(ax, frames, forces, wrench)
        if forces is None:
            lines.append(problem)
        else:
            residual = np.linalg.norm(G @ forces + wrench)
            lines.append(
                f"minimum-norm contact forces: |f| = {np.linalg.norm(forces):.3g}, "
                f"|G f + w| = {residual:.1e}"
            )
        _draw_forces_bars(bars, forces)
        _finish_scene(ax)
        return lines


def grasp_explorer(
    grasp_map_of: Callable[[list[tuple[np.ndarray, np.ndarray]]], ArrayLike],
    is_force_closure: Callable[[np.ndarray, float, float], bool] | None = None,
    two_finger_test: Callable[[list[tuple[np.ndarray, np.ndarray]], float], bool] | None = None,
    min_norm_forces: Callable[[np.ndarray, np.ndarray, float, float], ArrayLike] | None = None,
    *,
    exact_test: Callable[[np.ndarray, float, float], bool] | None = None,
    mu: float = 0.5,
    gamma: float = 0.1,
    wrench: ArrayLike = GRAVITY,
) -> Explorer:
    """Explore a grasp of the cube of side 2 by two soft fingers on its faces -y and +y.

    Sliders move each contact on its face (``x1, z1`` on -y, ``x2, z2`` on +y), tilt
    each contact normal by ``tilt1``, ``tilt2`` degrees (0 is the face's inward normal)
    about an axis in the face at ``axis1``, ``axis2`` degrees from the object's x axis
    towards its z axis (0: about x, 90: about z; see :func:`tilt_axis`), and set ``mu``
    and ``gamma``. Tilting the two normals about different axes makes them skew to the
    segment between the contacts, where the two-finger condition is sufficient but no
    longer necessary. For every setting the figure shows the contact frames, their exact
    friction cones, the line between the contacts, the external force, the verdicts of
    the force-closure tests and the minimum-norm contact forces that balance ``wrench``
    (``G f = -wrench``), drawn as arrows that start at the contacts and point along the
    forces applied to the cube.

    Every callable is the notebook's own; the explorer only calls them:

    - ``grasp_map_of(frames)``: the 6 x 8 grasp map of the soft-finger contacts with
      frames ``[(R_oc1, p_oc1), (R_oc2, p_oc2)]`` (built with ``contact_frame``);
    - ``is_force_closure(G, mu, gamma)``: True or False (the LP with pyramids);
    - ``two_finger_test(frames, mu)``: True or False (the two-finger condition);
    - ``min_norm_forces(G, wrench, mu, gamma)``: the 8 stacked contact forces
      ``(f1, f2, f3, f4)`` of both contacts, in their contact frames;
    - ``exact_test(G, mu, gamma)``: True or False, force closure with the round cones.

    Parameters
    ----------
    grasp_map_of, is_force_closure, two_finger_test, min_norm_forces : callable
        As above; all but ``grasp_map_of`` may be None (reported as not given).
    exact_test : callable, optional
        As above; when None its line is left out.
    mu, gamma : float, optional
        The initial friction coefficient and torsion coefficient (a length, in units
        of the cube's half-side), both sliders.
    wrench : array_like, shape (6,), optional
        The external wrench ``(f, tau)`` at the object's origin; the cube's weight of
        1 N by default.

    Returns
    -------
    Explorer
        Displayed when it is the last expression of a cell.
    """
    wrench = as_vector(wrench, "wrench", size=6)
    grasp = _Grasp(grasp_map_of, is_force_closure, two_finger_test, min_norm_forces, exact_test)
    controls = {
        "x1": _slider(0.0, -0.9, 0.9, 0.05, "C1 at x"),
        "z1": _slider(0.0, -0.9, 0.9, 0.05, "C1 at z"),
        "tilt1": _slider(0.0, -60.0, 60.0, 1.0, "C1 tilt (deg)"),
        "axis1": _slider(0.0, 0.0, 180.0, 15.0, "C1 tilt axis (deg)"),
        "x2": _slider(0.0, -0.9, 0.9, 0.05, "C2 at x"),
        "z2": _slider(0.0, -0.9, 0.9, 0.05, "C2 at z"),
        "tilt2": _slider(0.0, -60.0, 60.0, 1.0, "C2 tilt (deg)"),
        "axis2": _slider(0.0, 0.0, 180.0, 15.0, "C2 tilt axis (deg)"),
        "mu": _slider(mu, 0.05, 1.5, 0.05, "mu (friction)"),
        "gamma": _slider(gamma, 0.0, 0.3, 0.01, "gamma (torsion)"),
    }
    draw = functools.partial(grasp.draw, wrench=wrench)
    return Explorer("A two-finger grasp of the cube", controls, draw, figsize=(11.0, 5.5))
