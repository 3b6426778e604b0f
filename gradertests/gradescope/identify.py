"""Which notebook of an upload to grade, and as which assignment.

The submitted notebook is the one ``.ipynb`` in the upload (subfolders too) named
``<assignment id>.ipynb``, or else the one whose nbgrader cell ids match one
assignment's. Only regular files count: a symbolic link in an upload is never
followed. When there is no notebook, or no way to tell which, :class:`SubmissionProblem`
says what to upload instead. Grading the notebook is :mod:`gradertests.gradescope.run`'s.
"""

from __future__ import annotations

import contextlib
import os
import stat
from dataclasses import dataclass
from pathlib import Path

from gradertests.course.layout import present_assignments
from gradertests.gradescope.notebooks import cell_ids, read_json, solution_of

__all__ = ["Identified", "SubmissionProblem", "identify"]

#: At most this many of the other files of an upload are named in a message.
LISTED_FILES = 10


class SubmissionProblem(Exception):
    """The submission cannot be graded; the message says what to upload instead."""


@dataclass(frozen=True)
class Identified:
    """The notebook to grade and its assignment; ``how`` says how it was recognised."""

    notebook: Path
    assignment: str
    how: str
    note: str = ""


def _signatures(assignments: list[str]) -> dict[str, set[str]]:
    """Each assignment's cell ids that no other assignment uses (intro, setup are shared)."""
    ids = {a: cell_ids(solution_of(a)) for a in assignments}
    return {a: ids[a] - set().union(*(ids[b] for b in ids if b != a)) for a in ids}


def _best_match(notebook: object, signatures: dict[str, set[str]]) -> str | None:
    """The one assignment sharing most cell ids with ``notebook``; None on none or a tie."""
    found = cell_ids(notebook)
    counts = {a: len(found & ids) for a, ids in signatures.items()}
    best = max(counts.values(), default=0)
    winners = [a for a, n in counts.items() if n == best]
    return winners[0] if best > 0 and len(winners) == 1 else None


def _regular_files(folder: Path) -> list[Path]:
    """The regular files under ``folder``; symbolic links (to files or folders) are not followed.

    An uploaded archive may hold links, and a link could point at anything in the
    container the grader can read, the instructor notebooks among them.
    """
    files = []
    for top, folders, names in os.walk(folder, followlinks=False):
        folders.sort()
        for name in names:
            path = Path(top, name)
            with contextlib.suppress(OSError):
                if stat.S_ISREG(path.lstat().st_mode):
                    files.append(path)
    return sorted(files)


def _notebooks(folder: Path) -> tuple[list[Path], list[str]]:
    """The notebooks of an upload and its other files (checkpoints, hidden folders left out)."""
    notebooks, others = [], []
    for path in _regular_files(folder) if folder.is_dir() else []:
        parts = path.relative_to(folder).parts
        if any(p.startswith(".") or p == "__MACOSX" for p in parts):
            continue
        (notebooks if path.suffix == ".ipynb" else others).append(path)
    return notebooks, [p.relative_to(folder).as_posix() for p in others]


def _listed(folder: Path, paths: list[Path]) -> str:
    return ", ".join(path.relative_to(folder).as_posix() for path in paths)


def _several(folder: Path, notebooks: list[Path]) -> SubmissionProblem:
    listed = _listed(folder, notebooks)
    return SubmissionProblem(f"Your submission holds several notebooks ({listed}); upload one.")


def _no_notebook(others: list[str], upload: str) -> SubmissionProblem:
    received = ", ".join(others[:LISTED_FILES]) + (" ..." if len(others) > LISTED_FILES else "")
    holds = f" (it holds: {received})" if others else " (it is empty)"
    return SubmissionProblem(
        f"No Jupyter notebook (.ipynb file) was found in your submission{holds}. "
        f"Upload your notebook, {upload}, as a .ipynb file."
    )


def _by_name(folder: Path, named: list[Path], signatures: dict[str, set[str]]) -> Identified:
    """The notebook named after an assignment, with a note if its cells say otherwise."""
    if len(named) > 1:
        raise _several(folder, named)
    notebook = named[0]
    content = _best_match(read_json(notebook), signatures)
    note = ""
    if content and content != notebook.stem:
        note = (
            f"Note: the cells of {notebook.name} look like those of {content}; "
            "check that you uploaded the right notebook."
        )
    return Identified(notebook, notebook.stem, "its file name", note)


def _by_cells(
    folder: Path,
    notebooks: list[Path],
    assignments: list[str],
    signatures: dict[str, set[str]],
    upload: str,
) -> Identified:
    """The one notebook whose cells are those of a graded assignment."""
    matches = [(nb, _best_match(read_json(nb), signatures)) for nb in notebooks]
    matched = [(nb, a) for nb, a in matches if a]
    ours = [(nb, a) for nb, a in matched if a in assignments]
    if len(ours) > 1:
        raise _several(folder, [nb for nb, _ in ours])
    if ours:
        return Identified(*ours[0], "its nbgrader cells")
    if matched:
        notebook, other = matched[0]
        raise SubmissionProblem(
            f"{notebook.name} is a notebook of {other}, but this Gradescope assignment "
            f"grades {', '.join(assignments)}. Upload {upload}."
        )
    raise SubmissionProblem(
        f"No notebook of this assignment was found: {_listed(folder, notebooks)} has none "
        f"of its graded cells. Upload {upload}, the notebook you worked in (cells keep their ids)."
    )


def identify(folder: Path, assignments: list[str]) -> Identified:
    """Find the submitted notebook in ``folder`` and the assignment it belongs to.

    A notebook named ``<assignment>.ipynb`` is taken first; otherwise the notebook
    whose nbgrader cell ids match one assignment's best. Exactly one notebook must be
    found either way.

    Parameters
    ----------
    folder : path
        Where Gradescope put the student's files.
    assignments : list of str
        The assignment ids the autograder grades.

    Returns
    -------
    Identified
        The notebook, its assignment and how it was recognised.

    Raises
    ------
    SubmissionProblem
        With a message for the student when there is no notebook or no way to tell.

    Examples
    --------
    >>> identify(Path("/nonexistent"), ["01_convex_optimization"])
    Traceback (most recent call last):
    ...
    gradertests.gradescope.identify.SubmissionProblem: No Jupyter notebook ... (it is empty)...
    """
    folder = Path(folder)
    upload = ", ".join(f"{a}.ipynb" for a in assignments)
    notebooks, others = _notebooks(folder)
    if not notebooks:
        raise _no_notebook(others, upload)
    signatures = _signatures(present_assignments())
    named = [nb for nb in notebooks if nb.stem in assignments]
    if named:
        return _by_name(folder, named, signatures)
    return _by_cells(folder, notebooks, assignments, signatures, upload)
