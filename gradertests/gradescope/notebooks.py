"""Notebook JSON read leniently: an upload may be anything, a broken file reads as empty.

Only what the autograder needs to tell notebooks apart and to name their tests:
the JSON of a file (``{}`` when it cannot be read), a cell's source, the nbgrader
cell ids of a notebook and the instructor notebook of an assignment. Grading itself
reads the submission with nbformat, in :mod:`gradertests.grading`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from gradertests.course.layout import REPO_ROOT, notebook_path

__all__ = ["cell_ids", "read_json", "solution_of", "source_of"]


def read_json(path: Path) -> Any:
    """The JSON in ``path``, or ``{}`` when it cannot be read or parsed.

    Parameters
    ----------
    path : path
        The file to read (bytes that are not UTF-8 are replaced, not fatal).

    Returns
    -------
    object
        The parsed JSON (any JSON value), or an empty dict.

    Examples
    --------
    >>> read_json(Path("/nonexistent/notebook.ipynb"))
    {}
    """
    try:
        return json.loads(Path(path).read_text(encoding="utf-8", errors="replace"))
    except (OSError, ValueError):
        return {}


def source_of(cell: dict) -> str:
    r"""A cell's source as one string (notebook JSON may hold it as a list of lines).

    Examples
    --------
    >>> source_of({"source": ["a = 1\n", "b = 2"]})
    'a = 1\nb = 2'
    >>> source_of({})
    ''
    """
    source = cell.get("source", "")
    return "".join(source) if isinstance(source, list) else str(source)


def _nbgrader_meta(cell: object) -> dict:
    """The ``nbgrader`` metadata of a cell, ``{}`` for anything malformed."""
    meta = cell.get("metadata") if isinstance(cell, dict) else None
    nbgrader = meta.get("nbgrader") if isinstance(meta, dict) else None
    return nbgrader if isinstance(nbgrader, dict) else {}


def cell_ids(notebook: object) -> set[str]:
    """The nbgrader ``grade_id`` of every cell that has one; malformed JSON gives none.

    Examples
    --------
    >>> cell_ids({"cells": [{"metadata": {"nbgrader": {"grade_id": "test_solve_lp"}}}, 7]})
    {'test_solve_lp'}
    >>> cell_ids(["not", "a", "notebook"])
    set()
    """
    cells = notebook.get("cells") if isinstance(notebook, dict) else None
    if not isinstance(cells, list):
        return set()
    ids = (_nbgrader_meta(cell).get("grade_id") for cell in cells)
    return {grade_id for grade_id in ids if isinstance(grade_id, str)}


def solution_of(assignment: str) -> dict:
    """The instructor notebook of ``assignment`` as JSON (``{}`` if it is missing)."""
    notebook = read_json(notebook_path(REPO_ROOT / "solutions", assignment))
    return notebook if isinstance(notebook, dict) else {}
