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
- ``grasp_wrenches`` is judged by properties, block by block, in
  :mod:`gradertests.grasp_quality_wrenches` (importable from here too).
"""

from __future__ import annotations

import numpy as np

from gradertests.grasp_quality_wrenches import GRASP_WRENCHES, check_grasp_wrenches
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


CHECKS = {
    check.function: check
    for check in (PLANAR_PRIMITIVE_WRENCHES, PLANAR_FORCE_CLOSURE, FERRARI_CANNY, GRASP_WRENCHES)
}
