"""Hidden checks of 03_grasp_map's cube: cube_contact_frames and cube_grasp_map.

The cube of half side ``r`` (a positive sympy symbol or a number) is held by two soft
fingers, contact 1 at ``(0, -r, 0)`` and contact 2 at ``(0, r, 0)``. Results are judged
exactly for symbols (by simplifying differences) and to :data:`RTOL` for numbers. The
frames are the student's choice, so they are judged by their properties; the map passes
when it is built on the student's own frames or helpers (see :mod:`gradertests.grasp_map`,
where these checks are also importable, for the isolation rules).
"""

from __future__ import annotations

import functools
from fractions import Fraction

import numpy as np
import sympy

from gradertests.grasp_map_matching import RTOL, floats, helper_calls, same_floats
from gradertests.harness import Call, Case, Check, Outcome, magnitude, run
from gradertests.reference.grasp_map import contact_basis, cube_contact_frames, grasp_map
from graspkit.problems import as_rng
from graspkit.spatial import hat

__all__ = [
    "check_cube_contact_frames",
    "check_cube_grasp_map",
    "CUBE_CONTACT_FRAMES",
    "CUBE_GRASP_MAP",
]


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
    if same_floats(a, b, magnitude(floats(b)) if floats(b) is not None else 1.0):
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
    R = floats(R)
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


@functools.lru_cache(maxsize=256)
def _cube_frames(r: object) -> tuple:
    """The reference frames of the cube of half side ``r``, as immutable matrices, kept."""
    return tuple(
        (sympy.ImmutableMatrix(R), sympy.ImmutableMatrix(p)) for R, p in cube_contact_frames(r)
    )


def _frame_problem(frame: object, i: int, r: object) -> str | None:
    """Why ``frame`` is not a valid contact frame ``(R, p)`` for contact ``i`` of the cube."""
    R_ref, p_ref = _cube_frames(r)[i]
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


def _soft_cube_map(frames: list) -> sympy.Matrix | np.ndarray | None:
    """The reference soft-finger grasp map of two frames ``(R, p)``, or None if it fails.

    Frames of numbers give the map in floats (compared to :data:`RTOL` anyway), others an
    exact sympy map: the exact route checks every rotation symbolically, which made the
    numeric cases the slowest part of grading 03.
    """
    numbers = [(floats(R), floats(p)) for R, p in frames]
    if all(R is not None and p is not None and p.size == 3 for R, p in numbers):
        return _soft_map([(R, p.ravel()) for R, p in numbers])
    exact = [(_sym(R), _as_column3(p)) for R, p in frames]
    if any(R is None or p is None for R, p in exact):
        return None
    return _exact_soft_map(
        tuple((sympy.ImmutableMatrix(R), sympy.ImmutableMatrix(p)) for R, p in exact)
    )


def _soft_map(frames: list) -> sympy.Matrix | np.ndarray | None:
    """The reference soft-finger map of frames ``(R, p)`` as they are, or None if it fails."""
    try:
        return grasp_map([(R, p, contact_basis("soft")) for R, p in frames])
    except (TypeError, ValueError):
        return None


@functools.lru_cache(maxsize=1024)
def _exact_soft_map(frames: tuple) -> sympy.ImmutableMatrix | None:
    """:func:`_soft_map` of exact frames, kept: a class's right answers share their frames."""
    found = _soft_map(list(frames))
    return None if found is None else sympy.ImmutableMatrix(found)


def _read_off_frames(G: sympy.Matrix, r: object) -> list:
    """The frames G implies: each finger's force columns as R, at the cube's contact points."""
    return [(G[:3, 4 * i : 4 * i + 3], _cube_frames(r)[i][1]) for i in range(2)]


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
        self.calls = helper_calls(outcome)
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
