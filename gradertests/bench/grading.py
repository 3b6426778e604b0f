"""``make bench`` (grading part): serial ``nbgrader autograde`` against ``make grade``.

    python -m gradertests.bench.grading [--students 40] [--jobs N] [ASSIGNMENT ...]

Builds a synthetic class (by default 40 students for every assignment) from the
fixtures: full solutions, the partly wrong sample, blank releases, every
wrong-answer fixture, correct-but-chatty answers and, for assignment 01, tamper
attempts that are cheap to run (no endless loops or memory bombs: plain nbgrader
has no memory limit). The same class is graded twice in one run, in two course
folders: by plain ``nbgrader autograde`` and ``nbgrader generate_feedback``, one
assignment after another (what staff run to get scores and feedback), and by
``python -m gradertests.grading`` (which writes the same, plus grades.csv and the
class report). It checks that both give identical per-cell scores on every
submission that is not a tamper attempt and prints wall time, core-seconds per
notebook and the ratio (and the autograde-alone ratio), the grader's own overhead (all the
core-seconds of ``make grade``, its own process and every child, less the ``cpu_seconds``
the grade records give the students' cells)::

    grader overhead: X.XX core-s per notebook

and ends with one line::

    grading speedup: 12.3x (serial nbgrader 612.0 s, make grade 49.8 s, identical scores: yes)

A benchmark, not a test: nothing here asserts on time.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import nbformat

from gradertests.course.layout import REPO_ROOT, Course, present_assignments
from gradertests.course.submissions import Submission, graded_test_cells, submit_class
from gradertests.fixtures import class_of
from gradertests.fixtures.hostile import ASSIGNMENT as HOSTILE_ASSIGNMENT
from gradertests.fixtures.hostile import HOSTILE
from gradertests.grading import RECORD

__all__ = ["class_arguments", "main", "populate", "synthetic_class"]

#: Tamper attempts that plain nbgrader survives in reasonable time.
CHEAP_HOSTILE = {
    "patched_comparisons",
    "fake_grader_modules",
    "raises_to_skip",
    "reads_grader_source",
    "syntax_error",
    "calls_sys_exit",
    "renamed_function",
    "edited_test_cell",
    "edited_locked_cell",
}


def synthetic_class(assignment: str, students: int) -> dict[str, Submission]:
    """``students`` submissions of ``assignment``, cycling through its fixtures."""
    solution = nbformat.read(REPO_ROOT / "solutions" / assignment / f"{assignment}.ipynb", 4)
    kinds = class_of(assignment, graded_test_cells(solution))
    if assignment == HOSTILE_ASSIGNMENT:
        kinds += [s for s in HOSTILE if s.student in CHEAP_HOSTILE]
    return {f"student{i:03d}": kinds[i % len(kinds)] for i in range(students)}


def class_arguments(description: str) -> argparse.ArgumentParser:
    """The options every class benchmark takes: the assignments, the class size, the jobs."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("assignments", nargs="*", help="assignment ids (default: all present)")
    parser.add_argument("--students", type=int, default=40)
    parser.add_argument("--jobs", type=int, default=None)
    return parser


def populate(course: Course, classes: dict[str, dict[str, Submission]]) -> None:
    """Release each assignment in ``course`` and submit its synthetic class."""
    for assignment, submissions in classes.items():
        submit_class(course, assignment, submissions)


def _timed(command: list[str], course: Course) -> tuple[float, float, int]:
    """Wall seconds, core-seconds (all descendants) and exit code of ``command``.

    The kernels draw figures with matplotlib's inline backend, as when staff run
    nbgrader from a shell (and as ``make grade`` does).
    """
    env = course.environment()
    env.pop("MPLBACKEND", None)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.monotonic()
    result = subprocess.run(command, cwd=course.root, env=env, capture_output=True)
    wall = time.monotonic() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, result.returncode


def _per_cell(course: Course, assignment: str) -> dict[str, dict[str, tuple]]:
    return {
        student: {name: (s.score, s.max_score) for name, s in cells.items()}
        for student, cells in course.scores(assignment).items()
    }


def _cells_core_seconds(course: Course) -> float:
    """Core-seconds the sandbox children spent running the students' notebooks (records)."""
    records = (course.root / "autograded").glob(f"*/*/{RECORD}")
    return sum(json.loads(path.read_text()).get("cpu_seconds", 0.0) for path in records)


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark and print its figures."""
    args = class_arguments("Serial nbgrader autograde against make grade.").parse_args(argv)
    assignments = args.assignments or present_assignments()
    classes = {a: synthetic_class(a, args.students) for a in assignments}
    notebooks = sum(len(c) for c in classes.values())
    with tempfile.TemporaryDirectory(prefix="graspkit-bench-") as scratch:
        plain, fast = Course.create(Path(scratch) / "plain"), Course.create(Path(scratch) / "fast")
        populate(plain, classes)
        populate(fast, classes)
        print(f"synthetic class: {args.students} students x {len(assignments)} assignments")
        serial_wall = serial_cpu = autograde_wall = 0.0
        nbgrader = str(Path(sys.executable).parent / "nbgrader")
        for assignment in assignments:
            for step in ("autograde", "generate_feedback"):
                wall, cpu, code = _timed([nbgrader, step, assignment, "--force"], plain)
                serial_wall, serial_cpu = serial_wall + wall, serial_cpu + cpu
                autograde_wall += wall if step == "autograde" else 0.0
                print(f"  nbgrader {step} {assignment}: {wall:.1f} s (exit {code})", flush=True)
        grade = [sys.executable, "-m", "gradertests.grading", "--course", str(fast.root)]
        if args.jobs:
            grade += ["--jobs", str(args.jobs)]
        fast_wall, fast_cpu, code = _timed(grade + assignments, fast)
        print(f"  make grade: {fast_wall:.1f} s (exit {code})")
        cells_cpu = _cells_core_seconds(fast)
        mismatches = []
        for assignment, submissions in classes.items():
            serial, mine = _per_cell(plain, assignment), _per_cell(fast, assignment)
            for student, submission in submissions.items():
                if not submission.hostile and serial.get(student) != mine.get(student):
                    mismatches.append(f"{assignment}/{student} ({submission.student})")
    print(f"notebooks graded: {notebooks}")
    print(
        f"serial nbgrader (autograde + generate_feedback): {serial_wall:.1f} s wall, "
        f"{serial_cpu / notebooks:.2f} core-s per notebook; autograde alone {autograde_wall:.1f} s"
    )
    print(
        f"make grade (autograde, feedback, grades.csv, report): {fast_wall:.1f} s wall, "
        f"{fast_cpu / notebooks:.2f} core-s per notebook"
    )
    print(
        f"  of which running the students' cells (the same work under both graders): "
        f"{cells_cpu / notebooks:.2f} core-s per notebook"
    )
    print(f"grader overhead: {(fast_cpu - cells_cpu) / notebooks:.2f} core-s per notebook")
    print(f"autograde alone against make grade: {autograde_wall / fast_wall:.1f}x")
    if mismatches:
        print("different scores:", ", ".join(mismatches[:10]))
    identical = "yes" if not mismatches else f"no ({len(mismatches)} differ)"
    print(
        f"grading speedup: {serial_wall / fast_wall:.1f}x (serial nbgrader {serial_wall:.1f} s, "
        f"make grade {fast_wall:.1f} s, identical scores: {identical})"
    )


if __name__ == "__main__":
    main()
