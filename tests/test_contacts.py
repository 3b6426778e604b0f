import numpy as np
import pytest

from graspkit.contacts import (
    contact_frame,
    random_box_contact_frame,
    random_contact_frame,
    random_unit_vector,
)
from graspkit.shapes import FACES, Box
from graspkit.spatial import is_rotation

SPECIAL_NORMALS = [
    (0, 0, 1),
    (0, 0, -1),
    (1, 0, 0),
    (-1, 0, 0),
    (0, 1, 0),
    (0, -1, 0),
    (1e-9, 0, 1),
    (0, -1e-12, -1),
    (1e-8, 1e-8, -1),
    (1, 1, 1),
    (0, 0, 5),
]


def assert_contact_frame(R, p, point, normal):
    assert np.all(np.isfinite(R))
    assert is_rotation(R)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(R[:, 2], np.asarray(normal) / np.linalg.norm(normal), atol=1e-15)
    np.testing.assert_array_equal(p, point)


@pytest.mark.parametrize("normal", SPECIAL_NORMALS)
def test_contact_frame_for_special_normals(normal):
    point = np.array([0.1, -0.2, 0.3])
    R, p = contact_frame(point, normal)
    assert_contact_frame(R, p, point, normal)


@pytest.mark.parametrize("seed", range(50))
def test_contact_frame_for_random_normals(seed):
    rng = np.random.default_rng(seed)
    point, normal = rng.normal(size=(2, 3))
    R, p = contact_frame(point, normal)
    assert_contact_frame(R, p, point, normal)
    x_axis = np.eye(3)[np.argmin(np.abs(normal))]
    assert R[:, 0] @ x_axis > 0  # x is the projection of the least aligned world axis


def test_contact_frame_default_tangent_axes():
    np.testing.assert_array_equal(contact_frame([0, 0, 0], [0, 0, 1])[0], np.eye(3))
    np.testing.assert_array_equal(
        contact_frame([0, 0, 0], [0, 0, -1])[0], np.diag([1.0, -1.0, -1.0])
    )
    R, _ = contact_frame([0, 0, 0], [-1, 0, 0])
    np.testing.assert_array_equal(R[:, 0], [0, 1, 0])


@pytest.mark.parametrize("seed", range(20))
def test_contact_frame_with_tangent_hint(seed):
    rng = np.random.default_rng(seed)
    normal, hint = rng.normal(size=(2, 3))
    R, _ = contact_frame([0, 0, 0], normal, tangent_hint=hint)
    assert is_rotation(R)
    tangent_part = hint - (hint @ R[:, 2]) * R[:, 2]
    np.testing.assert_allclose(R[:, 0], tangent_part / np.linalg.norm(tangent_part), atol=1e-12)


def test_contact_frame_rejects_bad_input():
    with pytest.raises(ValueError, match="inward_normal: expected a nonzero 3-vector, got norm 0"):
        contact_frame([0, 0, 0], [0, 0, 0])
    with pytest.raises(
        ValueError, match="inward_normal: expected finite numbers, got NaN or infinity"
    ):
        contact_frame([0, 0, 0], [np.nan, 0, 1])
    with pytest.raises(
        ValueError, match=r"inward_normal: expected a vector of length 3, got shape \(2,\)"
    ):
        contact_frame([0, 0, 0], [0, 1])
    with pytest.raises(ValueError, match="point: expected finite numbers"):
        contact_frame([np.inf, 0, 0], [0, 0, 1])
    with pytest.raises(ValueError, match="tangent_hint: expected a nonzero direction not parallel"):
        contact_frame([0, 0, 0], [0, 0, 1], tangent_hint=[0, 0, -3])
    with pytest.raises(ValueError, match="tangent_hint: expected a nonzero direction not parallel"):
        contact_frame([0, 0, 0], [0, 0, 1], tangent_hint=[0, 0, 0])


@pytest.mark.parametrize("seed", range(20))
def test_random_contact_frames_are_reproducible_frames(seed):
    R, p = random_contact_frame(seed, scale=0.5)
    assert is_rotation(R)
    assert np.all(np.abs(p) <= 0.5)
    R2, p2 = random_contact_frame(np.random.default_rng(seed), scale=0.5)
    np.testing.assert_array_equal(R, R2)
    np.testing.assert_array_equal(p, p2)
    assert np.linalg.norm(random_unit_vector(seed)) == pytest.approx(1.0)


def test_random_contact_frame_without_spin_uses_the_default_axes():
    R, p = random_contact_frame(3, spin=False)
    np.testing.assert_allclose(R, contact_frame(p, R[:, 2])[0], atol=1e-12)


@pytest.mark.parametrize("seed", range(30))
def test_random_box_contact_frames_sit_on_the_surface_facing_in(seed):
    box = Box((0.5, 1.0, 2.0))
    R, p = random_box_contact_frame(box, seed)
    assert is_rotation(R)
    on = [
        face
        for face in FACES
        if np.isclose(p @ box.outward_normal(face), box.half_extents["xyz".index(face[1])])
    ]
    assert on, "the point is on no face"
    assert any(np.allclose(R[:, 2], box.inward_normal(face)) for face in on)
    assert np.all(np.abs(p) <= np.array(box.half_extents) + 1e-12)


def test_samplers_reject_bad_arguments():
    with pytest.raises(TypeError, match="box: expected a graspkit.shapes.Box, got tuple"):
        random_box_contact_frame((1, 1, 1), 0)
    with pytest.raises(TypeError, match="rng: expected a numpy Generator, an integer seed or None"):
        random_unit_vector(1.5)
    with pytest.raises(ValueError, match="scale: expected a non-negative scalar"):
        random_contact_frame(0, scale=-2)
