"""Shared fixtures: one graded course per assignment, built once per test worker.

Grading an assignment means the real commands on real notebooks: ``nbgrader
generate_assignment`` for the release, every fixture submission built from it,
then one ``nbgrader autograde`` and one ``nbgrader generate_feedback`` for the class.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import nbformat
import pytest

from gradertests.course.demo import grade_class
from gradertests.course.layout import REPO_ROOT, CellScore, Course, present_assignments
from gradertests.course.submissions import Submission, graded_test_cells
from gradertests.fixtures import class_of

ASSIGNMENTS = present_assignments()


@dataclass
class GradedClass:
    """An assignment graded for its whole fixture class."""

    assignment: str
    course: Course
    submissions: dict[str, Submission]
    scores: dict[str, dict[str, CellScore]]
    test_cells: frozenset[str]


def assignment_params():
    """Parametrize over the present assignments, grouping each on one xdist worker."""
    return [pytest.param(a, marks=pytest.mark.xdist_group(a), id=a) for a in ASSIGNMENTS]


@functools.cache
def _graded(assignment: str, root: Path) -> GradedClass:
    course = Course.create(root / assignment)
    solution = nbformat.read(REPO_ROOT / "solutions" / assignment / f"{assignment}.ipynb", 4)
    cells = graded_test_cells(solution)
    submissions = class_of(assignment, cells)
    scores = grade_class(course, assignment, submissions)
    return GradedClass(assignment, course, {s.student: s for s in submissions}, scores, cells)


@pytest.fixture(scope="session")
def grading_root(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("courses")


@pytest.fixture
def graded(request, grading_root) -> GradedClass:
    """The graded class of the test's ``assignment`` parameter."""
    return _graded(request.node.callspec.params["assignment"], grading_root)
