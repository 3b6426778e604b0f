"""Hidden checks of 02_wrenches: wrench_from_contact_force, gravity_wrench, transform_wrench.

A hidden test cell calls one ``check_*`` function with the student's function and a
seed. Each case is one call on seeded random contact frames, masses, poses and wrenches,
and the judge looks at the one wrench that came back: its shape, its force part (the
contact force rotated into the new frame, with its length kept; the weight
``(0, 0, -m g)``, the object frame's z axis pointing up), and its torque part (the moment
of a single force about the origin is perpendicular to it; the weight's moment
``p_com x f`` about the origin vanishes exactly when the centre of mass lies on the
vertical through the origin; a wrench moved to frame A and moved back to B with
``Ad_{g_ab}^T`` is the wrench it started as; a wrench moved with a composed pose
``g_ab = g_ax g_xb`` in one step equals the wrench moved in two steps), and finally
agreement with the definitions: the contact wrench ``(f, 0)`` moved from the contact frame
to the object frame, ``(f, p_com x f)``, and ``Ad_{g_ab^{-1}}^T F_b``. ``gravity_wrench`` is
called with ``g`` passed and with ``g`` left at its default. The two-step and
back-transformations use the library's ``adjoint`` and the reference of
:mod:`gradertests.reference.wrenches`, never the student's code.

The harness gives the judge one outcome per case, so properties that relate two calls
(composition, going there and back, linearity in ``f``) compare the one returned wrench
with what the reference makes of the other side; a zero force must give the zero wrench.
"""

from __future__ import annotations

import numpy as np

from gradertests.harness import Case, Check, Outcome, array_result, magnitude, run
from gradertests.reference.wrenches import (
    gravity_wrench,
    transform_wrench,
    wrench_from_contact_force,
)
from graspkit.contacts import random_box_contact_frame, random_contact_frame
from graspkit.problems import as_rng
from graspkit.shapes import Box
from graspkit.spatial import (
    FORCE,
    TORQUE,
    adjoint,
    random_rotation,
    random_transform,
    transform_from,
)

__all__ = [
    "check_wrench_from_contact_force",
    "check_gravity_wrench",
    "check_transform_wrench",
    "CHECKS",
]

#: Relative tolerance of every comparison (the answers are a few products of floats).
RTOL = 1e-8


def _close(a: np.ndarray, b: np.ndarray, scale: float) -> bool:
    return bool(np.all(np.abs(np.asarray(a) - np.asarray(b)) <= RTOL * scale))


# --- wrench_from_contact_force -----------------------------------------------------


def _contact_case(kind: str, f, R, p) -> Case:
    f, R, p = (np.asarray(x, dtype=float) for x in (f, R, p))
    # The contact wrench (f, 0) about the contact point, moved to the object frame.
    moved = transform_wrench(transform_from(R, p), np.concatenate([f, np.zeros(3)]))
    data = dict(f=f, R=R, p=p, F=moved, direct=wrench_from_contact_force(f, R, p))
    return Case(kind, args=(f, R, p), data=data)


def contact_force_cases(seed: int) -> list[Case]:
    """Random contact frames and forces, a fingertip on a box, and three special frames."""
    rng = as_rng(seed)
    cases = []
    for _ in range(2):
        R, p = random_contact_frame(rng, scale=1.0)
        cases.append(
            _contact_case("a random contact frame and a random force", rng.normal(size=3), R, p)
        )
    R, p = random_box_contact_frame(Box((0.3, 0.2, 0.1)), rng)
    push = np.array([*(0.3 * rng.normal(size=2)), 2.0])
    cases.append(_contact_case("a fingertip pushing on a face of a box", push, R, p))
    R, _ = random_contact_frame(rng)
    cases.append(
        _contact_case(
            "a contact frame at the object origin (p = 0)", rng.normal(size=3), R, np.zeros(3)
        )
    )
    cases.append(
        _contact_case(
            "a contact frame aligned with the object frame (R = I)",
            rng.normal(size=3),
            np.eye(3),
            rng.uniform(-1, 1, 3),
        )
    )
    R, p = random_contact_frame(rng, scale=1.0)
    cases.append(_contact_case("a zero force", np.zeros(3), R, p))
    return cases


def judge_contact_force(case: Case, outcome: Outcome) -> str | None:
    """Judge one wrench_from_contact_force outcome."""
    F, problem = array_result(outcome, (6,))
    if problem:
        return problem
    f, R, p, expected = (case.data[k] for k in ("f", "R", "p", "F"))
    scale = magnitude(f) * magnitude(p)
    force_o = R @ f
    if not _close(F[FORCE], force_o, scale):
        if _close(F[TORQUE], force_o, scale) and _close(F[FORCE], expected[TORQUE], scale):
            return "puts the torque before the force (a wrench is (f, tau), force first)"
        return "the force part is not the contact force written in object coordinates"
    if abs(float(F[TORQUE] @ F[FORCE])) > RTOL * scale**2:
        return "the torque part is not perpendicular to the force, as the moment of one force is"
    if not _close(F[TORQUE], expected[TORQUE], scale):
        return "the torque part is not the moment of the force about the object origin"
    if not _close(F, case.data["direct"], scale):
        return "disagrees with the wrench (R f, p x R f) of the force"
    return None


WRENCH_FROM_CONTACT_FORCE = Check(
    "wrench_from_contact_force", contact_force_cases, judge_contact_force
)


def check_wrench_from_contact_force(wrench_from_contact_force, seed: int) -> None:
    """Hidden check of ``wrench_from_contact_force(f, R, p)``."""
    run(WRENCH_FROM_CONTACT_FORCE, wrench_from_contact_force, seed)


# --- gravity_wrench ----------------------------------------------------------------


def _gravity_case(kind: str, mass: float, p_com, g: float | None = None) -> Case:
    p_com = np.asarray(p_com, dtype=float)
    kwargs = {} if g is None else {"g": g}
    expected = gravity_wrench(mass, p_com, **kwargs)
    data = dict(mass=mass, p_com=p_com, F=expected)
    return Case(kind, args=(mass, p_com), kwargs=kwargs, data=data)


def gravity_cases(seed: int) -> list[Case]:
    """Random masses and centres of mass, g given and left at 9.81, special centres."""
    rng = as_rng(seed)

    def mass() -> float:
        return float(rng.uniform(0.2, 5.0))

    cases = [
        _gravity_case(
            "a random mass and centre of mass, g at its default",
            mass(),
            rng.uniform(-0.5, 0.5, 3),
        ),
        _gravity_case(
            "a random mass and centre of mass on the Moon (g = 1.62)",
            mass(),
            rng.uniform(-0.5, 0.5, 3),
            g=1.62,
        ),
        _gravity_case(
            "a centre of mass off to the side in the horizontal plane",
            mass(),
            [*rng.uniform(-0.5, 0.5, 2), 0.0],
            g=float(rng.uniform(9.7, 9.9)),
        ),
        _gravity_case(
            "a centre of mass on the vertical through the origin (no torque)",
            mass(),
            [0.0, 0.0, float(rng.uniform(-0.5, 0.5))],
        ),
        _gravity_case("a centre of mass at the object origin", mass(), np.zeros(3)),
    ]
    return cases


def _gravity_problem(F: np.ndarray, expected: np.ndarray, p_com: np.ndarray, scale: float):
    """The phrase naming what is wrong with the wrench ``F`` (``expected`` is right)."""
    force, torque = expected[FORCE], expected[TORQUE]
    if _close(F, expected, scale):
        return None
    if _close(F, np.concatenate([torque, force]), scale):
        return "puts the torque before the force (a wrench is (f, tau), force first)"
    if _close(F[FORCE], -force, scale):
        return "the force points up: gravity pulls the object along -z, f = (0, 0, -m g)"
    if not _close(F[FORCE], force, scale):
        return "the force part is not the weight (0, 0, -m g) of the object"
    if _close(F[TORQUE], np.zeros(3), scale) and not _close(torque, np.zeros(3), scale):
        return (
            "the torque part is zero, as it is about the centre of mass; about the object "
            "origin the weight has the moment p_com x f"
        )
    if _close(F[TORQUE], -torque, scale):
        return "the torque part has the wrong sign (the moment is p_com x f, not f x p_com)"
    if abs(float(F[TORQUE] @ p_com)) > RTOL * scale**2:
        return "the torque part is not perpendicular to the lever arm p_com"
    return "the torque part is not the moment p_com x f of the weight about the object origin"


def judge_gravity(case: Case, outcome: Outcome) -> str | None:
    """Judge one gravity_wrench outcome."""
    F, problem = array_result(outcome, (6,))
    if problem:
        return problem
    expected, p_com = case.data["F"], case.data["p_com"]
    return _gravity_problem(F, expected, p_com, magnitude(expected) * magnitude(p_com))


GRAVITY_WRENCH = Check("gravity_wrench", gravity_cases, judge_gravity)


def check_gravity_wrench(gravity_wrench, seed: int) -> None:
    """Hidden check of ``gravity_wrench(mass, p_com, g=9.81)``."""
    run(GRAVITY_WRENCH, gravity_wrench, seed)


# --- transform_wrench --------------------------------------------------------------


def _transform_case(kind: str, g_ab, F_b, **data) -> Case:
    g_ab, F_b = np.asarray(g_ab, dtype=float), np.asarray(F_b, dtype=float)
    return Case(kind, args=(g_ab, F_b), data=dict(g_ab=g_ab, F_b=F_b, **data))


def transform_cases(seed: int) -> list[Case]:
    """Random poses and wrenches, pure translations and rotations, pure forces and torques."""
    rng = as_rng(seed)
    cases = [
        _transform_case(
            "a random pose and a random wrench",
            random_transform(rng, scale=2.0),
            rng.normal(size=6),
        )
        for _ in range(2)
    ]
    cases += [
        _transform_case(
            "a pure translation (R = I)",
            transform_from(np.eye(3), rng.uniform(-2, 2, 3)),
            rng.normal(size=6),
        ),
        _transform_case(
            "a pure rotation (p = 0)",
            transform_from(random_rotation(rng), np.zeros(3)),
            rng.normal(size=6),
        ),
        _transform_case("the identity pose", np.eye(4), rng.normal(size=6)),
        _transform_case(
            "a random pose and a pure force (zero torque part)",
            random_transform(rng, scale=2.0),
            np.concatenate([rng.normal(size=3), np.zeros(3)]),
        ),
        _transform_case(
            "a random pose and a pure torque (zero force part)",
            random_transform(rng, scale=2.0),
            np.concatenate([np.zeros(3), rng.normal(size=3)]),
        ),
    ]
    g_ax, g_xb = random_transform(rng, scale=1.5), random_transform(rng, scale=1.5)
    F_b = rng.normal(size=6)
    cases.append(
        _transform_case(
            "a pose composed of two random poses, g_ab = g_ax g_xb",
            g_ax @ g_xb,
            F_b,
            two_steps=transform_wrench(g_ax, transform_wrench(g_xb, F_b)),
        )
    )
    return cases


def judge_transform(case: Case, outcome: Outcome) -> str | None:
    """Judge one transform_wrench outcome."""
    F_a, problem = array_result(outcome, (6,))
    if problem:
        return problem
    g_ab, F_b = case.data["g_ab"], case.data["F_b"]
    R = g_ab[:3, :3]
    scale = magnitude(F_b) * magnitude(g_ab)
    if abs(np.linalg.norm(F_a[FORCE]) - np.linalg.norm(F_b[FORCE])) > RTOL * scale:
        return "the force part does not keep the length of the force"
    if not _close(F_a[FORCE], R @ F_b[FORCE], scale):
        return "the force part is not the force rotated into frame A"
    two_steps = case.data.get("two_steps")
    if two_steps is not None and not _close(F_a, two_steps, scale**2):
        return "moving the wrench in one step with the composed pose differs from two steps"
    if not _close(adjoint(g_ab).T @ F_a, F_b, scale**2):
        return (
            "moving the result back to frame B (with the inverse pose) does not recover the wrench"
        )
    if not _close(F_a, transform_wrench(g_ab, F_b), scale**2):
        return "disagrees with F_a = Ad_{g_ab^-1}^T F_b"
    return None


TRANSFORM_WRENCH = Check("transform_wrench", transform_cases, judge_transform)


def check_transform_wrench(transform_wrench, seed: int) -> None:
    """Hidden check of ``transform_wrench(g_ab, F_b)``."""
    run(TRANSFORM_WRENCH, transform_wrench, seed)


CHECKS = {
    check.function: check for check in (WRENCH_FROM_CONTACT_FORCE, GRAVITY_WRENCH, TRANSFORM_WRENCH)
}
