"""The grading pipeline, declared: the steps every submission goes through, and the class's.

Per submission, as ``nbgrader autograde`` does it, with nbgrader's own preprocessors wherever
they exist:

1. :data:`SANITIZE` (here, in the grading process) -- locked and test cells come back from
   the gradebook (that is, from ``solutions/``); deleted ones are put back;
2. execute (in a forked child of the warm zygote, :mod:`gradertests.grading.sandbox`) -- code
   cells run in an in-process IPython shell; a hidden test cell only calls the student's
   function on the check's cases (:mod:`gradertests.grading.hidden`);
3. judge (here) -- the child's results are read as untrusted data and each hidden cell's
   outcomes are judged by the check's pure judge (:mod:`gradertests.grading.record`);
4. :data:`RECORDERS` -- nbgrader writes the scores into the gradebook.

Per class, once its submissions are graded: :data:`CLASS_STEPS` -- feedback pages
(``nbgrader generate_feedback``'s converter), ``grades.csv`` (nbgrader's CSV exporter) and
the class report.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
from collections.abc import Callable

from gradertests.course.layout import Course
from gradertests.grading import gradebook

__all__ = ["CLASS_STEPS", "RECORDERS", "SANITIZE", "preprocessors"]

SANITIZE = [
    "ClearOutput",
    "DeduplicateIds",
    "DropEmptyNbgraderMetadata",
    "OverwriteKernelspec",
    "OverwriteCells",
    "CheckCellMetadata",
]
RECORDERS = [
    "IgnorePattern",
    "LimitOutput",
    "NoScoresFromOutputs",
    "SaveAutoGrades",
    "AssignLatePenalties",
    "CheckCellMetadata",
]


def preprocessors(config, names: list[str]) -> list:
    """Instantiate nbgrader's preprocessors by name (or the kit's own, if it has one)."""
    import nbgrader.preprocessors as nbgrader_preprocessors

    import gradertests.grading.preprocessors as own

    classes = [getattr(own, name, None) or getattr(nbgrader_preprocessors, name) for name in names]
    return [cls(config=config) for cls in classes]


# --- the class's steps -------------------------------------------------------------------


def _feedback_converter(coursedir, config):
    """The feedback converter of nbgrader, its HTML exporter built once instead of per student.

    ``BaseConverter.start`` makes a new exporter, and so compiles the feedback templates
    again, for every student; the rest of ``start`` is nbgrader's, unchanged.
    """
    from nbgrader.converters import GenerateFeedback

    class FeedbackConverter(GenerateFeedback):
        ready = False

        def start(self) -> None:
            if not self.ready:
                super().start()
                self.ready = True
                return
            self.init_notebooks()
            here = os.getcwd()
            os.chdir(self.coursedir.root)
            try:
                self.convert_notebooks()
            finally:
                os.chdir(here)

    return FeedbackConverter(coursedir=coursedir, config=config)


def _feedback_for(args: tuple) -> None:
    """Run nbgrader's feedback converter, made once, for each student of a chunk."""
    from nbgrader.coursedir import CourseDirectory

    root, config, assignment, students = args
    coursedir = CourseDirectory(config=config, root=root)
    coursedir.assignment_id = assignment
    converter = _feedback_converter(coursedir, config)
    converter.force = True
    for student in students:
        coursedir.student_id = student
        try:
            converter.start()
        except Exception as exc:  # one page that cannot be made must not cost the others theirs
            print(f"no feedback page for {student}: {type(exc).__name__}", file=sys.stderr)


def feedback_pages(run: ClassRun) -> None:
    """Feedback pages for the students graded in this run, with nbgrader's converter.

    The workers are forked from the grading process; they convert notebooks to HTML and
    run no student code.
    """
    if not run.feedback:
        return
    import nbgrader.converters  # noqa: F401  (imported once, before the workers fork)

    students = run.fresh
    workers = max(1, min(run.jobs, len(students) // 4))
    chunks = [students[i::workers] for i in range(workers)]
    work = [(str(run.course.root), run.config, run.assignment, c) for c in chunks if c]
    if len(work) <= 1:
        for item in work:
            _feedback_for(item)
        return
    with multiprocessing.get_context("fork").Pool(len(work)) as pool:
        pool.map(_feedback_for, work)


def grades_csv(run: ClassRun) -> None:
    """``grades.csv`` at the course root, with nbgrader's CSV exporter."""
    gradebook.export_grades(run.course, run.config)


def class_report(run: ClassRun) -> None:
    """``reports/<assignment>.html``: the class's scores and reasons, per cell."""
    from gradertests.grading.report import write_report

    write_report(run.course, run.assignment, run.records)


class ClassRun:
    """What the class steps of one assignment are given."""

    def __init__(self, course: Course, config, assignment: str, records: dict, **options) -> None:
        self.course, self.config, self.assignment, self.records = (
            course,
            config,
            assignment,
            records,
        )
        self.fresh: list[str] = options.get("fresh", [])
        self.jobs: int = options.get("jobs", 1)
        self.feedback: bool = options.get("feedback", True)


#: After grading, for each assignment, in order.
CLASS_STEPS: list[Callable[[ClassRun], None]] = [feedback_pages, grades_csv, class_report]
