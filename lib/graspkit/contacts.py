"""Contact frames: where a finger touches the object and how its frame is oriented.

What lives here: :func:`contact_frame`, which builds the frame ``g_oc = (R_oc, p_oc)`` of a
contact from its point and inward surface normal, and seeded samplers of contact frames
(anywhere, or on the surface of a :class:`~graspkit.shapes.Box`).

What does not live here: contact models and their bases ``B``, the wrench a contact
force applies and grasp maps. Those are what the assignments ask you to write.

Convention (see ``docs/conventions.md``): the contact frame has its origin at the contact point,
its z axis along the surface normal pointing **into** the object, x and y tangent, and it
is right-handed (``det R = +1``). Everything here is numeric (float64 numpy arrays).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from graspkit.shapes import FACES, Box
from graspkit.spatial import _generator, rotation_about
from graspkit.validation import as_float_array, as_vector

__all__ = [
    "contact_frame",
    "random_unit_vector",
    "random_contact_frame",
    "random_box_contact_frame",
]

_MIN_NORM = 1e-12  # a normal shorter than this has no direction worth trusting
_PARALLEL_RTOL = 1e-6  # a hint within ~1e-6 rad of the normal has no usable tangent part


def _unit(vector: ArrayLike, name: str) -> np.ndarray:
    v = as_vector(vector, name, size=3)
    norm = float(np.linalg.norm(v))
    if norm < _MIN_NORM:
        raise ValueError(f"{name}: expected a nonzero 3-vector, got norm {norm:.3g}")
    return v / norm


def contact_frame(
    point: ArrayLike, inward_normal: ArrayLike, tangent_hint: ArrayLike | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Return the contact frame ``(R, p)`` at ``point`` with z axis along ``inward_normal``.

    The columns of ``R = [x y z]`` are chosen as follows:

    - ``z`` is ``inward_normal`` divided by its norm;
    - ``x`` is a direction ``h`` projected onto the tangent plane, ``h - (h . z) z``, and
      normalized. ``h`` is ``tangent_hint`` when given; otherwise it is the coordinate
      axis ``e_i`` least aligned with the normal, the ``i`` with the smallest ``|z_i|``
      (the first such ``i`` on a tie, so x before y before z). That projection always
      has length at least ``sqrt(2/3)``, so every normal, vertical or not, gets a frame;
    - ``y = z x x`` (cross product), which makes the frame right-handed.

    For example the normal ``(0, 0, 1)`` gives ``R = I`` and ``(0, 0, -1)`` gives
    ``R = diag(1, -1, -1)``. The default x axis jumps where the least aligned axis
    changes (no choice can be continuous over all normals); pass ``tangent_hint`` when
    the tangent directions matter.

    Parameters
    ----------
    point : array_like, shape (3,)
        The contact point ``p_oc`` in the object frame.
    inward_normal : array_like, shape (3,)
        The surface normal pointing into the object; any nonzero length.
    tangent_hint : array_like, shape (3,), optional
        A direction for the x axis; its component along the normal is removed.

    Returns
    -------
    R : numpy.ndarray, shape (3, 3)
        The rotation ``R_oc``, columns ``x, y, z``.
    p : numpy.ndarray, shape (3,)
        The contact point ``p_oc``.

    Raises
    ------
    ValueError
        If ``point`` is not a finite 3-vector, ``inward_normal`` is zero (norm below
        1e-12) or not finite, or ``tangent_hint`` is zero or parallel to the normal.

    Examples
    --------
    >>> R, p = contact_frame([0, 0, -1], [0, 0, 1])
    >>> R
    array([[1., 0., 0.],
           [0., 1., 0.],
           [0., 0., 1.]])
    >>> R, p = contact_frame([1, 0, 0], [-2, 0, 0])
    >>> R
    array([[ 0.,  0., -1.],
           [ 1.,  0.,  0.],
           [ 0., -1.,  0.]])
    >>> contact_frame([1, 0, 0], [0, 0, 1], tangent_hint=[1, 1, 0])[0][:, 0]
    array([0.7071, 0.7071, 0.    ])
    >>> contact_frame([1, 0, 0], [0, 0, 0])
    Traceback (most recent call last):
    ...
    ValueError: inward_normal: expected a nonzero 3-vector, got norm 0
    """
    p = as_vector(point, "point", size=3)
    z = _unit(inward_normal, "inward_normal")
    if tangent_hint is None:
        hint = np.eye(3)[int(np.argmin(np.abs(z)))]
    else:
        hint = as_vector(tangent_hint, "tangent_hint", size=3)
    x = hint - (hint @ z) * z
    norm = float(np.linalg.norm(x))
    if norm <= _PARALLEL_RTOL * float(np.linalg.norm(hint)):  # also catches a zero hint
        raise ValueError(
            "tangent_hint: expected a nonzero direction not parallel to inward_normal, "
            f"got {hint.tolist()}"
        )
    x = x / norm
    R = np.column_stack([x, np.cross(z, x), z]) + 0.0  # + 0.0 turns -0.0 into 0.0
    return R, p.copy()


def random_unit_vector(rng: np.random.Generator | int | None = None) -> np.ndarray:
    """Return a unit 3-vector drawn uniformly from the sphere.

    Parameters
    ----------
    rng : numpy.random.Generator or int or None, optional
        The random generator, or a seed for a new one; None draws fresh entropy.

    Examples
    --------
    >>> n = random_unit_vector(0)
    >>> n.shape, bool(np.isclose(np.linalg.norm(n), 1.0))
    ((3,), True)
    """
    generator = _generator(rng)
    while True:  # a Gaussian 3-vector is (almost surely) nonzero; retry if it is not
        v = generator.standard_normal(3)
        norm = float(np.linalg.norm(v))
        if norm > _MIN_NORM:
            return v / norm


def _spun(R: np.ndarray, generator: np.random.Generator, spin: bool) -> np.ndarray:
    """Turn the tangent axes of ``R`` by a uniform random angle about its z axis."""
    if not spin:
        return R
    return R @ rotation_about("z", generator.uniform(0.0, 2.0 * np.pi))


def random_contact_frame(
    rng: np.random.Generator | int | None = None, *, scale: float = 1.0, spin: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Return a random contact frame ``(R, p)``: any point, any normal.

    Parameters
    ----------
    rng : numpy.random.Generator or int or None, optional
        The random generator, or a seed for a new one; None draws fresh entropy.
    scale : float, optional
        The point is drawn uniformly from ``[-scale, scale]^3``.
    spin : bool, optional
        Turn the tangent axes by a uniform random angle about the normal (default); if
        False, use the tangent axes that :func:`contact_frame` chooses.

    Returns
    -------
    R : numpy.ndarray, shape (3, 3)
    p : numpy.ndarray, shape (3,)

    Examples
    --------
    >>> R, p = random_contact_frame(0, scale=0.5)
    >>> bool(np.isclose(np.linalg.det(R), 1.0)), bool(np.all(np.abs(p) <= 0.5))
    (True, True)
    """
    generator = _generator(rng)
    size = as_float_array(scale, "scale")
    if size.ndim != 0 or size < 0:
        raise ValueError(f"scale: expected a non-negative scalar, got {scale!r}")
    p = generator.uniform(-size, size, 3)
    R, p = contact_frame(p, random_unit_vector(generator))
    return _spun(R, generator, spin), p


def random_box_contact_frame(
    box: Box, rng: np.random.Generator | int | None = None, *, spin: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Return a random contact frame on the surface of ``box``, z along the inward normal.

    The point is uniform over the surface (a face is picked with probability proportional
    to its area), the frame is :func:`contact_frame` of that point and the face's inward
    normal.

    Parameters
    ----------
    box : Box
        The object.
    rng : numpy.random.Generator or int or None, optional
        The random generator, or a seed for a new one; None draws fresh entropy.
    spin : bool, optional
        Turn the tangent axes by a uniform random angle about the normal (default).

    Returns
    -------
    R : numpy.ndarray, shape (3, 3)
    p : numpy.ndarray, shape (3,)

    Examples
    --------
    >>> R, p = random_box_contact_frame(Box.cube(1.0), 0)
    >>> float(np.max(np.abs(p)))  # on the surface of the cube
    1.0
    """
    if not isinstance(box, Box):
        raise TypeError(f"box: expected a graspkit.shapes.Box, got {type(box).__name__}")
    generator = _generator(rng)
    areas = np.array([np.prod(box.face_half_extents(face)) for face in FACES])
    face = FACES[generator.choice(len(FACES), p=areas / areas.sum())]
    half_u, half_v = box.face_half_extents(face)
    uv = generator.uniform([-half_u, -half_v], [half_u, half_v])
    R, p = contact_frame(box.surface_point(face, uv), box.inward_normal(face))
    return _spun(R, generator, spin), p
