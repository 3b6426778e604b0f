"""``python -m gradertests.grading``: ``make grade``'s command line (see :mod:`.grader`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gradertests.course.config import load_config
from gradertests.course.permissions import prepare_staff_only, say_problems
from gradertests.grading.grader import NotIsolated, grade
from gradertests.grading.limits import add_flags, from_config, from_flags


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m gradertests.grading",
        description="Grade every submission of a class in parallel.",
    )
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
    parser.add_argument(
        "--no-feedback", action="store_true", help="skip the feedback pages (grades only)"
    )
    parser.add_argument(
        "--allow-unisolated",
        action="store_true",
        help="grade even where student code cannot be isolated (it then sees what you see)",
    )
    add_flags(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; the exit status reports grader failures only."""
    args = _parser().parse_args(argv)
    config = load_config(args.course)
    # The record folders staff-only before the run (not a umask: the sandbox's children,
    # a uid of their own, read what the grader writes for them); the run ends with the pass.
    say_problems(prepare_staff_only(args.course, config))
    limits = from_flags(args, from_config(config))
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
