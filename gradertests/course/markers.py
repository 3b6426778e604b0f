r"""The markers of a source notebook, in one place, read from nbgrader's own settings.

nbgrader finds a solution region by a line containing ``ClearSolutions.begin_solution_delimeter``
and a hidden-test region by one containing ``ClearHiddenTests.begin_test_delimeter``; a course
may change either in ``nbgrader_config.py``. Every part of the kit that reads those regions
(the grader, Gradescope, the lecture site, the sample submissions, the feedback pages) asks
:func:`markers` for them, so a course that changes them changes them everywhere.

The kit adds two conventions of its own, also kept here:

- a hidden test region holds one *thin call*, ``from gradertests.<topic> import check_<f>``
  then ``check_<f>(<f>, seed=N)`` (:data:`HIDDEN_CALL`);
- a written answer's rubric starts at a line ``---`` followed by ``**Rubric`` (:data:`RUBRIC`).

Examples
--------
>>> m = markers()
>>> m.begin_hidden, m.end_solution
('BEGIN HIDDEN TESTS', 'END SOLUTION')
>>> m.hidden_region("x = 1\n### BEGIN HIDDEN TESTS\ncheck(f)\n### END HIDDEN TESTS\n")
'check(f)\n'
>>> m.without_solution_markers("### BEGIN SOLUTION\nx = 1\n### END SOLUTION")
'x = 1'
>>> strip_rubric("An answer.\n\n---\n**Rubric** (2 points): ...")
'An answer.'
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass

__all__ = [
    "HIDDEN_CALL",
    "RUBRIC",
    "Markers",
    "grade_id",
    "is_answer_cell",
    "is_test_cell",
    "markers",
    "strip_rubric",
]

#: The thin hidden call: groups topic, function, argument and seed.
HIDDEN_CALL = re.compile(
    r"from gradertests\.(\w+) import check_(\w+)\s+check_\2\((\w+), seed=(\d+)\)\s*$"
)
#: A written answer's rubric, from its ``---`` line to the end of the cell.
RUBRIC = re.compile(r"^[ \t]*---[ \t]*\n\*\*Rubric.*\Z", re.M | re.S)


@dataclass(frozen=True)
class Markers:
    """The four delimiters of nbgrader's regions (a line containing one is a marker line)."""

    begin_solution: str
    end_solution: str
    begin_hidden: str
    end_hidden: str

    @functools.cached_property
    def _hidden(self) -> re.Pattern:
        begin, end = re.escape(self.begin_hidden), re.escape(self.end_hidden)
        return re.compile(rf"^[^\n]*{begin}[^\n]*\n(.*?)^[^\n]*{end}[^\n]*(?:\n|\Z)", re.M | re.S)

    def hidden_region(self, source: str) -> str | None:
        """The text between the hidden-test marker lines of ``source``, or None."""
        match = self._hidden.search(source)
        return match.group(1) if match else None

    def without_hidden_tests(self, source: str) -> str:
        """``source`` with its hidden-test region, marker lines included, removed."""
        return self._hidden.sub("", source)

    def without_solution_markers(self, source: str) -> str:
        """``source`` without its solution marker lines (what lies between them stays)."""
        lines = source.split("\n")
        keep = [line for line in lines if not self.is_solution_marker(line)]
        return "\n".join(keep)

    def is_solution_marker(self, line: str) -> bool:
        """Whether ``line`` opens or closes a solution region, as nbgrader reads it."""
        return self.begin_solution in line or self.end_solution in line


def markers(config=None) -> Markers:
    """The delimiters nbgrader uses under ``config`` (a traitlets ``Config``; default: nbgrader's).

    Examples
    --------
    >>> from traitlets.config import Config
    >>> c = Config()
    >>> c.ClearSolutions.begin_solution_delimeter = "BEGIN ANSWER"
    >>> markers(c).begin_solution
    'BEGIN ANSWER'
    """
    return _from_config(config) if config is not None else _defaults()


@functools.cache
def _defaults() -> Markers:
    return _from_config(None)


def _from_config(config) -> Markers:
    from nbgrader.preprocessors import ClearHiddenTests, ClearSolutions

    options = {} if config is None else {"config": config}
    solutions, hidden = ClearSolutions(**options), ClearHiddenTests(**options)
    return Markers(
        solutions.begin_solution_delimeter,
        solutions.end_solution_delimeter,
        hidden.begin_test_delimeter,
        hidden.end_test_delimeter,
    )


def strip_rubric(text: str) -> str:
    """A written answer without its rubric (see :data:`RUBRIC`), trailing space removed."""
    return RUBRIC.sub("", text).rstrip()


def _nbgrader(cell) -> dict:
    """A cell's nbgrader metadata; ``{}`` when it has none, or none that is a mapping."""
    metadata = cell.get("metadata") if isinstance(cell, dict) else None
    found = metadata.get("nbgrader") if isinstance(metadata, dict) else None
    return found if isinstance(found, dict) else {}


def grade_id(cell) -> str | None:
    """The cell's nbgrader ``grade_id``, or None."""
    return _nbgrader(cell).get("grade_id")


def is_answer_cell(cell) -> bool:
    """Whether the cell is one a student answers in (nbgrader ``solution``)."""
    return bool(_nbgrader(cell).get("solution"))


def is_test_cell(cell) -> bool:
    """Whether the cell is an autograder test cell (graded code, not an answer)."""
    meta = _nbgrader(cell)
    return cell.get("cell_type") == "code" and bool(meta.get("grade")) and not meta.get("solution")
