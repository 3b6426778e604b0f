"""The runner on Gradescope: grade the container's one submission, write ``results.json``.

:func:`run` finds the submission (:mod:`gradertests.gradescope.identify`), grades it
with the engine of ``make grade`` (:func:`gradertests.grading.grade`: sanitize
with nbgrader's preprocessors, run the cells in a forked child of the warm sandbox,
judge the hidden cells here) in a scratch nbgrader course, and writes
``/autograder/results/results.json`` (:mod:`gradertests.gradescope.results`).
A notebook that is not valid JSON is graded like any broken submission (zero, with a
reason). The exit status is 0 whenever ``results.json`` describes the submission, 1
when the grader itself failed (``results.json`` then says so, with score 0).

Student code runs in the sandbox child of :mod:`gradertests.grading.sandbox`. Where
the container allows namespaces, the child has the same allow-listed view as under
``make grade``: the Python stack and its own submission, nothing else. Where it does
not, the child still becomes an unprivileged uid of its own and
:func:`gradertests.gradescope.lock.locked_away` keeps it out of the checks, the
solutions, the scratch course and ``results/``. The protections in force are listed
in ``extra_data`` and in the log, which staff see on Gradescope's stdout.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import sys
import tempfile
import time
import traceback
from collections.abc import Iterator
from pathlib import Path

from gradertests.course.layout import REPO_ROOT, Course
from gradertests.gradescope.bundle import manifest_assignments
from gradertests.gradescope.identify import Identified, SubmissionProblem, identify
from gradertests.gradescope.lock import locked_away
from gradertests.gradescope.results import (
    GRADER_FAILED,
    problem_results,
    results_for,
    summary,
    write_results,
)
from gradertests.grading import Limits, grade

__all__ = ["STUDENT", "run"]

#: The one student of a container's scratch course (Gradescope gives no student id).
STUDENT = "student"


@contextlib.contextmanager
def _tempdir(folder: Path) -> Iterator[None]:
    """Make ``folder`` the default temporary folder (the sandbox's go in there too)."""
    previous = tempfile.tempdir
    tempfile.tempdir = str(folder)
    try:
        yield
    finally:
        tempfile.tempdir = previous


def _secrets(root: Path, scratch: Path) -> list[Path]:
    """What student code must neither read nor write: results, scratch, checks, solutions."""
    secrets = [root / "results", scratch]
    if REPO_ROOT.resolve() == (root / "source").resolve():
        grader = (REPO_ROOT / "gradertests", REPO_ROOT / "solutions")
        secrets += [path for path in grader if path.exists()]
    return secrets


def _submit(scratch: Path, identified: Identified) -> Course:
    """A scratch course with the identified notebook as its one submission."""
    course = Course.create(scratch / "course")
    target = course.path("submitted", identified.assignment, STUDENT)
    target.parent.mkdir(parents=True)
    shutil.copyfile(identified.notebook, target, follow_symlinks=False)
    return course


def _grade_locked(
    course: Course, assignment: str, limits: Limits | None, secrets: list[Path], scratch: Path
) -> tuple[dict, dict, bool]:
    """Grade the submission with ``secrets`` locked away; its record, scores and the lock."""
    with locked_away(secrets) as locked:
        with _tempdir(scratch):
            # One container per submission: no student id, no secret. Namespaces are
            # seldom allowed: there the locked folders and the child's uid stand in.
            records = grade(
                course.root,
                [assignment],
                jobs=1,
                feedback=False,
                limits=limits,
                per_student_seeds=False,
                unisolated_ok=True,
            )
        scores = course.scores(assignment)[STUDENT]
    return records[assignment][STUDENT], scores, locked


def _log(identified: Identified, results: dict, record: dict) -> None:
    """What staff see in Gradescope's stdout box (students do not)."""
    extra = results["extra_data"]
    print(f"graded {identified.notebook} as {identified.assignment} ({identified.how})")
    for test in results["tests"]:
        print(f"  {test['score']:g}/{test['max_score']:g}  {test['name']}: {test['output']}")
    print(f"  score {results['score']:g} of {extra['autograded_points']:g} autograded points")
    print(f"  protections: {', '.join(extra['protections']) or 'none'}")
    if record.get("limits"):
        print(f"  limits hit: {record['limits']}")
    if record.get("grader_error"):
        print(f"  the sandbox failed:\n{record['grader_error']}")


def _grade_one(root: Path, identified: Identified, limits: Limits | None) -> tuple[dict, int]:
    """Grade the identified notebook in a scratch course; return results and exit status."""
    scratch = Path(tempfile.mkdtemp(prefix="graspkit-gradescope-"))
    try:
        course = _submit(scratch, identified)
        secrets = _secrets(root, scratch)
        record, scores, locked = _grade_locked(
            course, identified.assignment, limits, secrets, scratch
        )
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    results, manual = results_for(identified.assignment, scores, record)
    if locked:
        results["extra_data"]["protections"].append("locked-folders")
    results["output"] = summary(identified, results, manual)
    _log(identified, results, record)
    if record.get("grader_error"):
        results["output"] = GRADER_FAILED
        return results, 1
    return results, 0


def run(root: Path | None = None, limits: Limits | None = None) -> int:
    """Grade the submission of a Gradescope container and write ``results/results.json``.

    Parameters
    ----------
    root : path, optional
        The autograder folder (default: ``$AUTOGRADER_ROOT``, else ``/autograder``),
        holding ``source/``, ``submission/`` and ``results/``.
    limits : Limits, optional
        What the notebook may use (default: the course's, as under ``make grade``:
        :func:`gradertests.grading.limits.from_config`).

    Returns
    -------
    int
        0 when ``results.json`` describes the submission (broken or not), 1 when the
        grader itself failed (``results.json`` then says so).
    """
    root = Path(root or os.environ.get("AUTOGRADER_ROOT") or "/autograder").resolve()
    results_dir = root / "results"
    started = time.monotonic()
    status = 1
    write_results(results_dir, problem_results(GRADER_FAILED))  # until we know better
    try:
        identified = identify(root / "submission", manifest_assignments())
        results, status = _grade_one(root, identified, limits)
    except SubmissionProblem as problem:
        print(f"not graded: {problem}")
        results, status = problem_results(str(problem)), 0
    except Exception:
        traceback.print_exc(file=sys.stdout)
        results = problem_results(GRADER_FAILED)
    results["execution_time"] = round(time.monotonic() - started)
    write_results(results_dir, results)
    return status
