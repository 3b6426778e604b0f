"""``make grade``: grade a whole class, in parallel, into nbgrader's gradebook.

    python -m gradertests.grading [--course DIR] [--jobs N] [--force] [ASSIGNMENT ...]

Every submission in ``submitted/<student>/<assignment>/`` goes through the steps of
``nbgrader autograde`` (:mod:`gradertests.grading.pipeline` declares them): sanitized with
nbgrader's preprocessors, run in the sandbox, judged, recorded with nbgrader's
preprocessors. A submission whose autograded notebook and grade record match its current
content is not graded again, so a run stopped half way is finished by running it again;
one whose run is still valid but whose judges changed is judged again from its record,
without running it (:mod:`gradertests.grading.rejudge`); ``--force`` grades everything.
Nothing under ``submitted/`` is written. A broken submission is a graded submission with
zeros and a reason. At the end: the class report ``reports/<assignment>.html``, feedback
pages and ``grades.csv``.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

from gradertests.course.config import gradebook_url, load_config
from gradertests.course.layout import Course, present_assignments
from gradertests.grading import gradebook, rejudge
from gradertests.grading.gradebook_steps import shared_gradebook
from gradertests.grading.judge_worker import judge_worker
from gradertests.grading.limits import Limits, from_config
from gradertests.grading.pipeline import (
    CLASS_STEPS,
    RECORDERS,
    RUN_STEPS,
    SANITIZE,
    ClassRun,
    Run,
    preprocessors,
)
from gradertests.grading.pool import NotIsolated
from gradertests.grading.record import RECORD, read_record, record, write_record
from gradertests.grading.scheduler import Scheduler
from gradertests.grading.seeds import course_secret
from gradertests.grading.submission import (
    Job,
    late_inputs,
    late_settings,
    prepare,
    read,
    submissions,
)

__all__ = ["NotIsolated", "Progress", "grade"]


class Progress:
    """One line on a terminal: notebooks done of total, elapsed, estimated time left."""

    def __init__(self, total: int, stream=sys.stderr) -> None:
        self.total, self.done, self.stream = total, 0, stream
        self.start = time.monotonic()
        self.enabled = stream.isatty()

    def step(self) -> None:
        """One more notebook done."""
        self.done += 1
        if not self.enabled:
            return
        elapsed = time.monotonic() - self.start
        left = elapsed / self.done * (self.total - self.done)
        self.stream.write(
            f"\rgraded {self.done}/{self.total} notebooks, {_clock(elapsed)} elapsed, "
            f"about {_clock(left)} left "
        )
        if self.done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def _clock(seconds: float) -> str:
    minutes, seconds = divmod(int(round(seconds)), 60)
    return f"{minutes}:{seconds:02d}"


class _Grading:
    """One ``grade()`` call: the course, its config, and what each submission needs."""

    def __init__(self, course: Course, config, secret: bytes | None) -> None:
        self.course, self.config, self.secret = course, config, secret
        self.sanitizers = preprocessors(config, SANITIZE)
        self.recorders = preprocessors(config, RECORDERS)
        self.rejudged: list[tuple[str, str]] = []
        self.late_settings = late_settings(config)
        self.due: dict[str, object] = {}  # the gradebook's due date of each assignment

    def late(self, assignment: str, student: str) -> bytes:
        """What the late penalty of a submission depends on (:func:`late_inputs`)."""
        if assignment not in self.due:
            self.due[assignment] = gradebook.due_of(self.course, self.config, assignment)
        due = self.due[assignment]
        return late_inputs(self.course, assignment, student, due, self.late_settings)

    def prepare(self, assignment: str, student: str) -> Job | None:
        """A job for the sandbox, or None when the submission needs no run."""
        course, config = self.course, self.config
        late = self.late(assignment, student)
        submitted = read(course, assignment, student, self.secret, late)
        if submitted.graded:
            return None
        if rejudge.rejudge_submission(course, config, submitted, self.secret, self.recorders):
            self.rejudged.append((assignment, student))
            return None
        prepared = prepare(course, config, submitted, self.sanitizers, self.secret)
        if isinstance(prepared, Job):
            return prepared
        write_record(course.path("autograded", assignment, student).parent, prepared)
        return None

    def record(self, job: Job) -> None:
        """Judge and record a job that ran."""
        record(self.course, self.config, job, self.recorders)


def grade(
    course_root: Path,
    assignments: list[str] | None = None,
    jobs: int | None = None,
    force: bool = False,
    limits: Limits | None = None,
    feedback: bool = True,
    per_student_seeds: bool = True,
    unisolated_ok: bool = False,
) -> dict[str, dict[str, dict]]:
    """Grade every submission of ``assignments``; return each submission's grade record.

    ``limits`` default to the course's (:func:`gradertests.grading.limits.from_config`).
    With ``per_student_seeds`` and a course secret (:func:`course_secret`), every
    student's hidden inputs are their own. Raises :class:`NotIsolated` when the sandbox
    cannot isolate student code on this machine (see :mod:`gradertests.grading.isolation`),
    unless ``unisolated_ok``.
    """
    course = Course(course_root)
    bin_dir = str(Path(sys.executable).parent)  # nbgrader's gradebook calls `alembic`
    os.environ["PATH"] = bin_dir + os.pathsep + os.environ.get("PATH", "")
    config = load_config(course.root)
    grading = _Grading(course, config, course_secret(config) if per_student_seeds else None)
    limits = limits or from_config(grading.config)
    assignments = assignments or [a for a in present_assignments() if submissions(course, a)]
    jobs = jobs or os.cpu_count() or 1
    if force:
        for assignment in assignments:
            for stale in (course.root / "autograded").glob(f"*/{assignment}/{RECORD}"):
                stale.unlink()
    with shared_gradebook(gradebook_url(grading.config, course.root)):  # one for the run
        pending = []
        for assignment in assignments:
            gradebook.ensure_assignment(course, grading.config, assignment)
            pending += [(assignment, student) for student in submissions(course, assignment)]
        progress = Progress(len(pending))
        with tempfile.TemporaryDirectory(prefix="graspkit-grade-") as scratch, judge_worker():
            scheduler = Scheduler(
                course, limits, Path(scratch), grading.prepare, grading.record, jobs
            )
            graded = scheduler.run(pending, unisolated_ok, progress.step)
        rejudge.say_rejudged(grading.rejudged)
        records = {assignment: _after_class(grading, assignment) for assignment in assignments}
        fresh = [(job.assignment, job.student) for job in graded] + grading.rejudged
        run = Run(course, grading.config, fresh, jobs=jobs, feedback=feedback)
        for step in RUN_STEPS:
            step(run)
        return records


def _after_class(grading: _Grading, assignment: str) -> dict:
    """Read the class's grade records and run the class steps; return the records."""
    course = grading.course
    records = {}
    for student in submissions(course, assignment):
        found = read_record(course.path("autograded", assignment, student).parent / RECORD)
        if found:
            records[student] = found
    run = ClassRun(course, grading.config, assignment, records)
    for step in CLASS_STEPS:
        step(run)
    return records
