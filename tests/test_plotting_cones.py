import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

from graspkit.plotting import (
    cone_section,
    draw_friction_cone,
    draw_pyramid,
    plot_cone_sections,
    plot_friction_cones,
)

matplotlib.use("Agg")


def hexagon(mu=0.5, rows=3):
    t = 2 * np.pi * np.arange(6) / 6
    edges = np.vstack([mu * np.cos(t), mu * np.sin(t), np.ones(6)])
    if rows == 4:
        edges = np.vstack([np.hstack([edges, edges]), np.r_[0.1 * np.ones(6), -0.1 * np.ones(6)]])
    return edges


@pytest.fixture
def ax3d():
    fig = plt.figure()
    yield fig.add_subplot(projection="3d")
    plt.close(fig)


def test_section_of_a_regular_pyramid_is_its_polygon_counter_clockwise():
    polygon = cone_section(hexagon(0.5))
    assert polygon.shape == (6, 2)
    assert np.allclose(np.hypot(*polygon.T), 0.5)
    x, y = polygon.T
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0


def test_section_scales_with_the_level_and_normalizes_the_edges():
    scaled = hexagon(0.5) * np.arange(1, 7)  # the same rays, other lengths
    assert np.allclose(cone_section(scaled, level=2.0), cone_section(hexagon(0.5)) * 2.0)


def test_section_of_soft_finger_edges_uses_the_force_rows_and_drops_repeats():
    assert np.allclose(cone_section(hexagon(0.5, rows=4)), cone_section(hexagon(0.5)))


def test_section_keeps_interior_edges_out_and_degenerate_input_in():
    edges = np.hstack([hexagon(0.5), [[0.0], [0.0], [1.0]]])  # the axis is inside
    assert len(cone_section(edges)) == 6
    segment = cone_section([[1.0, -1.0, 0.0], [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    assert segment.tolist() == [[-1.0, 0.0], [1.0, 0.0]]
    assert cone_section([[1.0], [0.0], [-1.0]]).shape == (0, 2)  # below the apex plane


def test_bad_edges_and_levels_are_named():
    with pytest.raises(ValueError, match=r"edges: expected edges as the columns of a 3 x m"):
        cone_section(np.ones((2, 4)))
    with pytest.raises(ValueError, match="level: expected a positive number"):
        cone_section(hexagon(), level=0)
    with pytest.raises(ValueError, match="mu: expected a non-negative number"):
        plot_cone_sections(-1.0)
    with pytest.raises(TypeError, match="pyramids: expected a mapping"):
        plot_cone_sections(0.5, [hexagon()])
    with pytest.raises(ValueError, match=r"pyramids\['bad'\]: expected edges"):
        plot_friction_cones(0.5, {"bad": np.ones(3)})


def test_draw_pyramid_draws_faces_and_every_edge_as_given(ax3d):
    faces, lines = draw_pyramid(ax3d, hexagon(0.5) * 3, height=2.0, label="mine")
    assert isinstance(faces, Poly3DCollection) and isinstance(lines, Line3DCollection)
    assert faces.get_label() == "mine"
    ax3d.figure.canvas.draw()  # 3-D collections project their segments when drawn
    assert len(lines.get_segments()) == 6
    assert ax3d.get_zlim3d()[1] >= 2.0  # the limits hold the edges up to the height


def test_draw_friction_cone_needs_a_3d_axes():
    fig, flat = plt.subplots()
    try:
        with pytest.raises(TypeError, match="ax: expected a 3-D axes"):
            draw_friction_cone(flat, 0.5)
    finally:
        plt.close(fig)


def test_plot_friction_cones_titles_labels_and_legend():
    fig, ax = plot_friction_cones(0.5, {"n = 6": hexagon()}, height=2.0, title="cones")
    try:
        assert ax.get_title() == "cones"
        assert all((ax.get_xlabel(), ax.get_ylabel(), ax.get_zlabel()))
        assert [t.get_text() for t in ax.get_legend().get_texts()] == ["exact cone", "n = 6"]
        fig.canvas.draw()
    finally:
        plt.close(fig)


def test_plot_cone_sections_draws_the_circle_polygons_and_tips():
    fig, ax = plot_cone_sections(0.5, {"inscribed": hexagon(), "too wide": hexagon(0.6)})
    try:
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert labels == ["exact cone", "inscribed", "too wide"]
        circle = ax.lines[0].get_xydata()
        assert np.allclose(np.hypot(*circle.T), 0.5)
        polygon = [line for line in ax.lines if line.get_label() == "too wide"][0]
        assert np.allclose(np.hypot(*polygon.get_xydata().T), 0.6)
        assert ax.get_title() and ax.get_xlabel() and ax.get_ylabel()
    finally:
        plt.close(fig)
