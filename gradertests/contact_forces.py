"""Hidden checks of 05_contact_forces: min_norm_contact_forces, is_force_closure, the theorem.

A hidden test cell calls one ``check_*`` function with the student's function and a
seed. The cases are seeded soft-finger grasps of the cube ``|x|, |y|, |z| <= 1``.

- ``min_norm_contact_forces`` is judged by properties of the returned forces: they
  balance the wrench (``G f = -w``), every contact's block lies in its pyramid (found by
  non-negative least squares), and ``|f|^2`` is no larger than an independent solve's
  optimal value (Clarabel, over the pyramid weights); where no forces exist, a
  ``ValueError``. Random cases are kept when they are well conditioned (a clear
  force-closure margin, forces of order one); no case is dropped because some solver
  fails on it: the exercise names the solver to use (Clarabel), and
  ``python -m gradertests.bench.contact_solvers`` measures the model answer on 10,000
  random problems.
- ``is_force_closure`` is judged only on grasps whose verdict is clear (see
  :func:`~gradertests.reference.contact_forces.clear_closure`: the rank of the primitive
  wrenches ``W``, a closure or a separation margin of at least 1e-2), among them
  frictionless (``mu = 0``) and torsionless (``gamma = 0``) contacts, where ``rank G = 6``
  does not mean ``rank W = 6``, and a grasp in force closure with the exact cones but not
  with the pyramids (which an answer that ignores the pyramids gets wrong).
- ``two_soft_finger_force_closure`` is judged on contact pairs whose angles between the
  line and the normals are at least 0.02 rad away from ``atan(mu)``, against the
  theorem's condition (which is what the function is asked to apply).
"""

from __future__ import annotations

import numpy as np

from gradertests.harness import Case, Check, Outcome, array_result, judge_known_verdict, run
from gradertests.reference.contact_forces import (
    clear_closure,
    closure_margin,
    grasp_map,
    line_angles,
    min_norm_optimum,
    primitive_wrenches,
    pyramid_residual,
    two_finger_closure,
)
from graspkit.contacts import contact_frame, random_box_contact_frame, random_unit_vector
from graspkit.problems import as_rng
from graspkit.shapes import Box
from graspkit.spatial import rotation_about

__all__ = [
    "check_min_norm_contact_forces",
    "check_is_force_closure",
    "check_two_soft_finger_force_closure",
    "CHECKS",
]

CUBE = Box.cube(1.0)
BALANCE_TOL = 1e-5
PYRAMID_TOL = 1e-3
OBJECTIVE_RTOL = 1e-3
ANGLE_MARGIN = 0.02
_ATTEMPTS = 500


def _face_frame(face: str, uv=(0.0, 0.0), spin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    R, p = contact_frame(CUBE.surface_point(face, uv), CUBE.inward_normal(face))
    return R @ rotation_about("z", spin), p


def _random_grasp(rng, k: int) -> np.ndarray:
    return grasp_map([random_box_contact_frame(CUBE, rng) for _ in range(k)])


def _cone_parameters(rng) -> tuple[float, float, int]:
    return rng.uniform(0.35, 1.0), rng.uniform(0.05, 0.3), int(rng.choice([4, 5, 6, 8]))


# --- min_norm_contact_forces -------------------------------------------------------


def _force_case(kind: str, G, w, mu, gamma, n) -> Case:
    optimum = min_norm_optimum(G, w, mu, gamma, n)
    if optimum.status not in {"optimal", "infeasible"}:  # the reference never guesses
        raise RuntimeError(f"the reference QP failed ({optimum.status}) on: {kind}")
    data = dict(G=G, w=w, mu=mu, gamma=gamma, n=n, status=optimum.status, value=optimum.value)
    return Case(kind, args=(G, w, mu, gamma, n), data=data)


def _benign_random_cases(rng, count: int) -> list[Case]:
    """Random three-finger force-closure grasps and wrenches, scaled so that |f| = 2."""
    cases = []
    for _ in range(_ATTEMPTS):
        G = _random_grasp(rng, 3)
        mu, gamma, n = _cone_parameters(rng)
        if closure_margin(primitive_wrenches(G, mu, gamma, n)) < 0.05:
            continue
        w = rng.normal(size=6)
        optimum = min_norm_optimum(G, w, mu, gamma, n)
        if optimum.status != "optimal" or np.sqrt(optimum.value) > 10 * np.linalg.norm(w):
            continue
        w = w * 2.0 / np.sqrt(optimum.value)
        kind = "a random three-finger force-closure grasp resisting a random wrench"
        cases.append(_force_case(kind, G, w, mu, gamma, n))
        if len(cases) == count:
            return cases
    raise RuntimeError("could not make enough well-conditioned random grasps")


def force_cases(seed: int) -> list[Case]:
    """The weight example, a torque about the finger line, random grasps, two impossible ones."""
    rng = as_rng(seed)
    mu, gamma = rng.uniform(0.4, 0.9), rng.uniform(0.05, 0.3)
    weight = rng.uniform(1.0, 3.0)
    holding = grasp_map([_face_frame("-y"), _face_frame("+y")])
    across = grasp_map([_face_frame("+x", spin=rng.uniform(0, 6)), _face_frame("-x")])
    torque = np.r_[0.0, 0.0, 0.0, rng.uniform(0.2, 0.5), 0.0, 0.0]
    below = grasp_map([_face_frame("-z", uv) for uv in ((0.5, 0.0), (-0.4, 0.5), (0.0, -0.6))])
    lift = np.r_[rng.normal(size=2) * 0.2, rng.uniform(0.5, 2.0), rng.normal(size=3) * 0.2]
    single = grasp_map([_face_frame("-z")])
    sideways = np.r_[rng.uniform(0.5, 1.0), 0.0, 0.0, 0.0, 0.0, 0.0]
    cases = [
        _force_case(
            "two fingers on opposite faces holding the cube against its weight",
            holding,
            np.r_[0.0, 0.0, -weight, 0.0, 0.0, 0.0],
            mu,
            gamma,
            8,
        ),
        _force_case(
            "two fingers holding the cube against its weight, a six-edge pyramid",
            holding,
            np.r_[0.0, 0.0, -weight, 0.0, 0.0, 0.0],
            mu,
            gamma,
            6,
        ),
        _force_case(
            "two fingers resisting a torque about the line between them",
            across,
            torque,
            mu,
            gamma,
            int(rng.choice([4, 6])),
        ),
    ]
    cases += _benign_random_cases(rng, 3)
    cases += [
        _force_case(
            "fingers only under the cube and a wrench that lifts it (no forces can balance it)",
            below,
            lift,
            mu,
            gamma,
            6,
        ),
        _force_case(
            "one finger under the cube and a sideways push (no forces can balance it)",
            single,
            sideways,
            mu,
            gamma,
            4,
        ),
    ]
    return cases


def _no_forces_problem(outcome: Outcome) -> str | None:
    """Judge a case where no forces in the pyramids balance the wrench: a ValueError is due."""
    if not outcome.raised:
        return "returned forces where no forces in the pyramids balance the wrench"
    if outcome.error not in {"ValueError", "SolveError"}:
        return f"raised {outcome.error} instead of ValueError when no forces exist"
    return None


def _outside_pyramids(f: np.ndarray, data: dict) -> bool:
    """Whether some contact's block of 4 forces lies outside its friction pyramid."""
    for i in range(f.size // 4):
        block = f[4 * i : 4 * i + 4]
        residual = pyramid_residual(block, data["mu"], data["gamma"], data["n"])
        if residual > PYRAMID_TOL * (1 + np.linalg.norm(block)):
            return True
    return False


def judge_forces(case: Case, outcome: Outcome) -> str | None:
    """Judge one min_norm_contact_forces outcome: balance, pyramids, least |f|^2, or the error."""
    data = case.data
    if data["status"] != "optimal":
        return _no_forces_problem(outcome)
    size = data["G"].shape[1]
    f, problem = array_result(outcome, (size,), " where balancing forces exist")
    if problem:
        return problem
    w = data["w"]
    if np.linalg.norm(data["G"] @ f + w) > BALANCE_TOL * (1 + np.linalg.norm(w)):
        return "the forces do not balance the wrench (G f should be -w)"
    if _outside_pyramids(f, data):
        return "a contact's force is outside its friction pyramid"
    if f @ f > data["value"] * (1 + OBJECTIVE_RTOL) + 1e-6:
        return "the forces balance the wrench inside the pyramids, but |f|^2 is not the smallest"
    return None


MIN_NORM_CONTACT_FORCES = Check("min_norm_contact_forces", force_cases, judge_forces)


def check_min_norm_contact_forces(min_norm_contact_forces, seed: int) -> None:
    """Hidden check of ``min_norm_contact_forces(G, w, mu, gamma, n)``."""
    run(MIN_NORM_CONTACT_FORCES, min_norm_contact_forces, seed)


# --- is_force_closure --------------------------------------------------------------


def _closure_case(kind: str, G, mu, gamma, n, expected: bool) -> Case:
    if clear_closure(G, mu, gamma, n) is not expected:  # every hand-made case must be clear
        raise RuntimeError(f"a force-closure case without a clear verdict: {kind}")
    return Case(kind, args=(G, mu, gamma, n), data={"expected": expected})


def _pinwheel() -> np.ndarray:
    """Six fingers, one per face, offset so that the normal forces' moments cancel.

    Frictionless soft fingers there are in force closure (torsion supplies the missing
    torque directions); frictionless point contacts (``gamma = 0`` too) are not.
    """
    contacts = [
        ((1.0, -0.5, -0.5), (-1.0, 0.0, 0.0)),
        ((-1.0, 0.5, 0.5), (1.0, 0.0, 0.0)),
        ((-0.5, 1.0, -0.5), (0.0, -1.0, 0.0)),
        ((0.5, -1.0, 0.5), (0.0, 1.0, 0.0)),
        ((-0.5, -0.5, 1.0), (0.0, 0.0, -1.0)),
        ((0.5, 0.5, -1.0), (0.0, 0.0, 1.0)),
    ]
    return grasp_map([contact_frame(point, normal) for point, normal in contacts])


def _between_pyramid_and_cone(mu: float, n: int) -> np.ndarray:
    """Two opposed fingers across the cube, the segment between the pyramids and the cones.

    The second finger is offset so that the segment lies inside both round cones but
    outside both n-edge pyramids (half way between two edges of each).
    """
    inner, outer = np.arctan(mu * np.cos(np.pi / n)), np.arctan(mu)
    first = contact_frame([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0])  # tangent axes y, z
    R, p = first
    middle = np.pi / n  # half way between the edges at t = 0 and t = 2 pi / n
    offset = (
        2 * np.tan(0.5 * (inner + outer)) * (np.cos(middle) * R[:, 0] + np.sin(middle) * R[:, 1])
    )
    second = contact_frame([1.0, 0.0, 0.0] + offset, [-1.0, 0.0, 0.0])
    R2 = second[0]
    # turn the second frame so that its edges mirror the first one's about the segment
    spin = np.arctan2(-offset @ R2[:, 1], -offset @ R2[:, 0]) - middle
    return grasp_map([first, (R2 @ rotation_about("z", spin), second[1])])


def closure_cases(seed: int) -> list[Case]:
    """Clear force-closure verdicts: fixed grasps, degenerate cones, random grasps."""
    rng = as_rng(seed)
    mu, gamma, n = _cone_parameters(rng)
    plate = rng.uniform(-0.5, 0.5, 3) * np.array([1.0, 1.0, 0.0])
    pinch = grasp_map([(np.eye(3), plate), (np.diag([1.0, -1.0, -1.0]), plate)])
    triple = rng.uniform(-0.5, 0.5, 3)
    spins = rng.uniform(0, 2 * np.pi, 3)
    pinch3 = grasp_map(
        [
            (R @ rotation_about("z", s), triple)
            for R, s in zip(
                [np.eye(3), np.diag([1.0, -1.0, -1.0]), rotation_about("x", np.pi / 2)],
                spins,
                strict=True,
            )
        ]
    )
    below = grasp_map(
        [_face_frame("-z", uv, rng.uniform(0, 6)) for uv in ((0.5, 0.0), (-0.4, 0.5), (0.0, -0.6))]
    )
    across = grasp_map([_face_frame("+x", spin=rng.uniform(0, 6)), _face_frame("-x")])
    around = grasp_map(
        [_face_frame(face, spin=rng.uniform(0, 6)) for face in ("+x", "-x", "+y", "-y")]
    )
    band_mu, band_n = rng.uniform(0.6, 1.0), int(rng.choice([4, 5, 6]))
    cases = [
        _closure_case("two fingers straight across the cube", across, mu, gamma, n, True),
        _closure_case("three fingers under the cube", below, mu, gamma, n, False),
        _closure_case(
            "a rank-deficient grasp map (a thin plate pinched at one point)",
            pinch, mu, gamma, n, False,
        ),
        _closure_case(
            "a rank-deficient grasp map (three fingers pressing at one point)",
            pinch3, mu, gamma, n, False,
        ),
        _closure_case(
            "two frictionless fingers (mu = 0) straight across the cube",
            across, 0.0, gamma, n, False,
        ),
        _closure_case(
            "two fingers without torsion (gamma = 0) straight across the cube",
            across, mu, 0.0, n, False,
        ),
        _closure_case(
            "four fingers without torsion (gamma = 0) around the cube",
            around, mu, 0.0, n, True,
        ),
        _closure_case(
            "six frictionless soft fingers (mu = 0), one per face in a pinwheel",
            _pinwheel(), 0.0, gamma, n, True,
        ),
        _closure_case(
            "six frictionless point contacts (mu = 0, gamma = 0), one per face in a pinwheel",
            _pinwheel(), 0.0, 0.0, n, False,
        ),
        _closure_case(
            "two fingers whose segment is inside the round cones but outside the pyramids",
            _between_pyramid_and_cone(band_mu, band_n), band_mu, gamma, band_n, False,
        ),
    ]  # fmt: skip
    wanted = {True: 3, False: 2}
    for _ in range(_ATTEMPTS):
        k = int(rng.integers(2, 5))
        G = _random_grasp(rng, k)
        mu, gamma, n = _cone_parameters(rng)
        verdict = clear_closure(G, mu, gamma, n)
        if verdict is None or wanted[verdict] == 0:
            continue
        wanted[verdict] -= 1
        kind = f"a random {k}-finger grasp of the cube"
        cases.append(_closure_case(kind, G, mu, gamma, n, verdict))
        if not any(wanted.values()):
            return cases
    raise RuntimeError("could not make enough clear random grasps")


IS_FORCE_CLOSURE = Check("is_force_closure", closure_cases, judge_known_verdict)


def check_is_force_closure(is_force_closure, seed: int) -> None:
    """Hidden check of ``is_force_closure(G, mu, gamma, n)``."""
    run(IS_FORCE_CLOSURE, is_force_closure, seed)


# --- two_soft_finger_force_closure -------------------------------------------------


def _tilted(direction: np.ndarray, angle: float, rng) -> np.ndarray:
    """A unit vector at ``angle`` from ``direction``, turned about a random perpendicular axis."""
    axis = np.cross(direction, random_unit_vector(rng))
    axis /= np.linalg.norm(axis)
    return np.cos(angle) * direction + np.sin(angle) * np.cross(axis, direction)


def _pair_case(kind: str, p1, z1, p2, z2, mu: float) -> Case:
    p1, z1, p2, z2 = (np.asarray(v, dtype=float) for v in (p1, z1, p2, z2))
    angles = line_angles(p1, z1, p2, z2)
    if min(abs(a - np.arctan(mu)) for a in angles) < ANGLE_MARGIN:
        raise RuntimeError(f"a two-finger case too close to the cone boundary: {kind}")
    expected = two_finger_closure(p1, z1, p2, z2, mu)
    return Case(kind, args=(p1, z1, p2, z2, mu), data={"expected": expected})


def pair_cases(seed: int) -> list[Case]:
    """Fixed pairs that separate common mistakes, then random pairs with clear verdicts."""
    rng = as_rng(seed)
    mu = rng.uniform(0.3, 1.0)
    cone = np.arctan(mu)
    x = np.array([1.0, 0.0, 0.0])
    offset = 2 * np.tan(cone + rng.uniform(0.1, 0.3))
    tilt = rng.uniform(0.6, 0.8) * cone
    tilted_1 = np.array([np.cos(tilt), np.sin(tilt), 0.0])  # 2 tilt between the normals
    tilted_2 = np.array([-np.cos(tilt), np.sin(tilt), 0.0])
    cases = [
        _pair_case("two fingers straight across the cube", -x, x, x, -x, mu),
        _pair_case(
            "a pair with opposite normals but the fingers offset beyond the friction angle",
            -x, x, [1.0, offset, 0.0], -x, mu,
        ),
        _pair_case(
            "a pair with normals tilted apart (not opposite), the segment inside both cones",
            -x, tilted_1, x, tilted_2, mu,
        ),
        _pair_case(
            "a pair where one finger's normal points away from the other finger",
            -x, -x, x, -x, mu,
        ),
    ]  # fmt: skip
    patterns = [(True, True), (True, True), (True, False), (False, True), (False, False)]
    for inside1, inside2 in patterns:
        p1 = rng.uniform(-1, 1, 3)
        line = random_unit_vector(rng)
        p2 = p1 + rng.uniform(0.5, 2.0) * line

        def angle(inside):
            if inside:
                return rng.uniform(0.0, cone - 2 * ANGLE_MARGIN)
            return rng.uniform(cone + 2 * ANGLE_MARGIN, np.pi - 2 * ANGLE_MARGIN)

        z1 = _tilted(line, angle(inside1), rng)
        z2 = _tilted(-line, angle(inside2), rng)
        cases.append(_pair_case("a random pair of contacts", p1, z1, p2, z2, mu))
    return cases


TWO_SOFT_FINGER_FORCE_CLOSURE = Check(
    "two_soft_finger_force_closure", pair_cases, judge_known_verdict
)


def check_two_soft_finger_force_closure(two_soft_finger_force_closure, seed: int) -> None:
    """Hidden check of ``two_soft_finger_force_closure(p1, z1, p2, z2, mu)``."""
    run(TWO_SOFT_FINGER_FORCE_CLOSURE, two_soft_finger_force_closure, seed)


CHECKS = {
    check.function: check
    for check in (MIN_NORM_CONTACT_FORCES, IS_FORCE_CLOSURE, TWO_SOFT_FINGER_FORCE_CLOSURE)
}
