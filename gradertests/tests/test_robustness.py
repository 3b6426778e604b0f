"""Whatever a submission sends back, it can only lose its own points.

A property-based test throws random and adversarial values of every type at every
judge of every assignment and at the wire decoder; the other tests grade hostile
submissions of assignments other than 01 with ``make grade`` from the command line,
submissions that are symbolic links, and plain ``nbgrader autograde`` on the attacks
that used to fool or stop it.
"""

from __future__ import annotations

import importlib
import json
import math

import nbformat
import numpy as np
import pytest
import sympy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gradertests.course import present_assignments, topic_of
from gradertests.grade import _bounded, _event
from gradertests.harness import Call, Outcome, Verdict, judge, outcome_from_wire
from gradertests.wire import WireError, _Opaque, decode, encode

CHECKS = [
    (assignment, name, check)
    for assignment in present_assignments()
    for name, check in importlib.import_module(f"gradertests.{topic_of(assignment)}").CHECKS.items()
]

# --- values of every type, and the adversarial ones ----------------------------------

HUGE = (10**400, -(10**400), 2**63, -(2**63) - 1)
FLOATS = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(
    [0.0, -0.0, 1e308, -1e308, 5e-324, math.inf, -math.inf, math.nan]
)
TEXT = st.text(max_size=20) | st.sampled_from(["", "### BEGIN HIDDEN TESTS", "optimal", "\x00"])


def _arrays(draw) -> np.ndarray:
    shape = draw(st.lists(st.integers(0, 4), min_size=0, max_size=3))
    kind = draw(st.sampled_from(["float", "int", "bool", "object"]))
    size = math.prod(shape)
    if kind == "float":
        return np.array(draw(st.lists(FLOATS, min_size=size, max_size=size)), float).reshape(shape)
    if kind == "int":
        values = draw(st.lists(st.integers(-(2**62), 2**62), min_size=size, max_size=size))
        return np.array(values, dtype=np.int64).reshape(shape)
    if kind == "bool":
        return np.array(draw(st.lists(st.booleans(), min_size=size, max_size=size))).reshape(shape)
    array = np.empty(size, dtype=object)
    for index in range(size):
        array[index] = draw(SCALARS)
    return array.reshape(shape)


SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.sampled_from(HUGE),
    FLOATS,
    TEXT,
    st.sampled_from(
        [
            sympy.Symbol("r", positive=True),
            sympy.Rational(1, 3),
            sympy.sqrt(2) * sympy.Symbol("a"),
            sympy.zoo,
            sympy.nan,
            sympy.Matrix([[1, sympy.Symbol("x")]]),
            _Opaque("Widget"),
        ]
    ),
)
VALUES = st.recursive(
    SCALARS | st.builds(lambda d: d, st.composite(lambda draw: _arrays(draw))()),
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.lists(inner, max_size=4).map(tuple)
        | st.dictionaries(TEXT, inner, max_size=3)
    ),
    max_leaves=12,
)
ERRORS = st.sampled_from([None, "ValueError", "SolveError", "TypeError", "OverflowError", ""])


@st.composite
def outcomes(draw, helpers: tuple[str, ...]) -> Outcome:
    """A random outcome: a value or an error, and calls to the check's helpers."""
    calls = []
    for _ in range(draw(st.integers(0, 3)) if helpers else 0):
        args = tuple(draw(st.lists(VALUES, max_size=7)))
        kwargs = draw(st.dictionaries(st.sampled_from(["A", "b", "D", "e", "mu", "n"]), VALUES))
        inner = Outcome(value=draw(VALUES), error=draw(ERRORS), message=draw(TEXT))
        calls.append(Call(args, kwargs, inner, draw(st.sampled_from(helpers))))
    error = draw(ERRORS)
    return Outcome(
        value=None if error else draw(VALUES),
        error=error,
        message=draw(TEXT),
        calls=tuple(calls),
    )


_CASES: dict[str, list] = {}


def _cases(assignment, name, check) -> list:
    key = f"{assignment}.{name}"
    if key not in _CASES:
        from graspkit.checks import quiet

        with quiet():
            _CASES[key] = list(check.make_cases(7))
    return _CASES[key]


@pytest.mark.parametrize("assignment,name,check", CHECKS, ids=[f"{a}-{n}" for a, n, _ in CHECKS])
def test_no_value_escapes_a_judge_and_none_passes(assignment, name, check):
    cases = _cases(assignment, name, check)

    @settings(
        max_examples=40,
        deadline=None,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
    @given(outcome=outcomes(check.spies))
    def judged(outcome):
        verdict = judge(check, cases, [outcome] * len(cases))  # must not raise
        assert isinstance(verdict, Verdict) and not verdict.passed, verdict
        assert verdict.reason.startswith(f"{name}: ") and "\n" not in verdict.reason

    judged()


@settings(max_examples=300, deadline=None, database=None)
@given(value=VALUES)
def test_the_wire_carries_any_value_or_refuses_it(value):
    try:
        decoded = decode(json.loads(json.dumps(encode(value))))
    except WireError:
        return
    assert type(decoded) in {type(None), bool, int, float, str, list, tuple, dict, np.ndarray} or (
        isinstance(decoded, (_Opaque, sympy.Basic, sympy.MatrixBase))
    )


JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.sampled_from(HUGE) | FLOATS | TEXT,
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.dictionaries(
            TEXT | st.sampled_from(["__ndarray__", "shape", "__float__", "__tuple__", "__sympy__"]),
            inner,
            max_size=3,
        )
    ),
    max_leaves=15,
)
SREPR = st.sampled_from(
    [
        "Pow(Integer(3), Integer(10000007))",
        "Mul(" + ", ".join(["Pow(Integer(2), Integer(99999))"] * 20) + ")",
        "Pow(Pow(Integer(2), Integer(1000)), Integer(1000))",
        "Pow(Integer(2), Rational(1, 10000000))",
        "Float('1.5', 10000000)",
        "Integer(" + "9" * 5000 + ")",
        "Symbol('x', commutative=Symbol('y'))",
        "__import__('os').system('true')",
        "Add(" * 400 + ")" * 400,
        "eval('1')",
        "Matrix([[1, 2], [3]])",
    ]
)


@settings(max_examples=300, deadline=None, database=None)
@given(data=JSON | SREPR.map(lambda text: {"__sympy__": text}))
def test_the_wire_decoder_refuses_what_encode_cannot_write(data):
    try:
        decode(data)
    except WireError:
        pass  # the only way decoding may fail
    try:
        outcome_from_wire({"value": data, "calls": [{"args": data, "kwargs": data}]})
    except WireError:
        pass


def test_exact_powers_too_large_to_compute_are_refused_and_honest_ones_travel():
    r = sympy.Symbol("r", positive=True)
    honest = sympy.Matrix([[r / 2, -r, sympy.sqrt(2) * r, sympy.Rational(1, 3), 2**64]])
    assert decode(encode(honest)) == honest
    for attack in (
        sympy.Pow(3, 10**7, evaluate=False),
        sympy.Mul(*[sympy.Pow(2, 99_999, evaluate=False)] * 20, evaluate=False),
    ):
        with pytest.raises(WireError, match="too large"):
            decode(encode(attack))


def test_a_judgement_that_never_ends_is_stopped():
    def forever() -> Verdict:
        while True:
            pass

    assert _bounded(forever, 1.0) is None
    assert _bounded(lambda: Verdict(True, "f: passed.", 1), 30.0) == Verdict(True, "f: passed.", 1)


def test_lines_of_a_results_file_that_are_not_events_are_refused():
    class Job:
        notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("1")])

    good = {"event": "cell", "cell": 0, "outputs": [], "limit": None, "hidden": None}
    assert _event(json.dumps(good).encode(), Job) == good
    for bad in (
        b"}{ not json",
        b"\xff\xfe",
        b"[" * 100_000,
        b"1" * 5000,
        json.dumps(good | {"cell": 1}).encode(),
        json.dumps(good | {"cell": "0"}).encode(),
        json.dumps(good | {"limit": "cosmic rays"}).encode(),
        json.dumps(good | {"outputs": {}}).encode(),
        json.dumps({"event": "start", "cell": [0]}).encode(),
    ):
        assert _event(bad, Job) is None, bad
