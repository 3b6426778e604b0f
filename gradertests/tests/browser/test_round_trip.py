"""The round trip plays one student through a real nbgrader exchange: a scratch course
publishes 01 (``gradertests.course.publish``, as ``make publish``), JupyterLab runs in student
mode (``gradertests.course.lab``, as ``make lab``), the student fetches 01 from the Assignment
List, writes ``solve_lp`` (with a print of their own), runs all cells, validates and
submits; staff collect, run ``make grade`` and release the feedback; the student fetches
it and the page is opened. Screenshots of every step go to ``build/browser/round-trip/``.
The Assignment List is nbgrader's ``#released_assignments_list``,
``#fetched_assignments_list`` and ``#submitted_assignments_list``, whose ``.list_item``
rows carry the Fetch, Submit and Fetch Feedback buttons.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys

import nbformat
import pytest

from gradertests.course.layout import REPO_ROOT
from gradertests.tests.browser.kit import (
    ASSIGNMENT,
    MARKS,
    PANEL,
    SECONDS,
    Lab,
    Page,
    error_names,
    open_notebook,
    run_all_cells,
    screenshot_on_failure,
    validate,
)

pytestmark = MARKS


# --- the round trip: fetch, work, validate, submit; collect, grade; fetch feedback ---------

SHOTS = REPO_ROOT / "build" / "browser" / "round-trip"
STUDENT_PRINT = "my solve_lp was called"


def _shot(page: Page, name: str) -> None:
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SHOTS / f"{name}.png"), full_page=True)


def _my_solve_lp() -> str:
    """The instructor's solve_lp without the solution markers, with a print of my own."""
    solution = nbformat.read(REPO_ROOT / "solutions" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb", 4)
    ids = [c.metadata.get("nbgrader", {}).get("grade_id") for c in solution.cells]
    source = solution.cells[ids.index("solve_lp")].source
    source = source.replace("### BEGIN SOLUTION", f'print("{STUDENT_PRINT}")')
    return source.replace("    ### END SOLUTION\n", "").replace("### END SOLUTION", "") + "\n"


@pytest.fixture(scope="module")
def student_course(tmp_path_factory):
    """A scratch course with 01 published, and JupyterLab for its student (``make lab``)."""
    from gradertests.course.layout import Course
    from gradertests.course.publish import publish

    course = Course.create(tmp_path_factory.mktemp("course"))
    shutil.copytree(REPO_ROOT / "notebooks" / ASSIGNMENT, course.root / "notebooks" / ASSIGNMENT)
    publish(ASSIGNMENT, course=course.root)
    launcher = [sys.executable, "-m", "gradertests.course.lab", "--course", str(course.root)]
    launcher += ["--mode", "student", str(course.root / "work"), "--"]
    server = Lab(course.root, launcher=launcher)
    try:
        server.start(timeout=180)
        yield course, server
    finally:
        server.stop()


def _assignment_list(page: Page) -> None:
    page.get_by_role("menuitem", name="Nbgrader", exact=True).click()
    page.get_by_role("menuitem", name="Assignment List", exact=True).click()
    page.locator("#released_assignments_list").wait_for()


def test_a_student_round_trip_through_the_exchange(browser, student_course):
    course, lab = student_course
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    page = context.new_page()
    page.set_default_timeout(60 * SECONDS)
    try:
        with screenshot_on_failure(page, lab, "round-trip"):
            _round_trip(page, course, lab)
    finally:
        context.close()


def _round_trip(page: Page, course, lab: Lab) -> None:
    page.goto(f"{lab.base}/lab?reset&token={lab.token}")
    _assignment_list(page)
    released = page.locator("#released_assignments_list .list_item", has_text=ASSIGNMENT)
    released.get_by_role("button", name="Fetch").click()
    fetched = page.locator("#fetched_assignments_list .list_item", has_text=ASSIGNMENT)
    fetched.get_by_role("button", name="Submit").wait_for()
    _shot(page, "1-fetched")
    mine = course.root / "work" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb"
    assert mine.exists(), "Fetch should copy the assignment into the student's folder"

    open_notebook(page, lab, f"{ASSIGNMENT}/{ASSIGNMENT}.ipynb")
    answer = page.locator(f"{PANEL} .jp-CodeCell", has_text="def solve_lp").first
    answer.locator(".cm-content").click()
    page.keyboard.press("Control+a")
    page.keyboard.insert_text(_my_solve_lp())
    page.keyboard.press("Escape")
    page.keyboard.press("Control+s")
    page.locator(".jp-mod-dirty").wait_for(state="detached")
    assert STUDENT_PRINT in mine.read_text(), "the answer was not saved"

    run_all_cells(page, timeout=240)
    _shot(page, "2-run-all")
    prompts = page.locator(f"{PANEL} .jp-CodeCell .jp-InputPrompt").all_inner_texts()
    assert re.fullmatch(r"\[\d+\]:", prompts[-1].strip()), "Run All did not reach the last cell"
    assert set(error_names(page)) == {"NotImplementedError"}
    visible = page.locator(f"{PANEL} .jp-CodeCell", has_text="Visible tests of solve_lp on").first
    output = visible.locator(".jp-OutputArea").inner_text()
    assert STUDENT_PRINT in output, "the student's own print should show in the visible test"
    assert "Visible tests of solve_lp passed." in output

    kind, text = validate(page, timeout=240)
    _shot(page, "3-validated")
    assert kind == "validation-failed" and "solve_qp" in text, text

    _assignment_list(page)
    fetched.get_by_role("button", name="Submit").click()
    submitted = page.locator("#submitted_assignments_list .list_item", has_text=ASSIGNMENT)
    submitted.wait_for()
    _shot(page, "4-submitted")

    course.nbgrader("collect", ASSIGNMENT, "--update")  # make collect ID=...
    graded = subprocess.run(
        [
            "make",
            "--no-print-directory",
            "-o",
            ".venv/.installed",
            "grade",
            f"COURSE={course.root}",
        ],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert graded.returncode == 0, graded.stdout + graded.stderr
    student = next(iter(course.scores(ASSIGNMENT)))
    scores = course.scores(ASSIGNMENT)[student]
    assert scores["test_solve_lp"].score == scores["test_solve_lp"].max_score > 0
    assert scores["test_solve_qp"].score == 0
    course.nbgrader("release_feedback", ASSIGNMENT)  # make release-feedback ID=...

    page.locator("#refresh_assignments_list").click()
    submitted.get_by_text("feedback available to fetch").wait_for()
    submitted.get_by_role("button", name="Fetch Feedback").click()
    submitted.get_by_text("view feedback").wait_for()
    pages = list((course.root / "work" / ASSIGNMENT / "feedback").glob(f"*/{ASSIGNMENT}.html"))
    assert len(pages) == 1, pages
    _shot(page, "5-feedback-fetched")

    relative = pages[0].relative_to(course.root / "work").as_posix()
    page.goto(f"{lab.base}/files/{relative}?token={lab.token}")
    body = page.locator("body").inner_text()
    _shot(page, "6-feedback-page")
    assert "solve_lp" in body and "check_solve_lp" not in body, "no hidden tests in feedback"
    # What nbgrader's own page shows today: a score line per graded cell.
    assert re.search(r"test_solve_lp.*?Score: 3(\.0)? / 3(\.0)?", body, re.S), body[:2000]
    # The kit's question table on top: solve_lp passed with its points, solve_qp failed
    # with the check's one-sentence reason, the written answer (left blank) not answered.
    rows = {
        row.locator("td").first.inner_text().strip(): row.inner_text()
        for row in page.locator("#questions tbody tr").all()
    }
    lp = next(text for name, text in rows.items() if name.endswith("solve_lp"))
    assert "3.0 / 3.0" in lp and "passed" in lp, rows
    qp = next(text for name, text in rows.items() if name.endswith("solve_qp"))
    assert "solve_qp" in qp and "passed" not in qp, rows
    written = next(text for name, text in rows.items() if "closed form" in name)
    assert "0.0 / 2.0" in written and "not answered" in written, rows
