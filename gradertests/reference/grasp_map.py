"""Reference answers of assignment 03_grasp_map, used by the judges in ``gradertests.grasp_map``.

Contact bases (columns of the 6 x 6 identity), the map ``Ad_{g_oc^{-1}}^T B`` of one
contact, the grasp map ``[G_1 ... G_k]`` and the grasp map of the handout's cube held by
two soft fingers. The contact map and the grasp map accept numbers or sympy input, like
``graspkit.spatial``; the cube's map is always a sympy Matrix.
"""

from __future__ import annotations

import numpy as np
import sympy

from graspkit.spatial import adjoint, inverse_transform, transform_from

__all__ = [
    "CONTACT_MODELS",
    "contact_basis",
    "contact_grasp_map",
    "grasp_map",
    "cube_contact_frames",
    "cube_grasp_map",
]

#: The columns of the 6 x 6 identity that make up each contact model's basis.
CONTACT_MODELS = {"frictionless": (2,), "point": (0, 1, 2), "soft": (0, 1, 2, 5)}


def contact_basis(model: str) -> np.ndarray:
    """The 6 x m wrench basis ``B_c`` of a contact model."""
    return np.eye(6)[:, list(CONTACT_MODELS[model])]


def _exact(entry):
    """A whole number as an exact integer (fast); anything else through ``nsimplify``."""
    entry = sympy.sympify(entry)
    if entry.is_Number and float(entry).is_integer():
        return sympy.Integer(int(entry))
    return sympy.nsimplify(entry)


def contact_grasp_map(R, p, B):
    """``G_i = Ad_{g_oc^{-1}}^T B`` for the contact frame ``(R, p)``; sympy in, sympy out."""
    Ad_T = adjoint(inverse_transform(transform_from(R, p))).T
    if isinstance(Ad_T, sympy.MatrixBase):
        return Ad_T * sympy.Matrix(B).applyfunc(_exact)
    return Ad_T @ np.asarray(B, dtype=float)


def grasp_map(contacts):
    """``[G_1 ... G_k]`` of a sequence of contacts ``(R, p, B)``."""
    blocks = [contact_grasp_map(R, p, B) for R, p, B in contacts]
    if any(isinstance(block, sympy.MatrixBase) for block in blocks):
        return sympy.Matrix.hstack(*[sympy.Matrix(block) for block in blocks])
    return np.hstack(blocks)


def cube_contact_frames(r) -> list[tuple[sympy.Matrix, sympy.Matrix]]:
    """The two soft-finger frames ``(R_c, p_c)`` of the cube of side ``2 r`` (z axes inward)."""
    r = sympy.sympify(r)
    R_c1 = sympy.Matrix([[0, 1, 0], [0, 0, 1], [1, 0, 0]])
    R_c2 = sympy.Matrix([[1, 0, 0], [0, 0, -1], [0, 1, 0]])
    return [(R_c1, sympy.Matrix([0, -r, 0])), (R_c2, sympy.Matrix([0, r, 0]))]


def cube_grasp_map(r) -> sympy.Matrix:
    """The 6 x 8 grasp map of the cube of side ``2 r`` held by two soft fingers."""
    soft = contact_basis("soft")
    return grasp_map([(R, p, soft) for R, p in cube_contact_frames(r)])
