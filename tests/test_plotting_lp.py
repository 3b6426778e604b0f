import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

from graspkit.plotting import plot_lp_2d
from graspkit.plotting.lp import feasible_polygon

A = np.array([[1.0, 1.0], [-1.0, 2.0], [3.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
b = np.array([4.0, 4.0, 9.0, 0.0, 0.0])


def test_polygon_vertices_are_feasible_and_counter_clockwise():
    vertices = feasible_polygon(A, b)
    assert len(vertices) == 5
    assert np.all(vertices @ A.T <= b + 1e-9)
    x, y = vertices[:, 0], vertices[:, 1]
    signed_area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert signed_area > 0


def test_empty_polygon():
    assert feasible_polygon([[1, 0], [-1, 0]], [0, -1]).shape == (0, 2)


def test_plot_draws_the_given_point_title_labels_and_legend():
    fig, ax = plot_lp_2d([-1, -2], A, b, x=[4 / 3, 8 / 3], title="mine")
    assert ax.get_title() == "mine" and ax.get_xlabel() and ax.get_ylabel()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "feasible set" in labels and "x (your answer)" in labels
    star = [line for line in ax.lines if line.get_label() == "x (your answer)"][0]
    assert np.allclose(star.get_xydata(), [[4 / 3, 8 / 3]])


def test_unbounded_region_is_cut_to_the_window():
    fig, ax = plot_lp_2d([1, 1], [[-1, 0], [0, -1]], [0, 0], bounds=(-1, 3, -1, 3))
    assert ax.get_xlim() == (-1, 3)


def test_bad_shapes_are_named():
    with pytest.raises(ValueError, match=r"A: expected a matrix of shape \(m, 2\)"):
        plot_lp_2d([1, 1], np.ones((2, 3)), [1, 1])
    with pytest.raises(ValueError, match="x: expected a vector of length 2"):
        plot_lp_2d([1, 1], A, b, x=[1, 2, 3])
