"""Hidden check of 06_grasp_quality's grasp_wrenches: the primitive wrenches of 3-D contacts.

``grasp_wrenches(points, normals, mu, center, L, n=4, gamma=None)`` is judged by
properties, block by block: every force has normal component 1 along the inward normal
and its tip on the circle of radius ``mu``, the ``n`` tangential directions are evenly
spaced (any phase), and every torque is ``((p - center) x f + s n) / L`` with ``s = 0``,
or ``s = +gamma`` and ``-gamma`` once per direction each for a soft finger. The check is
importable from :mod:`gradertests.grasp_quality` as well.
"""

from __future__ import annotations

import numpy as np

from gradertests.harness import Case, Check, Outcome, array_result, run
from gradertests.reference.grasp_quality import tangent_basis
from graspkit.problems import as_rng

__all__ = ["check_grasp_wrenches", "GRASP_WRENCHES"]

#: Absolute tolerance of the edges' forces (their normal parts and tips).
TOL = 1e-9


def grasp_wrench_cases(seed: int) -> list[Case]:
    """Point and soft contacts on a sphere about a random centre, several n and L."""
    rng = as_rng(seed)
    cases = []
    for k, n, gamma in ((2, 4, 0.3), (3, 4, None), (2, 6, None), (3, 5, 0.1), (1, 3, None)):
        center = rng.uniform(-0.5, 0.5, 3)
        outward = rng.normal(size=(k, 3))
        outward /= np.linalg.norm(outward, axis=1, keepdims=True)
        points = center + rng.uniform(0.05, 0.3) * outward + rng.uniform(-0.02, 0.02, 3)
        mu, L = rng.uniform(0.2, 1.0), rng.uniform(0.05, 0.3)
        model = "point contacts" if gamma is None else "soft fingers"
        data = {"points": points, "normals": -outward, "mu": mu, "center": center, "L": L}
        data |= {"n": n, "gamma": gamma}
        kwargs = {"n": n} if gamma is None else {"n": n, "gamma": gamma}
        cases.append(
            Case(
                f"{k} {model} with n = {n} edges, L = {L:.3f}",
                args=(points, -outward, mu, center, L),
                kwargs=kwargs,
                data=data,
            )
        )
    return cases


def _evenly_spaced(angles: np.ndarray, n: int) -> bool:
    steps = np.mod(np.sort(np.mod(angles - angles[0], 2 * np.pi)), 2 * np.pi)
    return bool(np.all(np.abs(steps - 2 * np.pi * np.arange(n) / n) < 1e-7))


def _along(vectors: np.ndarray, normal: np.ndarray) -> bool:
    """Whether every column of ``vectors`` is a multiple of ``normal`` (to 1e-7)."""
    return np.allclose(vectors, np.outer(normal, normal @ vectors), atol=1e-7)


def _edge_force_problem(along: np.ndarray, tangential: np.ndarray, mu: float) -> str | None:
    """Why the edges' forces (normal and tangential parts) are not a pyramid's, or None."""
    if np.allclose(along, -1.0, atol=TOL):
        return "the edges point out of the object (use the inward normals)"
    if np.any(np.abs(along - 1.0) > TOL):
        return "an edge's normal component is not 1"
    if np.any(np.abs(np.linalg.norm(tangential, axis=0) - mu) > TOL * (1 + mu)):
        return "an edge's tip is not on the circle of radius mu (inscribed pyramid)"
    return None


def _edge_torque_problem(forces, torques, point, normal, center, L) -> str | None:
    """Why the edges' torques are not ((p - center) x f) / L plus torsion, or None."""
    lever = np.cross(point - center, forces.T).T
    if _along(torques - lever, normal) and abs(L - 1.0) > 1e-3:
        return "the torques are not divided by L"
    if _along(torques * L - np.cross(point, forces.T).T, normal) and np.linalg.norm(center) > 1e-3:
        return "the torques are taken about the origin, not about the centre"
    if not _along(torques * L - lever, normal):
        return "a torque is not ((p - center) x f) / L plus torsion about the normal"
    return None


def _edge_direction_problem(angles: np.ndarray, torsion: np.ndarray, n: int, gamma) -> str | None:
    """Why the edges' tangent directions and torsions are not the model's, or None."""
    if gamma is None:
        if np.any(np.abs(torsion) > 1e-7):
            return "a point contact's torque has a torsion part"
        return None if _evenly_spaced(angles, n) else "the n edge directions are not evenly spaced"
    if np.any(np.abs(np.abs(torsion) - gamma) > 1e-7):
        return "a soft finger's torsion is not +gamma or -gamma"
    for sign in (1.0, -1.0):
        chosen = angles[np.sign(torsion) == sign]
        if len(chosen) != n or not _evenly_spaced(chosen, n):
            return "the edges with torsion +gamma, or those with -gamma, are not n evenly spaced"
    return None


def _judge_block(block, point, normal, data) -> str | None:
    """Why one contact's block of columns is not its primitive wrenches, or None."""
    mu, center, L, n, gamma = (data[key] for key in ("mu", "center", "L", "n", "gamma"))
    forces, torques = block[:3], block[3:]
    along = normal @ forces
    tangential = forces - np.outer(normal, along)
    problem = _edge_force_problem(along, tangential, mu) or _edge_torque_problem(
        forces, torques, point, normal, center, L
    )
    if problem:
        return problem
    torsion = normal @ (torques * L - np.cross(point - center, forces.T).T)
    x, y = tangent_basis(normal)
    angles = np.arctan2(y @ tangential, x @ tangential)
    return _edge_direction_problem(angles, torsion, n, gamma)


def judge_grasp_wrenches(case: Case, outcome: Outcome) -> str | None:
    """Judge one grasp_wrenches outcome, block by block, by the properties of the columns."""
    data = case.data
    points, normals = data["points"], data["normals"]
    per_contact = data["n"] * (1 if data["gamma"] is None else 2)
    W, problem = array_result(outcome, (6, per_contact * len(points)))
    if problem:
        return problem
    for i, (point, normal) in enumerate(zip(points, normals, strict=True)):
        block = W[:, i * per_contact : (i + 1) * per_contact]
        problem = _judge_block(block, point, normal, data)
        if problem:
            return f"contact {i}: {problem}"
    return None


GRASP_WRENCHES = Check("grasp_wrenches", grasp_wrench_cases, judge_grasp_wrenches)


def check_grasp_wrenches(grasp_wrenches, seed: int) -> None:
    """Hidden check of ``grasp_wrenches(points, normals, mu, center, L, n=4, gamma=None)``."""
    run(GRASP_WRENCHES, grasp_wrenches, seed)
