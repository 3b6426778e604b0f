"""Hidden checks of 06_grasp_quality: planar wrenches and closure, epsilon, object wrenches.

A hidden test cell calls one ``check_*`` function with the student's function and a
seed.

- ``planar_primitive_wrenches`` is judged contact by contact: columns ``2i`` and
  ``2i + 1`` must be the two edges ``n +- mu t`` of contact ``i`` as wrenches
  ``(f_x, f_y, tau)`` about the origin, in either order; bad shapes and a negative ``mu``
  must raise ``ValueError``.
- ``planar_force_closure`` is judged on grasps whose verdict is clear: the classic cases
  (opposed fingers, three frictionless fingers whose normals meet, a frictionless
  pinwheel), grasps exactly on the boundary (the origin on a facet: no closure), flat
  wrench sets (collinear or coincident contacts, ``mu = 0``) and random grasps with an
  epsilon of at least 1e-3, or none even with 20 % more friction.
- ``ferrari_canny`` is judged against the reference epsilon (relative 1e-7); 0 must come
  back (within 1e-9) for an origin outside, on the boundary, or a flat hull.
- ``grasp_wrenches`` is judged by properties, block by block: every force has normal
  component 1 along the inward normal and its tip on the circle of radius ``mu``, the
  ``n`` tangential directions are evenly spaced (any phase), and every torque is
  ``((p - center) x f + s n) / L`` with ``s = 0``, or ``s = +gamma`` and ``-gamma`` once
  per direction each for a soft finger.
"""

from __future__ import annotations

import numpy as np

from gradertests.harness import (
    Case,
    Check,
    Outcome,
    array_result,
    judge_known_verdict,
    run,
)
from gradertests.reference.friction_cones import same_columns
from gradertests.reference.grasp_quality import (
    ferrari_canny,
    planar_primitive_wrenches,
    tangent_basis,
)
from graspkit.problems import as_rng

__all__ = [
    "check_planar_primitive_wrenches",
    "check_planar_force_closure",
    "check_ferrari_canny",
    "check_grasp_wrenches",
    "CHECKS",
]

TOL = 1e-9
EPSILON_RTOL = 1e-7
CLEAR_EPSILON = 1e-3
ERROR = "error"


def _on_circle(rng, k: int, radius: float, center=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Contacts at ``k`` random angles on a circle, with inward unit normals."""
    angles = np.sort(rng.uniform(0, 2 * np.pi, k))
    outward = np.column_stack([np.cos(angles), np.sin(angles)])
    return np.asarray(center) + radius * outward, -outward


# --- planar_primitive_wrenches ----------------------------------------------------


def _wrench_case(kind: str, points, normals, mu: float) -> Case:
    points, normals = np.asarray(points, dtype=float), np.asarray(normals, dtype=float)
    try:
        expected = planar_primitive_wrenches(points, normals, mu)
    except ValueError:
        expected = ERROR
    return Case(kind, args=(points, normals, mu), data={"expected": expected})


def planar_wrench_cases(seed: int) -> list[Case]:
    """Contacts on circles (centred off the origin too), mu = 0, coincident points, errors."""
    rng = as_rng(seed)
    cases = []
    for k, center in ((2, (0.0, 0.0)), (3, (0.7, -0.4)), (4, (-1.2, 0.9))):
        p, n = _on_circle(rng, k, rng.uniform(0.5, 2.0), center)
        cases.append(_wrench_case(f"{k} contacts on a circle", p, n, rng.uniform(0.2, 1.2)))
    p, n = _on_circle(rng, 3, 1.0, (0.3, 0.2))
    cases += [
        _wrench_case("frictionless contacts (mu = 0)", p, n, 0.0),
        _wrench_case("one contact", p[:1], n[:1], 0.6),
        _wrench_case(
            "two contacts at the same point", [[1.0, 0.5], [1.0, 0.5]], [[-1, 0], [0, -1]], 0.4
        ),
        _wrench_case("points of shape (2, 3)", np.ones((2, 3)), np.ones((2, 3)), 0.5),
        _wrench_case("normals of another shape than the points", p, n[:2], 0.5),
        _wrench_case("a negative mu", p, n, -0.3),
    ]
    return cases


def _describe_block(block: np.ndarray, expected: np.ndarray) -> str:
    flipped = expected * np.array([[1.0], [1.0], [-1.0]])
    if same_columns(block, flipped, TOL):
        return "a torque has the wrong sign (tau = x f_y - y f_x)"
    if same_columns(block, -expected, TOL):
        return "the edges point out of the object (use the inward normals)"
    scale = np.linalg.norm(expected[:2, :1])
    if scale > 0 and same_columns(block, expected / scale, TOL):
        return "an edge's normal component is not 1"
    return "columns 2i and 2i + 1 are not the two edges n +- mu t of contact i as wrenches"


def judge_planar_wrenches(case: Case, outcome: Outcome) -> str | None:
    """Judge one planar_primitive_wrenches outcome, contact by contact (columns in pairs)."""
    expected = case.data["expected"]
    if isinstance(expected, str):
        if not outcome.raised:
            return "returned wrenches instead of raising ValueError"
        return None if outcome.error == "ValueError" else f"raised {outcome.error}, not ValueError"
    W, problem = array_result(outcome, expected.shape)
    if problem:
        return problem
    for i in range(expected.shape[1] // 2):
        block, wanted = W[:, 2 * i : 2 * i + 2], expected[:, 2 * i : 2 * i + 2]
        if not same_columns(block, wanted, TOL):
            return _describe_block(block, wanted)
    return None


PLANAR_PRIMITIVE_WRENCHES = Check(
    "planar_primitive_wrenches", planar_wrench_cases, judge_planar_wrenches
)


def check_planar_primitive_wrenches(planar_primitive_wrenches, seed: int) -> None:
    """Hidden check of ``planar_primitive_wrenches(points, normals, mu)``."""
    run(PLANAR_PRIMITIVE_WRENCHES, planar_primitive_wrenches, seed)


# --- planar_force_closure ---------------------------------------------------------


def _closure_case(kind: str, points, normals, mu: float, expected: bool) -> Case:
    points, normals = np.asarray(points, dtype=float), np.asarray(normals, dtype=float)
    return Case(kind, args=(points, normals, mu), data={"expected": expected})


def _epsilon(points, normals, mu: float) -> float:
    return ferrari_canny(planar_primitive_wrenches(points, normals, mu))


def _offset_pair(offset: float) -> tuple[np.ndarray, np.ndarray]:
    """Fingers on the faces x = -1 and x = +1 of a box, offset by +-offset along y."""
    return np.array([[-1.0, -offset], [1.0, offset]]), np.array([[1.0, 0.0], [-1.0, 0.0]])


def _random_clear_grasps(rng, count: int) -> list[Case]:
    cases, attempts = [], 0
    while len(cases) < count and attempts < 400:
        attempts += 1
        k = int(rng.integers(2, 5))
        p, n = _on_circle(rng, k, rng.uniform(0.5, 1.5), rng.uniform(-1, 1, 2))
        mu = float(rng.choice([0.0, rng.uniform(0.1, 1.0)]))
        if _epsilon(p, n, mu) >= CLEAR_EPSILON:
            cases.append(_closure_case(f"{k} random contacts on a circle", p, n, mu, True))
        elif _epsilon(p, n, 1.2 * mu + 0.05) == 0.0:
            cases.append(_closure_case(f"{k} random contacts on a circle", p, n, mu, False))
    return cases


def planar_closure_cases(seed: int) -> list[Case]:
    """The classic grasps, exact boundaries, flat wrench sets and clear random grasps."""
    rng = as_rng(seed)
    r = rng.uniform(0.5, 2.0)
    opposed = np.array([[r, 0.0], [-r, 0.0]]), np.array([[-1.0, 0.0], [1.0, 0.0]])
    spokes = np.array([0.0, 2 * np.pi / 3, 4 * np.pi / 3]) + rng.uniform(0, np.pi)
    three = r * np.column_stack([np.cos(spokes), np.sin(spokes)])
    pinwheel = np.array([[-1.0, 0.5], [1.0, -0.5], [0.5, -1.0], [-0.5, 1.0]])
    pinwheel_normals = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    mu = rng.uniform(0.1, 0.9)
    offset = 0.25  # the line between the fingers leans by atan(0.25 / 1)
    cases = [
        _closure_case("two opposed fingers on a disk with friction", *opposed, mu, True),
        _closure_case("two opposed fingers on a disk without friction", *opposed, 0.0, False),
        _closure_case(
            "three frictionless fingers whose normals meet in a point",
            three,
            -three / r,
            0.0,
            False,
        ),
        _closure_case("three fingers on a disk with friction", three, -three / r, mu, True),
        _closure_case(
            "four frictionless fingers in a pinwheel", pinwheel, pinwheel_normals, 0.0, True
        ),
        _closure_case(
            "four frictionless fingers whose normals meet in a point",
            [[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]],
            pinwheel_normals,
            0.0,
            False,
        ),
        _closure_case("two offset fingers with enough friction", *_offset_pair(offset), 0.4, True),
        _closure_case(
            "two offset fingers with too little friction", *_offset_pair(offset), 0.2, False
        ),
        _closure_case(
            "two offset fingers with mu exactly on the boundary (the origin on a facet)",
            *_offset_pair(offset),
            0.25,
            False,
        ),
        _closure_case(
            "collinear contacts pressing across their line without friction",
            [[-1.0, 0.0], [0.0, 0.0], [1.0, 0.0]],
            [[0.0, 1.0], [0.0, -1.0], [0.0, 1.0]],
            0.0,
            False,
        ),
        _closure_case(
            "two fingers pinching one point from both sides",
            [[0.6, 0.3], [0.6, 0.3]],
            [[1.0, 0.0], [-1.0, 0.0]],
            0.8,
            False,
        ),
    ]
    return cases + _random_clear_grasps(rng, 4)


PLANAR_FORCE_CLOSURE = Check("planar_force_closure", planar_closure_cases, judge_known_verdict)


def check_planar_force_closure(planar_force_closure, seed: int) -> None:
    """Hidden check of ``planar_force_closure(points, normals, mu)``."""
    run(PLANAR_FORCE_CLOSURE, planar_force_closure, seed)


# --- ferrari_canny ----------------------------------------------------------------


def _epsilon_case(kind: str, W) -> Case:
    W = np.asarray(W, dtype=float)
    return Case(kind, args=(W,), data={"epsilon": ferrari_canny(W)})


def _inside_cloud(rng, d: int, m: int) -> np.ndarray:
    while True:
        W = rng.normal(size=(d, m)) + rng.uniform(-0.2, 0.2, (d, 1))
        if ferrari_canny(W) >= CLEAR_EPSILON:
            return W


def epsilon_cases(seed: int) -> list[Case]:
    """Clouds around the origin in 3-D and 6-D, and every way for epsilon to be zero."""
    rng = as_rng(seed)
    inside3, inside6 = _inside_cloud(rng, 3, 10), _inside_cloud(rng, 6, 12)
    simplex = np.hstack([np.eye(3), -np.ones((3, 1))]) * rng.uniform(0.5, 2.0)
    boundary = planar_primitive_wrenches(*_offset_pair(0.25), 0.25)
    flat = np.vstack([rng.normal(size=(2, 8)), np.zeros((1, 8))])
    tilted = np.linalg.qr(rng.normal(size=(3, 3)))[0] @ flat
    cases = [
        _epsilon_case("random wrenches around the origin in 3-D", inside3),
        _epsilon_case("random wrenches around the origin in 6-D", inside6),
        _epsilon_case("a simplex of d + 1 wrenches around the origin", simplex),
        _epsilon_case("wrenches around the origin, each given twice", np.hstack([inside3] * 2)),
        _epsilon_case(
            "the primitive wrenches of two opposed planar fingers",
            planar_primitive_wrenches([[1.0, 0.0], [-1.0, 0.0]], [[-1, 0], [1, 0]], 0.5),
        ),
        _epsilon_case("wrenches with the origin outside their hull", inside3 + 5.0),
        _epsilon_case("wrenches in 6-D with the origin outside their hull", inside6 - 4.0),
        _epsilon_case("wrenches with the origin exactly on a facet", boundary),
        _epsilon_case("a flat hull through the origin (less than full dimension)", tilted),
        _epsilon_case("a flat hull in 6-D (two point contacts)", _two_point_contacts(rng)),
        _epsilon_case("fewer than d + 1 wrenches", inside3[:, :3]),
    ]
    return cases


def _two_point_contacts(rng) -> np.ndarray:
    from gradertests.reference.grasp_quality import grasp_wrenches

    return grasp_wrenches(
        [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]], [[-1, 0, 0], [1, 0, 0]], 0.5, np.zeros(3), 1.0, 6
    )


def judge_epsilon(case: Case, outcome: Outcome) -> str | None:
    """Judge one ferrari_canny outcome: a float, the reference epsilon, 0 when not inside."""
    if outcome.raised:
        return f"raised {outcome.describe_error()}"
    value = outcome.value
    if not isinstance(value, (float, int, np.ndarray)) or np.ndim(value) != 0:
        return f"should return a float, got {type(value).__name__}"
    epsilon, expected = float(value), case.data["epsilon"]
    if not np.isfinite(epsilon):
        return "returned NaN or infinity"
    if expected == 0.0:
        return (
            None
            if abs(epsilon) <= TOL
            else "should return 0 when the origin is not strictly inside"
        )
    if epsilon <= TOL:
        return "returned 0 although the origin is strictly inside"
    if abs(epsilon - expected) > EPSILON_RTOL * max(1.0, expected):
        return "is not the distance from the origin to the nearest facet of the hull"
    return None


FERRARI_CANNY = Check("ferrari_canny", epsilon_cases, judge_epsilon)


def check_ferrari_canny(ferrari_canny, seed: int) -> None:
    """Hidden check of ``ferrari_canny(W)``."""
    run(FERRARI_CANNY, ferrari_canny, seed)


# --- grasp_wrenches ---------------------------------------------------------------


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


CHECKS = {
    check.function: check
    for check in (PLANAR_PRIMITIVE_WRENCHES, PLANAR_FORCE_CLOSURE, FERRARI_CANNY, GRASP_WRENCHES)
}
