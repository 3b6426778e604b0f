"""Hidden checks of 03_grasp_map: contact bases, contact maps, grasp maps, the cube.

A hidden test cell calls one ``check_*`` function with the student's function and a
seed; every check of the assignment is importable from here. The cube's two checks live
in :mod:`gradertests.grasp_map_cube` and what the judges share (numeric comparisons,
the student's recorded helper calls) in :mod:`gradertests.grasp_map_matching`.

The cases are seeded random contact frames (``graspkit.contacts``) with the bases
of the three contact models or a general basis; the cube is judged for positive sympy
symbols (exactly, by simplifying differences) and for a few numbers.

The cube's contact frames are the student's choice, so they are judged by their
properties, never against one expected matrix: contact 1 at ``(0, -r, 0)`` and contact 2
at ``(0, r, 0)``, in that order, each ``R`` orthonormal and right-handed with its z axis
the inward normal of its face (``+y`` at contact 1, ``-y`` at contact 2). Any rotation of
the tangent axes about the normal passes.

Cell isolation (each graded function loses only its own points):

- ``grasp_map`` passes when its result equals the reference ``[G_1 ... G_k]`` **or** the
  student's own ``contact_grasp_map`` results on the same contacts, side by side in the
  order of the contacts. The calls to ``contact_grasp_map`` are recorded (a spy) and
  matched to the contacts by their arguments ``(R, p, B)``.
- ``cube_grasp_map`` passes when its result is the soft-finger grasp map of valid cube
  frames (read off its own force columns: finger ``i``'s first three columns hold
  ``R_i`` in their force rows), **or** the reference map of the frames the student's own
  ``cube_contact_frames(r)`` returned, **or** what the student's own ``grasp_map``
  returned on the cube's two contacts, **or** the student's own ``contact_grasp_map``
  results on them side by side. A contact counts as the cube's when its frame is valid
  or is the student's own frame for that contact (same ``r``), in order, with the
  soft-finger basis (the reference basis or what the student's own
  ``contact_basis("soft")`` returned). So a wrong frame choice, basis, contact map or
  grasp map costs the cube nothing, while frames, points, order or contact model that
  are wrong in the cube itself do.
"""

from __future__ import annotations

import itertools

import numpy as np

from gradertests.grasp_map_cube import (
    CUBE_CONTACT_FRAMES,
    CUBE_GRASP_MAP,
    check_cube_contact_frames,
    check_cube_grasp_map,
)
from gradertests.grasp_map_matching import RTOL, floats, helper_calls, same_floats
from gradertests.harness import Case, Check, Outcome, array_result, magnitude, run
from gradertests.reference.grasp_map import (
    CONTACT_MODELS,
    contact_basis,
    contact_grasp_map,
    grasp_map,
)
from graspkit.contacts import random_box_contact_frame, random_contact_frame
from graspkit.problems import as_rng
from graspkit.shapes import Box
from graspkit.spatial import FORCE, TORQUE, adjoint, hat, transform_from

__all__ = [
    "check_contact_basis",
    "check_contact_grasp_map",
    "check_grasp_map",
    "check_cube_contact_frames",
    "check_cube_grasp_map",
    "CHECKS",
]

_LABELS = {"frictionless": "frictionless", "point": "point-contact", "soft": "soft-finger"}


# --- contact_basis -----------------------------------------------------------------


def basis_cases(seed: int) -> list[Case]:
    """The three models, in a seeded order, and two names that are not models."""
    rng = as_rng(seed)
    models = [str(m) for m in rng.permutation(list(CONTACT_MODELS))]
    cases = [
        Case(f"the {_LABELS[m]} model", args=(m,), data=dict(model=m, B=contact_basis(m)))
        for m in models
    ]
    cases += [
        Case("an unknown model name", args=(name,), data=dict(model=None))
        for name in ("bogus", "friction")
    ]
    return cases


def judge_basis(case: Case, outcome: Outcome) -> str | None:
    """Judge one contact_basis outcome."""
    model = case.data["model"]
    if model is None:
        if not outcome.raised:
            return "returned a value instead of raising ValueError for an unknown model name"
        if outcome.error != "ValueError":
            return f"raised {outcome.error} instead of ValueError for an unknown model name"
        message = outcome.message.lower()
        if not all(name in message for name in CONTACT_MODELS):
            return "raised ValueError, but its message does not list the valid model names"
        return None
    expected = case.data["B"]
    B, problem = array_result(outcome, expected.shape)
    if problem:
        return problem
    forces = len(CONTACT_MODELS[model]) - (model == "soft")
    if not np.allclose(B[:, :forces], expected[:, :forces], rtol=0, atol=RTOL):
        return (
            f"the force columns of the {_LABELS[model]} basis are not unit forces "
            "along the contact frame's axes"
        )
    if not np.allclose(B, expected, rtol=0, atol=RTOL):
        return "the torsion column of the soft-finger basis is not a unit torque about the normal"
    return None


CONTACT_BASIS = Check("contact_basis", basis_cases, judge_basis)


def check_contact_basis(contact_basis, seed: int) -> None:
    """Hidden check of ``contact_basis(model)``."""
    run(CONTACT_BASIS, contact_basis, seed)


# --- contact_grasp_map -------------------------------------------------------------


def _contact_map_case(kind: str, R, p, B) -> Case:
    R, p, B = (np.asarray(x, dtype=float) for x in (R, p, B))
    return Case(kind, args=(R, p, B), data=dict(R=R, p=p, B=B, G=contact_grasp_map(R, p, B)))


def contact_map_cases(seed: int) -> list[Case]:
    """Random frames with each model's basis and a general basis, a box face, the origin."""
    rng = as_rng(seed)
    cases = []
    for model in CONTACT_MODELS:
        R, p = random_contact_frame(rng, scale=1.0)
        cases.append(
            _contact_map_case(
                f"a random contact frame with the {_LABELS[model]} basis",
                R,
                p,
                contact_basis(model),
            )
        )
    R, p = random_contact_frame(rng, scale=1.0)
    cases.append(
        _contact_map_case(
            "a random contact frame with a general 6 x 2 basis", R, p, rng.normal(size=(6, 2))
        )
    )
    R, p = random_box_contact_frame(Box((0.4, 0.3, 0.2)), rng)
    cases.append(
        _contact_map_case("a soft-finger contact on a face of a box", R, p, contact_basis("soft"))
    )
    R, _ = random_contact_frame(rng)
    cases.append(
        _contact_map_case(
            "a soft-finger contact frame at the object origin (p = 0)",
            R,
            np.zeros(3),
            contact_basis("soft"),
        )
    )
    return cases


def judge_contact_map(case: Case, outcome: Outcome) -> str | None:
    """Judge one contact_grasp_map outcome."""
    R, p, B = (case.data[k] for k in ("R", "p", "B"))
    G, problem = array_result(outcome, (6, B.shape[1]))
    if problem:
        return problem
    scale = magnitude(B) * magnitude(p)
    if not np.allclose(G[FORCE], R @ B[FORCE], rtol=0, atol=RTOL * scale):
        return "the force rows are not the basis forces rotated into the object frame"
    torque_rows = hat(p) @ R @ B[FORCE] + R @ B[TORQUE]
    if not np.allclose(G[TORQUE], torque_rows, rtol=0, atol=RTOL * scale):
        return (
            "the torque rows are not the moments of the basis forces about the object origin "
            "plus the rotated basis torques"
        )
    if not np.allclose(adjoint(transform_from(R, p)).T @ G, B, rtol=0, atol=RTOL * scale**2):
        return "mapping the result back to the contact frame does not give the basis"
    return None


CONTACT_GRASP_MAP = Check("contact_grasp_map", contact_map_cases, judge_contact_map)


def check_contact_grasp_map(contact_grasp_map, seed: int) -> None:
    """Hidden check of ``contact_grasp_map(R, p, B)``."""
    run(CONTACT_GRASP_MAP, contact_grasp_map, seed)


# --- grasp_map ---------------------------------------------------------------------


def _grasp_case(kind: str, contacts) -> Case:
    contacts = [tuple(np.asarray(x, dtype=float) for x in contact) for contact in contacts]
    blocks = [contact_grasp_map(*contact) for contact in contacts]
    data = dict(contacts=contacts, blocks=blocks, G=grasp_map(contacts))
    return Case(kind, args=(contacts,), data=data)


def grasp_cases(seed: int) -> list[Case]:
    """One to four contacts of mixed models, on a box and anywhere."""
    rng = as_rng(seed)
    box = Box((0.3, 0.2, 0.15))
    soft, point, frictionless = (contact_basis(m) for m in ("soft", "point", "frictionless"))
    on_box = [(*random_box_contact_frame(box, rng), point) for _ in range(2)]
    mixed = [(*random_contact_frame(rng), B) for B in (frictionless, point, soft)]
    single = [(*random_box_contact_frame(box, rng), soft)]
    four = [(*random_contact_frame(rng, scale=2.0), B) for B in (soft, point, soft, frictionless)]
    cases = [
        _grasp_case("two point contacts with friction on a box", on_box),
        _grasp_case("three contacts of different models", mixed),
        _grasp_case("a single soft-finger contact", single),
        _grasp_case("four random contacts of mixed models", four),
    ]
    as_tuple = _grasp_case("three contacts given as a tuple", mixed[::-1])
    return cases + [Case(as_tuple.kind, args=(tuple(as_tuple.args[0]),), data=as_tuple.data)]


def _own_contact_maps(outcome: Outcome, contacts, scale: float) -> list | None:
    """The student's own contact map of each contact, from the recorded calls, or None."""
    calls = [(call, a) for call, a in helper_calls(outcome)["contact"] if not call.outcome.raised]
    found = []
    for R, p, B in contacts:
        for call, arguments in calls:
            if all(
                same_floats(np.ravel(arguments[name]) if name == "p" else arguments[name], x, scale)
                for name, x in (("R", R), ("p", p), ("B", B))
            ):
                found.append(call.outcome.value)
                break
        else:
            return None
    return found


def judge_grasp(case: Case, outcome: Outcome) -> str | None:
    """Judge one grasp_map outcome (a wrong contact_grasp_map is not held against it)."""
    blocks = case.data["blocks"]
    columns = sum(block.shape[1] for block in blocks)
    G, problem = array_result(outcome, (6, columns))
    if problem:
        return problem
    scale = magnitude(*[c[1] for c in case.data["contacts"]])
    if same_floats(G, case.data["G"], scale):
        return None
    own = _own_contact_maps(outcome, case.data["contacts"], scale)
    candidates = [blocks]
    if own is not None and all(
        (f := floats(b)) is not None and f.shape == r.shape
        for b, r in zip(own, blocks, strict=True)
    ):
        own = [floats(b) for b in own]
        if same_floats(G, np.hstack(own), scale):
            return None
        candidates.append(own)
    for candidate in candidates:
        for order in itertools.permutations(range(len(candidate))):
            if order != tuple(range(len(candidate))) and same_floats(
                G, np.hstack([candidate[i] for i in order]), scale
            ):
                return "the contact blocks are not in the order of the contacts"
    return "is not the contact maps G_1 to G_k placed side by side"


GRASP_MAP = Check("grasp_map", grasp_cases, judge_grasp, spies=("contact_grasp_map",))


def check_grasp_map(grasp_map, seed: int) -> None:
    """Hidden check of ``grasp_map(contacts)``; its own ``contact_grasp_map`` is trusted."""
    run(GRASP_MAP, grasp_map, seed)


CHECKS = {
    check.function: check
    for check in (CONTACT_BASIS, CONTACT_GRASP_MAP, GRASP_MAP, CUBE_CONTACT_FRAMES, CUBE_GRASP_MAP)
}
