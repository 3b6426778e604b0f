"""``make grade``'s command line leaves the course's records staff-only and still grades: the
sandbox's children (an unprivileged uid of their own when root grades) read what the grader
writes for them, which a staff umask on the run would close to them."""

from __future__ import annotations

import os
import stat
import subprocess
import sys

import nbformat
import pytest

from gradertests.course.layout import REPO_ROOT, Course

ASSIGNMENT = "01_convex_optimization"


@pytest.mark.xdist_group("isolation")
def test_make_grade_grades_in_full_and_leaves_the_records_staff_only(tmp_path):
    course = Course.create(tmp_path / "course")
    solution = nbformat.read(REPO_ROOT / "solutions" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb", 4)
    course.submit("alex_full", ASSIGNMENT, solution)
    (course.root / "autograded").mkdir(mode=0o755)  # left open by an earlier kit
    command = [sys.executable, "-m", "gradertests.grading", "--course", str(course.root)]
    command += ["--jobs", "1"]
    for _ in range(2):  # the second run grades inside the folders the first left 0700
        graded = subprocess.run(command, env=course.environment(), capture_output=True, text=True)
        assert graded.returncode == 0, graded.stderr[-3000:]
        scores = course.scores(ASSIGNMENT)["alex_full"]
        lost = {cell for cell, score in scores.items() if score.score != score.max_score}
        assert lost <= {"answer_min_norm_qp"}, lost  # a written answer waits for a grader
        command.append("--force")
    records = [course.root / name for name in ("gradebook.db", "grades.csv")]
    for folder in ("submitted", "autograded", "feedback", "reports"):
        records += [course.root / folder, *(course.root / folder).rglob("*")]
    modes = {p: stat.S_IMODE(p.lstat().st_mode) for p in records}
    loose = {p: oct(m) for p, m in modes.items() if m != (0o700 if p.is_dir() else 0o600)}
    assert loose == {}, loose
    assert os.geteuid() != 0 or "own-uid" in graded.stderr  # root's children: a uid of their own
