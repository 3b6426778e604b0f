"""The lecture site in a real browser, opened from disk with every request that is not a
file refused: its math is typeset with its own TeX fonts and its navigation resolves."""

from __future__ import annotations

import pytest

from gradertests.course.layout import REPO_ROOT
from gradertests.tests.browser.kit import ASSIGNMENT, MARKS, SECONDS, Page

pytestmark = MARKS


@pytest.fixture(scope="module")
def lecture_site(tmp_path_factory):
    from gradertests.course.lectures import build_lectures

    target = tmp_path_factory.mktemp("lectures")
    build_lectures(target, [ASSIGNMENT])
    return target


@pytest.fixture
def offline_page(browser):
    """A page that may load files only; every refused or failed request is recorded."""
    context = browser.new_context(viewport={"width": 1200, "height": 900})
    page = context.new_page()
    page.set_default_timeout(30 * SECONDS)
    page.refused, page.failed = [], []

    def only_files(route):
        if route.request.url.startswith(("file:", "data:")):
            route.continue_()
        else:
            page.refused.append(route.request.url)
            route.abort()

    page.route("**/*", only_files)
    page.on("requestfailed", lambda request: page.failed.append(request.url))
    page.on("response", lambda r: r.status >= 400 and page.failed.append(f"{r.status} {r.url}"))
    try:
        yield page
    finally:
        context.close()


def _loaded_fonts(page: Page) -> list[str]:
    """The families of the web fonts the page loaded, once its fonts have settled."""
    return page.evaluate(
        """async () => {
            await document.fonts.ready;
            return [...document.fonts].filter(f => f.status === 'loaded').map(f => f.family);
        }"""
    )


def test_lecture_math_is_typeset_offline_with_its_tex_fonts(offline_page, lecture_site):
    page = offline_page
    page.goto((lecture_site / f"{ASSIGNMENT}.html").as_uri())
    page.locator("mjx-container").first.wait_for()
    assert page.locator("mjx-merror").count() == 0
    # \mathbb{R} is drawn from MathJax's AMS font (blackboard bold), not a fallback letter.
    reals = page.locator("mjx-container mjx-c.TEX-A").first
    reals.wait_for()
    fonts = _loaded_fonts(page)
    assert "MJXTEX-A" in [f.strip("'\"") for f in fonts], fonts
    assert "MJXTEX" in [f.strip("'\"") for f in fonts], fonts
    shots = REPO_ROOT / "build" / "screenshots"
    shots.mkdir(parents=True, exist_ok=True)
    reals.locator("xpath=ancestor::p[1]").screenshot(path=str(shots / "lecture-reals.png"))
    assert page.refused == [] and page.failed == []


def test_lecture_site_navigation_resolves_offline(offline_page, lecture_site):
    page = offline_page
    page.goto((lecture_site / "index.html").as_uri())
    bar = page.locator("nav.site-contents")
    titles = bar.locator("a").all_inner_texts()
    assert titles[0] == "Contents" and titles[-1] == "Conventions" and len(titles) == 3
    bar.get_by_role("link", name="Conventions").click()
    page.get_by_role("heading", name="graspkit conventions").wait_for()
    assert page.url.endswith("/conventions.html")
    page.locator('a[rel="prev"]').click()
    page.wait_for_url(f"**/{ASSIGNMENT}.html")
    page.locator("mjx-container").first.wait_for()
    page.locator("a[href='conventions.html']", has_text="conventions.md").click()
    page.wait_for_url("**/conventions.html")
    page.locator('a[rel="prev"]').click()
    page.locator('a[rel="prev"]').click()
    page.wait_for_url("**/index.html")
    page.locator('a[rel="next"]').click()
    page.wait_for_url(f"**/{ASSIGNMENT}.html")
    assert page.refused == [] and page.failed == []
