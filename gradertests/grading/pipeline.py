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

Per class, once its submissions are graded: :data:`CLASS_STEPS` -- the class report; then,
once per run, :data:`RUN_STEPS` -- feedback pages (``nbgrader generate_feedback``'s converter,
every assignment's pages at once), ``grades.csv`` (nbgrader's CSV exporter, every
assignment at once) and the staff-only modes of what the run wrote.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from gradertests.course.layout import Course
from gradertests.grading import gradebook

__all__ = [
    "CLASS_STEPS",
    "RECORDERS",
    "RUN_STEPS",
    "SANITIZE",
    "ClassRun",
    "Run",
    "preprocessors",
]

#: The kit's steps that share one open gradebook per process (nbgrader's open their own
#: for every notebook): :mod:`gradertests.grading.gradebook_steps`.
SHARED = "gradertests.grading.gradebook_steps."
SANITIZE = [
    "ClearOutput",
    "DeduplicateIds",
    "DropEmptyNbgraderMetadata",
    SHARED + "OverwriteKernelspec",
    SHARED + "OverwriteCells",
    "CheckCellMetadataOnce",
]
RECORDERS = [
    "IgnorePattern",
    "LimitOutput",
    "NoScoresFromOutputs",
    SHARED + "SaveAutoGrades",
    SHARED + "AssignLatePenalties",
    "CheckCellMetadataOnce",
]


def preprocessors(config, names: list[str]) -> list:
    """Instantiate the steps: dotted names imported, others nbgrader's (or the kit's own).

    A name without a dot is a class of :mod:`gradertests.grading.preprocessors` or else
    of ``nbgrader.preprocessors``.
    """
    import nbgrader.preprocessors as nbgrader_preprocessors
    from traitlets.utils.importstring import import_item

    import gradertests.grading.preprocessors as own

    def step(name: str):
        if "." in name:
            return import_item(name)
        return getattr(own, name, None) or getattr(nbgrader_preprocessors, name)

    return [step(name)(config=config) for name in names]


# --- the class's steps and the run's ----------------------------------------------------


@dataclass
class ClassRun:
    """What the class steps of one assignment are given."""

    course: Course
    config: object
    assignment: str
    records: dict[str, dict]


@dataclass
class Run:
    """What the run's steps are given, once every class is graded."""

    course: Course
    config: object
    fresh: list[tuple[str, str]] = field(default_factory=list)  # (assignment, student) graded
    jobs: int = 1
    feedback: bool = True


def class_report(run: ClassRun) -> None:
    """``reports/<assignment>.html``: the class's scores and reasons, per cell."""
    from gradertests.grading.report import write_report

    write_report(run.course, run.assignment, run.records)


def feedback_pages(run: Run) -> None:
    """Feedback pages for the submissions graded in this run, with nbgrader's converter.

    :func:`gradertests.grading.feedback.generate_feedback`: one converter, exporter and
    compiled template per worker, for every assignment; the workers are forked from the
    grading process and run no student code.
    """
    if not run.feedback:
        return
    from gradertests.grading.feedback import generate_feedback

    generate_feedback(run.course.root, run.config, run.fresh, run.jobs)


def grades_csv(run: Run) -> None:
    """``grades.csv`` at the course root, with nbgrader's CSV exporter: every assignment's."""
    gradebook.export_grades(run.course, run.config)


def staff_only(run: Run) -> None:
    """The course's private records staff-only (:mod:`gradertests.course.permissions`)."""
    from gradertests.course.permissions import make_staff_only, say_problems

    say_problems(make_staff_only(run.course.root, run.config))


#: After grading, for each assignment, in order.
CLASS_STEPS: list[Callable[[ClassRun], None]] = [class_report]
#: After the class steps of every assignment, once per run, in order.
RUN_STEPS: list[Callable[[Run], None]] = [feedback_pages, grades_csv, staff_only]
