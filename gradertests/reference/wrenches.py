"""Reference answers of assignment 02_wrenches, used by the judges in ``gradertests.wrenches``.

The wrench ``F = (f, tau)`` (force first, MLS order) of a contact force, the wrench about
the object origin of gravity acting at an off-origin centre of mass, and the change of
frame of a wrench with the adjoint transpose, built from the library's ``adjoint`` and
``inverse_transform``. Numbers only.
"""

from __future__ import annotations

import numpy as np

from graspkit.spatial import adjoint, inverse_transform

__all__ = ["wrench_from_contact_force", "gravity_wrench", "transform_wrench"]


def wrench_from_contact_force(f, R, p) -> np.ndarray:
    """The wrench ``(R f, p x R f)`` about the object origin of the contact force ``f``."""
    force = np.asarray(R, dtype=float) @ np.asarray(f, dtype=float)
    return np.concatenate([force, np.cross(np.asarray(p, dtype=float), force)])


def gravity_wrench(mass, p_com, g=9.81) -> np.ndarray:
    """The wrench ``(f, p_com x f)`` about the object origin of the weight ``f = (0, 0, -m g)``.

    The object frame's z axis points up, so gravity pulls along ``-z``; the weight acts at
    the centre of mass ``p_com`` (object coordinates).
    """
    force = np.array([0.0, 0.0, -float(mass) * float(g)])
    return np.concatenate([force, np.cross(np.asarray(p_com, dtype=float), force)])


def transform_wrench(g_ab, F_b) -> np.ndarray:
    """The wrench ``F_b`` written in frame A: ``Ad_{g_ab^{-1}}^T F_b``."""
    return adjoint(inverse_transform(g_ab)).T @ np.asarray(F_b, dtype=float)
