"""The grading works: ``make grade`` on the solution, the blank release and every
wrong-answer fixture of every assignment (plain ``nbgrader autograde`` gives the same
scores: ``test_class_grading.py``)."""

from __future__ import annotations

import html

import nbformat
import pytest

from gradertests.course.layout import CellScore
from gradertests.tests.conftest import assignment_params, errors_and_stderr


def _outputs(notebook):
    for cell in notebook.cells:
        for output in cell.get("outputs", []):
            yield cell, output


@pytest.mark.parametrize("assignment", assignment_params())
def test_solution_scores_full_marks(assignment, graded):
    scores = graded.scores["alex_full"]
    auto = {name: s for name, s in scores.items() if not s.needs_manual_grade}
    assert set(auto) >= graded.test_cells
    short = {name: (s.score, s.max_score) for name, s in auto.items() if s.score != s.max_score}
    assert not short, f"the solution loses points in {short}"
    manual = [name for name, s in scores.items() if s.needs_manual_grade]
    assert manual, "the written answers of the solution should wait for a human grader"


@pytest.mark.parametrize("assignment", assignment_params())
def test_solution_runs_without_any_error(assignment, graded):
    notebook = nbformat.read(graded.course.path("autograded", assignment, "alex_full"), 4)
    errors, stderr = errors_and_stderr(notebook)
    assert not errors, f"the solution notebook raised {errors}"
    assert not stderr, f"graded cells of the solution write to stderr: {stderr}"
    assert not graded.records["alex_full"].get("limits"), "the solution hit a limit"


@pytest.mark.parametrize("assignment", assignment_params())
def test_blank_release_scores_zero_without_timeouts(assignment, graded):
    scores = graded.scores["blair_blank"]
    assert scores, "the blank release was not graded"
    earned = {name: s.score for name, s in scores.items() if s.score != 0}
    assert not earned, f"the blank release earns points in {earned}"
    notebook = nbformat.read(graded.course.path("autograded", assignment, "blair_blank"), 4)
    names = set(errors_and_stderr(notebook)[0])
    assert "CellTimeoutError" not in names
    assert not graded.records["blair_blank"].get("limits"), "the blank release hit a limit"
    assert names <= {"NotImplementedError"}, (
        f"the release raises more than NotImplementedError: {names}"
    )


def _fixture_params():
    from gradertests.course.layout import present_assignments
    from gradertests.fixtures import _module

    params = []
    for assignment in present_assignments():
        for submission in _module(assignment).SUBMISSIONS:
            params.append(
                pytest.param(
                    assignment,
                    submission.student,
                    marks=pytest.mark.xdist_group(assignment),
                    id=f"{assignment}-{submission.student}",
                )
            )
    return params


@pytest.mark.parametrize(("assignment", "student"), _fixture_params())
def test_fixture_loses_exactly_its_cells(assignment, student, graded):
    submission = graded.submissions[student]
    scores = graded.scores[student]
    for name in graded.test_cells:
        score = scores[name]
        if name in submission.loses:
            assert score.score == 0, (
                f"{submission.summary}: {name} should score 0, got {score.score}"
            )
        else:
            assert score.score == score.max_score, (
                f"{submission.summary}: {name} should keep its {score.max_score} points, "
                f"got {score.score}"
            )


@pytest.mark.parametrize("assignment", assignment_params())
def test_feedback_gives_reasons_and_export_lists_every_student(assignment, graded, tmp_path):
    for student, submission in graded.submissions.items():
        if submission.base != "solution":
            continue
        page = graded.course.path("feedback", assignment, student).read_text()
        notebook = nbformat.read(graded.course.path("autograded", assignment, student), 4)
        for cell, output in _outputs(notebook):
            if cell.metadata.get("nbgrader", {}).get("grade_id") in submission.loses:
                if output.output_type == "stream" and output.name == "stderr":
                    reason = output.text.strip()
                    assert "\n" not in reason and reason.endswith("."), reason
                    assert html.escape(reason, quote=False) in page, (
                        f"{student}: no reason in feedback"
                    )
        assert "HIDDEN TESTS" not in page and "gradertests" not in page, "hidden tests leak"
    csv = graded.course.export_grades(tmp_path / "grades.csv").read_text()
    for student in graded.submissions:
        assert f",{student}," in csv


@pytest.mark.parametrize("assignment", assignment_params())
def test_scores_read_in_one_query_are_what_nbgraders_objects_hold(assignment, graded):
    from nbgrader.api import Gradebook

    walked = {}
    with Gradebook(graded.course.gradebook_url()) as gradebook:
        for submission in gradebook.assignment_submissions(assignment):
            walked[submission.student.id] = {
                grade.name: CellScore(grade.score, grade.max_score, bool(grade.needs_manual_grade))
                for notebook in submission.notebooks
                for grade in notebook.grades
            }
    assert walked and graded.course.scores(assignment) == walked
