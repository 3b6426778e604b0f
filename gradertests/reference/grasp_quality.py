"""Reference answers of assignment 06_grasp_quality, for the judges only.

Planar primitive wrenches and force closure, the L1 Ferrari-Canny measure computed two
independent ways (the facets of Qhull's hull, and the support function minimized over
the normals of every hyperplane through ``d`` columns, which needs no hull), and the
primitive wrenches of contacts on a 3-D object with torques about a centre divided by a
length. Written the way the conventions page and the notebook state them.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.spatial import ConvexHull, QhullError

__all__ = [
    "INTERIOR_TOL",
    "planar_primitive_wrenches",
    "planar_force_closure",
    "ferrari_canny",
    "ferrari_canny_support",
    "full_dimensional",
    "grasp_wrenches",
    "tangent_basis",
]

INTERIOR_TOL = 1e-9
"""The origin counts as strictly inside only when it is farther than this from the boundary."""


def _planar_contacts(points, normals, mu: float) -> tuple[np.ndarray, np.ndarray]:
    p, n = np.asarray(points, dtype=float), np.asarray(normals, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points: expected a k x 2 array, got shape {p.shape}")
    if n.shape != p.shape:
        raise ValueError(f"normals: expected shape {p.shape} like points, got {n.shape}")
    if mu < 0:
        raise ValueError(f"mu: expected a non-negative friction coefficient, got {mu}")
    return p, n


def planar_primitive_wrenches(points, normals, mu: float) -> np.ndarray:
    """The 3 x 2k wrenches ``(f_x, f_y, tau)`` of the edges ``n +- mu t`` of each contact.

    ``t = (-n_y, n_x)`` is the normal turned by a quarter turn; ``tau = x f_y - y f_x``
    is the torque about the origin. Contact ``i`` gives columns ``2i`` and ``2i + 1``.
    """
    p, n = _planar_contacts(points, normals, mu)
    t = np.column_stack([-n[:, 1], n[:, 0]])
    columns = []
    for point, normal, tangent in zip(p, n, t, strict=True):
        for sign in (1.0, -1.0):
            f = normal + sign * mu * tangent
            columns.append([f[0], f[1], point[0] * f[1] - point[1] * f[0]])
    return np.array(columns, dtype=float).reshape(-1, 3).T


def full_dimensional(W: np.ndarray, rtol: float = 1e-10) -> bool:
    """Whether the columns of ``W`` (d x m) have a convex hull of full dimension d."""
    d, m = W.shape
    if m < d + 1:
        return False
    lifted = np.vstack([W, np.ones(m)])
    singular = np.linalg.svd(lifted, compute_uv=False)
    return bool(singular[-1] > rtol * max(singular[0], 1.0)) if len(singular) == d + 1 else False


def ferrari_canny(W) -> float:
    """The L1 epsilon from the hull's facets: the least distance of a facet plane to 0.

    0.0 when the hull is flat (Qhull refuses it) or the origin is not farther than
    :data:`INTERIOR_TOL` inside.
    """
    W = np.asarray(W, dtype=float)
    if not full_dimensional(W):
        return 0.0
    try:
        hull = ConvexHull(W.T)
    except QhullError:
        return 0.0
    epsilon = float(np.min(-hull.equations[:, -1]))  # unit outward normals: n.x + b <= 0
    return epsilon if epsilon > INTERIOR_TOL else 0.0


def ferrari_canny_support(W) -> float:
    """The L1 epsilon without a hull: the least support value over candidate normals.

    The candidates are the normals ``u`` of all hyperplanes through ``d`` columns, and the
    support function is ``h(u) = max_j u . w_j``.

    Every unit ``u`` has ``h(u) >= epsilon`` (the ball is inside), and the nearest facet's
    normal is among the candidates, where ``h`` equals its distance.
    """
    W = np.asarray(W, dtype=float)
    d, m = W.shape
    if not full_dimensional(W):
        return 0.0
    subsets = np.array(list(itertools.combinations(range(m), d)))
    corners = W.T[subsets]  # (c, d, d): d points per candidate hyperplane
    spans = corners[:, 1:] - corners[:, :1]
    _, singular, vt = np.linalg.svd(spans)
    proper = singular[:, -1] > 1e-9 * np.maximum(singular[:, 0], 1e-300)
    normals = vt[proper, -1]
    support = np.minimum((normals @ W).max(axis=1), (-normals @ W).max(axis=1))
    epsilon = float(support.min())
    return epsilon if epsilon > INTERIOR_TOL else 0.0


def planar_force_closure(points, normals, mu: float) -> bool:
    """Whether the planar primitive wrenches hold the origin strictly inside their hull."""
    return ferrari_canny(planar_primitive_wrenches(points, normals, mu)) > 0.0


def tangent_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents ``x, y`` with ``(x, y, normal)`` right-handed and orthonormal."""
    hint = np.eye(3)[int(np.argmin(np.abs(normal)))]
    x = hint - (hint @ normal) * normal
    x /= np.linalg.norm(x)
    return x, np.cross(normal, x)


def grasp_wrenches(
    points, normals, mu: float, center, length: float, n: int = 4, gamma: float | None = None
) -> np.ndarray:
    """The 6 x (k c) primitive wrenches of k contacts on a 3-D object, c = n or 2n.

    Contact ``i`` (inward unit normal ``n_i``) gives the forces ``n_i + mu (cos t x + sin t
    y)``, ``t = 2 pi j / n``, and the torques ``((p_i - center) x f + s n_i) / length``,
    with ``s = 0`` (point contact) or ``s = +-gamma`` (soft finger), as one block of columns.
    """
    p, nrm = np.asarray(points, dtype=float), np.asarray(normals, dtype=float)
    c = np.asarray(center, dtype=float)
    angles = 2 * np.pi * np.arange(n) / n
    torsions = [0.0] if gamma is None else [gamma, -gamma]
    columns = []
    for point, normal in zip(p, nrm, strict=True):
        x, y = tangent_basis(normal)
        for s in torsions:
            for t in angles:
                f = normal + mu * (np.cos(t) * x + np.sin(t) * y)
                torque = (np.cross(point - c, f) + s * normal) / length
                columns.append(np.concatenate([f, torque]))
    return np.array(columns).T
