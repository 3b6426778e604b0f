"""nbgrader preprocessors of the kit's own, for what nbgrader 0.9.6 leaves undone.

Every route that grades (``make grade``, Gradescope, and plain ``nbgrader autograde``
and ``generate_feedback`` through ``nbgrader_config.py``) uses them, so that what a
student's code shows or types can never be read as a grade or break a step for the
whole class.
"""

from __future__ import annotations

import functools
import traceback

import fastjsonschema
import jsonschema
import nbformat
from nbgrader import utils
from nbgrader.nbgraderformat import MetadataValidator, ValidationError
from nbgrader.nbgraderformat.common import BaseMetadataValidator
from nbgrader.preprocessors import CheckCellMetadata, ClearHiddenTests, NbGraderPreprocessor

from gradertests.course.markers import markers

__all__ = [
    "CheckCellMetadataOnce",
    "ClearHiddenTestsOfTestCells",
    "DropEmptyNbgraderMetadata",
    "NoScoresFromOutputs",
]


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


class _SchemaCheckedOnce(BaseMetadataValidator):
    """The schema step of nbgrader's metadata check, the schema itself checked once.

    nbgrader validates each cell's metadata with ``jsonschema.validate``, which checks
    the schema against the JSON Schema meta-schema every time; here the schema, checked
    once, is compiled with fastjsonschema (nbformat's fast validator), and only metadata it
    refuses is validated again with jsonschema, for nbgrader's own error. A cell of another schema
    version goes to nbgrader's own step, which says it is too old or too new.
    """

    def __init__(self) -> None:
        super().__init__()
        cls = jsonschema.validators.validator_for(self.schema)
        cls.check_schema(self.schema)
        self._cells = cls(self.schema)
        # nbformat's fast validator says yes or no; jsonschema finds nbgrader's error
        self._valid = fastjsonschema.compile(self.schema, use_default=False)

    def validate_cell(self, cell) -> None:
        """Validate the cell's nbgrader metadata against the prepared validators."""
        meta = cell.metadata.get("nbgrader")
        if meta is None or meta.get("schema_version", 0) != self.schema_version:
            return super().validate_cell(cell)
        try:
            self._valid(meta)
            return None
        except fastjsonschema.JsonSchemaException:
            pass
        error = jsonschema.exceptions.best_match(self._cells.iter_errors(meta))
        if error is not None:
            raise error
        return None


class _MetadataValidator(MetadataValidator, _SchemaCheckedOnce):
    """nbgrader's validator; its schema step (the ``super()`` call) is the one above.

    ``MetadataValidatorV3.validate_cell`` calls ``super().validate_cell`` for the schema
    and then checks grade ids, points and cell types; with this base order that call
    reaches :class:`_SchemaCheckedOnce`.
    """


@functools.cache
def _metadata_validator() -> _MetadataValidator:
    return _MetadataValidator()


class CheckCellMetadataOnce(CheckCellMetadata):
    """nbgrader's ``CheckCellMetadata`` with one validator per process (schema checked once)."""

    def preprocess(self, nb, resources):
        """Validate every cell's nbgrader metadata; raise nbgrader's error when one fails."""
        try:
            _metadata_validator().validate_nb(nb)
        except ValidationError:
            self.log.error(traceback.format_exc())
            msg = "Notebook failed to validate; the nbgrader metadata may be corrupted."
            self.log.error(msg)
            raise ValidationError(msg) from None
        return nb, resources
