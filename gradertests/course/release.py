"""``make release``: regenerate ``notebooks/`` from ``solutions/`` with nbgrader.

``nbgrader generate_assignment`` runs in a scratch course folder (so no gradebook is
left in the repository) and the release notebooks are copied into ``notebooks/``.

The release never destroys anyone's work. Every notebook it writes carries, in its
metadata (``graspkit.release``), a fingerprint of its own content. Before a notebook is
replaced, its fingerprint is checked: a notebook that changed since the release wrote
it (someone typed into it, ran it, saved it) is moved aside to
``kept/<id>/<id>-<UTC time>.ipynb`` beside the release folder, and the command says so.
Files the release did not write (a student's own notes, checkpoints) are left alone.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import subprocess
import tempfile
from datetime import UTC, datetime
from pathlib import Path

from nbgrader.preprocessors import NbGraderPreprocessor

from gradertests.course.layout import REPO_ROOT, Course, present_assignments

__all__ = [
    "Released",
    "TagVisibleTests",
    "fingerprint",
    "is_generated",
    "generate_releases",
    "install_release",
    "kept_lines",
    "main",
]

STAMP = "graspkit"  # the notebook metadata key that holds the release fingerprint
WHEN = "%Y%m%dT%H%M%SZ"  # the UTC time in the name of a kept notebook


class TagVisibleTests(NbGraderPreprocessor):
    """Tag every visible test cell (a test cell of 0 points) ``raises-exception``.

    Added to ``nbgrader generate_assignment`` in ``nbgrader_config.py``: JupyterLab's
    Run All and nbclient go on past a cell with this tag when it raises, so a test of a
    function not yet written does not stop the notebook; its error is still shown, and
    nbgrader's Validate still reports it.
    """

    def preprocess_cell(self, cell, resources, index):
        """Add the tag to a visible test cell; leave every other cell as it is."""
        meta = cell.metadata.get("nbgrader", {})
        visible_test = meta.get("grade") and not meta.get("solution") and not meta.get("points")
        if cell.cell_type == "code" and visible_test:
            tags = cell.metadata.setdefault("tags", [])
            if "raises-exception" not in tags:
                tags.append("raises-exception")
        return cell, resources


class Released(list):
    """The notebooks a release wrote; ``kept`` maps each moved-aside file to its new place."""

    def __init__(self) -> None:
        super().__init__()
        self.kept: dict[Path, Path] = {}


def fingerprint(notebook: dict) -> str:
    """The SHA-256 of a notebook's JSON content, without the fingerprint itself.

    Examples
    --------
    >>> blank = {"cells": [], "metadata": {}, "nbformat": 4, "nbformat_minor": 5}
    >>> stamped = dict(blank, metadata={STAMP: {"release": "anything"}})
    >>> fingerprint(blank) == fingerprint(stamped)
    True
    """
    metadata = {k: v for k, v in notebook.get("metadata", {}).items() if k != STAMP}
    canonical = json.dumps(dict(notebook, metadata=metadata), sort_keys=True)
    return hashlib.sha256(canonical.encode()).hexdigest()


def _stamp(path: Path) -> None:
    """Write the fingerprint of the notebook at ``path`` into its metadata."""
    notebook = json.loads(path.read_text())
    notebook["metadata"][STAMP] = {"release": fingerprint(notebook)}
    path.write_text(json.dumps(notebook, sort_keys=True, indent=1, ensure_ascii=False) + "\n")


def _committed(path: Path) -> bytes | None:
    """The file at ``path`` as git's HEAD holds it, or None."""
    try:
        relative = path.resolve().relative_to(REPO_ROOT)
        shown = subprocess.run(
            ["git", "show", f"HEAD:{relative.as_posix()}"],
            cwd=REPO_ROOT,
            capture_output=True,
            check=True,
        )
        return shown.stdout
    except (ValueError, OSError, subprocess.CalledProcessError):
        return None


def _committed_notebook(path: Path) -> dict | None:
    """The notebook at ``path`` as git's HEAD holds it, or None."""
    try:
        return json.loads(_committed(path) or b"")
    except (json.JSONDecodeError, UnicodeDecodeError):
        return None


def is_generated(path: Path) -> bool:
    """Whether the notebook at ``path`` is exactly as the release wrote it.

    A notebook with a fingerprint must match it. One without (written before the
    release stamped its notebooks) counts as generated only when git's HEAD holds
    exactly its content. Anything unreadable counts as someone's work.
    """
    try:
        notebook = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return False
    if not isinstance(notebook, dict) or not isinstance(notebook.get("metadata"), dict):
        return False
    stamp = notebook["metadata"].get(STAMP, {})
    if isinstance(stamp, dict) and "release" in stamp:
        return stamp["release"] == fingerprint(notebook)
    return notebook == _committed_notebook(Path(path))


def _keep(path: Path, kept_root: Path, when: str) -> Path:
    """Move ``path`` (a file of the release folder) to ``kept_root`` under a dated name."""
    assignment = path.parent.name
    target = kept_root / assignment / f"{path.stem}-{when}{path.suffix}"
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.move(path, target)
    return target


def _install(fresh: Path, destination: Path, released: Released, when: str) -> None:
    """Copy the freshly generated folder over ``destination``, keeping what is not ours."""
    kept_root = destination.parent.parent / "kept"
    for source in sorted(p for p in fresh.rglob("*") if p.is_file()):
        target = destination / source.relative_to(fresh)
        if source.suffix == ".ipynb":
            _stamp(source)
        if target.exists():
            if target.suffix == ".ipynb":
                ours = is_generated(target)
            else:  # a copied file (conventions.md): the new copy, or the one committed
                ours = target.read_bytes() in (source.read_bytes(), _committed(target))
            if not ours:
                released.kept[target] = _keep(target, kept_root, when)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, target)
        if target.suffix == ".ipynb":
            released.append(target)


def install_release(fresh: Path, destination: Path) -> Released:
    """Install one freshly generated release folder over ``destination``, as the release does.

    An edited notebook of ``destination`` is moved to ``kept/`` beside it (listed in the
    result's ``kept``); every notebook written carries its fingerprint.
    """
    released = Released()
    _install(Path(fresh), Path(destination), released, datetime.now(UTC).strftime(WHEN))
    return released


def kept_lines(released: Released) -> list[str]:
    """What a release says about each edited notebook it moved aside."""
    return [
        f"KEPT: {edited} had changed since the last release; it was not overwritten but "
        f"moved to {kept}. Work in your own fetched copy (see the README), not in notebooks/."
        for edited, kept in released.kept.items()
    ]


def generate_releases(target: Path, assignments: list[str] | None = None) -> Released:
    """Write the release of each assignment (default: all present) under ``target``.

    Returns the notebooks written; its ``kept`` attribute lists the edited notebooks
    that were moved aside instead of being overwritten.
    """
    assignments = present_assignments() if assignments is None else assignments
    released = Released()
    when = datetime.now(UTC).strftime(WHEN)
    with tempfile.TemporaryDirectory(prefix="graspkit-release-") as scratch:
        course = Course.create(Path(scratch))
        for assignment in assignments:
            course.generate_release(assignment)
            fresh = course.root / "notebooks" / assignment
            _install(fresh, Path(target) / assignment, released, when)
    return released


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point: ``python -m gradertests.course.release [ASSIGNMENT ...]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("assignments", nargs="*", help="assignment ids (default: all present)")
    parser.add_argument("--to", type=Path, default=REPO_ROOT / "notebooks", help="release folder")
    args = parser.parse_args(argv)
    released = generate_releases(args.to, args.assignments or None)
    for path in released:
        print(f"released {path.relative_to(path.parents[2])}")
    for line in kept_lines(released):
        print(line)


if __name__ == "__main__":
    main()
