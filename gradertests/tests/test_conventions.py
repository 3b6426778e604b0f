"""The conventions page travels with every assignment, so a notebook's link to it works
in JupyterLab (whose root is the folder of the notebooks) and in a fetched copy."""

from __future__ import annotations

import re

import nbformat
import pytest
from jupyter_server.services.contents.filemanager import FileContentsManager

from gradertests.course.layout import REPO_ROOT, present_assignments

CONVENTIONS = REPO_ROOT / "docs" / "conventions.md"
LINK = re.compile(r"\]\(([^)]*conventions[^)]*)\)")


@pytest.mark.parametrize("assignment", present_assignments())
def test_the_intro_links_the_conventions_beside_the_notebook(assignment):
    for folder in ("solutions", "notebooks"):
        notebook = nbformat.read(REPO_ROOT / folder / assignment / f"{assignment}.ipynb", 4)
        intro = notebook.cells[0]
        assert intro.metadata["nbgrader"]["grade_id"] == "intro"
        assert LINK.findall(intro.source) == ["conventions.md"], f"{folder}/{assignment}"


@pytest.mark.parametrize("assignment", present_assignments())
def test_each_assignment_folder_holds_the_conventions(assignment):
    source = REPO_ROOT / "solutions" / assignment / "conventions.md"
    assert source.is_symlink() and source.resolve() == CONVENTIONS.resolve()
    release = REPO_ROOT / "notebooks" / assignment / "conventions.md"
    assert release.read_text() == CONVENTIONS.read_text(), "run `make release`"


@pytest.mark.parametrize("folder", ["notebooks", "solutions"])
def test_jupyterlab_serves_the_page_in_student_and_staff_mode(folder):
    contents = FileContentsManager(root_dir=str(REPO_ROOT / folder))
    for assignment in present_assignments():
        model = contents.get(f"{assignment}/conventions.md", content=True)
        assert model["type"] == "file" and model["content"] == CONVENTIONS.read_text()
