"""The lecture site: every walkthrough executed, solutions shown, nothing of the grader left."""

from __future__ import annotations

import html
import re

import nbformat
import pytest

from gradertests.course.layout import REPO_ROOT, notebook_path, present_assignments
from gradertests.course.lectures import (
    ClearRubrics,
    DropEmptyTestCells,
    ShowSolutions,
    build_lectures,
    title_of,
)

pytestmark = pytest.mark.xdist_group("lectures")

EMBEDDED_PNG = re.compile(r"<img\b[^>]*\bsrc=\"data:image/png;base64,")
SOLUTION_REGION = re.compile(r"### BEGIN SOLUTION\n(.*?)### END SOLUTION", re.S)
CONTENTS_BAR = re.compile(r'<nav\b[^>]*class="site-contents"[^>]*>.*?</nav>', re.S)
FORBIDDEN = ("HIDDEN TESTS", "gradertests", "Rubric", "BEGIN SOLUTION", "END SOLUTION")


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    target = tmp_path_factory.mktemp("lectures")
    lectures = build_lectures(target)
    return target, {lecture.assignment: lecture for lecture in lectures}


def _outputs(notebook):
    for cell in notebook.cells:
        yield from cell.get("outputs", [])


def _source(assignment):
    return nbformat.read(notebook_path(REPO_ROOT / "solutions", assignment), 4)


def test_index_links_every_walkthrough_under_its_heading(site):
    target, lectures = site
    page = (target / "index.html").read_text()
    assert "<title>graspkit lectures</title>" in page
    index = CONTENTS_BAR.split(page, 1)[1]
    assert list(lectures) == present_assignments()
    for assignment, lecture in lectures.items():
        assert lecture.page == target / f"{assignment}.html" and lecture.page.exists()
        assert f'href="{assignment}.html"' in index, f"{assignment} is not linked"
        assert lecture.title == title_of(_source(assignment))
        assert lecture.title in index


@pytest.mark.parametrize("assignment", present_assignments())
def test_every_figure_is_embedded_and_no_cell_failed(assignment, site):
    target, lectures = site
    lecture = lectures[assignment]
    page = lecture.page.read_text()
    images = [o for o in _outputs(lecture.notebook) if "image/png" in o.get("data", {})]
    assert len(EMBEDDED_PNG.findall(page)) == len(images)
    errors = [o for o in _outputs(lecture.notebook) if o.output_type == "error"]
    assert not errors, f"{assignment} raised {[o.ename for o in errors]}"
    assert "Traceback" not in page


def test_the_walkthroughs_draw_figures(site):
    _, lectures = site
    count = sum(
        "image/png" in o.get("data", {})
        for lecture in lectures.values()
        for o in _outputs(lecture.notebook)
    )
    assert count > 0, "no walkthrough drew a figure"


@pytest.mark.parametrize("assignment", present_assignments())
def test_pages_show_solutions_and_hold_no_hidden_test_or_rubric(assignment, site):
    target, lectures = site
    page = lectures[assignment].page.read_text()
    for marker in FORBIDDEN:
        assert marker not in page, f"the {assignment} page contains {marker!r}"
    shown = "\n".join(cell.source for cell in lectures[assignment].notebook.cells)
    for cell in _source(assignment).cells:
        for region in SOLUTION_REGION.findall(cell.source):
            for line in filter(None, (line.strip() for line in region.splitlines())):
                assert line in shown, f"solution line {line!r} is missing from the lecture"
    manual = [
        c
        for c in lectures[assignment].notebook.cells
        if c.cell_type == "markdown" and c.metadata.get("nbgrader", {}).get("solution")
    ]
    assert all(c.source.strip() for c in manual), "a model answer was cut away"


def _links(html_text, attribute):
    """The targets of the links that carry ``attribute`` (attributes in any order)."""
    anchors = re.findall(r"<a\b[^>]*>", html_text)
    return [re.search(r'href="([^"]+)"', a).group(1) for a in anchors if attribute in a]


def _pages(target):
    return ["index.html", *(f"{a}.html" for a in present_assignments()), "conventions.html"]


def test_math_is_typeset_by_the_mathjax_and_fonts_beside_the_pages(site):
    target, _ = site
    assert (target / "mathjax" / "output" / "chtml" / "fonts" / "woff-v2").is_dir()
    assert (target / "mathjax" / "output/chtml/fonts/woff-v2/MathJax_AMS-Regular.woff").exists()
    for name in _pages(target):
        page = (target / name).read_text()
        scripts = re.findall(r'<script[^>]*\bsrc="([^"]+)"', page)
        assert scripts == ["mathjax/config.js", "mathjax/tex-chtml-full.js"], (name, scripts)
        assert all((target / script).exists() for script in scripts)
        assert not re.search(r"""(?:src=|<link\b[^>]*href=|url\()\s*["']?(?:https?:)?//""", page)


def test_every_page_has_the_contents_bar_and_its_neighbours(site):
    target, _ = site
    pages = _pages(target)
    for i, name in enumerate(pages):
        page = (target / name).read_text()
        bars = CONTENTS_BAR.findall(page)
        assert len(bars) == 1, f"{name} has {len(bars)} contents bars"
        assert re.findall(r'href="([^"]+)"', bars[0]) == pages
        assert _links(bars[0], 'aria-current="page"') == [name]
        previous, following = _links(page, 'rel="prev"'), _links(page, 'rel="next"')
        assert previous == pages[i - 1 : i] if i else previous == []
        assert following == pages[i + 1 : i + 2]


def test_the_conventions_are_a_page_that_every_walkthrough_links(site):
    target, lectures = site
    page = (target / "conventions.html").read_text()
    source = (REPO_ROOT / "docs" / "conventions.md").read_text()
    for heading in re.findall(r"^#+ (.*)$", source, re.M):
        assert html.escape(heading, quote=False) in page, f"{heading!r} is missing"
    assert "<table>" in page, "the contact-model table should render as a table"
    for assignment, lecture in lectures.items():
        text = lecture.page.read_text()
        assert 'href="conventions.html"' in text, f"{assignment} does not link the page"
        assert 'href="conventions.md"' not in text


def _cell(cell_type, source, **nbgrader):
    make = nbformat.v4.new_code_cell if cell_type == "code" else nbformat.v4.new_markdown_cell
    cell = make(source)
    if nbgrader:
        cell.metadata["nbgrader"] = {"grade_id": "x", "schema_version": 3, **nbgrader}
    return cell


def _run(preprocessor, *cells):
    notebook = nbformat.v4.new_notebook(cells=list(cells))
    notebook, _ = preprocessor(enabled=True)(notebook, {})
    return notebook.cells


def test_show_solutions_removes_only_the_marker_lines():
    source = "def f(x):\n    ### BEGIN SOLUTION\n    return x\n    ### END SOLUTION\n"
    (cell,) = _run(ShowSolutions, _cell("code", source, solution=True))
    assert cell.source == "def f(x):\n    return x\n"


def test_clear_rubrics_keeps_the_model_answer():
    source = "The answer is $x$.\n\n---\n**Rubric (2 points).**\n- 1 point: something"
    (answer, other) = _run(
        ClearRubrics, _cell("markdown", source, solution=True, grade=True), _cell("markdown", "---")
    )
    assert answer.source == "The answer is $x$."
    assert other.source == "---"


def test_drop_empty_test_cells_keeps_visible_tests():
    kept = _run(
        DropEmptyTestCells,
        _cell("code", "# Hidden tests of f (3 points): ...\n", grade=True),
        _cell("code", "# Visible tests\nassert f(1) == 1", grade=True),
        _cell("code", "# a plain comment cell"),
    )
    assert [c.source for c in kept] == [
        "# Visible tests\nassert f(1) == 1",
        "# a plain comment cell",
    ]
