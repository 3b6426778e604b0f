"""What ``make grade`` tells nbgrader's gradebook, and what it leaves alone.

- On a fresh gradebook it registers the assignment and its source cells as plain
  ``nbgrader generate_assignment`` does, but writes nothing under the course's
  ``notebooks/`` (the committed release keeps its fingerprint): in a fresh ``git clone``,
  ``git status`` stays clean.
- The due date of ``c.GraspkitCourse.due`` is the gradebook's and ``grades.csv``'s; a
  submission handed in after it is late, and penalised as ``c.LateSubmissionPlugin`` says.

Everything runs the real commands (``python -m gradertests.grading``, as ``make grade``
does; ``nbgrader generate_assignment``) on real notebooks.
"""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
import sys
from datetime import datetime
from pathlib import Path

import nbformat
import pytest

from gradertests.course.config import load_config
from gradertests.course.layout import REPO_ROOT, Course, notebook_path
from gradertests.course.submissions import Submission, build_submission
from gradertests.grading import gradebook

ONE = "01_convex_optimization"
DUE = datetime(2027, 2, 5, 23, 59)  # c.GraspkitCourse.due of 01 in nbgrader_config.py, UTC
ON_TIME = "2027-02-05 12:00:00.000000 UTC"
LATE = "2027-02-07 08:30:00.000000 UTC"
LATE_SECONDS = (24 + 8) * 3600 + 31 * 60


def _git(root: Path, *args: str) -> str:
    done = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, check=True)
    return done.stdout


def _fresh_clone(target: Path) -> Path:
    """A ``git clone`` of this checkout whose HEAD is its working tree (tracked and new files).

    The clone's own commit holds what this checkout has not committed yet, so the test
    grades the code under test and the clone starts with a clean ``git status``.
    """
    subprocess.run(
        ["git", "clone", "--quiet", "--shared", str(REPO_ROOT), str(target)],
        check=True,
        capture_output=True,
    )
    listed = _git(REPO_ROOT, "ls-files", "-z", "--cached", "--others", "--exclude-standard")
    for name in filter(None, listed.split("\0")):
        source = REPO_ROOT / name
        if source.is_file() and not source.is_symlink():
            (target / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target / name)
    _git(target, "add", "-A")
    _git(
        target,
        "-c",
        "user.name=graspkit",
        "-c",
        "user.email=dev@graspkit.invalid",
        "commit",
        "--quiet",
        "--allow-empty",
        "-m",
        "the working tree under test",
    )
    assert _git(target, "status", "--porcelain") == ""
    return target


def _hand_in(course: Course, student: str, timestamp: str, release_root: Path) -> None:
    """A solved submission of ONE, built from the committed release, handed in at ``timestamp``."""
    release = nbformat.read(notebook_path(release_root / "notebooks", ONE), 4)
    solution = nbformat.read(notebook_path(release_root / "solutions", ONE), 4)
    notebook = build_submission(release, solution, Submission(student, "solved"))
    target = course.submit(student, ONE, notebook)
    (target.parent / "timestamp.txt").write_text(timestamp)


def _make_grade(course_root: Path, *args: str, code: Path | None = None):
    """The grader command of ``make grade``, with the code of ``code`` (the course's own)."""
    env = dict(os.environ, PYTHONPATH=str(code or course_root))
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    command = [sys.executable, "-m", "gradertests.grading", "--course", str(course_root)]
    return subprocess.run(
        [*command, "--jobs", "1", *args, ONE],
        cwd=course_root,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )


def _tree(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_make_grade_on_a_fresh_gradebook_leaves_git_status_clean(tmp_path):
    clone = _fresh_clone(tmp_path / "course")
    course = Course(clone)
    released = _tree(clone / "notebooks")
    _hand_in(course, "ada", ON_TIME, clone)
    assert not (clone / "gradebook.db").exists()

    done = _make_grade(clone)  # everything make grade writes: feedback, report, grades.csv

    assert done.returncode == 0, done.stderr[-3000:]
    assert course.path("feedback", ONE, "ada").exists()
    assert (clone / "grades.csv").exists() and (clone / "reports" / f"{ONE}.html").exists()
    assert _git(clone, "status", "--porcelain", "--untracked-files=all") == ""
    assert _tree(clone / "notebooks") == released
    autograded = [c for c in course.scores(ONE)["ada"].values() if not c.needs_manual_grade]
    assert sum(c.max_score for c in autograded) > 0  # it did grade, into the fresh gradebook
    assert all(cell.score == cell.max_score for cell in autograded)


def _registered(course: Course) -> dict:
    """What the gradebook holds of ONE, the source notebook's cells included, without ids."""
    from nbgrader.api import Gradebook

    def plain(entry) -> dict:
        return {k: v for k, v in entry.to_dict().items() if k != "id"}

    with Gradebook(course.gradebook_url()) as book:
        assignment = book.find_assignment(ONE)
        found = {"assignment": plain(assignment)}
        for notebook in assignment.notebooks:
            found[notebook.name] = {
                kind: sorted((plain(cell) for cell in getattr(notebook, kind)), key=str)
                for kind in ("grade_cells", "solution_cells", "task_cells", "source_cells")
            } | {"kernelspec": notebook.kernelspec}
        return found


def _named_only(course: Course) -> None:
    """The assignment by name alone, as the formgrader's "Add new assignment" leaves it."""
    from nbgrader.api import Gradebook

    with Gradebook(course.gradebook_url()) as book:
        book.add_assignment(ONE, duedate="2030-01-01 00:00:00 UTC")


@pytest.mark.parametrize("before", [None, _named_only], ids=["fresh", "named_only"])
def test_make_grade_registers_what_nbgrader_generate_assignment_registers(
    tmp_path, monkeypatch, before
):
    bin_dir = str(Path(sys.executable).parent)  # nbgrader's gradebook calls `alembic`
    monkeypatch.setenv("PATH", bin_dir + os.pathsep + os.environ.get("PATH", ""))
    graded = Course.create(tmp_path / "graded")
    if before:
        before(graded)
    gradebook.ensure_assignment(graded, load_config(graded.root), ONE)
    assert not (graded.root / "notebooks").exists()  # nothing released into the course

    plain = Course.create(tmp_path / "plain")
    plain.nbgrader("generate_assignment", ONE, "--force")

    ours, theirs = _registered(graded), _registered(plain)
    assert ours == theirs
    assert datetime.fromisoformat(ours["assignment"]["duedate"]) == DUE
    # the source cells hold the hidden tests, which autograde restores from them
    sources = [cell["source"] for cell in ours[ONE]["source_cells"]]
    assert any("### BEGIN HIDDEN TESTS" in source for source in sources)

    # the comparison sees a difference in any registered cell
    from nbgrader.api import Gradebook

    with Gradebook(plain.gradebook_url()) as book:
        cell = book.find_notebook(ONE, ONE).source_cells[0]
        cell.source += "\n# changed"
        book.db.commit()
    assert _registered(graded) != _registered(plain)


def _csv_rows(course_root: Path) -> dict[str, dict]:
    with (course_root / "grades.csv").open(newline="") as handle:
        return {row["student_id"]: row for row in csv.DictReader(handle)}


def _lateness(course: Course) -> dict[str, tuple[float, float | None, float]]:
    """Per student of ONE: seconds late, the late penalty (0: none), the score before it."""
    from nbgrader.api import Gradebook

    with Gradebook(course.gradebook_url()) as book:
        return {
            s.student_id: (s.total_seconds_late, s.late_submission_penalty, s.score)
            for s in book.find_assignment(ONE).submissions
        }


def _formgrader_due(course: Course) -> str | None:
    """The due date the formgrader's Manage Assignments shows for ONE (its API's)."""
    from nbgrader.apps.api import NbGraderAPI
    from nbgrader.coursedir import CourseDirectory

    config = load_config(course.root)
    coursedir = CourseDirectory(config=config, root=str(course.root))
    api = NbGraderAPI(coursedir=coursedir, config=config)
    return api.get_assignment(ONE, released=[ONE])["display_duedate"]


def test_due_dates_reach_the_gradebook_and_late_work_is_flagged_then_penalised(tmp_path):
    course = Course.create(tmp_path / "course")
    _hand_in(course, "prompt", ON_TIME, REPO_ROOT)
    _hand_in(course, "tardy", LATE, REPO_ROOT)

    done = _make_grade(course.root, "--no-feedback", code=REPO_ROOT)
    assert done.returncode == 0, done.stderr[-3000:]

    # nbgrader's default LateSubmissionPlugin: late, no penalty
    late = _lateness(course)
    full = late["prompt"][2]
    assert full > 0
    assert late["prompt"] == (0, 0, full)
    assert late["tardy"] == (LATE_SECONDS, 0, full)
    rows = _csv_rows(course.root)
    assert {rows[s]["duedate"] for s in rows} == {str(DUE)}
    assert _formgrader_due(course) == "2027-02-05 23:59:00 UTC"
    assert rows["tardy"]["late_submission_penalty"] == "0.0"
    assert float(rows["tardy"]["score"]) == float(rows["prompt"]["score"]) == full

    # a penalty configured: the late submission scores zero at the next make grade
    config = course.root / "nbgrader_config.py"
    config.write_text(config.read_text() + '\nc.LateSubmissionPlugin.penalty_method = "zero"\n')
    done = _make_grade(course.root, "--no-feedback", code=REPO_ROOT)
    assert done.returncode == 0, done.stderr[-3000:]

    late = _lateness(course)
    assert late["prompt"] == (0, 0, full)
    assert late["tardy"] == (LATE_SECONDS, full, full)
    rows = _csv_rows(course.root)
    assert float(rows["tardy"]["raw_score"]) == full
    assert float(rows["tardy"]["score"]) == 0
    assert float(rows["tardy"]["late_submission_penalty"]) == full
    assert float(rows["prompt"]["score"]) == full

    # the same notebook handed in again after the due date: late, at the next make grade
    (course.path("submitted", ONE, "prompt").parent / "timestamp.txt").write_text(LATE)
    done = _make_grade(course.root, "--no-feedback", code=REPO_ROOT)
    assert done.returncode == 0, done.stderr[-3000:]
    assert _lateness(course)["prompt"] == (LATE_SECONDS, full, full)


def test_a_grade_record_is_out_of_date_when_what_decides_lateness_changes(tmp_path):
    from traitlets.config import Config

    from gradertests.grading.submission import late_inputs, late_settings, read

    course = Course.create(tmp_path / "course")
    _hand_in(course, "ada", ON_TIME, REPO_ROOT)
    settings = late_settings(load_config(course.root))

    def record_matches(due, settings=settings) -> bool:
        """Whether a grade record written now would still be the grade under ``due``."""
        late = late_inputs(course, ONE, "ada", due, settings)
        return read(course, ONE, "ada", None, late).full_print == current

    current = read(course, ONE, "ada", None, late_inputs(course, ONE, "ada", DUE, settings))
    current = current.full_print
    assert record_matches(DUE)  # nothing changed: still the grade
    assert not record_matches(datetime(2027, 2, 4))  # the due date moved
    penalty = Config()
    penalty.LateSubmissionPlugin.penalty_method = "zero"
    assert not record_matches(DUE, late_settings(penalty))  # a penalty configured
    (course.path("submitted", ONE, "ada").parent / "timestamp.txt").write_text(LATE)
    assert not record_matches(DUE)  # handed in again, later
