"""Building student submissions from the release notebook and a set of answers.

A submission is the release notebook with some answer cells filled in, exactly
what a student hands in. The answers come from the solution notebook (the
solution regions without their markers) or from a fixture that replaces one
answer with a wrong one. Submissions are built from the current notebooks every
time, so fixtures never go stale when an assignment's text changes.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import nbformat

from gradertests.course.layout import Course
from gradertests.course.markers import grade_id, is_answer_cell, markers, strip_rubric

__all__ = [
    "Submission",
    "graded_test_cells",
    "solution_answers",
    "build_submission",
    "answer_namespace",
    "submit_class",
]


@dataclass(frozen=True)
class Submission:
    """A sample or wrong-answer submission of one assignment.

    ``base`` is ``"solution"`` (every answer cell filled from the solution notebook)
    or ``"release"`` (the blank release); ``answers`` replaces answer cells by
    ``grade_id``; ``loses`` names the test cells that must score zero, every other
    autograded cell must earn full marks.
    """

    student: str
    summary: str
    answers: Mapping[str, str] = field(default_factory=dict)
    base: str = "solution"
    loses: frozenset[str] = frozenset()
    #: Hostile submissions: any cell's source replaced (locked and test cells too),
    #: cells deleted or duplicated, or the file's raw text; and the limits the grade
    #: record must report. Their scores under plain nbgrader may differ (it can be fooled).
    cells: Mapping[str, str] = field(default_factory=dict)
    delete: tuple[str, ...] = ()
    duplicate: tuple[str, ...] = ()
    raw: str | None = None
    limits: frozenset[str] = frozenset()
    hostile: bool = False


def graded_test_cells(notebook: nbformat.NotebookNode) -> frozenset[str]:
    """The autograded test cells of a notebook that carry points."""
    return frozenset(
        cell.metadata["nbgrader"]["grade_id"]
        for cell in notebook.cells
        if cell.metadata.get("nbgrader", {}).get("grade")
        and not cell.metadata["nbgrader"].get("solution")
        and cell.metadata["nbgrader"].get("points", 0) > 0
    )


def solution_answers(solution: nbformat.NotebookNode) -> dict[str, str]:
    """The answer of every solution cell: code without the markers, prose without the rubric."""
    answers, delimiters = {}, markers()
    for cell in solution.cells:
        if not is_answer_cell(cell):
            continue
        if cell.cell_type == "code":
            answers[grade_id(cell)] = delimiters.without_solution_markers(cell.source)
        else:
            answers[grade_id(cell)] = strip_rubric(cell.source).strip()
    return answers


def build_submission(
    release: nbformat.NotebookNode,
    solution: nbformat.NotebookNode,
    submission: Submission,
) -> nbformat.NotebookNode | str:
    """The notebook a student with ``submission``'s answers would hand in (or its raw text)."""
    if submission.raw is not None:
        return submission.raw
    answers = {} if submission.base == "release" else solution_answers(solution)
    answers.update(submission.answers)
    unknown = set(submission.answers) - {grade_id(c) for c in release.cells if is_answer_cell(c)}
    named = set(submission.cells) | set(submission.delete) | set(submission.duplicate)
    unknown |= named - {grade_id(c) for c in release.cells}
    if unknown:
        raise ValueError(
            f"submission {submission.student!r}: no answer cell named {sorted(unknown)}"
        )
    notebook = copy.deepcopy(release)
    for cell in notebook.cells:
        if is_answer_cell(cell) and grade_id(cell) in answers:
            cell.source = answers[grade_id(cell)]
        if grade_id(cell) in submission.cells:
            cell.source = submission.cells[grade_id(cell)]
    cells = []
    for cell in notebook.cells:
        if grade_id(cell) not in submission.delete:
            cells.append(cell)
        if grade_id(cell) in submission.duplicate:
            cells.append(copy.deepcopy(cell))
    notebook.cells = cells
    return notebook


def answer_namespace(solution_path: Path, answers: Mapping[str, str] | None = None) -> dict:
    """Run a notebook's locked setup code and its answers in a fresh namespace, no kernel.

    Used by the unit tests of the checks: the namespace holds the graded functions as
    a student's kernel would, with ``answers`` replacing the solution's where given.
    """
    solution = nbformat.read(solution_path, as_version=4)
    sources = solution_answers(solution)
    sources.update(answers or {})
    namespace: dict = {"__name__": "__submission__"}
    for cell in solution.cells:
        meta = cell.metadata.get("nbgrader", {})
        if cell.cell_type != "code":
            continue
        if meta.get("locked") and not meta.get("grade"):
            exec(compile(cell.source, f"<{grade_id(cell)}>", "exec"), namespace)
        elif is_answer_cell(cell):
            exec(compile(sources[grade_id(cell)], f"<{grade_id(cell)}>", "exec"), namespace)
    return namespace


def submit_class(course: Course, assignment: str, submissions: Mapping[str, Submission]) -> None:
    """Release ``assignment`` in ``course`` and hand in each student's submission.

    ``submissions`` maps each student id to the :class:`Submission` they hand in
    (several students may hand in the same one). The release is made with
    ``nbgrader generate_assignment`` and every submission built from it.
    """
    release = nbformat.read(course.generate_release(assignment), 4)
    solution = nbformat.read(course.path("solutions", assignment), 4)
    for student, submission in submissions.items():
        course.submit(student, assignment, build_submission(release, solution, submission))
