"""The browser tests' fixtures: one JupyterLab server and one Chromium per module, a fresh
page per test (see :mod:`gradertests.tests.browser.kit`)."""

from __future__ import annotations

import shutil

import pytest

from gradertests.course.layout import REPO_ROOT
from gradertests.tests.browser.kit import (
    CHROMIUM,
    CHROMIUM_ARGS,
    SECONDS,
    Lab,
    _explorer_notebook,
    sync_playwright,
)


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    root = tmp_path_factory.mktemp("student-seat")
    for folder in ("notebooks", "solutions"):
        shutil.copytree(REPO_ROOT / folder, root / folder)
    _explorer_notebook(root / "scratch" / "explorer.ipynb")
    server = Lab(root)
    try:
        server.start()
        yield server
    finally:
        server.stop()


@pytest.fixture(scope="module")
def browser():
    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(
            executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS
        )
        try:
            yield chromium
        finally:
            chromium.close()


@pytest.fixture
def page(browser, lab):
    """A fresh browser context (no cookies, no storage) for each test."""
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    page = context.new_page()
    page.set_default_timeout(30 * SECONDS)
    try:
        yield page
    finally:
        context.close()
