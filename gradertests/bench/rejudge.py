"""``make bench`` (rejudge part): judging a class again from its records, against a regrade.

    python -m gradertests.bench.rejudge [--students 40] [--jobs N] [ASSIGNMENT ...]

Grades a synthetic class (:func:`gradertests.bench.grading.synthetic_class`) once, then
changes what the judges are made of, as a TA who fixes a check does (here the fingerprint of
the checks, so the verdicts stay those of today's judges), and grades again: every notebook
is judged from its record, none runs. Then a full regrade (``--force``) of the same class
runs every notebook. Both must give the same per-cell scores and reasons. Ends with::

    rejudge: 120 notebooks in 9.8 s (full regrade 140.2 s, 14.3x), verdicts equal to a
    full regrade's: yes

A benchmark, not a test: nothing here asserts on time.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from gradertests.bench.grading import class_arguments, populate, synthetic_class
from gradertests.course.layout import Course, present_assignments
from gradertests.grading import grade, hidden, submission
from gradertests.grading.record import RECORD, read_record

__all__ = ["main"]


def _verdicts(course: Course, assignments: list[str]) -> dict:
    """Every submission's per-cell scores and the reasons of its grade record."""
    found = {}
    for assignment in assignments:
        for student, cells in course.scores(assignment).items():
            record = read_record(course.path("autograded", assignment, student).parent / RECORD)
            scores = {name: (s.score, s.max_score) for name, s in cells.items()}
            found[assignment, student] = (scores, record.get("reasons"))
    return found


def _timed_grade(course: Course, assignments: list[str], jobs, **options) -> tuple[float, dict]:
    start = time.monotonic()
    records = grade(course.root, assignments, jobs, **options)
    return time.monotonic() - start, records


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark and print its figures."""
    args = class_arguments("Rejudging from records against a full regrade.").parse_args(argv)
    assignments = args.assignments or present_assignments()
    with tempfile.TemporaryDirectory(prefix="graspkit-bench-rejudge-") as scratch:
        course = Course.create(Path(scratch) / "course")
        populate(course, {a: synthetic_class(a, args.students) for a in assignments})
        first, _ = _timed_grade(course, assignments, args.jobs)
        print(f"  make grade, first time: {first:.1f} s")
        checks = submission._judging_inputs()
        submission._judging_inputs = lambda: checks + b"\n# a judge fixed mid-semester\n"
        hidden.check_and_cases.cache_clear()
        again, records = _timed_grade(course, assignments, args.jobs)
        rejudged = sum(bool(r.get("rejudged")) for c in records.values() for r in c.values())
        judged = _verdicts(course, assignments)
        full, _ = _timed_grade(course, assignments, args.jobs, force=True)
        same = "yes" if _verdicts(course, assignments) == judged else "no"
    print(
        f"rejudge: {rejudged} notebooks in {again:.1f} s (full regrade {full:.1f} s, "
        f"{full / again:.1f}x), verdicts equal to a full regrade's: {same}"
    )


if __name__ == "__main__":
    main()
