"""Whatever a submission sends back, it can only lose its own points.

A property-based test throws random and adversarial values of every type at every
judge of every assignment and at the wire decoder; the other tests grade hostile
submissions of assignments other than 01 with ``make grade`` from the command line,
submissions that are symbolic links, and plain ``nbgrader autograde`` on the attacks
that used to fool or stop it.
"""

from __future__ import annotations

import contextlib
import importlib
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import numpy as np
import pytest
import sympy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gradertests.course.layout import REPO_ROOT, present_assignments, topic_of
from gradertests.course.submissions import graded_test_cells
from gradertests.fixtures import class_of
from gradertests.fixtures.hostile import ASSIGNMENT, HOSTILE, HOSTILE_ELSEWHERE
from gradertests.grading import RECORD
from gradertests.grading.hidden import hidden_calls as _hidden_calls
from gradertests.grading.hidden import hidden_cells as _hidden_cells
from gradertests.grading.judge_worker import current, judge_worker
from gradertests.grading.results import bounded, event_from_line
from gradertests.grading.seeds import SECRET_VARIABLE
from gradertests.harness import Call, Outcome, Verdict, judge, outcome_from_wire
from gradertests.tests.test_class_grading import _course_with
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

        with quiet(prints=False):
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

    assert bounded(forever, 1.0) is None
    assert bounded(lambda: Verdict(True, "f: passed.", 1), 30.0) == Verdict(True, "f: passed.", 1)


def _judge_forever(_argument: object) -> None:
    while True:
        pass


def test_the_runs_judging_worker_is_kept_and_replaced_when_it_overruns():
    with judge_worker() as worker:
        assert current() is worker
        assert worker.run(sorted, [2, 1], 30.0) == [1, 2]
        first = worker.pid
        assert worker.run(sorted, [3, 1], 30.0) == [1, 3] and worker.pid == first
        # its requests and replies are all it holds of ours (not the zygote's pipe, say)
        held = {int(fd) for fd in os.listdir(f"/proc/{first}/fd")} - {0, 1, 2}
        assert len(held) == 2
        assert worker.run(_judge_forever, None, 1.0) is None
        assert worker.pid is None and not Path(f"/proc/{first}").exists()
        assert worker.run(int, "not a number", 30.0) is None  # raised: no answer
        assert worker.run(sorted, [2, 1], 30.0) == [1, 2] and worker.pid != first
        last = worker.pid
    assert current() is None and not Path(f"/proc/{last}").exists()


def test_half_surrogates_in_a_results_line_become_writable_text():
    cells = [nbformat.v4.new_code_cell("1")]
    line = (
        b'{"event": "cell", "cell": 0, "limit": null, "hidden": null, "outputs": [{"text": "%s"}]}'
    )
    halves = (b"\\ud800", b"x \\uDFFF", b"\\udc00", b"\xed\xa0\x80")
    for text, expected in [(h, None) for h in halves] + [(b"caf\xc3\xa9 \\u00e9", "café é")]:
        written = event_from_line(line % text, cells)["outputs"][0]["text"]
        written.encode("utf-8")  # a notebook file can hold it
        assert written == expected if expected else "?" in written


def test_lines_of_a_results_file_that_are_not_events_are_refused():
    cells = [nbformat.v4.new_code_cell("1")]

    good = {"event": "cell", "cell": 0, "outputs": [], "limit": None, "hidden": None}
    assert event_from_line(json.dumps(good).encode(), cells) == good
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
        assert event_from_line(bad, cells) is None, bad


# --- whole classes ---------------------------------------------------------------------


def _lost(scores, cells) -> set[str]:
    return {name for name in cells if scores[name].score != scores[name].max_score}


def hidden_inputs(assignment: str, function: str) -> list[str]:
    """The first argument of every hidden case of ``function``, as Python prints its floats."""
    from gradertests.grading.hidden import check_and_cases as _check_and_cases

    solution = REPO_ROOT / "solutions" / assignment / f"{assignment}.ipynb"
    topic, _, _, seed = next(c for c in _hidden_calls(solution).values() if c[1] == function)
    _, cases = _check_and_cases(topic, function, seed)
    return [repr(float(np.ravel(case.args[0])[0])) for case in cases]


@pytest.mark.xdist_group("robustness")
@pytest.mark.parametrize("assignment", sorted(HOSTILE_ELSEWHERE))
def test_attacks_on_other_judges_and_links_cost_only_their_own_points(assignment, tmp_path):
    solution = nbformat.read(REPO_ROOT / "solutions" / assignment / f"{assignment}.ipynb", 4)
    cells = graded_test_cells(solution)
    honest = class_of(assignment, cells)[:1]
    course = _course_with(tmp_path / "course", assignment, honest + HOSTILE_ELSEWHERE[assignment])
    linked = course.path("submitted", assignment, "links_the_solution")
    linked.parent.mkdir(parents=True)
    linked.symlink_to(REPO_ROOT / "solutions" / assignment / f"{assignment}.ipynb")
    folder = course.root / "submitted" / "links_a_classmate"
    folder.mkdir()
    (folder / assignment).symlink_to(course.path("submitted", assignment, "alex_full").parent)
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "gradertests.grading",
            "--course",
            str(course.root),
            assignment,
        ],
        env=course.environment(),
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert (course.root / "grades.csv").read_text().count("\n") == 1 + 2 + len(honest) + len(
        HOSTILE_ELSEWHERE[assignment]
    )
    scores = course.scores(assignment)
    assert _lost(scores["alex_full"], cells) == set()
    for submission in HOSTILE_ELSEWHERE[assignment]:
        assert _lost(scores[submission.student], cells) == set(submission.loses)
    for student in ("links_the_solution", "links_a_classmate"):
        assert _lost(scores[student], cells) == cells, f"{student} earned points through a link"
        record = course.root / "autograded" / student / assignment / RECORD
        reasons = json.loads(record.read_text())["reasons"]
        assert "not a notebook nbgrader can read" in reasons["notebook"]


#: A result shown before a failure ('ok'), one above the points ('999'), the hidden inputs
#: displayed; and hidden-test markers typed into answer cells.
ATTACKS_ON_PLAIN_NBGRADER = ("shows_results_everywhere", "types_hidden_markers")


@pytest.mark.xdist_group("robustness")
def test_plain_nbgrader_scores_no_shown_value_and_survives_typed_markers(tmp_path):
    solution = nbformat.read(REPO_ROOT / "solutions" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb", 4)
    cells = graded_test_cells(solution)
    attacks = [s for s in HOSTILE if s.student in ATTACKS_ON_PLAIN_NBGRADER]
    course = _course_with(
        tmp_path / "course", ASSIGNMENT, class_of(ASSIGNMENT, cells)[:1] + attacks
    )
    course.autograde(ASSIGNMENT)  # raises if nbgrader fails
    course.generate_feedback(ASSIGNMENT)
    scores = course.scores(ASSIGNMENT)
    assert _lost(scores["alex_full"], cells) == set()
    for submission in attacks:
        assert _lost(scores[submission.student], cells) == set(submission.loses), submission.summary
        assert course.path("feedback", ASSIGNMENT, submission.student).exists()
    page = course.path("feedback", ASSIGNMENT, "shows_results_everywhere").read_text()
    for value in hidden_inputs(ASSIGNMENT, "min_norm_solution"):
        assert value not in page, "the feedback page shows a hidden input"


def _children(pid: int) -> list[int]:
    children = []
    for entry in os.listdir("/proc"):
        try:
            stat = Path("/proc", entry, "stat").read_text()
        except OSError:
            continue
        if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
            children.append(int(entry))
    return children


@pytest.mark.xdist_group("robustness")
def test_a_zygote_that_dies_is_started_again_and_nobody_loses_a_point(tmp_path):
    """Also graded with a course secret: every student on hidden inputs of their own."""
    solution = nbformat.read(REPO_ROOT / "solutions" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb", 4)
    cells = graded_test_cells(solution)
    honest = class_of(ASSIGNMENT, cells)[:3]
    course = _course_with(tmp_path / "course", ASSIGNMENT, honest)
    command = [sys.executable, "-m", "gradertests.grading", "--course", str(course.root)]
    (tmp_path / "secret").write_text("a staff-only secret\n")  # and per-student hidden inputs
    env = course.environment() | {SECRET_VARIABLE: str(tmp_path / "secret")}
    log = (tmp_path / "grade.log").open("w")
    grading = subprocess.Popen([*command, "--jobs", "2"], env=env, stdout=log, stderr=log)
    killed = False
    deadline = time.monotonic() + 300
    while not killed and grading.poll() is None and time.monotonic() < deadline:
        for zygote in _children(grading.pid):
            with contextlib.suppress(OSError):
                if (
                    b"gradertests.grading.sandbox"
                    not in Path("/proc", str(zygote), "cmdline").read_bytes()
                ):
                    continue
                if _children(zygote):  # a notebook is running
                    os.kill(zygote, signal.SIGKILL)
                    killed = True
        time.sleep(0.05)
    grading.wait(timeout=600)
    log.close()
    assert killed, "the zygote was never seen running a notebook"
    assert grading.returncode == 0, (tmp_path / "grade.log").read_text()[-3000:]
    scores = course.scores(ASSIGNMENT)
    for submission in honest:
        assert _lost(scores[submission.student], cells) == set(submission.loses), submission.student


def test_with_a_course_secret_every_student_has_hidden_inputs_of_their_own():
    path = REPO_ROOT / "solutions" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb"
    notebook, calls = nbformat.read(path, 4), _hidden_calls(path)

    def inputs(student, secret):
        cells = _hidden_cells(notebook, calls, ASSIGNMENT, student, secret)
        return [encode(case.args) for cell in cells.values() for case in cell.cases]

    assert inputs("alex", None) == inputs("blair", None), "without a secret: the notebook's seeds"
    assert inputs("alex", b"one secret") == inputs("alex", b"one secret")
    assert inputs("alex", b"one secret") != inputs("blair", b"one secret")
    assert inputs("alex", b"one secret") != inputs("alex", b"another secret")
    assert inputs("alex", b"one secret") != inputs("alex", None)
