"""The student's seat: JupyterLab in a real browser, driven as a student would drive it.

JupyterLab runs on 127.0.0.1 (a free port, a token, no browser of its own) in a copy of
``notebooks/`` and ``solutions/``; Debian's Chromium, headless, is driven through the
``playwright`` package (never a browser Playwright downloads). The test opens the 01
release and the 01 solution by their ``lab/tree/...`` URLs, runs every cell from the
menu (Run > Run All Cells), waits for the kernel to be idle, reads the outputs in the
page, and presses nbgrader's Validate button, reading its result dialog. A screenshot of
a failure lands next to the test's temporary files.

How the page is read: :mod:`gradertests.tests.browser.kit`.
"""

from __future__ import annotations

import re

import pytest

from gradertests.tests.browser.kit import (
    ASSIGNMENT,
    MARKS,
    PANEL,
    SECONDS,
    error_names,
    open_notebook,
    run_all_cells,
    screenshot_on_failure,
    validate,
)

pytestmark = MARKS


def test_release_notebook_fails_only_with_not_implemented(page, lab):
    with screenshot_on_failure(page, lab, "release"):
        open_notebook(page, lab, f"notebooks/{ASSIGNMENT}/{ASSIGNMENT}.ipynb")
        run_all_cells(page)
        names = error_names(page)
        assert names, "the tests of the unwritten exercises should fail"
        assert set(names) == {"NotImplementedError"}, f"the release raises {names}"
        prompts = page.locator(f"{PANEL} .jp-CodeCell .jp-InputPrompt").all_inner_texts()
        assert re.fullmatch(r"\[\d+\]:", prompts[-1].strip()), "Run All stopped early"
        kind, text = validate(page)
        assert kind == "validation-failed", text
        assert "NotImplementedError" in text


def test_solution_notebook_runs_clean_draws_and_validates(page, lab):
    with screenshot_on_failure(page, lab, "solution"):
        open_notebook(page, lab, f"solutions/{ASSIGNMENT}/{ASSIGNMENT}.ipynb")
        run_all_cells(page)
        assert error_names(page) == []
        prompts = page.locator(f"{PANEL} .jp-CodeCell .jp-InputPrompt").all_inner_texts()
        assert all(re.fullmatch(r"\[\d+\]:", p.strip()) for p in prompts), prompts
        figures = page.locator(f"{PANEL} .jp-OutputArea-output img")
        assert figures.count() >= 1, "the solution should draw its figures"
        kind, text = validate(page)
        assert kind == "validation-success", text


def test_explorer_redraws_when_a_slider_moves(page, lab):
    with screenshot_on_failure(page, lab, "explorer"):
        open_notebook(page, lab, "scratch/explorer.ipynb")
        run_all_cells(page)
        assert error_names(page) == []
        slider = page.locator(f"{PANEL} .widget-slider").first
        slider.wait_for()
        figure = page.locator(f"{PANEL} .jp-OutputArea-output img").last
        figure.wait_for()
        before = figure.get_attribute("src")
        readout = slider.locator(".widget-readout")
        assert readout.inner_text().strip() == "0.50"
        slider.locator(".noUi-handle").first.focus()
        page.keyboard.press("ArrowRight")
        page.wait_for_function(
            """([panel, before]) => {
                const images = document.querySelectorAll(panel + ' .jp-OutputArea-output img');
                const last = images[images.length - 1];
                return last && last.getAttribute('src') !== before;
            }""",
            arg=[PANEL, before],
            timeout=30 * SECONDS,
        )
        assert readout.inner_text().strip() == "0.55"


@pytest.mark.parametrize("folder", ["notebooks", "solutions"])
def test_conventions_link_opens_the_page_in_jupyterlab(page, lab, folder):
    with screenshot_on_failure(page, lab, f"conventions-{folder}"):
        page.goto(lab.url(f"{folder}/{ASSIGNMENT}/{ASSIGNMENT}.ipynb"))
        # JupyterLab resolves the href of a relative link; the text stays the file's name.
        link = page.locator(f"{PANEL} .jp-RenderedMarkdown a", has_text="conventions.md")
        link.first.wait_for(timeout=60 * SECONDS)
        link.first.click()
        tab = page.locator(".lm-TabBar-tab", has_text="conventions.md")
        tab.first.wait_for()
        page.get_by_text("graspkit conventions").filter(visible=True).first.wait_for()
        assert page.get_by_text("Could not find path").count() == 0
