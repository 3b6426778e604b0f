"""``python -m gradertests.gradescope build|run``: write the archive, or grade in a container.

    python -m gradertests.gradescope build [--to DIR] [--assignment ID ...]
    python -m gradertests.gradescope run [--root DIR] [--cell-timeout S] ...

``make gradescope`` runs ``build``; the archive's ``run_autograder`` runs ``run``, whose
limit flags are those of ``make grade`` (:mod:`gradertests.grading.limits`), with the
same defaults: the course's.
"""

from __future__ import annotations

import argparse
import json
import sys
import zipfile
from pathlib import Path

from gradertests.course.config import load_config
from gradertests.course.layout import REPO_ROOT
from gradertests.gradescope.bundle import MANIFEST, build
from gradertests.gradescope.run import run
from gradertests.grading.limits import add_flags, from_config, from_flags

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m gradertests.gradescope")
    commands = parser.add_subparsers(dest="command", required=True)
    make = commands.add_parser("build", help="write autograder.zip")
    make.add_argument("--to", type=Path, default=REPO_ROOT / "dist" / "gradescope")
    make.add_argument(
        "--assignment",
        action="append",
        dest="assignments",
        help="grade only this assignment (repeatable; default: every present one)",
    )
    grade_it = commands.add_parser("run", help="grade the submission of this container")
    grade_it.add_argument("--root", type=Path, default=None, help="default: $AUTOGRADER_ROOT")
    add_flags(grade_it)
    return parser


def _build(args: argparse.Namespace) -> int:
    path = build(args.to, args.assignments)
    with zipfile.ZipFile(path) as archive:
        manifest = json.loads(archive.read(MANIFEST))
        count = len(archive.namelist())
    print(f"wrote {path} ({count} files, {path.stat().st_size // 1024} KiB)")
    print(f"grades: {', '.join(manifest['assignments'])}")
    return 0


def _run(args: argparse.Namespace) -> int:
    return run(args.root, from_flags(args, from_config(load_config(REPO_ROOT))))


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point: ``build`` the archive or ``run`` the autograder."""
    args = _parser().parse_args(argv)
    return _build(args) if args.command == "build" else _run(args)


if __name__ == "__main__":
    sys.exit(main())
