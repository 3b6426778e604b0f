"""Object shapes: an axis-aligned box centred at the object origin, with named faces.

What lives here: :class:`Box` (``Box.cube(r)`` for the cube of side ``2 r``), its faces
``"+x", "-x", "+y", "-y", "+z", "-z"``, face centres, outward and inward normals, points
on a face from 2-D face coordinates, and vertices and edges for drawing.

What does not live here: contact frames (see :mod:`graspkit.contacts`), contact bases and
grasp maps. Everything is expressed in the object frame O; numbers only.

Face coordinates ``(u, v)`` are lengths measured from the face centre along the face axes
``(e_u, e_v)``: the two other coordinate axes in cyclic order, so ``(y, z)`` on the x
faces, ``(z, x)`` on the y faces and ``(x, y)`` on the z faces. Hence
``cross(e_u, e_v) = +e_i`` on the faces ``"+i"`` and ``"-i"`` alike.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from graspkit.validation import as_float_array, as_vector

__all__ = ["FACES", "Box"]

FACES: tuple[str, ...] = ("+x", "-x", "+y", "-y", "+z", "-z")
"""The face names of a box: the sign and axis of each outward normal."""

_ON_FACE_RTOL = 1e-9  # face coordinates may overshoot the edge by this fraction (rounding)


def _face_axis_and_sign(face: object) -> tuple[int, float]:
    if not isinstance(face, str) or face not in FACES:
        names = ", ".join(repr(f) for f in FACES)
        raise ValueError(f"face: expected one of {names}, got {face!r}")
    return "xyz".index(face[1]), 1.0 if face[0] == "+" else -1.0


@dataclass(frozen=True)
class Box:
    """An axis-aligned box ``|x| <= a, |y| <= b, |z| <= c`` centred at the object origin.

    Parameters
    ----------
    half_extents : tuple of float
        The positive half side lengths ``(a, b, c)`` along x, y and z.

    Raises
    ------
    ValueError
        If ``half_extents`` is not three positive finite numbers.

    Examples
    --------
    >>> box = Box((1.0, 2.0, 0.5))
    >>> box.face_centre("+y")
    array([0., 2., 0.])
    >>> box.inward_normal("+y")
    array([ 0., -1.,  0.])
    >>> box.surface_point("+z", (0.5, -1.0))
    array([ 0.5, -1. ,  0.5])
    >>> Box((1.0, 0.0, 1.0))
    Traceback (most recent call last):
    ...
    ValueError: half_extents: expected three positive lengths, got (1.0, 0.0, 1.0)
    """

    half_extents: tuple[float, float, float]

    def __post_init__(self) -> None:
        extents = as_vector(self.half_extents, "half_extents", size=3)
        as_tuple = tuple(float(x) for x in extents)
        if np.any(extents <= 0):
            raise ValueError(f"half_extents: expected three positive lengths, got {as_tuple}")
        object.__setattr__(self, "half_extents", as_tuple)

    @classmethod
    def cube(cls, r: float) -> Box:
        """Return the cube of side ``2 r``: ``|x|, |y|, |z| <= r``.

        Examples
        --------
        >>> Box.cube(0.5)
        Box(half_extents=(0.5, 0.5, 0.5))
        >>> Box.cube(-1)
        Traceback (most recent call last):
        ...
        ValueError: r: expected a positive half side length, got -1.0
        """
        half = as_float_array(r, "r")
        if half.ndim != 0 or half <= 0:
            raise ValueError(f"r: expected a positive half side length, got {half.tolist()}")
        return cls((float(half),) * 3)

    @property
    def faces(self) -> tuple[str, ...]:
        """The face names ``("+x", "-x", "+y", "-y", "+z", "-z")``."""
        return FACES

    def outward_normal(self, face: str) -> np.ndarray:
        """Return the unit normal of ``face`` pointing out of the box.

        Examples
        --------
        >>> Box.cube(1).outward_normal("-x")
        array([-1.,  0.,  0.])
        """
        axis, sign = _face_axis_and_sign(face)
        normal = np.zeros(3)
        normal[axis] = sign
        return normal

    def inward_normal(self, face: str) -> np.ndarray:
        """Return the unit normal of ``face`` pointing into the box (a contact z axis).

        Examples
        --------
        >>> Box.cube(1).inward_normal("-x")
        array([1., 0., 0.])
        """
        return -self.outward_normal(face) + 0.0  # + 0.0 turns -0.0 into 0.0

    def face_centre(self, face: str) -> np.ndarray:
        """Return the centre of ``face``.

        Examples
        --------
        >>> Box((1, 2, 3)).face_centre("-z")
        array([ 0.,  0., -3.])
        """
        axis, _ = _face_axis_and_sign(face)
        return self.outward_normal(face) * self.half_extents[axis]

    def face_axes(self, face: str) -> tuple[np.ndarray, np.ndarray]:
        """Return the unit face axes ``(e_u, e_v)`` of the face coordinates on ``face``.

        Examples
        --------
        >>> Box.cube(1).face_axes("+x")
        (array([0., 1., 0.]), array([0., 0., 1.]))
        """
        axis, _ = _face_axis_and_sign(face)
        eye = np.eye(3)
        return eye[(axis + 1) % 3], eye[(axis + 2) % 3]

    def face_half_extents(self, face: str) -> tuple[float, float]:
        """Return the half side lengths of ``face`` along its axes ``(e_u, e_v)``.

        Examples
        --------
        >>> Box((1, 2, 3)).face_half_extents("+x")
        (2.0, 3.0)
        """
        axis, _ = _face_axis_and_sign(face)
        return self.half_extents[(axis + 1) % 3], self.half_extents[(axis + 2) % 3]

    def surface_point(self, face: str, uv: ArrayLike) -> np.ndarray:
        """Return the point of ``face`` at face coordinates ``uv = (u, v)``.

        Parameters
        ----------
        face : str
            One of :data:`FACES`.
        uv : array_like, shape (2,)
            Lengths from the face centre along ``face_axes(face)``, with ``|u|`` and ``|v|`` at
            most ``face_half_extents(face)``.

        Returns
        -------
        numpy.ndarray, shape (3,)

        Raises
        ------
        ValueError
            If ``face`` is not a face name or ``uv`` lies off the face.

        Examples
        --------
        >>> Box.cube(1).surface_point("+x", (0.5, -0.25))
        array([ 1.  ,  0.5 , -0.25])
        >>> Box.cube(1).surface_point("+x", (1.5, 0.0))
        Traceback (most recent call last):
        ...
        ValueError: uv: expected coordinates on face '+x' with |u| <= 1 and |v| <= 1,
        got (1.5, 0)
        """
        e_u, e_v = self.face_axes(face)
        u, v = as_vector(uv, "uv", size=2)
        half_u, half_v = self.face_half_extents(face)
        if abs(u) > half_u * (1 + _ON_FACE_RTOL) or abs(v) > half_v * (1 + _ON_FACE_RTOL):
            raise ValueError(
                f"uv: expected coordinates on face {face!r} with |u| <= {half_u:g} and "
                f"|v| <= {half_v:g}, got ({u:g}, {v:g})"
            )
        return self.face_centre(face) + u * e_u + v * e_v

    def face_vertices(self, face: str) -> np.ndarray:
        """Return the 4 corners of ``face``, counter-clockwise seen from outside the box.

        Examples
        --------
        >>> Box.cube(1).face_vertices("+z")
        array([[-1., -1.,  1.],
               [ 1., -1.,  1.],
               [ 1.,  1.,  1.],
               [-1.,  1.,  1.]])
        """
        half_u, half_v = self.face_half_extents(face)
        corners = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
        if face[0] == "-":  # there cross(e_u, e_v) points inward: walk the other way
            corners = corners[::-1]
        return np.array(
            [self.surface_point(face, (su * half_u, sv * half_v)) for su, sv in corners]
        )

    def vertices(self) -> np.ndarray:
        """Return the 8 corners of the box, one per sign pattern ``(+-a, +-b, +-c)``.

        Examples
        --------
        >>> Box((1, 2, 3)).vertices()[[0, -1]]
        array([[-1., -2., -3.],
               [ 1.,  2.,  3.]])
        """
        signs = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))
        return signs * np.array(self.half_extents)

    def edges(self) -> tuple[tuple[int, int], ...]:
        """Return the 12 edges as index pairs into :meth:`vertices`.

        Examples
        --------
        >>> len(Box.cube(1).edges()), Box.cube(1).edges()[0]
        (12, (0, 1))
        """
        signs = list(itertools.product((-1, 1), repeat=3))
        return tuple(
            (i, j)
            for i, j in itertools.combinations(range(8), 2)
            if sum(a != b for a, b in zip(signs[i], signs[j], strict=True)) == 1
        )
