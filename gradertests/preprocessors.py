"""nbgrader preprocessors of the kit's own, for what nbgrader 0.9.6 leaves undone."""

from __future__ import annotations

from nbgrader.preprocessors import NbGraderPreprocessor

__all__ = ["DropEmptyNbgraderMetadata"]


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
