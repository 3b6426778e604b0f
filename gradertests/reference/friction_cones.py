"""Reference answers of assignment 04_friction_cones, for the judges only.

Exact membership in the closed friction cone, the inscribed pyramid's edges and the
soft-finger edges with torsion, written the way the conventions page states them, and
two small geometric helpers the judges use to describe what a returned set of edges is.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "BOUNDARY_TOL",
    "in_friction_cone",
    "pyramid_edges",
    "soft_finger_edges",
    "edge_angles",
    "same_columns",
]

BOUNDARY_TOL = 1e-9
"""Points this close to the boundary of the closed cone count as inside."""


def in_friction_cone(f, mu: float, gamma: float | None = None, tol: float = BOUNDARY_TOL) -> bool:
    """Whether ``f`` lies in the closed point-contact (3) or soft-finger (4) friction cone."""
    f = np.asarray(f, dtype=float)
    if f.ndim != 1 or f.shape[0] not in (3, 4):
        raise ValueError(f"f: expected a 3-vector or a 4-vector, got shape {f.shape}")
    if mu < 0:
        raise ValueError(f"mu: expected a non-negative friction coefficient, got {mu}")
    if (f.shape[0] == 4) != (gamma is not None):
        raise ValueError("gamma: give it exactly when f is a soft-finger 4-vector")
    if gamma is not None and gamma < 0:
        raise ValueError(f"gamma: expected a non-negative torsion coefficient, got {gamma}")
    inside = f[2] >= -tol and np.hypot(f[0], f[1]) <= mu * f[2] + tol
    if gamma is not None:
        inside = inside and abs(f[3]) <= gamma * f[2] + tol
    return bool(inside)


def pyramid_edges(mu: float, n: int) -> np.ndarray:
    """The 3 x n edges ``(mu cos t_k, mu sin t_k, 1)``, ``t_k = 2 pi k / n``."""
    t = 2 * np.pi * np.arange(n) / n
    return np.vstack([mu * np.cos(t), mu * np.sin(t), np.ones(n)])


def soft_finger_edges(mu: float, gamma: float, n: int) -> np.ndarray:
    """The 4 x 2n soft-finger edges: the pyramid's edges with torsion +gamma, then -gamma."""
    edges = pyramid_edges(mu, n)
    torsion = gamma * np.concatenate([np.ones(n), -np.ones(n)])
    return np.vstack([np.hstack([edges, edges]), torsion])


def edge_angles(edges: np.ndarray) -> np.ndarray:
    """The tangential angle ``atan2(f2, f1)`` of every column, in ``[0, 2 pi)``."""
    return np.mod(np.arctan2(edges[1], edges[0]), 2 * np.pi)


def same_columns(actual: np.ndarray, expected: np.ndarray, tol: float) -> bool:
    """Whether two matrices hold the same columns (with multiplicity), in any order."""
    if actual.shape != expected.shape:
        return False
    unused = list(range(expected.shape[1]))
    for column in actual.T:
        distances = [np.max(np.abs(column - expected[:, j])) for j in unused]
        best = int(np.argmin(distances)) if distances else -1
        if best < 0 or distances[best] > tol:
            return False
        unused.pop(best)
    return True
