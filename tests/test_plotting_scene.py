import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
import sympy
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

from graspkit.contacts import contact_frame
from graspkit.plotting.scene import (
    draw_box,
    draw_force,
    draw_frame,
    draw_torque,
    plot_grasp_scene,
    set_equal_axes,
)
from graspkit.shapes import Box

matplotlib.use("Agg")  # no window: switch before any figure is made


@pytest.fixture
def ax():
    fig = plt.figure()
    yield fig.add_subplot(projection="3d")
    plt.close(fig)


def arrows(ax):
    return [c for c in ax.collections if isinstance(c, Line3DCollection)]


def test_draw_box_adds_six_faces(ax):
    faces = draw_box(ax, Box((1.0, 2.0, 3.0)))
    assert isinstance(faces, Poly3DCollection)
    ax.figure.canvas.draw()  # 3-D collections project their paths when drawn
    assert len(faces.get_paths()) == 6
    assert faces.get_label() == "object"


def test_draw_frame_draws_red_green_blue_axes(ax):
    R = np.diag([1.0, -1.0, -1.0])  # drawn as given
    drawn = draw_frame(ax, R, [0, 0, 1], length=0.5, label="C1")
    assert [a.get_label() for a in drawn] == ["x axis", "y axis", "z axis"]
    colours = [tuple(a.get_color()[0][:3]) for a in drawn]
    assert colours == [(1.0, 0.0, 0.0), (0.0, 0.5019607843137255, 0.0), (0.0, 0.0, 1.0)]
    assert [t.get_text() for t in ax.texts] == ["C1"]


def test_draw_frame_draws_non_rotations_too(ax):
    assert len(draw_frame(ax, -np.eye(3), [0, 0, 0])) == 3


def test_draw_force_and_torque(ax):
    force = draw_force(ax, [0, 0, -1], [0, 0, 2], scale=0.5)
    torque = draw_torque(ax, [0, 0, 0], [1, 0, 0])
    assert force.get_label() == "force"
    assert len(torque) == 2 and torque[0].get_label() == "torque"
    assert len(arrows(ax)) == 3
    assert ax.get_zlim3d()[1] >= 0.0  # the limits hold the force's tip
    assert ax.get_xlim3d()[1] >= 1.0  # and the torque's


def test_force_arrow_starts_at_the_point_and_points_along_the_force(ax):
    point, force, scale = np.array([0.0, -1.0, 0.0]), np.array([0.0, 2.0, 1.0]), 0.5
    shaft, *barbs = np.asarray(draw_force(ax, point, force, scale=scale)._segments3d)
    tip = point + scale * force
    assert {tuple(end) for end in shaft} == {tuple(point), tuple(tip)}
    for barb in barbs:  # the head sits at the tip and its barbs point back along the force
        assert barb[0] == pytest.approx(tip)
        assert (barb[1] - barb[0]) @ force < 0


def test_plot_grasp_scene_draws_forces_from_their_points():
    fig, ax = plot_grasp_scene(Box.cube(1.0), forces=[([0, -1, 0], [0, 1, 0])], force_scale=0.5)
    try:
        (arrow,) = arrows(ax)
        shaft = np.asarray(arrow._segments3d)[0]
        assert {tuple(end) for end in shaft} == {(0.0, -1.0, 0.0), (0.0, -0.5, 0.0)}
    finally:
        plt.close(fig)


def test_plot_grasp_scene_draws_everything_it_is_given():
    box = Box.cube(1.0)
    frames = [contact_frame(box.face_centre(f), box.inward_normal(f)) + (f,) for f in ("+x", "-x")]
    forces = [(p, 2 * R[:, 2]) for R, p, _ in frames]
    torques = [(np.zeros(3), sympy.Matrix([0, 0, 1]))]  # a numeric sympy column is accepted
    fig, ax = plot_grasp_scene(
        box, frames=frames, forces=forces, torques=torques, title="Two fingers"
    )
    try:
        assert ax.get_title() == "Two fingers"
        assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_zlabel()) == ("x", "y", "z")
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        assert legend == ["object", "x axis", "y axis", "z axis", "force", "torque"]
        assert len(arrows(ax)) == 2 * 3 + 2 + 2
        assert sorted(t.get_text() for t in ax.texts) == ["+x", "-x"]
        spans = [np.diff(lim)[0] for lim in (ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d())]
        assert spans == pytest.approx([spans[0]] * 3)
        fig.canvas.draw()
    finally:
        plt.close(fig)


def test_plot_grasp_scene_on_given_axes_without_a_box(ax):
    fig, same = plot_grasp_scene(frames=[(np.eye(3), [0, 0, 0])], ax=ax)
    assert same is ax and fig is ax.figure
    assert len(arrows(ax)) == 3


def test_set_equal_axes(ax):
    ax.set_xlim3d(0, 4)
    ax.set_ylim3d(-1, 1)
    ax.set_zlim3d(0, 1)
    set_equal_axes(ax)
    assert ax.get_xlim3d() == pytest.approx((0, 4))
    assert ax.get_ylim3d() == pytest.approx((-2, 2))
    assert ax.get_zlim3d() == pytest.approx((-1.5, 2.5))


def test_bad_input_is_named(ax):
    with pytest.raises(TypeError, match=r"ax: expected a 3-D axes \(projection='3d'\), got Axes"):
        fig, flat = plt.subplots()
        try:
            draw_force(flat, [0, 0, 0], [1, 0, 0])
        finally:
            plt.close(fig)
    with pytest.raises(ValueError, match=r"force: expected a vector of length 3"):
        draw_force(ax, [0, 0, 0], [1, 0])
    with pytest.raises(ValueError, match=r"R: expected a matrix of shape \(3, 3\)"):
        draw_frame(ax, np.eye(2), [0, 0, 0])
    with pytest.raises(ValueError, match="length: expected a positive number, got \\[0.0\\]"):
        draw_frame(ax, np.eye(3), [0, 0, 0], length=0)
    with pytest.raises(ValueError, match=r"frames\[0\]: expected \(R, p\) or \(R, p, label\)"):
        plot_grasp_scene(frames=[np.eye(3)])
    with pytest.raises(ValueError, match=r"forces\[1\]: expected a pair \(point, vector\)"):
        plot_grasp_scene(forces=[([0, 0, 0], [1, 0, 0]), [0, 0, 0]])
    with pytest.raises(TypeError, match="box: expected a graspkit.shapes.Box"):
        draw_box(ax, (1, 1, 1))
