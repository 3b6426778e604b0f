"""The formgrader's Release and Generate buttons, pressed in Chromium on staff's ``make lab
LAB_DIR=solutions``: nothing is published early and no edited release is lost."""

from __future__ import annotations

import pytest

from gradertests.course.release import is_generated
from gradertests.tests.browser.kit import MARKS, SECONDS, Page, screenshot_on_failure
from gradertests.tests.formgrader_course import (
    EARLY,
    EDIT,
    EDITED,
    SAFE,
    edit_release,
    kept,
    published,
    staff_lab,
)

pytestmark = MARKS


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    with staff_lab(tmp_path_factory.mktemp("formgrader-browser")) as (course, lab):
        yield course, lab


def _press(page: Page, assignment: str, column: str) -> tuple[str, str]:
    """Press a row's button (the link in its ``column`` cell); the modal's id and text."""
    row = page.locator("tr", has=page.locator("td.name", has_text=assignment))
    row.locator(f"td.{column} a").click()
    modal = page.locator("#success-modal, #error-modal")
    modal.wait_for(timeout=300 * SECONDS)
    kind, text = modal.get_attribute("id"), modal.inner_text()
    modal.locator(".modal-footer button").click()
    modal.wait_for(state="detached")
    return kind, text


def test_the_buttons_go_through_the_kits_gates(browser, served):
    course, lab = served
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    page = context.new_page()
    page.set_default_timeout(60 * SECONDS)
    try:
        with screenshot_on_failure(page, lab, "formgrader-gates"):
            page.goto(f"{lab.base}/formgrader/manage_assignments?token={lab.token}")
            page.locator("td.name", has_text=EARLY).wait_for()

            kind, text = _press(page, EARLY, "release")
            assert kind == "error-modal" and "open until" in text, text
            assert not published(course, EARLY)
            kind, text = _press(page, SAFE, "release")
            assert kind == "success-modal", text
            assert published(course, SAFE)

            release = edit_release(course, EDITED)
            kind, text = _press(page, EDITED, "assign")
            assert kind == "success-modal" and "KEPT" in text, text
            [moved] = kept(course, EDITED)
            assert EDIT in moved.read_text()
            assert is_generated(release) and EDIT not in release.read_text()
    finally:
        context.close()
