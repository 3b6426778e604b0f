"""One submission on its way to the sandbox: read safely, sanitized with nbgrader, fingerprinted.

A submission is read without following links (a link could point at a classmate's notebook
or the solution), checked to be a notebook nbgrader can read, and put through nbgrader's
sanitizing steps (:data:`gradertests.grading.pipeline.SANITIZE`). One that cannot be read
is recorded at once with zeros and a reason; one whose grade record still matches is not
graded again.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import stat
from dataclasses import dataclass, field
from pathlib import Path

import nbformat

from gradertests.course.layout import REPO_ROOT, Course
from gradertests.grading import gradebook
from gradertests.grading.hidden import HiddenCell, hidden_calls, hidden_cells
from gradertests.grading.record import RECORD, read_record
from gradertests.grading.results import writable

__all__ = [
    "Job",
    "Submitted",
    "late_inputs",
    "late_settings",
    "prepare",
    "read",
    "read_submission",
    "regular_file",
    "resources_for",
    "submissions",
]


@dataclass
class Job:
    """One submission on its way through the sandbox."""

    student: str
    assignment: str
    notebook: nbformat.NotebookNode
    resources: dict
    fingerprint: str
    hidden: dict[int, HiddenCell]
    skip: dict[int, tuple[str, str]] = field(default_factory=dict)  # cell: (limit, reason)
    results: dict[int, dict] = field(default_factory=dict)
    protections: list[str] = field(default_factory=list)
    restarts: int = 0
    deadline: float | None = None  # one wall-clock budget for every attempt (monotonic)
    cpu_seconds: float = 0.0
    stopped: str | None = None
    grader_error: str = ""
    garbled: int = 0  # lines of the results file that were not events (student tampering)
    run_fingerprint: str = ""  # what the run depends on, judges aside (see rejudge)


def fingerprint(*parts: bytes) -> str:
    """A digest of ``parts``, each hashed on its own (so no two splits of them collide)."""
    digest = hashlib.sha256()
    for part in parts:
        digest.update(hashlib.sha256(part).digest())
    return digest.hexdigest()


#: The modules a child's run depends on (besides the submission, the source notebook and
#: the cases): change one and every notebook must run again.
RUN_MODULES = ("harness.py", "wire.py", "grading/sandbox.py", "grading/hidden.py")


@functools.cache
def _judging_inputs() -> bytes:
    """Every check, reference and grading module: a change to a judge changes this."""
    grader = REPO_ROOT / "gradertests"
    files = sorted(grader.glob("*.py")) + sorted(grader.glob("reference/*.py"))
    files += sorted(grader.glob("grading/*.py"))
    return b"".join(path.read_bytes() for path in files)


@functools.cache
def _run_inputs(solution: Path) -> bytes:
    grader = REPO_ROOT / "gradertests"
    return solution.read_bytes() + b"".join((grader / name).read_bytes() for name in RUN_MODULES)


def late_settings(config) -> bytes:
    """The settings a late penalty follows: nbgrader's ``AssignLatePenalties`` and its plugin's.

    That is ``c.AssignLatePenalties`` (which plugin) and the plugin's section and those of
    the classes it derives from (``c.LateSubmissionPlugin.penalty_method`` for nbgrader's).

    Examples
    --------
    >>> from traitlets.config import Config
    >>> c = Config()
    >>> c.LateSubmissionPlugin.penalty_method = "zero"
    >>> late_settings(c) == late_settings(Config())
    False
    """
    from nbgrader.preprocessors import AssignLatePenalties

    plugin = AssignLatePenalties(config=config).plugin_class
    sections = ["AssignLatePenalties", *(k.__name__ for k in plugin.mro())]
    found = {s: {k: repr(v) for k, v in config[s].items()} for s in sections if s in config}
    return json.dumps(
        [f"{plugin.__module__}.{plugin.__qualname__}", found], sort_keys=True
    ).encode()


def late_inputs(course: Course, assignment: str, student: str, due, settings: bytes) -> bytes:
    """What a submission's late penalty depends on, besides its score.

    The assignment's due date ``due`` (the gradebook's), the submission's
    ``timestamp.txt`` (read only when it is a regular file) and the late-penalty
    ``settings`` (:func:`late_settings`): a change to any of them makes the grade record
    out of date, so the penalty is worked out again (without running the notebook).
    """
    stamp = course.path("submitted", assignment, student).parent / "timestamp.txt"
    written = b""
    if regular_file(stamp):
        with stamp.open("rb") as handle:
            written = handle.read(200)  # a time is short; a huge file is not read whole
    return b"\0".join([str(due).encode(), written, settings])


def regular_file(path: Path) -> bool:
    """Whether ``path`` is a regular file itself, not a symbolic link to one."""
    try:
        return stat.S_ISREG(path.lstat().st_mode)
    except OSError:
        return False


def read_submission(course: Course, assignment: str, student: str) -> bytes | None:
    """The submitted notebook's bytes, or None when it or a folder above it is a link.

    A link could point at anything the grader can read (a classmate's notebook, the
    solution); it is never followed.
    """
    path = course.path("submitted", assignment, student)
    if any(p.is_symlink() for p in (path.parent.parent, path.parent)):
        return None
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError:
        return None
    with os.fdopen(fd, "rb") as handle:
        if not stat.S_ISREG(os.fstat(handle.fileno()).st_mode):
            return None
        return handle.read()


def submissions(course: Course, assignment: str) -> list[str]:
    """The students with a submission of ``assignment``, sorted."""
    pattern = f"*/{assignment}/{assignment}.ipynb"
    return sorted(p.parts[-3] for p in (course.root / "submitted").glob(pattern))


def resources_for(course: Course, config, assignment: str, student: str) -> dict:
    """The resources nbgrader's preprocessors expect for one submission."""
    from gradertests.course.config import gradebook_url

    return {
        "nbgrader": {
            "db_url": gradebook_url(config, course.root),
            "assignment": assignment,
            "notebook": assignment,
            "student": student,
        }
    }


def _sanitized(raw: bytes | None, resources: dict, sanitizers) -> nbformat.NotebookNode:
    if raw is None:
        raise OSError("the submission is a link or not a regular file")
    text = json.dumps(writable(json.loads(raw.decode("utf-8", errors="replace"))))
    notebook = nbformat.reads(text, as_version=4)
    for sanitizer in sanitizers:
        notebook, resources = sanitizer(notebook, resources)
    return notebook


@dataclass(frozen=True)
class Submitted:
    """A submission as a run sees it, read once: its bytes, fingerprints, last grade record.

    ``run_print`` covers what a run depends on (the submission, the source notebook, the
    sandbox and the harness, the secret); ``full_print`` adds the checks and the grader,
    and what the late penalty depends on (the due date, the submission's time, the
    late-penalty settings), so a grade record that matches it is still the grade.
    """

    assignment: str
    student: str
    raw: bytes | None  # None: a link, or not a regular file
    run_print: str
    full_print: str
    record: dict  # the last grade record; {} when there is none

    @property
    def graded(self) -> bool:
        """Whether the last grade record is still the grade."""
        return self.record.get("fingerprint") == self.full_print


def read(
    course: Course, assignment: str, student: str, secret: bytes | None, late: bytes = b""
) -> Submitted:
    """Read a submission and its last grade record once, for every step that needs them.

    ``late``: what its late penalty depends on (:func:`late_inputs`); part of what decides
    whether its grade record is still its grade, not of what decides whether it must run.
    """
    raw = read_submission(course, assignment, student)
    solution = course.path("solutions", assignment)
    submitted = raw or b"not a regular file"
    run_print = fingerprint(submitted, _run_inputs(solution), secret or b"")
    full_print = fingerprint(run_print.encode(), _judging_inputs(), late)
    record = read_record(course.path("autograded", assignment, student).parent / RECORD)
    return Submitted(assignment, student, raw, run_print, full_print, record)


def prepare(
    course: Course, config, submitted: Submitted, sanitizers, secret: bytes | None = None
) -> Job | dict:
    """A job for the sandbox; or, for a submission that cannot run, its grade record."""
    assignment, student = submitted.assignment, submitted.student
    resources = resources_for(course, config, assignment, student)
    try:
        gradebook.register(course, config, assignment, student)
        notebook = _sanitized(submitted.raw, resources, sanitizers)
    except Exception as exc:  # a broken submission, not a broken grader
        reason = f"the submission is not a notebook nbgrader can read ({type(exc).__name__})"
        gradebook.register(course, config, assignment, student, timestamp=False)
        gradebook.zero_grades(course, config, assignment, student)
        return {
            "fingerprint": submitted.full_print,
            "reasons": {"notebook": reason},
            "limits": {"notebook": "unreadable"},
        }
    calls = hidden_calls(course.path("solutions", assignment))
    hidden = hidden_cells(notebook, calls, assignment, student, secret)
    job = Job(student, assignment, notebook, resources, submitted.full_print, hidden)
    job.run_fingerprint = submitted.run_print
    return job
