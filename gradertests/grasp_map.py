"""Hidden checks of 03_grasp_map: contact bases, contact maps, grasp maps, the cube.

A hidden test cell calls one ``check_*`` function with the student's function and a
seed. The cases are seeded random contact frames (``graspkit.contacts``) with the bases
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

import inspect
import itertools
from fractions import Fraction

import numpy as np
import sympy

from gradertests.harness import Call, Case, Check, Outcome, array_result, bind, magnitude, run
from gradertests.reference.grasp_map import (
    CONTACT_MODELS,
    contact_basis,
    contact_grasp_map,
    cube_contact_frames,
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

#: Relative tolerance of the numeric comparisons.
RTOL = 1e-8

_LABELS = {"frictionless": "frictionless", "point": "point-contact", "soft": "soft-finger"}


def _parameters(*names: str) -> inspect.Signature:
    kind = inspect.Parameter.POSITIONAL_OR_KEYWORD
    return inspect.Signature([inspect.Parameter(name, kind) for name in names])


_CONTACT_MAP_SIGNATURE = _parameters("R", "p", "B")
_GRASP_MAP_SIGNATURE = _parameters("contacts")
_BASIS_SIGNATURE = _parameters("model")
_CUBE_FRAMES_SIGNATURE = _parameters("r")


def _floats(value: object) -> np.ndarray | None:
    """``value`` as a float array, or None when it is not numeric (symbols, None, ...)."""
    if value is None or isinstance(value, str | bytes | bool):
        return None
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        return None
    return array if np.all(np.isfinite(array)) else None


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


def _same_floats(a: object, b: object, scale: float) -> bool:
    a, b = _floats(a), _floats(b)
    return (
        a is not None
        and b is not None
        and a.shape == b.shape
        and bool(np.allclose(a, b, rtol=0, atol=RTOL * scale))
    )


def _helper_calls(outcome: Outcome) -> dict[str, list[tuple[Call, dict]]]:
    """The recorded helper calls, by helper, each with its arguments bound to their names."""
    signatures = {
        "contact_basis": ("basis", _BASIS_SIGNATURE),
        "grasp_map": ("grasp", _GRASP_MAP_SIGNATURE),
        "contact_grasp_map": ("contact", _CONTACT_MAP_SIGNATURE),
        "cube_contact_frames": ("frames", _CUBE_FRAMES_SIGNATURE),
    }
    calls: dict[str, list[tuple[Call, dict]]] = {kind: [] for kind, _ in signatures.values()}
    for call in outcome.calls:
        kind, signature = signatures.get(call.helper, (None, None))
        if kind and (arguments := bind(signature, call)) is not None:
            calls[kind].append((call, arguments))
    return calls


def _own_contact_maps(outcome: Outcome, contacts, scale: float) -> list | None:
    """The student's own contact map of each contact, from the recorded calls, or None."""
    calls = [(call, a) for call, a in _helper_calls(outcome)["contact"] if not call.outcome.raised]
    found = []
    for R, p, B in contacts:
        for call, arguments in calls:
            if all(
                _same_floats(
                    np.ravel(arguments[name]) if name == "p" else arguments[name], x, scale
                )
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
    if _same_floats(G, case.data["G"], scale):
        return None
    own = _own_contact_maps(outcome, case.data["contacts"], scale)
    candidates = [blocks]
    if own is not None and all(
        (f := _floats(b)) is not None and f.shape == r.shape
        for b, r in zip(own, blocks, strict=True)
    ):
        own = [_floats(b) for b in own]
        if _same_floats(G, np.hstack(own), scale):
            return None
        candidates.append(own)
    for candidate in candidates:
        for order in itertools.permutations(range(len(candidate))):
            if order != tuple(range(len(candidate))) and _same_floats(
                G, np.hstack([candidate[i] for i in order]), scale
            ):
                return "the contact blocks are not in the order of the contacts"
    return "is not the contact maps G_1 to G_k placed side by side"


GRASP_MAP = Check("grasp_map", grasp_cases, judge_grasp, spies=("contact_grasp_map",))


def check_grasp_map(grasp_map, seed: int) -> None:
    """Hidden check of ``grasp_map(contacts)``; its own ``contact_grasp_map`` is trusted."""
    run(GRASP_MAP, grasp_map, seed)


# --- the cube: exact comparisons ---------------------------------------------------


def _sym(value: object) -> sympy.Matrix | None:
    """``value`` as a sympy Matrix of expressions, or None when it is not one."""
    try:
        matrix = sympy.Matrix(value.tolist() if isinstance(value, np.ndarray) else value)
    except (TypeError, ValueError, AttributeError, sympy.SympifyError):
        return None
    if not all(isinstance(entry, sympy.Expr) for entry in matrix):
        return None
    return matrix


def _is_zero(entry: sympy.Expr) -> bool:
    """Whether ``entry`` is zero: exactly, or up to float round-off in its coefficients."""
    if entry == 0:
        return True
    entry = sympy.expand(entry)
    symbols = sorted(entry.free_symbols, key=str)
    if not symbols:
        return abs(complex(entry.evalf())) <= RTOL * 10
    if entry.is_polynomial(*symbols):  # e.g. 0.7071067811865476 r - sqrt(2) r / 2
        coefficients = sympy.Poly(entry, *symbols).coeffs()
        return all(abs(complex(c.evalf())) <= RTOL * 10 for c in coefficients)
    return sympy.simplify(entry) == 0


def _same(a: object, b: object) -> bool:
    """Whether two matrices (numbers or sympy expressions) are equal: exactly, or to RTOL."""
    if _same_floats(a, b, magnitude(_floats(b)) if _floats(b) is not None else 1.0):
        return True
    A, B = _sym(a), _sym(b)
    if A is None or B is None or A.shape != B.shape:
        return False
    return all(_is_zero(entry) for entry in A - B)


def _as_column3(value: object) -> sympy.Matrix | None:
    matrix = _sym(value)
    if matrix is None or matrix.shape not in ((3, 1), (1, 3)):
        return None
    return matrix.reshape(3, 1)


def _two(value: object) -> list | None:
    """``value`` as a list of exactly two items, or None."""
    if value is None or isinstance(value, str | bytes):
        return None
    try:
        items = list(value)
    except TypeError:
        return None
    return items if len(items) == 2 else None


# --- cube_contact_frames ------------------------------------------------------------

#: The cube's contact points, as the exercise names them.
_CUBE_POINTS = ("(0, -r, 0)", "(0, r, 0)")


def _rotation_problem(R: object, normal: np.ndarray) -> str | None:
    """Why ``R`` is not a right-handed orthonormal frame with z along ``normal``, or None."""
    R = _floats(R)
    if R is None or R.shape != (3, 3):
        return "is not a 3 x 3 matrix of numbers"
    if not np.allclose(R.T @ R, np.eye(3), rtol=0, atol=RTOL):
        return "has axes that are not orthonormal (R^T R is not I)"
    if np.linalg.det(R) < 0:
        return "is left-handed (det R = -1)"
    if np.allclose(R[:, 2], -normal, rtol=0, atol=RTOL):
        return "has its z axis pointing out of the cube instead of into it"
    if not np.allclose(R[:, 2], normal, rtol=0, atol=RTOL):
        return "has a z axis that is not the normal of its face"
    return None


def _frame_problem(frame: object, i: int, r: object) -> str | None:
    """Why ``frame`` is not a valid contact frame ``(R, p)`` for contact ``i`` of the cube."""
    R_ref, p_ref = cube_contact_frames(r)[i]
    pair = _two(frame)
    if pair is None:
        return "is not a pair (R, p)"
    problem = _rotation_problem(pair[0], np.array(R_ref[:, 2], dtype=float).ravel())
    if problem:
        return problem
    column = _as_column3(pair[1])
    if column is None or not _same(column, p_ref):
        return f"does not have its origin at the contact point {_CUBE_POINTS[i]}"
    return None


def _frames_problem(frames: object, r: object, subject: str = "the frame of contact") -> str | None:
    """Why ``frames`` are not two valid contact frames of the cube, in order; or None."""
    items = _two(frames)
    if items is None:
        return "should return a list of two pairs (R, p), one per contact"
    problems = [_frame_problem(frame, i, r) for i, frame in enumerate(items)]
    if not any(problems):
        return None
    if not any(_frame_problem(frame, 1 - i, r) for i, frame in enumerate(items)):
        return "has the two contacts in the wrong order (contact 1 is on the face y = -r)"
    i = next(k for k, problem in enumerate(problems) if problem)
    return f"{subject} {i + 1} {problems[i]}"


def cube_cases(seed: int) -> list[Case]:
    """The half side: two positive symbols (named r and a) and three numbers, one of them 1."""
    rng = as_rng(seed)
    numbers = [1, float(rng.choice([0.5, 0.75])), float(rng.choice([2.5, 3.0]))]
    symbols = [(name, sympy.Symbol(name, positive=True)) for name in ("r", "a")]
    cases = [
        Case(f"a positive sympy symbol {name} as the half side", args=(s,), data=dict(r=s))
        for name, s in symbols
    ]
    return cases + [
        Case(
            f"the cube of half side r = {Fraction(number).limit_denominator()}",
            args=(number,),
            data=dict(r=number),
        )
        for number in numbers
    ]


def judge_cube_frames(case: Case, outcome: Outcome) -> str | None:
    """Judge one cube_contact_frames outcome by the frames' properties (any valid choice)."""
    if outcome.raised:
        return f"raised {outcome.describe_error()}"
    return _frames_problem(outcome.value, case.data["r"])


CUBE_CONTACT_FRAMES = Check("cube_contact_frames", cube_cases, judge_cube_frames)


def check_cube_contact_frames(cube_contact_frames, seed: int) -> None:
    """Hidden check of ``cube_contact_frames(r)``: any right-handed frames with inward z pass."""
    run(CUBE_CONTACT_FRAMES, cube_contact_frames, seed)


# --- cube_grasp_map -----------------------------------------------------------------


def _soft_cube_map(frames: list) -> sympy.Matrix | None:
    """The reference soft-finger grasp map of two frames ``(R, p)``, or None if it fails."""
    soft = contact_basis("soft")
    try:
        contacts = [(_sym(R), _as_column3(p), soft) for R, p in frames]
        return grasp_map(contacts) if all(c[0] is not None for c in contacts) else None
    except (TypeError, ValueError):
        return None


def _read_off_frames(G: sympy.Matrix, r: object) -> list:
    """The frames G implies: each finger's force columns as R, at the cube's contact points."""
    return [(G[:3, 4 * i : 4 * i + 3], cube_contact_frames(r)[i][1]) for i in range(2)]


def _is_cube_map(G: sympy.Matrix, r: object) -> bool:
    """Whether ``G`` is the soft-finger map of valid cube frames (read off its force columns)."""
    frames = _read_off_frames(G, r)
    return _frames_problem(frames, r) is None and _same(G, _soft_cube_map(frames))


def _own_frames(calls: list[tuple[Call, dict]], r: object) -> list[list]:
    """The frames the student's own ``cube_contact_frames(r)`` returned (same ``r``)."""
    found = []
    for call, arguments in calls:
        if call.outcome.raised or not _same_value(arguments["r"], r):
            continue
        frames = _two(call.outcome.value)
        if frames is not None and all(_two(frame) is not None for frame in frames):
            found.append(frames)
    return found


def _same_value(a: object, b: object) -> bool:
    try:
        return bool(sympy.simplify(sympy.sympify(a) - sympy.sympify(b)) == 0)
    except (TypeError, ValueError, sympy.SympifyError):
        return False


class _CubeUse:
    """What the student's cube_grasp_map may build on: its own frames, basis and helpers."""

    def __init__(self, outcome: Outcome, r: object) -> None:
        self.r = r
        self.calls = _helper_calls(outcome)
        self.frames = _own_frames(self.calls["frames"], r)
        self.soft_bases = [contact_basis("soft")] + [
            call.outcome.value
            for call, arguments in self.calls["basis"]
            if isinstance(arguments["model"], str)
            and arguments["model"] == "soft"
            and not call.outcome.raised
        ]

    def frame_ok(self, frame: tuple, i: int) -> bool:
        """A valid frame for contact ``i``, or the student's own frame ``i``."""
        if _frame_problem(frame, i, self.r) is None:
            return True
        return any(
            _same(frame[0], own[i][0]) and _same(_as_column3(frame[1]), _as_column3(own[i][1]))
            for own in self.frames
        )

    def contact_ok(self, contact: object, i: int) -> bool:
        """``contact`` = (R, p, B) is contact ``i`` of the cube, with a soft-finger basis."""
        try:
            R, p, B = contact
        except (TypeError, ValueError):
            return False
        return self.frame_ok((R, p), i) and any(_same(B, soft) for soft in self.soft_bases)

    def candidates(self, G: sympy.Matrix):
        """Every map the student's cube_grasp_map may rightly return, lazily."""
        yield G if _is_cube_map(G, self.r) else None
        for frames in self.frames:
            yield _soft_cube_map(frames)
        for call, arguments in self.calls["grasp"]:
            contacts = _two(arguments["contacts"])
            if contacts and not call.outcome.raised:
                if all(self.contact_ok(c, i) for i, c in enumerate(contacts)):
                    yield call.outcome.value
        yield self._own_blocks()

    def _own_blocks(self) -> sympy.Matrix | None:
        blocks = []
        for i in range(2):
            for call, a in self.calls["contact"]:
                if not call.outcome.raised and self.contact_ok((a["R"], a["p"], a["B"]), i):
                    blocks.append(_sym(call.outcome.value))
                    break
        if len(blocks) != 2 or any(block is None for block in blocks):
            return None
        return sympy.Matrix.hstack(*blocks)


def _cube_map_problem(G: sympy.Matrix, r: object) -> str:
    """The first property of the cube's map that ``G`` gets wrong, as a phrase."""
    if _is_cube_map(sympy.Matrix.hstack(G[:, 4:], G[:, :4]), r):
        return "has the two fingers' columns in the wrong order (finger 1, on y = -r, first)"
    problem = _frames_problem(_read_off_frames(G, r), r, "the frame read off finger")
    if problem:
        return problem
    for i, (R, p) in enumerate(_read_off_frames(G, r)):
        R = _sym(R)
        if not _same(G[3:, 4 * i : 4 * i + 3], hat(p) * R):
            return (
                f"the torque rows of finger {i + 1} are not the moments about the origin of "
                f"forces at its contact point {_CUBE_POINTS[i]}"
            )
        if not _same(G[:, 4 * i + 3], sympy.Matrix.vstack(sympy.zeros(3, 1), R[:, 2])):
            return f"column {4 * i + 4} is not a soft finger's unit torsion about its normal"
    return "is not the grasp map of the cube held by two soft fingers"


def judge_cube(case: Case, outcome: Outcome) -> str | None:
    """Judge one cube_grasp_map outcome (see the module docstring for isolation)."""
    if outcome.raised:
        return f"raised {outcome.describe_error()}"
    G = _sym(outcome.value)
    if G is None:
        return f"should return a sympy Matrix of shape (6, 8), got {type(outcome.value).__name__}"
    if G.shape != (6, 8):
        return f"should return a matrix of shape (6, 8), got shape {G.shape}"
    use = _CubeUse(outcome, case.data["r"])
    if any(c is not None and _same(G, c) for c in use.candidates(G)):
        return None
    return _cube_map_problem(G, case.data["r"])


CUBE_GRASP_MAP = Check(
    "cube_grasp_map",
    cube_cases,
    judge_cube,
    spies=("cube_contact_frames", "grasp_map", "contact_grasp_map", "contact_basis"),
)


def check_cube_grasp_map(cube_grasp_map, seed: int) -> None:
    """Hidden check of ``cube_grasp_map(r)``; its own helpers are trusted (module docstring)."""
    run(CUBE_GRASP_MAP, cube_grasp_map, seed)


CHECKS = {
    check.function: check
    for check in (CONTACT_BASIS, CONTACT_GRASP_MAP, GRASP_MAP, CUBE_CONTACT_FRAMES, CUBE_GRASP_MAP)
}
