"""Hidden checks of assignment 03_grasp_map: contact bases, contact maps, grasp maps, the cube.

A hidden test cell calls one ``check_*`` function with the student's function and a
seed. The cases are seeded random contact frames (``graspkit.contacts``) with the bases
of the three contact models or a general basis; the cube is judged for a positive
sympy symbol (exactly, by simplifying the difference from the reference) and for a few
numbers.

Cell isolation (each graded function loses only its own points):

- ``grasp_map`` passes when its result equals the reference ``[G_1 ... G_k]`` **or** the
  student's own ``contact_grasp_map`` results on the same contacts, side by side in the
  order of the contacts. The calls to ``contact_grasp_map`` are recorded (a spy) and
  matched to the contacts by their arguments ``(R, p, B)``.
- ``cube_grasp_map`` passes when its result equals the reference cube map, **or** it is
  what the student's own ``grasp_map`` returned on the cube's two contacts, **or** the
  student's own ``contact_grasp_map`` results on the two contacts side by side. A call
  counts only when its inputs are the cube's: two contacts, in order, with the rotations
  ``R_c1``, ``R_c2`` (z axes inward) at ``(0, -r, 0)`` and ``(0, r, 0)``, each with the
  soft-finger basis, which may be the reference basis or what the student's own
  ``contact_basis("soft")`` returned (also recorded). So a wrong basis, contact map or
  grasp map costs the cube nothing, while wrong frames, positions, order or contact
  model in the cube do.
"""

from __future__ import annotations

import inspect
import itertools
from fractions import Fraction

import numpy as np
import sympy

from gradertests.harness import Call, Case, Check, Outcome, bind, run
from gradertests.reference.grasp_map import (
    CONTACT_MODELS,
    contact_basis,
    contact_grasp_map,
    cube_contact_frames,
    cube_grasp_map,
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


def _scale(*arrays: np.ndarray) -> float:
    return 1.0 + max(float(np.max(np.abs(a))) if np.size(a) else 0.0 for a in arrays)


def _floats(value: object) -> np.ndarray | None:
    """``value`` as a float array, or None when it is not numeric (symbols, None, ...)."""
    if value is None or isinstance(value, str | bytes | bool):
        return None
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        return None
    return array if np.all(np.isfinite(array)) else None


def _as_map(outcome: Outcome, shape: tuple[int, int]) -> tuple[np.ndarray | None, str | None]:
    """The returned matrix as a float array of ``shape``, or the phrase saying why not."""
    if outcome.raised:
        return None, f"raised {outcome.describe_error()}"
    value = outcome.value
    if not isinstance(value, np.ndarray):
        return None, f"should return a numpy array of shape {shape}, got {type(value).__name__}"
    if value.shape != shape:
        return None, f"should return an array of shape {shape}, got shape {value.shape}"
    if not np.all(np.isfinite(value)):
        return None, "returned an array holding NaN or infinity"
    return value, None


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
    B, problem = _as_map(outcome, expected.shape)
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
    G, problem = _as_map(outcome, (6, B.shape[1]))
    if problem:
        return problem
    scale = _scale(B) * _scale(p)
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
    }
    calls: dict[str, list[tuple[Call, dict]]] = {"basis": [], "grasp": [], "contact": []}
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
    G, problem = _as_map(outcome, (6, columns))
    if problem:
        return problem
    scale = _scale(*[c[1] for c in case.data["contacts"]])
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


# --- cube_grasp_map ----------------------------------------------------------------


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
    if entry == 0:
        return True
    entry = sympy.expand(entry)
    if not entry.free_symbols:
        return abs(complex(entry.evalf())) <= RTOL * 10
    return sympy.simplify(entry) == 0


def _same(a: object, b: object) -> bool:
    """Whether two matrices (numbers or sympy expressions) are equal: exactly, or to RTOL."""
    if _same_floats(a, b, _scale(_floats(b)) if _floats(b) is not None else 1.0):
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


def _cube_contacts_problem(contacts: object, r: object, soft_bases: list) -> str | None:
    """Whether ``contacts`` are the cube's two soft-finger contacts, in order."""
    try:
        items = list(contacts)
    except TypeError:
        return "hands its helpers something other than a sequence of contacts"
    if len(items) != 2:
        return "does not use exactly the cube's two contacts"
    for (R, p), item in zip(cube_contact_frames(r), items, strict=True):
        try:
            R_i, p_i, B_i = item
        except (TypeError, ValueError):
            return "hands its helpers contacts that are not triples (R, p, B)"
        problem = _cube_contact_problem((R, p), (R_i, p_i, B_i), soft_bases)
        if problem:
            return problem
    return None


def _cube_contact_problem(frame, contact, soft_bases: list) -> str | None:
    R, p = frame
    R_i, p_i, B_i = contact
    if not _same(R_i, R):
        return "the contact frames it uses are not the cube's frames with inward z axes, in order"
    column = _as_column3(p_i)
    if column is None or not _same(column, p):
        return "the contact points it uses are not the centres of the faces y = -r and y = r"
    if not any(_same(B_i, soft) for soft in soft_bases):
        return "the contacts it uses are not soft-finger contacts"
    return None


def cube_cases(seed: int) -> list[Case]:
    """Two positive symbols (named r and a) and three numbers, one of them r = 1."""
    rng = as_rng(seed)
    numbers = [1, float(rng.choice([0.5, 0.75])), float(rng.choice([2.5, 3.0]))]
    cases = [
        Case(
            f"a positive sympy symbol {name} as the half side",
            args=(symbol,),
            data=dict(r=symbol, G=cube_grasp_map(symbol)),
        )
        for name, symbol in (
            ("r", sympy.Symbol("r", positive=True)),
            ("a", sympy.Symbol("a", positive=True)),
        )
    ]
    cases += [
        Case(
            f"the cube of half side r = {Fraction(number).limit_denominator()}",
            args=(number,),
            data=dict(r=number, G=np.array(cube_grasp_map(number), dtype=float)),
        )
        for number in numbers
    ]
    return cases


def judge_cube(case: Case, outcome: Outcome) -> str | None:
    """Judge one cube_grasp_map outcome (see the module docstring for isolation)."""
    if outcome.raised:
        return f"raised {outcome.describe_error()}"
    G = _sym(outcome.value)
    if G is None:
        return f"should return a sympy Matrix of shape (6, 8), got {type(outcome.value).__name__}"
    if G.shape != (6, 8):
        return f"should return a matrix of shape (6, 8), got shape {G.shape}"
    if _same(G, case.data["G"]):
        return None
    r = case.data["r"]
    calls = _helper_calls(outcome)
    soft_bases = [contact_basis("soft")] + [
        call.outcome.value
        for call, arguments in calls["basis"]
        if arguments["model"] == "soft" and not call.outcome.raised
    ]
    problems = []
    for call, arguments in calls["grasp"]:
        problem = _cube_contacts_problem(arguments["contacts"], r, soft_bases)
        if problem is None and not call.outcome.raised and _same(G, call.outcome.value):
            return None
        problems.append(problem)
    own = []
    for i, frame in enumerate(cube_contact_frames(r)):
        tried = [
            (call, _cube_contact_problem(frame, (a["R"], a["p"], a["B"]), soft_bases))
            for call, a in calls["contact"]
        ]
        good = [call for call, problem in tried if problem is None and not call.outcome.raised]
        if good:
            own.append(_sym(good[0].outcome.value))
        elif tried:
            problems.append(tried[min(i, len(tried) - 1)][1])
    if len(own) == 2 and all(block is not None for block in own):
        if _same(G, sympy.Matrix.hstack(*own)):
            return None
    for problem in problems:
        if problem:
            return problem
    return "is not the grasp map of the cube held by two soft fingers"


CUBE_GRASP_MAP = Check(
    "cube_grasp_map",
    cube_cases,
    judge_cube,
    spies=("grasp_map", "contact_grasp_map", "contact_basis"),
)


def check_cube_grasp_map(cube_grasp_map, seed: int) -> None:
    """Hidden check of ``cube_grasp_map(r)``; its own helpers are trusted (module docstring)."""
    run(CUBE_GRASP_MAP, cube_grasp_map, seed)


CHECKS = {
    check.function: check for check in (CONTACT_BASIS, CONTACT_GRASP_MAP, GRASP_MAP, CUBE_GRASP_MAP)
}
