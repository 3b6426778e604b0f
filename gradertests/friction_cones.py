"""Hidden checks of 04_friction_cones: in_friction_cone, pyramid_edges, soft_finger_edges.

A hidden test cell calls one ``check_*`` function with the student's function and a
seed. ``in_friction_cone`` is judged on forces whose verdict is clear: well inside,
well outside, on the boundary of the closed cone (within 1e-12: inside), 1e-6 outside
(outside), below the apex plane, and on the input errors. The edges are judged by their
properties: normalized to ``f3 = 1``, tips on the circle of radius ``mu`` (inscribed),
the angles ``t_k = 2 pi k / n``; the soft-finger edges as a set of columns, so any order
is right, and against the student's own ``pyramid_edges`` when they build on it.
"""

from __future__ import annotations

import numpy as np

from gradertests.harness import (
    Case,
    Check,
    Outcome,
    array_result,
    as_verdict,
    bind,
    helper_signature,
    run,
)
from gradertests.reference.friction_cones import (
    edge_angles,
    in_friction_cone,
    same_columns,
    soft_finger_edges,
)
from graspkit.problems import as_rng

__all__ = ["check_in_friction_cone", "check_pyramid_edges", "check_soft_finger_edges", "CHECKS"]

EDGE_TOL = 1e-9
ERROR = "error"


# --- in_friction_cone --------------------------------------------------------------


def _cone_case(kind: str, f, mu: float, gamma: float | None = None) -> Case:
    f = np.asarray(f, dtype=float)
    try:
        expected = in_friction_cone(f, mu, gamma)
    except ValueError:
        expected = ERROR
    kwargs = {} if gamma is None else {"gamma": gamma}
    return Case(kind, args=(f, mu), kwargs=kwargs, data={"expected": expected})


def _tangent(radius: float, angle: float) -> list[float]:
    return [radius * np.cos(angle), radius * np.sin(angle)]


def in_cone_cases(seed: int) -> list[Case]:
    """Clear verdicts for point contacts and soft fingers, boundaries, the apex, errors."""
    rng = as_rng(seed)
    mu, gamma = rng.uniform(0.3, 1.2), rng.uniform(0.05, 0.4)
    cases = []

    def point(kind, fraction, f3=None, offset=0.0, mu=mu):
        f3 = rng.uniform(1.0, 3.0) if f3 is None else f3
        radius = fraction * mu * f3 + offset * f3
        return _cone_case(kind, [*_tangent(radius, rng.uniform(0, 2 * np.pi)), f3], mu)

    def soft(kind, fraction, torsion, offset=0.0):
        f3 = rng.uniform(1.0, 3.0)
        f4 = rng.choice([-1.0, 1.0]) * (torsion * gamma * f3 + offset * f3)
        tangential = _tangent(fraction * mu * f3, rng.uniform(0, 2 * np.pi))
        return _cone_case(kind, [*tangential, f3, f4], mu, gamma)

    for _ in range(2):
        cases.append(point("a point-contact force well inside the cone", rng.uniform(0.1, 0.8)))
        cases.append(point("a point-contact force well outside the cone", rng.uniform(1.3, 3.0)))
    cases += [
        _cone_case("a point-contact force exactly on the cone's boundary", [3, 4, 10], 0.5),
        _cone_case("a point-contact force exactly on the cone's boundary", [-4, 3, 10], 0.5),
        point("a force 1e-12 outside the boundary (inside the closed cone)", 1.0, offset=1e-12),
        point("a force about 1e-6 outside the cone's boundary", 1.0, offset=1e-6),
        _cone_case("the apex f = 0 of the closed cone", [0, 0, 0], mu),
        _cone_case("a normal force on a frictionless contact (mu = 0)", [0, 0, 2.0], 0.0),
        _cone_case("a force pulling on the contact (f3 < 0)", [0.05, -0.05, -1.0], mu),
        _cone_case("a force pulling on the contact (f3 < 0)", [0, 0, -1e-6], mu),
        soft("a soft-finger force well inside the cone", rng.uniform(0.1, 0.8), 0.5),
        soft("a soft-finger force with too much torsion", rng.uniform(0.1, 0.8), 2.0),
        soft("a soft-finger force outside in its tangential part", rng.uniform(1.3, 3.0), 0.5),
        _cone_case("a soft-finger force with torsion on its bound", [0, 3, 8, 2], 0.5, 0.25),
        _cone_case("a soft-finger force with torsion on its bound", [3, 0, 8, -2], 0.5, 0.25),
        soft("a soft-finger force 1e-12 beyond its torsion bound (inside)", 0.5, 1.0, 1e-12),
        soft("a soft-finger force about 1e-6 beyond its torsion bound", 0.5, 1.0, 1e-6),
        _cone_case("the apex f = 0 of the soft-finger cone", [0, 0, 0, 0], mu, gamma),
        _cone_case("a pulling soft-finger force (f3 < 0)", [0.05, 0, -1.0, 0.0], mu, gamma),
        _cone_case("a force f of shape (2,)", [0.0, 1.0], mu),
        _cone_case("a force f of shape (5,)", [0.0, 0.0, 1.0, 0.0, 0.0], mu, gamma),
        _cone_case("a force f of shape (2, 3)", [[0, 0, 1.0], [0, 0, 1.0]], mu),
        _cone_case("a negative mu", [0.0, 0.0, 1.0], -0.5),
        _cone_case("a negative gamma", [0.0, 0.0, 1.0, 0.0], mu, -0.1),
        _cone_case("a soft-finger 4-vector given without gamma", [0.0, 0.0, 1.0, 0.0], mu),
        _cone_case("a point-contact 3-vector given with a gamma", [0.0, 0.0, 1.0], mu, gamma),
    ]
    return cases


def judge_in_cone(case: Case, outcome: Outcome) -> str | None:
    """Judge one in_friction_cone outcome: the right verdict, or ValueError on bad input."""
    expected = case.data["expected"]
    if expected == ERROR:
        if not outcome.raised:
            return "returned a verdict instead of raising ValueError"
        if outcome.error != "ValueError":
            return f"raised {outcome.error} instead of ValueError"
        return None
    if outcome.raised:
        return f"raised {outcome.describe_error()} on a valid force"
    verdict = as_verdict(outcome.value)
    if verdict is None:
        return f"should return True or False, got {type(outcome.value).__name__}"
    if verdict != expected:
        return "says the force is inside" if verdict else "says the force is outside"
    return None


IN_FRICTION_CONE = Check("in_friction_cone", in_cone_cases, judge_in_cone)


def check_in_friction_cone(in_friction_cone, seed: int) -> None:
    """Hidden check of ``in_friction_cone(f, mu, gamma=None)``."""
    run(IN_FRICTION_CONE, in_friction_cone, seed)


# --- pyramid_edges -----------------------------------------------------------------


def _edge_problem(edges: np.ndarray, mu: float) -> str | None:
    """The first failed property of the force rows of a set of edges (any order)."""
    if np.any(np.abs(edges[2] - 1.0) > EDGE_TOL):
        return "an edge's normal component f3 is not 1"
    if np.any(np.abs(np.hypot(edges[0], edges[1]) - mu) > EDGE_TOL * (1 + mu)):
        return "an edge's tip is not on the circle of radius mu (the pyramid must be inscribed)"
    return None


def _angle_gap(angles: np.ndarray, targets: np.ndarray) -> np.ndarray:
    gap = np.mod(angles - targets, 2 * np.pi)
    return np.minimum(gap, 2 * np.pi - gap)


def _same_angles(found: np.ndarray, targets: np.ndarray, tol: float = 1e-8) -> bool:
    """Whether ``found`` holds each of the distinct ``targets`` once (angles mod 2 pi)."""
    if found.shape != targets.shape:
        return False
    gaps = _angle_gap(found[:, None], targets[None, :])
    return bool(np.all(gaps.min(axis=0) <= tol) and np.all(gaps.min(axis=1) <= tol))


def _mu_values(rng) -> list[float]:
    return [rng.uniform(0.2, 0.9), rng.uniform(1.1, 1.8), rng.uniform(0.2, 0.9)]


def pyramid_cases(seed: int) -> list[Case]:
    """Pyramids with 3 to 13 edges, mu below and above 1."""
    rng = as_rng(seed)
    low, high, other = _mu_values(rng)
    params = [(low, 4), (high, 3), (other, 5), (rng.uniform(0.3, 0.9), 8), (low, 13)]
    return [
        Case(f"a pyramid with n = {n} edges", args=(mu, n), data={"mu": mu, "n": n})
        for mu, n in params
    ]


def judge_pyramid(case: Case, outcome: Outcome) -> str | None:
    """Judge one pyramid_edges outcome: shape, normalization, inscribed tips, the angles t_k."""
    mu, n = case.data["mu"], case.data["n"]
    edges, problem = array_result(outcome, (3, n))
    if problem:
        return problem
    problem = _edge_problem(edges, mu)
    if problem:
        return problem
    targets = 2 * np.pi * np.arange(n) / n
    if np.any(_angle_gap(edge_angles(edges), targets) > 1e-8):
        return "column k is not at the angle t_k = 2 pi k / n"
    return None


PYRAMID_EDGES = Check("pyramid_edges", pyramid_cases, judge_pyramid)


def check_pyramid_edges(pyramid_edges, seed: int) -> None:
    """Hidden check of ``pyramid_edges(mu, n)``."""
    run(PYRAMID_EDGES, pyramid_edges, seed)


# --- soft_finger_edges -------------------------------------------------------------

_PYRAMID_SIGNATURE = helper_signature("mu", "n")


def soft_finger_cases(seed: int) -> list[Case]:
    """Soft-finger pyramids with 3 to 8 tangential directions."""
    rng = as_rng(seed)
    low, high, other = _mu_values(rng)
    params = [(low, rng.uniform(0.05, 0.5), 4), (high, rng.uniform(0.05, 0.5), 3)]
    params += [(other, rng.uniform(0.05, 0.5), 6), (rng.uniform(0.3, 0.9), 1.3, 8)]
    return [
        Case(
            f"soft-finger edges with n = {n} tangential directions",
            args=(mu, gamma, n),
            data={"mu": mu, "gamma": gamma, "n": n},
        )
        for mu, gamma, n in params
    ]


def _torsion_extensions(pyramid: np.ndarray, gamma: float) -> list[np.ndarray]:
    """The right soft-finger edges on a given 3 x n pyramid: torsion +-gamma, or +-gamma f3."""
    doubled = np.hstack([pyramid, pyramid])
    ones = np.ones(pyramid.shape[1])
    constant = gamma * np.concatenate([ones, -ones])
    per_unit = gamma * np.concatenate([pyramid[2], -pyramid[2]])
    return [np.vstack([doubled, constant]), np.vstack([doubled, per_unit])]


def _built_on_own_pyramid(case: Case, outcome: Outcome, edges: np.ndarray) -> bool:
    """Whether the edges are the right torsion extension of the student's own pyramid_edges."""
    mu, gamma, n = case.data["mu"], case.data["gamma"], case.data["n"]
    for call in outcome.calls:
        arguments = bind(_PYRAMID_SIGNATURE, call)
        if arguments is None or call.outcome.raised:
            continue
        try:
            same_input = np.isclose(float(arguments["mu"]), mu) and int(arguments["n"]) == n
        except (TypeError, ValueError):
            continue
        pyramid = call.outcome.value
        if not same_input or not isinstance(pyramid, np.ndarray) or pyramid.shape != (3, n):
            continue
        if any(same_columns(edges, c, EDGE_TOL) for c in _torsion_extensions(pyramid, gamma)):
            return True
    return False


def judge_soft_finger(case: Case, outcome: Outcome) -> str | None:
    """Judge one soft_finger_edges outcome, as a set of columns (any order is right).

    Right are the ``2n`` edges of the conventions, or the same torsion extension of the
    student's own ``pyramid_edges(mu, n)`` when the function builds on it: a wrong
    pyramid is graded in its own cell.
    """
    mu, gamma, n = case.data["mu"], case.data["gamma"], case.data["n"]
    edges, problem = array_result(outcome, (4, 2 * n))
    if problem:
        return problem
    if same_columns(edges, soft_finger_edges(mu, gamma, n), EDGE_TOL):
        return None
    if _built_on_own_pyramid(case, outcome, edges):
        return None
    problem = _edge_problem(edges[:3], mu)
    if problem:
        return problem
    if np.any(np.abs(np.abs(edges[3]) - gamma) > EDGE_TOL * (1 + gamma)):
        return "an edge's torsion f4 is not +gamma or -gamma"
    targets = 2 * np.pi * np.arange(n) / n
    angles = edge_angles(edges)
    for sign in (1.0, -1.0):
        if not _same_angles(angles[np.sign(edges[3]) == sign], targets):
            return (
                "the edges with torsion +gamma, or those with -gamma, are not the n tangential "
                "directions t_k = 2 pi k / n (torsion must be bounded on both sides)"
            )
    return "the columns are not the pyramid's edges with torsion +gamma and -gamma"


SOFT_FINGER_EDGES = Check(
    "soft_finger_edges", soft_finger_cases, judge_soft_finger, spies=("pyramid_edges",)
)


def check_soft_finger_edges(soft_finger_edges, seed: int) -> None:
    """Hidden check of ``soft_finger_edges(mu, gamma, n)`` (its columns in any order)."""
    run(SOFT_FINGER_EDGES, soft_finger_edges, seed)


CHECKS = {check.function: check for check in (IN_FRICTION_CONE, PYRAMID_EDGES, SOFT_FINGER_EDGES)}
