"""Feedback pages a student understands, built by ``make grade`` and by plain nbgrader.

casey_partial, the partly wrong student of the demo class, hands in
``01_convex_optimization`` (one function right, two wrong, a written answer); the same
submission is graded once by ``make grade`` and once by ``nbgrader autograde`` +
``nbgrader generate_feedback``, and every test reads the pages of both routes.
"""

from __future__ import annotations

import html
import os
import re

import nbformat
import pytest

from gradertests.course.layout import Course
from gradertests.course.submissions import build_submission, graded_test_cells
from gradertests.fixtures import sample_class
from gradertests.grading import Limits, grade

pytestmark = pytest.mark.xdist_group("feedback")

ASSIGNMENT = "01_convex_optimization"
STUDENTS = ("casey_partial",)
WRITTEN = "answer_min_norm_qp"  # the written answer of 01, graded by hand
ROW = re.compile(
    r'<tr class="(?P<state>\w+)">\s*<td><a href="#(?P<grade_id>[^"]+)">(?P<name>[^<]*)</a></td>'
    r'\s*<td class="text-right">(?P<points>[^<]*)</td>\s*<td class="result">(?P<result>[^<]*)</td>'
)
EMBEDDED_PNG = re.compile(r"<img\b[^>]*\bsrc=\"data:image/png;base64,")
# What a page loads by itself (links a student may click are fine).
REMOTE = re.compile(
    r"""(?:\bsrc=|<link\b[^>]*\bhref=|url\(|@import)\s*["']?\s*(?:https?:)?//""", re.I
)


def _course(root) -> Course:
    course = Course.create(root)
    release = nbformat.read(course.generate_release(ASSIGNMENT), 4)
    solution = nbformat.read(course.path("solutions", ASSIGNMENT), 4)
    for submission in sample_class(ASSIGNMENT, graded_test_cells(solution)):
        if submission.student in STUDENTS:
            notebook = build_submission(release, solution, submission)
            course.submit(submission.student, ASSIGNMENT, notebook)
    return course


@pytest.fixture(scope="module")
def routes(tmp_path_factory):
    """The graded course of each route: ``make grade`` and plain nbgrader."""
    fast = _course(tmp_path_factory.mktemp("make-grade"))
    grade(fast.root, [ASSIGNMENT], jobs=2, limits=Limits(cell_seconds=60, notebook_seconds=600))
    plain = _course(tmp_path_factory.mktemp("plain-nbgrader"))
    plain.autograde(ASSIGNMENT)
    plain.generate_feedback(ASSIGNMENT)
    return {"make grade": fast, "nbgrader": plain}


ROUTES = ["make grade", "nbgrader"]


def _page(course: Course, student: str) -> str:
    return course.path("feedback", ASSIGNMENT, student).read_text(encoding="utf-8")


def _rows(page: str) -> dict[str, dict[str, str]]:
    table = page[page.index('id="questions"') : page.index("</table>")]
    return {m["grade_id"]: m.groupdict() for m in ROW.finditer(table)}


def _graded_cells(course: Course) -> dict[str, float]:
    solution = nbformat.read(course.path("solutions", ASSIGNMENT), 4)
    cells = {}
    for cell in solution.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("grade"):
            cells[meta["grade_id"]] = float(meta.get("points", 0))
    return cells


def _stderr_line(course: Course, student: str, grade_id: str) -> str:
    notebook = nbformat.read(course.path("autograded", ASSIGNMENT, student), 4)
    (cell,) = [
        c for c in notebook.cells if c.metadata.get("nbgrader", {}).get("grade_id") == grade_id
    ]
    text = "".join(o.text for o in cell.outputs if o.get("name") == "stderr")
    return text.strip().splitlines()[0]


@pytest.mark.parametrize("route", ROUTES)
def test_the_table_has_one_row_per_question_with_points(route, routes):
    course = routes[route]
    graded = _graded_cells(course)
    scored = [g for g, points in graded.items() if points > 0]
    visible = [g for g, points in graded.items() if points == 0]
    assert visible, "01 should have visible (0-point) test cells"
    for student in STUDENTS:
        page = _page(course, student)
        rows = _rows(page)
        assert list(rows) == scored, f"{route}, {student}: rows {list(rows)}"
        assert "Test cell" not in page
        for grade_id in visible:
            assert f'href="#{grade_id}"' not in page, f"{grade_id} is listed as a question"
        assert rows["test_solve_lp"]["name"] == "Exercise 1: solve_lp"
        assert rows["test_solve_lp"]["points"] == "3.0 / 3.0"


@pytest.mark.parametrize("route", ROUTES)
def test_each_row_says_passed_or_the_checks_reason(route, routes):
    course = routes[route]
    scores = course.scores(ASSIGNMENT)
    for student in STUDENTS:
        rows = _rows(_page(course, student))
        for grade_id, row in rows.items():
            cell = scores[student][grade_id]
            if grade_id == WRITTEN:
                continue
            if cell.score == cell.max_score:
                assert (row["state"], row["result"]) == ("passed", "passed"), (student, row)
            else:
                reason = _stderr_line(course, student, grade_id)
                assert reason.endswith(".") and grade_id.removeprefix("test_") in reason
                assert row["state"] == "failed"
                assert row["result"] == html.escape(reason, quote=False), (student, row)
    casey = _rows(_page(course, "casey_partial"))
    assert [r["state"] for r in casey.values()] == ["passed", "failed", "failed", "pending"]


@pytest.mark.parametrize("route", ROUTES)
def test_a_written_answer_awaits_hand_grading(route, routes):
    course = routes[route]
    for student in STUDENTS:
        assert course.scores(ASSIGNMENT)[student][WRITTEN].needs_manual_grade
        page = _page(course, student)
        row = _rows(page)[WRITTEN]
        assert (row["state"], row["result"]) == ("pending", "awaiting hand grading")
        assert row["name"] == "Exercise 4: why the closed form"
        assert "Awaiting hand grading (2.0 points)" in page
        assert "2.0 of these points are for written answers that await hand grading." in page


@pytest.mark.parametrize("route", ROUTES)
def test_pages_fetch_nothing_and_embed_the_students_figures(route, routes):
    course = routes[route]
    for student in STUDENTS:
        page = _page(course, student)
        assert not REMOTE.findall(page), f"{route}, {student}: {REMOTE.findall(page)[:3]}"
        assert "<script src=" not in page, "the page must not load a script from anywhere"
        assert "window.MathJax" in page and "MathJax" in page
        assert len(EMBEDDED_PNG.findall(page)) >= 1, f"{route}, {student}: no figure"


def test_a_hand_grade_replaces_awaiting(routes):
    from nbgrader.api import Gradebook

    course = routes["nbgrader"]

    def hand_grade(score):  # as the formgrader saves a score
        with Gradebook(course.gradebook_url()) as gradebook:
            written = gradebook.find_grade(WRITTEN, ASSIGNMENT, ASSIGNMENT, "casey_partial")
            written.manual_score = score
            written.needs_manual_grade = score is None
            gradebook.db.commit()

    hand_grade(1.5)
    try:  # pages into another folder, so the other tests keep theirs
        course.nbgrader(
            "generate_feedback",
            ASSIGNMENT,
            "--force",
            "--CourseDirectory.feedback_directory=graded",
        )
    finally:
        hand_grade(None)
    page = (
        course.root / "graded" / "casey_partial" / ASSIGNMENT / f"{ASSIGNMENT}.html"
    ).read_text()
    row = _rows(page)[WRITTEN]
    assert (row["points"], row["state"], row["result"]) == ("1.5 / 2.0", "graded", "graded by hand")
    assert "await hand grading" not in page and "Awaiting" not in page


def test_the_formgrader_button_makes_the_same_page_and_keeps_its_grading_view(routes):
    from nbconvert import HTMLExporter
    from nbgrader.apps import NbGraderAPI
    from nbgrader.coursedir import CourseDirectory
    from traitlets.config.loader import PyFileConfigLoader

    course = routes["nbgrader"]
    config = PyFileConfigLoader("nbgrader_config.py", path=str(course.root)).load_config()
    page = course.path("feedback", ASSIGNMENT, "casey_partial")
    page.unlink()
    api = NbGraderAPI(
        coursedir=CourseDirectory(config=config, root=str(course.root)), config=config
    )
    here = os.getcwd()
    os.chdir(course.root)
    try:  # what Formgrader > Manage Submissions > Generate Feedback calls
        result = api.generate_feedback(ASSIGNMENT, "casey_partial", force=True)
    finally:
        os.chdir(here)
    assert result["success"], result.get("error")
    rows = _rows(page.read_text(encoding="utf-8"))
    assert [r["state"] for r in rows.values()] == ["passed", "failed", "failed", "pending"]
    grading_view = HTMLExporter(config=config, template_name="formgrade").template.filename
    assert "nbgrader" in grading_view and "formgrade" in grading_view


def _offline_browser():
    if not os.path.exists("/usr/bin/chromium"):
        pytest.skip("no /usr/bin/chromium")
    pytest.importorskip("playwright.sync_api")
    os.environ["PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD"] = "1"
    from gradertests.tests.browser.kit import CHROMIUM, CHROMIUM_ARGS

    return CHROMIUM, CHROMIUM_ARGS


def test_math_is_typeset_with_the_network_off(routes):
    chromium, args = _offline_browser()
    from playwright.sync_api import sync_playwright

    page_file = routes["make grade"].path("feedback", ASSIGNMENT, "casey_partial")
    blocked = []
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(
            executable_path=str(chromium), headless=True, args=args
        )
        try:
            page = browser.new_page()

            def only_files(route):
                if route.request.url.startswith(("file:", "data:")):
                    route.continue_()
                else:
                    blocked.append(route.request.url)
                    route.abort()

            page.route("**/*", only_files)
            page.goto(page_file.as_uri())
            page.wait_for_selector("mjx-container svg", timeout=30_000)
            count = page.locator("mjx-container").count()
            errors = page.locator("mjx-merror").count()
        finally:
            browser.close()
    assert blocked == []
    assert count > 10 and errors == 0


@pytest.mark.parametrize("embed_images", [False, True])
def test_pages_share_rendered_text_but_each_embeds_its_own_images(embed_images, tmp_path):
    import base64

    from gradertests.grading.feedback import FeedbackExporter

    exporter = FeedbackExporter(embed_images=embed_images)
    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("![plot](fig.png)")])
    for student, image in (("ana", b"ana's figure"), ("ben", b"ben's figure")):
        folder = tmp_path / student
        folder.mkdir()
        (folder / "fig.png").write_bytes(image)
        page, _ = exporter.from_notebook_node(notebook, {"metadata": {"path": str(folder)}})
        embedded = base64.b64encode(image).decode()
        assert (embedded in page) == embed_images, student
        assert ('src="fig.png"' in page) != embed_images, student
