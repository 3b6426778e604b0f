"""What the grader writes into nbgrader's gradebook itself (``SaveAutoGrades`` writes the scores).

The gradebook is the course's ``c.CourseDirectory.db_url``
(:func:`gradertests.course.config.gradebook_url`), so a course whose gradebook lives
elsewhere (another SQLite file, a database server) is graded into it. Every function here
works on the process's one open gradebook (:mod:`gradertests.grading.gradebook_steps`), as
the steps of the pipeline do.
"""

from __future__ import annotations

import tempfile

from gradertests.course.config import gradebook_url
from gradertests.course.due_dates import save_due_date
from gradertests.course.layout import Course
from gradertests.grading.gradebook_steps import notebook_session

__all__ = ["due_of", "ensure_assignment", "export_grades", "register", "zero_grades"]


def _gradebook(course: Course, config):
    """The process's shared gradebook for one piece of work (its session ends after it)."""
    return notebook_session(gradebook_url(config, course.root))


def ensure_assignment(course: Course, config, assignment: str) -> None:
    """Make sure the gradebook knows ``assignment`` as ``nbgrader generate_assignment`` does.

    When it does not know its notebook (a fresh gradebook, or an assignment that the
    formgrader's "Add new assignment" created by name alone), nbgrader's
    ``GenerateAssignment`` converter runs here, in the grading process (nbgrader's own
    command would start a new Python for it), with its steps of ``nbgrader_config.py``,
    so its ``SaveCells`` registers the source cells the hidden tests are restored from.
    Its release is written to a scratch folder and thrown away: nothing under the
    course's ``notebooks/`` is written (the release there is ``make release``'s, with its
    fingerprint). Every time, the gradebook's due date is set from
    ``c.GraspkitCourse.due`` (:func:`gradertests.course.due_dates.save_due_date`).
    """
    from nbgrader.api import MissingEntry

    with _gradebook(course, config) as gradebook:
        try:
            gradebook.find_notebook(assignment, assignment)  # the kit's one notebook per id
            known = True
        except MissingEntry:
            known = False
    if not known:
        _generate_unreleased(course, config, assignment)
    with _gradebook(course, config) as gradebook:
        save_due_date(gradebook, config, assignment)


def _generate_unreleased(course: Course, config, assignment: str) -> None:
    """Run nbgrader's ``GenerateAssignment`` on ``assignment`` into a scratch release folder."""
    from nbgrader.converters import GenerateAssignment
    from nbgrader.coursedir import CourseDirectory

    with tempfile.TemporaryDirectory(prefix="graspkit-register-") as scratch:
        coursedir = CourseDirectory(config=config, root=str(course.root))
        coursedir.release_directory = scratch  # absolute: nbgrader joins it to the root as is
        coursedir.assignment_id = assignment
        converter = GenerateAssignment(coursedir=coursedir, config=config)
        converter.force = converter.create_assignment = True
        converter.start()


def due_of(course: Course, config, assignment: str):
    """The gradebook's due date of ``assignment`` (naive UTC), or None."""
    with _gradebook(course, config) as gradebook:
        return gradebook.find_assignment(assignment).duedate


def register(course: Course, config, assignment: str, student: str, timestamp: bool = True) -> None:
    """What ``nbgrader autograde`` does before converting: the student and the submission.

    The timestamp is read from the submission's ``timestamp.txt`` (which a student's
    ``nbgrader submit`` writes) unless ``timestamp`` is false.
    """
    from nbgrader.coursedir import CourseDirectory

    coursedir = CourseDirectory(config=config, root=str(course.root))
    submitted = course.path("submitted", assignment, student).parent
    timestamp = timestamp and coursedir.get_existing_timestamp(str(submitted))
    with _gradebook(course, config) as gradebook:
        gradebook.update_or_create_student(student)
        extra = {"timestamp": timestamp} if timestamp else {}
        gradebook.update_or_create_submission(assignment, student, **extra)


def zero_grades(course: Course, config, assignment: str, student: str) -> None:
    """Give every graded cell of a submission 0 in the gradebook."""
    with _gradebook(course, config) as gradebook:
        submission = gradebook.find_submission_notebook(assignment, assignment, student)
        for grade in submission.grades:
            grade.auto_score = 0
            grade.needs_manual_grade = False
        gradebook.db.commit()


def export_grades(course: Course, config) -> None:
    """Write ``grades.csv`` at the course root with nbgrader's CSV exporter, in process."""
    from nbgrader.plugins import CsvExportPlugin

    exporter = CsvExportPlugin(config=config)
    exporter.to = str(course.root / "grades.csv")
    with _gradebook(course, config) as gradebook:
        exporter.export(gradebook)
