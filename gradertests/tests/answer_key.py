"""The answer key of the course, and a search for it in a folder tree.

What a student installs must hold nothing of it: no file of ``solutions/`` or
``gradertests/``, no nbgrader solution or hidden-test marker (outside nbgrader's own
package, which names them), no distinctive line of a solution region or of a hidden
test, no ``gradertests`` folder. :func:`leaks` lists every such place of a tree;
``test_student_env.py`` runs it on the student environment, ``test_answer_key.py`` on
planted trees.
"""

from __future__ import annotations

import base64
import csv
import hashlib
import os
from collections.abc import Iterator
from pathlib import Path

import nbformat

from gradertests.course.layout import REPO_ROOT, notebook_path

__all__ = ["MARKERS", "answer_lines", "key_files", "leaks", "published_files", "record_digest"]

MARKERS = (b"### BEGIN SOLUTION", b"### END SOLUTION", b"### BEGIN HIDDEN TESTS")
#: A line shorter than this is too common to tell an answer (``return x``).
DISTINCTIVE = 24
#: Files bigger than this are compiled code, fonts or bundles, searched for markers only.
LINE_SEARCH_LIMIT = 4 << 20


def _regions(source: str, begin: str, end: str) -> Iterator[str]:
    inside = False
    for line in source.splitlines():
        if line.strip() == begin:
            inside = True
        elif line.strip() == end:
            inside = False
        elif inside:
            yield line


def _secret_lines(cell) -> Iterator[str]:
    """The lines of a cell that the release does not hand out."""
    yield from _regions(cell.source, "### BEGIN HIDDEN TESTS", "### END HIDDEN TESTS")
    if cell.metadata.get("nbgrader", {}).get("solution"):
        if "### BEGIN SOLUTION" in cell.source:
            yield from _regions(cell.source, "### BEGIN SOLUTION", "### END SOLUTION")
        else:
            yield from cell.source.splitlines()


def _normal(line: str) -> str:
    """A line with its indentation and a notebook's JSON quoting taken off."""
    line = line.strip().removesuffix(",").removesuffix('"').removesuffix("\\n")
    return line.removeprefix('"').strip()


def answer_lines(solutions: Path = REPO_ROOT / "solutions") -> set[str]:
    """The distinctive lines of every solution region and hidden test of ``solutions/``.

    A line that the release notebook of the assignment holds too is no secret (a
    signature, a comment repeated in the instructions) and is left out.
    """
    lines = set()
    for path in sorted(Path(solutions).glob("*/*.ipynb")):
        release = notebook_path(REPO_ROOT / "notebooks", path.parent.name)
        public = (
            {_normal(x) for x in release.read_text().splitlines()} if release.exists() else set()
        )
        for cell in nbformat.read(path, as_version=4).cells:
            for line in map(_normal, _secret_lines(cell)):
                if len(line) >= DISTINCTIVE and line not in public:
                    lines.add(line)
    return lines


def key_files() -> dict[str, str]:
    """{sha256: path} of every file of ``solutions/`` and ``gradertests/`` (not tiny ones)."""
    found = {}
    for tree in ("solutions", "gradertests"):
        for path in (REPO_ROOT / tree).rglob("*"):
            if path.is_file() and not path.is_symlink() and "__pycache__" not in path.parts:
                data = path.read_bytes()
                if len(data) >= 200:
                    found[hashlib.sha256(data).hexdigest()] = str(path.relative_to(REPO_ROOT))
    return found


def published_files(tree: Path) -> dict[Path, str]:
    """{file: (distribution, hash)} of the files that third-party wheels installed in ``tree``.

    The hash is the one their ``RECORD`` lists (empty for files made at install time);
    graspkit's own files are not among them.
    """
    found = {}
    for record in tree.glob("lib/python3*/site-packages/*.dist-info/RECORD"):
        distribution = record.parent.name.split("-")[0].lower()
        if distribution == "graspkit":
            continue
        site = record.parent.parent
        for path, digest, _size in csv.reader(record.read_text().splitlines()):
            found[(site / path).resolve()] = (distribution, digest)
    return found


def record_digest(data: bytes) -> str:
    """A file's hash as a wheel's ``RECORD`` writes it."""
    return "sha256=" + base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()


def _leaks_of(path: Path, data: bytes, lines: set[str], keys: dict, shipped: str | None) -> list:
    found = []
    key = keys.get(hashlib.sha256(data).hexdigest())
    if key:
        found.append(f"{path} is {key}")
    if shipped != "nbgrader" and any(m in data for m in MARKERS):
        found.append(f"{path} holds nbgrader's solution markers")
    if shipped is None and len(data) <= LINE_SEARCH_LIMIT:
        hits = {_normal(x) for x in data.decode("utf-8", errors="ignore").splitlines()} & lines
        found += [f"{path} holds the answer line {hit!r}" for hit in sorted(hits)[:3]]
    return found


def leaks(tree: Path, lines: set[str], keys: dict[str, str]) -> list[str]:
    """Every place in ``tree`` that holds a piece of the answer key, as readable strings.

    Every file is compared with the files of ``solutions/`` and ``gradertests/``
    (``keys``) and searched for nbgrader's markers, which only nbgrader's own files may
    name. Every file but those a third-party wheel shipped untouched
    (:func:`published_files`: the pinned releases of PyPI, which hold common lines such
    as ``A = np.asarray(A, dtype=float)`` by chance) is searched for the answer
    ``lines``. Symbolic links are not followed (a venv's ``lib64`` is one).
    """
    published = published_files(tree)
    found = []
    for folder, dirs, files in os.walk(tree):
        where = Path(folder)
        found += [f"a folder {where / d}" for d in dirs if d == "gradertests"]
        for name in files:
            path = where / name
            if path.is_symlink() or not path.is_file():
                continue
            data = path.read_bytes()
            found += _leaks_of(path, data, lines, keys, _shipped_by(path, data, published))
    return found


def _shipped_by(path: Path, data: bytes, published: dict) -> str | None:
    """The distribution that shipped ``path`` untouched, or None.

    pip compiles a wheel's modules as it installs them and lists the ``.pyc`` files in
    ``RECORD`` without a hash: one counts as shipped when its source does.
    """
    distribution, digest = published.get(path.resolve(), (None, None))
    if digest == record_digest(data):
        return distribution
    if distribution and not digest and path.suffix == ".pyc" and path.parent.name == "__pycache__":
        source = path.parent.parent / f"{path.name.split('.')[0]}.py"
        if source.is_file() and _shipped_by(source, source.read_bytes(), published):
            return distribution
    return None
