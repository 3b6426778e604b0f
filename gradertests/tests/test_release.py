"""The release is what nbgrader makes from the solutions, and it gives nothing away."""

from __future__ import annotations

import json
import re

import nbformat
import pytest

from gradertests.course.layout import REPO_ROOT, present_assignments
from gradertests.course.release import generate_releases

SOLUTION_REGION = re.compile(r"### BEGIN SOLUTION\n(.*?)### END SOLUTION", re.S)
HIDDEN_REGION = re.compile(r"### BEGIN HIDDEN TESTS\n(.*?)### END HIDDEN TESTS", re.S)
# Lines too generic to prove a leak when they appear in the release.
GENERIC = re.compile(r"^(return\b.*|constraints = \[\]|[)\]}]+|else:|try:|pass)$")


def _read(kind, assignment):
    return nbformat.read(REPO_ROOT / kind / assignment / f"{assignment}.ipynb", 4)


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory):
    target = tmp_path_factory.mktemp("release")
    generate_releases(target)
    return target


@pytest.mark.xdist_group("release")  # one regeneration of every release, on one worker
@pytest.mark.parametrize("assignment", present_assignments())
def test_committed_release_is_what_nbgrader_makes_now(assignment, regenerated):
    fresh = json.loads((regenerated / assignment / f"{assignment}.ipynb").read_text())
    committed = json.loads(
        (REPO_ROOT / "notebooks" / assignment / f"{assignment}.ipynb").read_text()
    )
    assert committed == fresh, "notebooks/ is out of date: run `make release` and commit it"


def _secret_lines(solution):
    """Every meaningful line of the solution regions, hidden tests and rubric/model answers."""
    lines = set()
    for cell in solution.cells:
        meta = cell.metadata.get("nbgrader", {})
        regions = SOLUTION_REGION.findall(cell.source) + HIDDEN_REGION.findall(cell.source)
        if cell.cell_type == "markdown" and meta.get("solution"):
            regions.append(cell.source)
        for region in regions:
            for line in region.splitlines():
                line = line.strip()
                if len(line) > 12 and not GENERIC.match(line):
                    lines.add(line)
    return lines


@pytest.mark.parametrize("assignment", present_assignments())
def test_release_holds_no_solution_hidden_test_or_rubric(assignment):
    solution, release = _read("solutions", assignment), _read("notebooks", assignment)
    text = "\n".join(cell.source for cell in release.cells)
    for marker in (
        "BEGIN SOLUTION",
        "HIDDEN TESTS",
        "MARK SCHEME",
        "gradertests",
        "Rubric",
        "seed=",
    ):
        assert marker not in text, f"the release contains {marker!r}"
    secrets = _secret_lines(solution)
    assert secrets, "no solution text found to look for"
    leaked = sorted(line for line in secrets if line in text)
    assert not leaked, f"the release leaks {leaked[:5]}"


@pytest.mark.parametrize("kind", ["solutions", "notebooks"])
@pytest.mark.parametrize("assignment", present_assignments())
def test_notebooks_committed_clean_with_nbgrader_metadata(kind, assignment):
    notebook = _read(kind, assignment)
    nbformat.validate(notebook)
    ids = []
    for cell in notebook.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, "commit without outputs"
        meta = cell.metadata.get("nbgrader")
        if meta is not None:
            assert meta["schema_version"] == 3 and meta["grade_id"]
            ids.append(meta["grade_id"])
            if kind == "notebooks" and (meta["grade"] or meta["solution"] or meta["locked"]):
                assert "checksum" in meta, f"{meta['grade_id']} has no checksum in the release"
    assert len(ids) == len(set(ids)), "grade_id values must be unique"
    solution_ids = [
        c.metadata["nbgrader"]["grade_id"]
        for c in _read("solutions", assignment).cells
        if "nbgrader" in c.metadata
    ]
    assert ids == solution_ids


@pytest.mark.parametrize("assignment", present_assignments())
def test_stated_total_and_weights_match_cell_metadata(assignment):
    notebook = _read("solutions", assignment)
    points = {
        c.metadata["nbgrader"]["grade_id"]: c.metadata["nbgrader"]["points"]
        for c in notebook.cells
        if c.metadata.get("nbgrader", {}).get("grade")
    }
    intro = notebook.cells[0].source
    total = re.search(r"\*\*total\*\*\s*\|[^|]*\|\s*\*\*(\d+)\*\*", intro)
    assert total, "the introduction must state the total in its points table"
    assert int(total.group(1)) == sum(points.values())
    for cell in notebook.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("grade") and meta.get("points") and not meta.get("solution"):
            function = meta["grade_id"].removeprefix("test_")
            row = re.search(rf"`{function}`\s*\|\s*(\d+)", intro)
            assert row and int(row.group(1)) == meta["points"], f"weight of {function} not stated"
