"""``make grade``: grade a whole class, in parallel, into nbgrader's gradebook.

    python -m gradertests.grading.grade [--course DIR] [--jobs N] [--force] [ASSIGNMENT ...]

Every submission in ``submitted/<student>/<assignment>/`` goes through the steps of
``nbgrader autograde``, with nbgrader's own preprocessors wherever they exist:

1. *sanitize* (here, in the grading process): ``ClearOutput``, ``DeduplicateIds``,
   ``OverwriteKernelspec``, ``OverwriteCells`` (locked and test cells come back from
   the gradebook, that is from ``solutions/``; deleted ones are put back) and
   ``CheckCellMetadata``;
2. *execute* (in a forked child of the warm :mod:`gradertests.grading.sandbox` zygote, several
   at once): code cells run in an in-process IPython shell, figures drawn inline as in
   a Jupyter kernel; a hidden test cell only calls the student's function on the
   check's cases;
3. *judge* (here): the child's results are read as the untrusted data they are
   (:mod:`gradertests.grading.results`); each hidden cell's outcomes are judged by the check's
   pure judge, and its only output is the pass line or the one-sentence reason on
   stderr, exactly what the in-kernel check prints under plain ``nbgrader autograde``;
4. *record* (here): ``LimitOutput``, the kit's ``NoScoresFromOutputs``,
   ``SaveAutoGrades`` and ``AssignLatePenalties``
   write the scores into the SQLite gradebook, and the autograded notebook is saved
   where the formgrader and ``nbgrader generate_feedback`` expect it.

A submission whose autograded notebook and grade record match its current content
is not graded again, so a run stopped half way is finished by running it again;
``--force`` grades everything. Nothing under ``submitted/`` is written. The exit
status is non-zero only for failures of the grader itself; a broken submission is a
graded submission with zeros and a reason. At the end: feedback pages
(``nbgrader generate_feedback``), ``grades.csv`` (``nbgrader export``) and the class
report ``reports/<assignment>.html``.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import hashlib
import importlib
import json
import os
import re
import secrets
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import time
from collections import deque
from dataclasses import asdict, dataclass, field
from pathlib import Path

import nbformat

from gradertests.course.layout import REPO_ROOT, Course, present_assignments, topic_of
from gradertests.grading.results import (
    JUDGE_SECONDS,
    LIMIT_REASONS,
    bounded,
    event_from_line,
    output_from_child,
    verdict_of_result,
    writable,
)
from gradertests.grading.sandbox import LineReader
from gradertests.grading.seeds import course_secret, hidden_seed
from gradertests.harness import Check, Verdict
from gradertests.wire import encode

__all__ = ["Limits", "NotIsolated", "grade", "main"]

HIDDEN_CALL = re.compile(
    r"from gradertests\.(\w+) import check_(\w+)\s+check_\2\((\w+), seed=(\d+)\)\s*$"
)
HIDDEN_REGION = re.compile(r"### BEGIN HIDDEN TESTS\n(.*?)### END HIDDEN TESTS\n?", re.S)
RECORD = "graspkit-grade.json"
MAX_RESTARTS = 3
#: Zygotes started again in one run, at most, after one died (a grader failure beyond).
MAX_ZYGOTES = 10


@dataclass(frozen=True)
class Limits:
    """What one notebook may use. Times in seconds, sizes in MiB or KiB."""

    cell_seconds: float = 60.0
    notebook_seconds: float = 300.0
    memory_mb: int = 2048
    file_mb: int = 64
    output_kb_per_cell: int = 256
    output_kb_per_notebook: int = 2048
    display_mb_per_notebook: int = 32
    processes: int = 32


@dataclass
class HiddenCell:
    """A thin hidden test cell: which check, on which function, with which seed."""

    index: int
    grade_id: str
    check: Check
    function: str
    cases: list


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


# --- preparing a submission -----------------------------------------------------------


def _preprocessors(config, names: list[str]) -> list:
    """Instantiate nbgrader's preprocessors by name (or the kit's own, if it has one)."""
    import nbgrader.preprocessors as nbgrader_preprocessors

    import gradertests.grading.preprocessors as own

    classes = [getattr(own, name, None) or getattr(nbgrader_preprocessors, name) for name in names]
    return [cls(config=config) for cls in classes]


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


def _fingerprint(*parts: bytes) -> str:
    digest = hashlib.sha256()
    for part in parts:
        digest.update(hashlib.sha256(part).digest())
    return digest.hexdigest()


@functools.cache
def _grading_inputs(solution: Path, topic: str) -> bytes:
    """What a grade depends on besides the submission: the source notebook and the checks.

    Read once per run and assignment, not once per submission.
    """
    grader = REPO_ROOT / "gradertests"
    files = [solution, grader / f"{topic}.py", grader / "reference" / f"{topic}.py"]
    files += [grader / name for name in ("harness.py", "wire.py", "grading/results.py")]
    return b"".join(path.read_bytes() for path in files if path.exists())


@functools.cache
def _hidden_calls(solution: Path) -> dict[str, tuple[str, str, str, int]]:
    """The thin hidden call of every test cell of the source notebook, by grade id.

    Read from ``solutions/`` once per run, never from a submission: what a student
    types (even the hidden-test markers, in an answer cell) cannot make a cell hidden.
    A hidden region not of the thin form is the course's mistake, and stops the run.
    """
    calls = {}
    for cell in nbformat.read(solution, as_version=4).cells:
        meta = cell.metadata.get("nbgrader", {})
        region = HIDDEN_REGION.search(cell.source) if cell.cell_type == "code" else None
        if not region:
            continue
        match = HIDDEN_CALL.search(region.group(1).strip())
        if not match or not meta.get("grade") or meta.get("solution"):
            raise RuntimeError(
                f"hidden tests of cell {meta.get('grade_id')!r} in {solution} are not of the thin "
                "form 'from gradertests.<topic> import check_<f>' + 'check_<f>(<f>, seed=N)'"
            )
        topic, function, argument, seed = match.groups()
        calls[meta["grade_id"]] = (topic, function, argument, int(seed))
    return calls


def _hidden_cells(
    notebook: nbformat.NotebookNode,
    calls: dict,
    assignment: str = "",
    student: str = "",
    secret: bytes | None = None,
) -> dict[int, HiddenCell]:
    """The submission's test cells that the source notebook's hidden calls grade."""
    hidden = {}
    for index, cell in enumerate(notebook.cells):
        meta = cell.metadata.get("nbgrader", {})
        if cell.cell_type != "code" or not meta.get("grade") or meta.get("solution"):
            continue
        call = calls.get(meta.get("grade_id"))
        if call is None:
            continue
        topic, function, argument, seed = call
        seed = hidden_seed(seed, assignment, student, secret)
        check, cases = _check_and_cases(topic, function, seed)
        hidden[index] = HiddenCell(index, meta["grade_id"], check, argument, cases)
    return hidden


@functools.cache
def _check_and_cases(topic: str, function: str, seed: int) -> tuple[Check, list]:
    """A check and its cases; the same for every student, so made once per run."""
    from graspkit.checks import quiet

    check = importlib.import_module(f"gradertests.{topic}").CHECKS[function]
    with quiet(prints=False):
        return check, list(check.make_cases(seed))


def _job_cells(job: Job) -> list[dict]:
    cells = []
    for index, cell in enumerate(job.notebook.cells):
        if cell.cell_type != "code":
            continue
        if index in job.hidden:
            hidden = job.hidden[index]
            cells.append(
                {
                    "index": index,
                    "kind": "hidden",
                    "source": HIDDEN_REGION.sub("", cell.source),
                    "function": hidden.function,
                    "spies": list(hidden.check.spies),
                    "cases": [
                        {"args": encode(c.args), "kwargs": encode(c.kwargs)} for c in hidden.cases
                    ],
                }
            )
        else:
            cells.append({"index": index, "kind": "code", "source": cell.source})
    return cells


# --- the sandbox pool -------------------------------------------------------------------


#: The environment variables the zygote (and so every child) gets; nothing else of the
#: grader's environment, which may hold a course secret, reaches student code.
ZYGOTE_ENVIRONMENT = ("PATH", "HOME", "LANG", "LC_ALL", "LC_CTYPE", "TZ", "MPLCONFIGDIR")
ISOLATED = "allow-list-view"


class NotIsolated(RuntimeError):
    """Raised when the sandbox cannot isolate student code and staff did not accept that."""


class SandboxPool:
    """The warm zygote process, and the children it forks for us."""

    def __init__(self) -> None:
        env = {name: os.environ[name] for name in ZYGOTE_ENVIRONMENT if name in os.environ}
        env.update(
            PYTHONPATH=str(REPO_ROOT),
            OPENBLAS_NUM_THREADS="1",
            OMP_NUM_THREADS="1",
            MKL_NUM_THREADS="1",
        )
        self.process = subprocess.Popen(
            [sys.executable, "-m", "gradertests.grading.sandbox"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            bufsize=1,
            env=env,
        )
        self.reader = LineReader(self.process.stdout.fileno())
        self.ready = False

    def submit(self, control: dict) -> None:
        """Ask for a child: ``control`` says where its job and results files are, no more."""
        if not self.ready:  # the zygote warms up while the first submissions are prepared
            if not self.reader.lines(timeout=300):
                raise RuntimeError("the sandbox zygote did not start (see its stderr above)")
            self.ready = True
        with contextlib.suppress(BrokenPipeError):  # a zygote that died: see `dead`
            self.process.stdin.write(json.dumps(control) + "\n")
            self.process.stdin.flush()

    def events(self, timeout: float) -> list[dict]:
        """The zygote's events; after its death (see :attr:`dead`), none."""
        events = []
        for line in self.reader.lines(timeout):
            with contextlib.suppress(ValueError):
                events.append(json.loads(line))
        return [e for e in events if isinstance(e, dict) and isinstance(e.get("event"), str)]

    @property
    def dead(self) -> bool:
        """Whether the zygote has exited (its children are then on their own)."""
        return self.reader.closed

    def close(self) -> None:
        """Let the zygote finish its children and exit; one never used need not warm up."""
        if not self.ready:
            self.process.kill()
        with contextlib.suppress(BrokenPipeError):
            self.process.stdin.close()
        self.process.wait(timeout=60)


def _kill(pid: int) -> None:
    for target in (lambda: os.killpg(pid, signal.SIGKILL), lambda: os.kill(pid, signal.SIGKILL)):
        try:
            target()
            return
        except (ProcessLookupError, PermissionError):
            continue


@dataclass
class _Attempt:
    job: Job
    results: Path
    started: float
    pid: int | None = None
    offset: int = 0
    cell: int | None = None
    cell_started: float = 0.0


def _read_events(attempt: _Attempt) -> list[dict]:
    """The child's new complete lines, as events; a line that is not one is counted, skipped.

    Student code can write to the results file the child holds open, so a line may be
    anything: it can cost the student the cells whose events it spoils, nothing more.
    """
    events = []
    with attempt.results.open("rb") as handle:
        handle.seek(attempt.offset)
        for line in handle:
            if not line.endswith(b"\n"):
                break
            attempt.offset += len(line)
            event = event_from_line(line, attempt.job.notebook.cells)
            if event is None:
                attempt.job.garbled += 1
            else:
                events.append(event)
    return events


def _absorb(attempt: _Attempt, events: list[dict]) -> bool:
    """Take a child's events into its job; return whether the child reached the end."""
    finished = False
    for event in events:
        kind = event.get("event")
        if kind == "ready":
            attempt.job.protections = event.get("protections", [])
        elif kind == "start":
            attempt.cell, attempt.cell_started = event["cell"], time.monotonic()
        elif kind == "cell":
            attempt.job.results[event["cell"]] = event
            attempt.cell = None
        elif kind in {"end", "failed"}:
            finished = kind == "end"
            if kind == "failed":
                attempt.job.stopped = "the grader could not run this notebook"
                attempt.job.grader_error = event.get("error", "")
    return finished


# --- judging and recording -------------------------------------------------------------


def _stream(name: str, text: str) -> dict:
    return nbformat.v4.new_output("stream", name=name, text=text + "\n")


def _one_line(text: object, width: int = 200) -> str:
    """Text of the child's (a student's) as one short line."""
    return " ".join(str(text).split())[:width]


def _hidden_outputs(hidden: HiddenCell, result: dict | None, limit: str | None) -> tuple[list, str]:
    """The outputs of a hidden test cell (the grader's verdict alone), and its reason."""
    name = hidden.check.function
    if limit:
        verdict = Verdict(False, f"{name}: {LIMIT_REASONS[limit]} while being tested.", 0)
    elif result is None:
        verdict = Verdict(False, f"{name}: could not be tested.", 0)
    elif "missing" in result:
        verdict = Verdict(
            False, f"{name}: is not defined (was the function renamed or its cell deleted?).", 0
        )
    elif "crashed" in result:
        verdict = Verdict(
            False, f"{name}: stopped the tests by raising {_one_line(result['crashed'])}.", 0
        )
    else:
        verdict = bounded(lambda: verdict_of_result(hidden, result), JUDGE_SECONDS) or Verdict(
            False,
            f"{name}: returned results the grader could not read or judge "
            f"within {JUDGE_SECONDS:g} s.",
            0,
        )
    stream = "stdout" if verdict.passed else "stderr"
    return [_stream(stream, verdict.reason)], ("" if verdict.passed else verdict.reason)


def _fill_outputs(job: Job) -> tuple[dict[str, str], dict[str, str]]:
    """Put every cell's outputs into the notebook; return reasons and limits per graded cell.

    A hidden test cell shows the grader's verdict alone: whatever the student's
    function displayed while it was tested (a value nbgrader would score, the hidden
    inputs) is left out.
    """
    reasons, limits, count = {}, {}, 0
    for index, cell in enumerate(job.notebook.cells):
        if cell.cell_type != "code":
            continue
        count += 1
        grade_id = cell.metadata.get("nbgrader", {}).get("grade_id", f"cell {index}")
        result = job.results.get(index)
        if result is None:
            limit, reason = job.skip.get(index, ("stopped", job.stopped or "not run"))
            text = f"{grade_id}: not graded: {reason}."
            cell.outputs = [_stream("stderr", text)]
            reasons[grade_id], limits[grade_id] = text, limit
            continue
        cell.execution_count = count
        if result.get("limit"):
            limits[grade_id] = result["limit"]
        if index in job.hidden:
            cell.outputs, reason = _hidden_outputs(
                job.hidden[index], result.get("hidden"), result.get("limit")
            )
            if reason:
                reasons[grade_id] = reason
        else:
            cell.outputs = [output_from_child(o) for o in result["outputs"]]
    return reasons, limits


def _record(course: Course, job: Job, recorders: list) -> dict:
    """Save the grades with nbgrader, write the autograded notebook and the grade record."""
    reasons, limits = _fill_outputs(job)
    notebook, resources = job.notebook, job.resources
    try:
        for preprocessor in recorders:
            notebook, resources = preprocessor(notebook, resources)
    except Exception as exc:  # nbgrader met something in this notebook it cannot score
        reason = f"the graded notebook could not be scored by nbgrader ({type(exc).__name__})"
        _zero_grades(course, job.assignment, job.student)
        reasons, limits = {"notebook": reason}, {"notebook": "unscorable"}
    target = course.path("autograded", job.assignment, job.student)
    target.parent.mkdir(parents=True, exist_ok=True)
    source_dir = course.path("submitted", job.assignment, job.student).parent
    for extra in source_dir.iterdir():
        if _regular_file(extra) and extra.suffix != ".ipynb":
            shutil.copyfile(extra, target.parent / extra.name, follow_symlinks=False)
    temporary = target.with_suffix(".partial")
    nbformat.write(notebook, temporary)
    temporary.replace(target)
    record = {
        "fingerprint": job.fingerprint,
        "reasons": reasons,
        "limits": limits,
        "protections": job.protections,
        "restarts": job.restarts,
        "cpu_seconds": round(job.cpu_seconds, 3),
    }
    if job.grader_error:
        record["grader_error"] = job.grader_error
    if job.garbled:
        record["garbled_lines"] = job.garbled
    (target.parent / RECORD).write_text(json.dumps(record, indent=1))
    return record


# --- the whole class -----------------------------------------------------------------------


class Progress:
    """One line on a terminal: notebooks done of total, elapsed, estimated time left."""

    def __init__(self, total: int, stream=sys.stderr) -> None:
        self.total, self.done, self.stream = total, 0, stream
        self.start = time.monotonic()
        self.enabled = stream.isatty()

    def step(self) -> None:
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


def _load_config(course: Course):
    from traitlets.config.loader import PyFileConfigLoader

    return PyFileConfigLoader("nbgrader_config.py", path=str(course.root)).load_config()


def _ensure_assignment(course: Course, assignment: str) -> None:
    from nbgrader.api import Gradebook, MissingEntry

    with Gradebook(f"sqlite:///{course.root / 'gradebook.db'}") as gradebook:
        try:
            gradebook.find_assignment(assignment)
            return
        except MissingEntry:
            pass
    course.nbgrader("generate_assignment", assignment, "--force")


def _register(
    course: Course, config, assignment: str, student: str, timestamp: bool = True
) -> None:
    """What ``nbgrader autograde`` does before converting: the student and the submission.

    The timestamp is read from the submission's ``timestamp.txt`` (which a student's
    ``nbgrader submit`` writes) unless ``timestamp`` is false.
    """
    from nbgrader.api import Gradebook
    from nbgrader.coursedir import CourseDirectory

    coursedir = CourseDirectory(config=config, root=str(course.root))
    submitted = course.path("submitted", assignment, student).parent
    timestamp = timestamp and coursedir.get_existing_timestamp(str(submitted))
    with Gradebook(f"sqlite:///{course.root / 'gradebook.db'}") as gradebook:
        gradebook.update_or_create_student(student)
        extra = {"timestamp": timestamp} if timestamp else {}
        gradebook.update_or_create_submission(assignment, student, **extra)


def _zero_grades(course: Course, assignment: str, student: str) -> None:
    """Give every graded cell of a submission 0 in the gradebook."""
    from nbgrader.api import Gradebook

    with Gradebook(f"sqlite:///{course.root / 'gradebook.db'}") as gradebook:
        submission = gradebook.find_submission_notebook(assignment, assignment, student)
        for grade in submission.grades:
            grade.auto_score = 0
            grade.needs_manual_grade = False
        gradebook.db.commit()


def _zero_unreadable(course: Course, assignment: str, student: str, reason: str) -> dict:
    """Give every graded cell 0 when the submission is not a notebook nbgrader can read."""
    _zero_grades(course, assignment, student)
    return {"reasons": {"notebook": reason}, "limits": {"notebook": "unreadable"}}


def _regular_file(path: Path) -> bool:
    """Whether ``path`` is a regular file itself, not a symbolic link to one."""
    try:
        return stat.S_ISREG(path.lstat().st_mode)
    except OSError:
        return False


def _read_submission(course: Course, assignment: str, student: str) -> bytes | None:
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


def _prepare(
    course: Course, config, assignment: str, student: str, sanitizers, secret: bytes | None = None
) -> Job | dict:
    raw = _read_submission(course, assignment, student)
    solution = course.path("solutions", assignment)
    calls = _hidden_calls(solution)
    inputs = _grading_inputs(solution, topic_of(assignment))
    fingerprint = _fingerprint(raw or b"not a regular file", inputs, secret or b"")
    record = course.path("autograded", assignment, student).parent / RECORD
    if record.exists() and json.loads(record.read_text()).get("fingerprint") == fingerprint:
        return {"skipped": True}
    resources = {
        "nbgrader": {
            "db_url": f"sqlite:///{course.root / 'gradebook.db'}",
            "assignment": assignment,
            "notebook": assignment,
            "student": student,
        }
    }
    try:
        _register(course, config, assignment, student)
        if raw is None:
            raise OSError("the submission is a link or not a regular file")
        text = json.dumps(writable(json.loads(raw.decode("utf-8", errors="replace"))))
        notebook = nbformat.reads(text, as_version=4)
        for sanitizer in sanitizers:
            notebook, resources = sanitizer(notebook, resources)
    except Exception as exc:  # a broken submission, not a broken grader
        reason = f"the submission is not a notebook nbgrader can read ({type(exc).__name__})"
        _register(course, config, assignment, student, timestamp=False)
        return _zero_unreadable(course, assignment, student, reason) | {"fingerprint": fingerprint}
    hidden = _hidden_cells(notebook, calls, assignment, student, secret)
    return Job(student, assignment, notebook, resources, fingerprint, hidden)


def _submissions(course: Course, assignment: str) -> list[str]:
    pattern = f"*/{assignment}/{assignment}.ipynb"
    return sorted(p.parts[-3] for p in (course.root / "submitted").glob(pattern))


def grade(
    course_root: Path,
    assignments: list[str] | None = None,
    jobs: int | None = None,
    force: bool = False,
    limits: Limits = Limits(),
    feedback: bool = True,
    per_student_seeds: bool = True,
    unisolated_ok: bool = False,
) -> dict[str, dict[str, dict]]:
    """Grade every submission of ``assignments``; return each submission's grade record.

    With ``per_student_seeds`` and a course secret (:func:`course_secret`), every
    student's hidden inputs are their own. Raises :class:`NotIsolated` when the sandbox
    cannot isolate student code on this machine (see :mod:`gradertests.grading.isolation`),
    unless ``unisolated_ok``.
    """
    course = Course(course_root)
    bin_dir = str(Path(sys.executable).parent)  # nbgrader's gradebook calls `alembic`
    os.environ["PATH"] = bin_dir + os.pathsep + os.environ.get("PATH", "")
    config = _load_config(course)
    secret = course_secret(config) if per_student_seeds else None
    assignments = assignments or [a for a in present_assignments() if _submissions(course, a)]
    jobs = jobs or os.cpu_count() or 1
    if force:
        for assignment in assignments:
            for record in (course.root / "autograded").glob(f"*/{assignment}/{RECORD}"):
                record.unlink()
    sanitizers, recorders = _preprocessors(config, SANITIZE), _preprocessors(config, RECORDERS)
    records: dict[str, dict[str, dict]] = {a: {} for a in assignments}
    pending = deque()
    for assignment in assignments:
        _ensure_assignment(course, assignment)
        pending.extend((assignment, student) for student in _submissions(course, assignment))

    def prepare(assignment: str, student: str) -> Job | None:
        """Sanitize one submission for the sandbox, or record it at once if it cannot run."""
        prepared = _prepare(course, config, assignment, student, sanitizers, secret)
        if isinstance(prepared, Job):
            return prepared
        if not prepared.get("skipped"):
            target = course.path("autograded", assignment, student).parent
            target.mkdir(parents=True, exist_ok=True)
            (target / RECORD).write_text(json.dumps(prepared, indent=1))
        return None

    progress = Progress(len(pending))
    with tempfile.TemporaryDirectory(prefix="graspkit-grade-") as scratch:
        graded = _run_all(
            course,
            pending,
            prepare,
            jobs,
            limits,
            Path(scratch),
            recorders,
            progress,
            unisolated_ok,
        )
    for assignment in assignments:
        for student in _submissions(course, assignment):
            record = course.path("autograded", assignment, student).parent / RECORD
            if record.exists():
                records[assignment][student] = json.loads(record.read_text())
        if feedback:
            fresh = [job.student for job in graded if job.assignment == assignment]
            _generate_feedback(course, config, assignment, fresh, jobs)
    _export_grades(course, config)
    from gradertests.grading.report import write_report

    for assignment in assignments:
        write_report(course, assignment, records[assignment])
    return records


def _export_grades(course: Course, config) -> Path:
    """Write ``grades.csv`` at the course root with nbgrader's CSV exporter, in process."""
    from nbgrader.api import Gradebook
    from nbgrader.plugins import CsvExportPlugin

    target = course.root / "grades.csv"
    exporter = CsvExportPlugin(config=config)
    exporter.to = str(target)
    with Gradebook(f"sqlite:///{course.root / 'gradebook.db'}") as gradebook:
        exporter.export(gradebook)
    return target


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


def _generate_feedback(course: Course, config, assignment: str, students: list[str], jobs: int):
    """Run nbgrader's feedback converter for the students graded in this run, in parallel.

    The workers are forked from the grading process; they convert notebooks to HTML
    and run no student code.
    """
    import multiprocessing

    import nbgrader.converters  # noqa: F401  (imported once, before the workers fork)

    workers = max(1, min(jobs, len(students) // 4))
    chunks = [students[i::workers] for i in range(workers)]
    work = [(str(course.root), config, assignment, chunk) for chunk in chunks if chunk]
    if len(work) <= 1:
        for item in work:
            _feedback_for(item)
        return
    with multiprocessing.get_context("fork").Pool(len(work)) as pool:
        pool.map(_feedback_for, work)


def _view(course: Course, limits: Limits) -> tuple[dict, list[str]]:
    """What a child may see (an allow-list), and the folders to drop from its ``sys.path``.

    Visible: the system folders, the Python installation and the venv (their standard
    library and every site-packages folder on ``sys.path``), and the ``graspkit``
    package itself; not the other folders that happen to be on ``sys.path`` (the
    current folder, the kit's repository). The kit's repository
    (its ``.git``, ``dist/``, ``build/``, ``gradertests/``, ``solutions/``) and the
    course (``submitted/``, ``autograded/``, the gradebook) are not, and are covered
    by empty mounts should a visible folder contain them.
    """
    import site
    import sysconfig

    import graspkit
    from gradertests.grading.isolation import SYSTEM_FOLDERS, View

    private = [REPO_ROOT.resolve(), course.root.resolve()]
    paths = [sys.prefix, sys.base_prefix, *site.getsitepackages()]
    paths += [sysconfig.get_paths()[k] for k in ("stdlib", "platstdlib", "purelib", "platlib")]
    paths += [p for p in sys.path if Path(p).name in ("site-packages", "dist-packages")]
    if site.ENABLE_USER_SITE:
        paths.append(site.getusersitepackages())
    stack = [Path(p).resolve() for p in paths if os.path.isdir(p)]
    stack.append(Path(graspkit.__file__).parent.resolve())
    visible = [Path(p) for p in SYSTEM_FOLDERS if os.path.lexists(p)] + stack
    view = View(
        visible=[str(p) for p in _outermost(visible)],
        covered=[str(p) for p in private],
        tmp_mb=4 * limits.file_mb,
        shm_mb=limits.file_mb,
        processes=limits.processes,
    )
    return asdict(view), [str(p) for p in private]


def _outermost(paths: list[Path]) -> list[Path]:
    """The paths not already visible through another one (on the same file system)."""
    kept: list[Path] = []
    for path in sorted(set(paths), key=lambda p: len(p.parts)):
        device = path.lstat().st_dev
        if not any(k in path.parents and k.lstat().st_dev == device for k in kept):
            kept.append(path)
    return kept


def _run_all(
    course,
    todo: deque,
    prepare,
    jobs: int,
    limits: Limits,
    scratch: Path,
    recorders,
    progress,
    unisolated_ok: bool = False,
) -> list[Job]:
    """Prepare, run and record every pending submission, ``jobs`` at a time.

    ``todo`` holds ``(assignment, student)`` pairs still to prepare (preparing is done
    here, while the children of earlier ones run) and jobs to run again after a crash.
    Each submission has one wall-clock budget, ``limits.notebook_seconds``, for all its
    attempts together, kept here, outside the child. Returns the jobs recorded.
    """
    graded: list[Job] = []
    if not todo:
        return graded
    pool = SandboxPool()
    view, hide_roots = _view(course, limits)
    base = {"limits": asdict(limits), "view": view, "hide_roots": hide_roots}
    running: dict[str, _Attempt] = {}
    suspects: set[int] = set()  # jobs that ran when a zygote died: they now run alone
    counter = zygotes = 0
    try:
        protections = _probe(pool, scratch, base)
        while protections is None:  # the zygote died while it probed
            zygotes += 1
            if zygotes > MAX_ZYGOTES:
                raise RuntimeError("the sandbox zygote keeps dying (see its stderr above)")
            pool.close()
            pool = SandboxPool()
            protections = _probe(pool, scratch, base)
        _check_isolation(protections, unisolated_ok)
        while todo or running:
            while todo and len(running) < jobs:
                if running and (
                    id(todo[0]) in suspects or any(id(a.job) in suspects for a in running.values())
                ):
                    break
                job = todo.popleft()
                if not isinstance(job, Job):
                    job = prepare(*job)
                    if job is None:
                        progress.step()
                        continue
                counter += 1
                attempt_id = f"{counter:05d}"
                spec = {**base, "cells": _job_cells(job), "skip": sorted(job.skip)}
                submitted = course.path("submitted", job.assignment, job.student)
                control = _write_job(scratch, spec, submitted)
                pool.submit({"id": attempt_id, **control})
                job.results = {}
                if job.deadline is None:
                    job.deadline = time.monotonic() + limits.notebook_seconds
                running[attempt_id] = _Attempt(job, Path(control["results"]), time.monotonic())
            if pool.dead:
                zygotes += 1
                if zygotes > MAX_ZYGOTES:
                    raise RuntimeError("the sandbox zygote keeps dying (see its stderr above)")
                _zygote_died(course, running, todo, suspects, recorders, graded, progress)
                pool.close()
                pool = SandboxPool()
                continue
            for event in pool.events(timeout=0.05):
                attempt = running.get(event.get("id"))
                if attempt is None:
                    continue
                if event["event"] == "started":
                    attempt.pid = event["pid"]
                elif event["event"] in {"exited", "refused"}:
                    del running[event["id"]]
                    attempt.job.cpu_seconds += event.get("cpu_seconds", 0.0)
                    finished = _absorb(attempt, _read_events(attempt))
                    _clean(attempt.results)
                    if _retry(attempt, finished, refused=event["event"] == "refused"):
                        todo.appendleft(attempt.job)
                    else:
                        _record(course, attempt.job, recorders)
                        graded.append(attempt.job)
                        progress.step()
            _watch(running, limits)
    finally:
        pool.close()
    return graded


def _zygote_died(course, running, todo, suspects, recorders, graded, progress) -> None:
    """After the zygote's death, run again every notebook that was running.

    Which child killed it is known only when one ran alone: that one is treated as a
    child that died in its cell (run again without it). Otherwise each notebook that
    was running is run again, alone, so that an honest classmate loses nothing.
    """
    alone = len(running) == 1
    for attempt in list(running.values()):
        if attempt.pid:
            _kill(attempt.pid)
        job = attempt.job
        finished = _absorb(attempt, _read_events(attempt))
        _clean(attempt.results)
        if alone and id(job) in suspects:
            if not _retry(attempt, finished):
                job.stopped = job.stopped or "the sandbox died while it ran this notebook"
                _record(course, job, recorders)
                graded.append(job)
                progress.step()
                continue
        suspects.add(id(job))
        todo.appendleft(job)
    running.clear()


def _write_job(scratch: Path, spec: dict, submission: Path | None) -> dict[str, str]:
    """Write a child's job beside a folder of its own; return where its files are.

    The folder (a random name, mode 0700, in the run's own scratch folder) holds a copy
    of the submission; the job (``spec`` and where the folder is) and the results file
    lie beside it. The child reads the job itself, so the zygote, which forks every
    child, never holds a student's code or data.
    """
    folder = _private_workdir(scratch)
    files = []
    if submission is not None:
        shutil.copy(submission, folder / submission.name)
        files.append(submission.name)
    results = scratch / f"{folder.name}.jsonl"
    results.touch(mode=0o600)
    job_file = scratch / f"{folder.name}.json"
    job_file.touch(mode=0o600)
    job_file.write_text(json.dumps({**spec, "folder": str(folder), "files": files}))
    return {"job": str(job_file), "results": str(results)}


def _probe(pool: SandboxPool, scratch: Path, base: dict) -> list[str] | None:
    """The protections a child gets on this machine: run one with no cells and ask it.

    ``None`` when the zygote died before the probe ended (it is then started again).
    """
    control = _write_job(scratch, {**base, "cells": [], "skip": []}, None)
    pool.submit({"id": "probe", **control})
    results = Path(control["results"])
    while not any(e.get("event") in {"exited", "refused"} for e in pool.events(timeout=1.0)):
        if pool.dead:
            _clean(results)
            return None
    events = [json.loads(line) for line in results.read_text().splitlines() if line]
    _clean(results)
    ready = [e for e in events if e.get("event") == "ready"]
    return ready[0]["protections"] if ready else []


def _check_isolation(protections: list[str], unisolated_ok: bool) -> None:
    """Say which protections are in force; refuse to grade without isolation unless told."""
    from gradertests.grading.isolation import PROTECTIONS

    print("make grade: student code runs with these protections:", file=sys.stderr)
    for name in protections:
        print(f"  {name}: {PROTECTIONS.get(name, name)}", file=sys.stderr)
    if ISOLATED in protections:
        return
    message = (
        "\n!!! make grade: THE SANDBOX CANNOT ISOLATE STUDENT CODE ON THIS MACHINE !!!\n"
        "No private namespaces (run as root, or allow unprivileged user namespaces:\n"
        "sysctl kernel.unprivileged_userns_clone=1 / user.max_user_namespaces > 0).\n"
        "Student code could then read the solutions, the other submissions and the\n"
        "gradebook, and change grades. Pass --allow-unisolated to grade anyway.\n"
    )
    if not unisolated_ok:
        raise NotIsolated(message)
    print(
        message.replace("Pass --allow-unisolated to grade anyway.", "Grading anyway."),
        file=sys.stderr,
    )


def _watch(running: dict[str, _Attempt], limits: Limits) -> None:
    """Stop the children past their cell's limit or their submission's budget."""
    now = time.monotonic()
    for attempt in running.values():
        _absorb(attempt, _read_events(attempt))
        over_budget = now > attempt.job.deadline
        over_cell = (
            attempt.cell is not None and now - attempt.cell_started > limits.cell_seconds + 10
        )
        if attempt.pid and (over_budget or over_cell):
            attempt.job.stopped = "the notebook ran past its time limit"
            if over_cell and not over_budget:
                reason = "the cell ran past the time limit"
                attempt.job.skip[attempt.cell] = ("time", reason)
            _kill(attempt.pid)


def _clean(results: Path) -> None:
    """Remove a finished child's folder, job and results files."""
    shutil.rmtree(results.with_suffix(""), ignore_errors=True)
    for path in (results.with_suffix(".json"), results):
        path.unlink(missing_ok=True)


def _private_workdir(scratch: Path) -> Path:
    """A folder with a random name, mode 0700, for one child (it builds its view on it)."""
    workdir = scratch / secrets.token_hex(16)
    workdir.mkdir(mode=0o700)
    return workdir


def _retry(attempt: _Attempt, finished: bool, refused: bool = False) -> bool:
    """After a child died in a cell, run the notebook again without that cell.

    Never past the submission's wall-clock budget, and at most :data:`MAX_RESTARTS`
    times; a child the zygote could not fork (``refused``) is tried again likewise.
    """
    job = attempt.job
    if finished or (attempt.cell is None and not refused):
        return False
    if attempt.cell is not None and attempt.cell not in job.skip:
        job.skip[attempt.cell] = (
            "crash",
            "the kernel died while running this cell (a crash, os._exit or similar)",
        )
    if time.monotonic() >= job.deadline:
        job.stopped = "the notebook ran past its time limit"
        return False
    if job.restarts >= MAX_RESTARTS:
        job.stopped = job.stopped or "the kernel died too many times"
        return False
    job.restarts += 1
    job.stopped = None
    if refused:
        time.sleep(0.5)  # the machine is out of processes for a moment
    return True


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; the exit status reports grader failures only."""
    parser = argparse.ArgumentParser(description="Grade every submission of a class in parallel.")
    parser.add_argument(
        "assignments", nargs="*", help="assignment ids (default: all with submissions)"
    )
    parser.add_argument(
        "--course", type=Path, default=Path.cwd(), help="the nbgrader course folder"
    )
    parser.add_argument(
        "--jobs", type=int, default=None, help="notebooks at once (default: all cores)"
    )
    parser.add_argument("--force", action="store_true", help="grade again what is already graded")
    parser.add_argument("--cell-timeout", type=float, default=Limits.cell_seconds)
    parser.add_argument("--notebook-timeout", type=float, default=Limits.notebook_seconds)
    parser.add_argument("--memory-mb", type=int, default=Limits.memory_mb)
    parser.add_argument(
        "--processes",
        type=int,
        default=Limits.processes,
        help="processes and threads a notebook may run at once",
    )
    parser.add_argument(
        "--no-feedback", action="store_true", help="skip the feedback pages (grades only)"
    )
    parser.add_argument(
        "--allow-unisolated",
        action="store_true",
        help="grade even where student code cannot be isolated (it then sees what you see)",
    )
    args = parser.parse_args(argv)
    limits = Limits(
        cell_seconds=args.cell_timeout,
        notebook_seconds=args.notebook_timeout,
        memory_mb=args.memory_mb,
        processes=args.processes,
    )
    try:
        records = grade(
            args.course,
            args.assignments or None,
            args.jobs,
            args.force,
            limits,
            feedback=not args.no_feedback,
            unisolated_ok=args.allow_unisolated,
        )
    except NotIsolated as refusal:
        print(refusal, file=sys.stderr)
        return 2
    for assignment, per_student in records.items():
        print(f"{assignment}: {len(per_student)} graded; report: reports/{assignment}.html")
    print(f"grades: {Path(args.course) / 'grades.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
