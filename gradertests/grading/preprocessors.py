"""nbgrader preprocessors of the kit's own, for what nbgrader 0.9.6 leaves undone.

Every route that grades (``make grade``, Gradescope, and plain ``nbgrader autograde``
and ``generate_feedback`` through ``nbgrader_config.py``) uses them, so that what a
student's code shows or types can never be read as a grade or break a step for the
whole class.
"""

from __future__ import annotations

import functools

import nbformat
from nbgrader import utils
from nbgrader.preprocessors import ClearHiddenTests, NbGraderPreprocessor

from gradertests.course.markers import markers

__all__ = ["DropEmptyNbgraderMetadata", "NoScoresFromOutputs", "ClearHiddenTestsOfTestCells"]


def _is_test_cell(cell) -> bool:
    """An autograder test cell: graded, not an answer (its source comes from ``solutions/``)."""
    return utils.is_grade(cell) and not utils.is_solution(cell)


class DropEmptyNbgraderMetadata(NbGraderPreprocessor):
    """Remove the empty ``nbgrader`` metadata that ``DeduplicateIds`` leaves on duplicates.

    ``DeduplicateIds`` keeps one copy of a duplicated graded cell and empties the
    metadata of the others; ``OverwriteCells`` with ``add_missing_cells`` then fails
    on a cell whose ``nbgrader`` metadata has no ``grade_id``. Without the empty
    dictionary the duplicate is an ordinary cell, as intended.
    """

    def preprocess_cell(self, cell, resources, cell_index):
        """Drop ``metadata.nbgrader`` when it is empty."""
        if "nbgrader" in cell.metadata and not cell.metadata["nbgrader"]:
            del cell.metadata["nbgrader"]
        return cell, resources


class NoScoresFromOutputs(NbGraderPreprocessor):
    """Keep what a test cell displays from counting as its score; runs before ``SaveAutoGrades``.

    nbgrader reads the first ``execute_result`` of a test cell as its score: a number
    as partial credit (and a number above the cell's points fails the whole run), any
    other value as full credit, even when the check's failure follows it. The kit's
    checks display nothing and give no partial credit, so a result shown in a test cell
    came from the student's code: it is kept as ``display_data`` (shown, never scored).
    In a cell with hidden tests, displayed outputs are left out altogether: they were
    made by the student's function while it ran on the hidden inputs, which they may show.
    """

    @functools.cached_property
    def _begin_hidden(self) -> str:
        return markers(self.config).begin_hidden

    def preprocess_cell(self, cell, resources, cell_index):
        """Turn results into displays in test cells; drop displays in hidden-test cells."""
        if cell.cell_type != "code" or not _is_test_cell(cell):
            return cell, resources
        hidden = self._begin_hidden in cell.source
        outputs = []
        for output in cell.outputs:
            if output.output_type in {"execute_result", "display_data"}:
                if hidden:
                    continue
                output = nbformat.v4.new_output(
                    "display_data", data=output.get("data", {}), metadata=output.get("metadata", {})
                )
            outputs.append(output)
        cell.outputs = outputs
        return cell, resources


class ClearHiddenTestsOfTestCells(ClearHiddenTests):
    """nbgrader's ``ClearHiddenTests``, applied to autograder test cells only.

    nbgrader's own step also reads every other cell, and stops the feedback of the
    whole class when a student has typed the hidden-test markers (even as a comment)
    into an answer cell. Hidden tests only ever come from ``solutions/`` into test
    cells, so the other cells are the student's own text and stay as they are.
    """

    def preprocess_cell(self, cell, resources, cell_index):
        """Remove the hidden-test region of a test cell; leave any other cell alone."""
        if not _is_test_cell(cell):
            return cell, resources
        return super().preprocess_cell(cell, resources, cell_index)
