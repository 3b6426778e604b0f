"""Shared fixtures: one graded course per assignment, built once per test worker.

Grading an assignment means the real commands on real notebooks: ``nbgrader
generate_assignment`` for the release, every fixture submission built from it, then
``make grade``'s engine (:func:`gradertests.grading.grade`, nbgrader's preprocessors,
gradebook and feedback converter) for the whole class. That plain ``nbgrader autograde``
gives the same scores is checked in ``test_class_grading.py`` on a sample that makes
every hidden check both pass and fail.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import nbformat
import pytest

from gradertests.course.layout import REPO_ROOT, CellScore, Course, present_assignments
from gradertests.course.submissions import Submission, graded_test_cells, submit_class
from gradertests.fixtures import class_of
from gradertests.grading import grade
from gradertests.tests.student_server import build_student_server
from gradertests.tests.unix_users import open_folder, unavailable, user_python

ASSIGNMENTS = present_assignments()


@dataclass
class GradedClass:
    """An assignment graded by ``make grade`` for its whole fixture class."""

    assignment: str
    course: Course
    submissions: dict[str, Submission]
    scores: dict[str, dict[str, CellScore]]
    records: dict[str, dict]
    test_cells: frozenset[str]


def errors_and_stderr(notebook) -> tuple[list[str], list[str]]:
    """The errors a graded notebook raised, and the graded cells that wrote to stderr."""
    errors, stderr = [], []
    for cell in notebook.cells:
        graded = cell.metadata.get("nbgrader", {}).get("grade")
        for output in cell.get("outputs", []):
            if output.output_type == "error":
                errors.append(output.get("ename"))
            if graded and output.output_type == "stream" and output.name == "stderr":
                stderr.append(cell.metadata["nbgrader"]["grade_id"])
    return errors, stderr


def assignment_params():
    """Parametrize over the present assignments, grouping each on one xdist worker."""
    return [pytest.param(a, marks=pytest.mark.xdist_group(a), id=a) for a in ASSIGNMENTS]


@functools.cache
def _graded(assignment: str, root: Path) -> GradedClass:
    course = Course.create(root / assignment)
    solution = nbformat.read(REPO_ROOT / "solutions" / assignment / f"{assignment}.ipynb", 4)
    cells = graded_test_cells(solution)
    submissions = {s.student: s for s in class_of(assignment, cells)}
    submit_class(course, assignment, submissions)
    records = grade(course.root, [assignment], jobs=2)[assignment]
    return GradedClass(assignment, course, submissions, course.scores(assignment), records, cells)


@pytest.fixture(scope="session")
def grading_root(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("courses")


@pytest.fixture
def graded(request, grading_root) -> GradedClass:
    """The graded class of the test's ``assignment`` parameter."""
    return _graded(request.node.callspec.params["assignment"], grading_root)


@pytest.fixture(scope="session")
def kit_python() -> Path:
    """A Python every unix user may run with the kit's packages (``unix_users.user_python``).

    Made once per test worker, in a folder of the temporary folder open to all (pytest's
    own are ``0700``); skips where real users cannot be made (``unix_users.unavailable``).
    """
    reason = unavailable()
    if reason:
        pytest.skip(reason)
    with open_folder("graspkit-python-") as root:
        yield user_python(root)


@pytest.fixture(scope="session")
def student_server() -> Path:
    """A course server's student side: ``env/`` (``make student-env``), ``exchange/``, ``dist/``.

    Built once per test worker (``student_server.build_student_server``), in a folder of
    the temporary folder open to all; skips where real users cannot be made. A test that
    uses the exchange (course id ``graspkit``) leaves it as it found it: empty.
    """
    reason = unavailable()
    if reason:
        pytest.skip(reason)
    with open_folder("graspkit-server-") as root:
        yield build_student_server(root)
