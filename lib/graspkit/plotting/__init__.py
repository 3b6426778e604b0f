"""Figures that draw what they are given: the student's own results, right or wrong.

One module per kind of figure:

- :mod:`graspkit.plotting.lp` -- a 2-D linear program: feasible polygon, level lines, a point.
- :mod:`graspkit.plotting.scene` -- a 3-D grasp: the object, frames, forces and torques.
- :mod:`graspkit.plotting.cones` -- friction cones and the pyramids spanned by given edges.
- :mod:`graspkit.plotting.viewer` -- a 3-D figure the reader turns with the mouse (HTML canvas).

Importing this package imports matplotlib.
"""

from graspkit.plotting.cones import (
    cone_section,
    draw_friction_cone,
    draw_pyramid,
    plot_cone_sections,
    plot_friction_cones,
)
from graspkit.plotting.lp import plot_lp_2d
from graspkit.plotting.scene import (
    draw_box,
    draw_force,
    draw_frame,
    draw_torque,
    plot_grasp_scene,
    set_equal_axes,
)
from graspkit.plotting.viewer import Layer, rotatable_figure

__all__ = [
    "plot_lp_2d",
    "draw_box",
    "draw_force",
    "draw_frame",
    "draw_torque",
    "plot_grasp_scene",
    "set_equal_axes",
    "cone_section",
    "draw_friction_cone",
    "draw_pyramid",
    "plot_cone_sections",
    "plot_friction_cones",
    "Layer",
    "rotatable_figure",
]
