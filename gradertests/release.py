"""``make release``: regenerate ``notebooks/`` from ``solutions/`` with nbgrader.

``nbgrader generate_assignment`` runs in a scratch course folder (so no gradebook is
left in the repository) and the release notebooks are copied into ``notebooks/``.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

from gradertests.course import REPO_ROOT, Course, present_assignments

__all__ = ["generate_releases", "main"]


def generate_releases(target: Path, assignments: list[str] | None = None) -> list[Path]:
    """Write the release of each assignment (default: all present) under ``target``."""
    assignments = present_assignments() if assignments is None else assignments
    written = []
    with tempfile.TemporaryDirectory(prefix="graspkit-release-") as scratch:
        course = Course.create(Path(scratch))
        for assignment in assignments:
            course.generate_release(assignment)
            destination = Path(target) / assignment
            shutil.rmtree(destination, ignore_errors=True)
            shutil.copytree(course.root / "notebooks" / assignment, destination)
            written.append(destination / f"{assignment}.ipynb")
    return written


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point: ``python -m gradertests.release [ASSIGNMENT ...]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("assignments", nargs="*", help="assignment ids (default: all present)")
    parser.add_argument("--to", type=Path, default=REPO_ROOT / "notebooks", help="release folder")
    args = parser.parse_args(argv)
    for path in generate_releases(args.to, args.assignments or None):
        print(f"released {path.relative_to(path.parents[2])}")


if __name__ == "__main__":
    main()
