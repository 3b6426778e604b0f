"""Regrading from the grade records: a fixed judge rejudges the class without running a
notebook, with the verdicts of a full regrade; changed cases are named and run again; and
the gradebook is the one the course's ``nbgrader_config.py`` names."""

from __future__ import annotations

import dataclasses

import pytest

import gradertests.wrenches as topic
from gradertests.course.config import gradebook_url, load_config
from gradertests.course.layout import Course
from gradertests.course.submissions import Submission
from gradertests.grading import Limits, grade, hidden, pool, submission
from gradertests.grading.record import RECORD, read_record
from gradertests.tests.test_class_grading import _course_with

ASSIGNMENT = "02_wrenches"
LIMITS = Limits(cell_seconds=30, notebook_seconds=300, memory_mb=1024)
CLASS = [
    Submission("alex_full", "the full solution"),
    Submission("blair_blank", "the blank release", base="release"),
]
#: The judge a TA "fixes": one check becomes stricter and now fails every case.
FIXED = "transform_wrench"
CELL = "test_transform_wrench"


def _verdicts(course: Course) -> dict:
    scores = course.scores(ASSIGNMENT)
    reasons = {
        student: read_record(course.path("autograded", ASSIGNMENT, student).parent / RECORD)[
            "reasons"
        ]
        for student in scores
    }
    return {"scores": scores, "reasons": reasons}


@pytest.fixture
def fresh_cases():
    """Checks' cases are cached per run; these tests change checks, so no cache may outlive them."""
    hidden.check_and_cases.cache_clear()
    yield
    hidden.check_and_cases.cache_clear()


def _fix_the_judge(monkeypatch) -> None:
    """Make one judge of 02 stricter, as if a TA had edited gradertests/wrenches.py."""
    check = topic.CHECKS[FIXED]
    stricter = dataclasses.replace(check, judge_case=lambda case, outcome: "is too lax")
    monkeypatch.setitem(topic.CHECKS, FIXED, stricter)
    monkeypatch.setattr(submission, "_judging_inputs", lambda: b"wrenches.py with a fixed judge")
    hidden.check_and_cases.cache_clear()


def _no_sandbox(*args, **kwargs):
    raise AssertionError("a notebook was run: the sandbox was started")


@pytest.mark.xdist_group(ASSIGNMENT)
def test_a_fixed_judge_rejudges_the_class_without_running_it(tmp_path, fresh_cases, monkeypatch):
    course = _course_with(tmp_path / "course", ASSIGNMENT, CLASS)
    grade(course.root, [ASSIGNMENT], jobs=2, limits=LIMITS, feedback=False)
    first = _verdicts(course)
    assert first["scores"]["alex_full"][CELL].score == first["scores"]["alex_full"][CELL].max_score

    _fix_the_judge(monkeypatch)

    with monkeypatch.context() as no_run:
        no_run.setattr(pool.SandboxPool, "__init__", _no_sandbox)
        records = grade(course.root, [ASSIGNMENT], jobs=2, limits=LIMITS, feedback=False)
    assert all(record.get("rejudged") for record in records[ASSIGNMENT].values())
    rejudged = _verdicts(course)
    assert rejudged["scores"]["alex_full"][CELL].score == 0
    assert rejudged["reasons"]["alex_full"][CELL].startswith("transform_wrench: is too lax, on ")
    unchanged = set(first["scores"]["alex_full"]) - {CELL}
    for cell in unchanged:
        assert rejudged["scores"]["alex_full"][cell] == first["scores"]["alex_full"][cell]

    grade(course.root, [ASSIGNMENT], jobs=2, limits=LIMITS, feedback=False, force=True)
    assert _verdicts(course) == rejudged


@pytest.mark.xdist_group(ASSIGNMENT)
def test_changed_cases_are_named_and_the_notebook_runs_again(
    tmp_path, fresh_cases, monkeypatch, capfd
):
    course = _course_with(tmp_path / "course", ASSIGNMENT, CLASS[:1])
    grade(course.root, [ASSIGNMENT], jobs=1, limits=LIMITS, feedback=False)
    check = topic.CHECKS[FIXED]
    fewer = dataclasses.replace(check, make_cases=lambda seed: list(check.make_cases(seed))[:1])
    monkeypatch.setitem(topic.CHECKS, FIXED, fewer)
    monkeypatch.setattr(submission, "_judging_inputs", lambda: b"wrenches.py with fewer cases")
    hidden.check_and_cases.cache_clear()
    capfd.readouterr()
    records = grade(course.root, [ASSIGNMENT], jobs=1, limits=LIMITS, feedback=False)
    said = capfd.readouterr().err
    assert f"{ASSIGNMENT}/alex_full: the cases of {CELL} changed" in said
    assert not records[ASSIGNMENT]["alex_full"].get("rejudged")
    scores = course.scores(ASSIGNMENT)["alex_full"]
    assert all(s.score == s.max_score for s in scores.values() if not s.needs_manual_grade)


def test_the_gradebook_is_the_one_the_course_config_names(tmp_path):
    course = _course_with(tmp_path / "course", ASSIGNMENT, CLASS[:1])
    elsewhere = tmp_path / "kept-elsewhere" / "grades.db"
    elsewhere.parent.mkdir()
    config = course.root / "nbgrader_config.py"
    config.write_text(
        config.read_text() + f"\nc.CourseDirectory.db_url = 'sqlite:///{elsewhere}'\n"
    )
    assert gradebook_url(load_config(course.root), course.root) == f"sqlite:///{elsewhere}"
    grade(course.root, [ASSIGNMENT], jobs=1, limits=LIMITS, feedback=False)
    from nbgrader.api import Gradebook

    with Gradebook(f"sqlite:///{elsewhere}") as gradebook:
        graded = gradebook.find_submission(ASSIGNMENT, "alex_full")
        assert graded.score == graded.max_score - sum(
            g.max_score for g in graded.notebooks[0].grades if g.needs_manual_grade
        )
