import numpy as np
import pytest

from graspkit.shapes import FACES, Box

BOXES = [Box.cube(1.0), Box((0.5, 2.0, 1.5)), Box.cube(0.05)]


def test_cube_has_equal_half_extents():
    assert Box.cube(2).half_extents == (2.0, 2.0, 2.0)
    assert Box.cube(2) == Box((2, 2, 2))


@pytest.mark.parametrize("box", BOXES)
@pytest.mark.parametrize("face", FACES)
def test_face_geometry(box, face):
    centre = box.face_centre(face)
    outward = box.outward_normal(face)
    np.testing.assert_array_equal(box.inward_normal(face), -outward)
    assert np.linalg.norm(outward) == 1.0
    axis = int(np.flatnonzero(outward)[0])
    assert centre[axis] == outward[axis] * box.half_extents[axis]
    e_u, e_v = box.face_axes(face)
    np.testing.assert_array_equal(np.abs(np.cross(e_u, e_v)), np.abs(outward))
    assert e_u @ outward == 0 and e_v @ outward == 0


@pytest.mark.parametrize("box", BOXES)
@pytest.mark.parametrize("face", FACES)
def test_surface_points_lie_on_the_face(box, face):
    rng = np.random.default_rng(7)
    half_u, half_v = box.face_half_extents(face)
    for _ in range(10):
        uv = rng.uniform([-half_u, -half_v], [half_u, half_v])
        point = box.surface_point(face, uv)
        assert (point - box.face_centre(face)) @ box.outward_normal(face) == pytest.approx(0)
        assert np.all(np.abs(point) <= np.array(box.half_extents) + 1e-12)
    np.testing.assert_array_equal(box.surface_point(face, (0, 0)), box.face_centre(face))
    box.surface_point(face, (half_u, -half_v))  # corners are on the face


@pytest.mark.parametrize("face", FACES)
def test_face_vertices_are_counter_clockwise_seen_from_outside(face):
    box = Box((1.0, 2.0, 3.0))
    corners = box.face_vertices(face)
    assert corners.shape == (4, 3)
    turn = np.cross(corners[1] - corners[0], corners[2] - corners[1])
    assert turn @ box.outward_normal(face) > 0


def test_vertices_and_edges():
    box = Box((1.0, 2.0, 3.0))
    vertices = box.vertices()
    assert vertices.shape == (8, 3)
    assert len({tuple(v) for v in vertices}) == 8
    edges = box.edges()
    assert len(edges) == 12
    lengths = sorted(np.linalg.norm(vertices[i] - vertices[j]) for i, j in edges)
    np.testing.assert_allclose(lengths, [2.0] * 4 + [4.0] * 4 + [6.0] * 4)


def test_bad_boxes_are_rejected():
    with pytest.raises(
        ValueError, match=r"half_extents: expected three positive lengths, got \(1.0, -1.0, 1.0\)"
    ):
        Box((1, -1, 1))
    with pytest.raises(ValueError, match=r"half_extents: expected a vector of length 3"):
        Box((1, 1))
    with pytest.raises(ValueError, match="half_extents: expected finite numbers"):
        Box((1, np.nan, 1))
    with pytest.raises(ValueError, match="r: expected a positive half side length, got 0.0"):
        Box.cube(0)


def test_bad_faces_and_face_coordinates_are_rejected():
    box = Box.cube(1.0)
    with pytest.raises(ValueError, match=r"face: expected one of '\+x', '-x', .*, got 'x'"):
        box.face_centre("x")
    with pytest.raises(ValueError, match=r"face: expected one of .*, got 3"):
        box.inward_normal(3)
    with pytest.raises(
        ValueError,
        match=r"uv: expected coordinates on face '-y' with \|u\| <= 1 and \|v\| <= 1, "
        r"got \(0, 1.2\)",
    ):
        box.surface_point("-y", (0.0, 1.2))
    with pytest.raises(ValueError, match=r"uv: expected a vector of length 2"):
        box.surface_point("-y", (0.0, 0.0, 0.0))


def test_box_is_immutable():
    box = Box.cube(1.0)
    with pytest.raises(AttributeError):
        box.half_extents = (2.0, 2.0, 2.0)
