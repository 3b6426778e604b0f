"""The student's seat: JupyterLab in a real browser, driven as a student would drive it.

JupyterLab runs on 127.0.0.1 (a free port, a token, no browser of its own) in a copy of
``notebooks/`` and ``solutions/``; Debian's Chromium, headless, is driven through the
``playwright`` package (never a browser Playwright downloads). The test opens the 01
release and the 01 solution by their ``lab/tree/...`` URLs, runs every cell from the
menu (Run > Run All Cells), waits for the kernel to be idle, reads the outputs in the
page, and presses nbgrader's Validate button, reading its result dialog. A screenshot of
a failure lands next to the test's temporary files.

The round trip plays one student through a real nbgrader exchange: a scratch course
publishes 01 (``gradertests.course.publish``, as ``make publish``), JupyterLab runs in student
mode (``gradertests.course.lab``, as ``make lab``), the student fetches 01 from the Assignment
List, writes ``solve_lp`` (with a print of their own), runs all cells, validates and
submits; staff collect, run ``make grade`` and release the feedback; the student fetches
it and the page is opened. Screenshots of every step go to ``build/browser/round-trip/``.
The Assignment List is nbgrader's ``#released_assignments_list``,
``#fetched_assignments_list`` and ``#submitted_assignments_list``, whose ``.list_item``
rows carry the Fetch, Submit and Fetch Feedback buttons.

Where the page is read (JupyterLab 4, nbgrader 0.9, ipywidgets 8):

- the notebook shown is ``.jp-NotebookPanel:not(.lm-mod-hidden)``; its toolbar holds the
  execution indicator ``.jp-Notebook-ExecutionIndicator[data-status]`` and nbgrader's
  Validate button (a ``jp-button`` of class ``validate-button``);
- the kernel is ready when the status bar's ``.jp-StatusBar-TextItem`` reads
  ``<kernel name> | Idle``;
- a run is over when the indicator says ``idle`` and no ``.jp-InputPrompt`` shows ``[*]``;
- outputs are ``.jp-OutputArea-output``; an error is a ``data-mime-type`` of
  ``application/vnd.jupyter.stderr`` holding ``Traceback``, whose exception name is the
  first word of its header line; figures are ``img`` elements in output areas;
- Validate answers in a ``.jp-Dialog`` titled "Validation Results" whose
  ``.jp-Dialog-body`` has the class ``validation-failed`` or ``validation-success``;
- an ipywidgets slider is ``.widget-slider``: its handle ``.noUi-handle`` takes arrow keys.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import nbformat
import pytest

from gradertests.course.layout import REPO_ROOT

pytestmark = pytest.mark.xdist_group("browser")

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
ASSIGNMENT = "01_convex_optimization"
PANEL = ".jp-NotebookPanel:not(.lm-mod-hidden)"
SECONDS = 1000  # Playwright counts milliseconds
# A fresh user's settings, but for two: no news pop-up (the machine is offline), and every
# cell kept in the page (JupyterLab 4 otherwise leaves cells scrolled out of view unrendered).
LAB_SETTINGS = {
    "apputils-extension/notification": '{"fetchNews": "false", "checkForUpdates": false}',
    "notebook-extension/tracker": '{"windowingMode": "none"}',
}


def _why_no_browser() -> str | None:
    if not CHROMIUM.exists():
        return "no /usr/bin/chromium (apt-get install chromium; .ci/run installs it)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "the playwright package is missing (pip install -e '.[dev]')"
    return None


if _why_no_browser():
    pytest.skip(_why_no_browser(), allow_module_level=True)

os.environ["PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD"] = "1"
from playwright.sync_api import Page, sync_playwright  # noqa: E402
from playwright.sync_api import TimeoutError as PlaywrightTimeout  # noqa: E402


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class Lab:
    """A JupyterLab server on 127.0.0.1 serving a scratch folder.

    With a ``launcher`` (a command line that ends in ``--`` and takes JupyterLab's
    arguments after it, such as ``python -m gradertests.course.lab ... --``) the server is
    started through it, and it serves the folder the launcher names.
    """

    def __init__(self, root: Path, launcher: list[str] | None = None) -> None:
        self.root = root
        self.launcher = launcher
        self.port = _free_port()
        self.token = secrets.token_hex(16)
        self.base = f"http://127.0.0.1:{self.port}"
        self.log = root / "jupyterlab.log"
        self.process: subprocess.Popen | None = None

    def start(self, timeout: float = 60.0) -> None:
        settings = self.root / ".lab-settings"
        for plugin, value in LAB_SETTINGS.items():
            path = settings / "@jupyterlab" / f"{plugin}.jupyterlab-settings"
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(value)
        env = dict(os.environ)
        env.pop("MPLBACKEND", None)  # the kernel's inline backend draws the figures
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO_ROOT), env.get("PYTHONPATH")]))
        env["JUPYTER_CONFIG_DIR"] = str(self.root / ".jupyter-config")
        env["JUPYTER_RUNTIME_DIR"] = str(self.root / ".jupyter-runtime")
        arguments = [
            "--no-browser",
            "--ip=127.0.0.1",
            f"--port={self.port}",
            f"--IdentityProvider.token={self.token}",
            f"--LabApp.user_settings_dir={settings}",
            f"--LabApp.workspaces_dir={self.root / '.lab-workspaces'}",
        ]
        if self.launcher is None:
            jupyter = str(Path(sys.executable).parent / "jupyter")
            root = f"--ServerApp.root_dir={self.root}"
            command = [jupyter, "lab", "--allow-root", root, *arguments]
        else:
            command = [*self.launcher, *arguments]
        with self.log.open("w") as log:
            self.process = subprocess.Popen(
                command, cwd=self.root, env=env, stdout=log, stderr=subprocess.STDOUT
            )
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"JupyterLab exited early:\n{self.log.read_text()[-3000:]}")
            with contextlib.suppress(OSError):
                url = f"{self.base}/api/status?token={self.token}"
                with urllib.request.urlopen(url, timeout=2) as answer:
                    if answer.status == 200:
                        return
            time.sleep(0.25)
        raise RuntimeError(f"JupyterLab did not answer in {timeout} s; see {self.log}")

    def stop(self) -> None:
        if self.process is None or self.process.poll() is not None:
            return
        self.process.terminate()
        try:
            self.process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait(timeout=15)

    def url(self, path: str) -> str:
        return f"{self.base}/lab/tree/{path}?reset&token={self.token}"


def _explorer_notebook(path: Path) -> None:
    """A small notebook that calls the cone explorer with stand-in edge functions."""
    setup = "from graspkit.explorers import cone_explorer\nimport numpy as np"
    edges = (
        "def square_edges(mu, n):\n"
        "    # a stand-in: four edges whatever n is\n"
        "    return np.array([[mu, 0, -mu, 0], [0, mu, 0, -mu], [1.0, 1, 1, 1]])"
    )
    notebook = nbformat.v4.new_notebook(
        cells=[
            nbformat.v4.new_markdown_cell("# An explorer in the browser"),
            nbformat.v4.new_code_cell(setup),
            nbformat.v4.new_code_cell(edges),
            nbformat.v4.new_code_cell("cone_explorer(square_edges)"),
        ],
        metadata={
            "kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"}
        },
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(notebook, path)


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


@contextlib.contextmanager
def screenshot_on_failure(page: Page, lab: Lab, name: str):
    """Save a screenshot of the page into the scratch folder when the block fails."""
    try:
        yield
    except BaseException:
        shot = lab.root / f"failure-{name}.png"
        with contextlib.suppress(Exception):
            page.screenshot(path=str(shot), full_page=True)
        print(f"screenshot: {shot}; JupyterLab log: {lab.log}")
        raise


def open_notebook(page: Page, lab: Lab, path: str) -> None:
    """Open a notebook by its URL and wait until its kernel is idle."""
    page.goto(lab.url(path))
    page.locator(f"{PANEL} .jp-Notebook .jp-Cell").first.wait_for(timeout=60 * SECONDS)
    ready = re.compile(r"^(?!No Kernel).*\| Idle$")
    page.locator(".jp-StatusBar-TextItem", has_text=ready).wait_for(timeout=60 * SECONDS)


def run_all_cells(page: Page, timeout: float = 90) -> None:
    """Run > Run All Cells, then wait until the kernel is idle with nothing queued."""
    for attempt in range(3):  # on a loaded machine the menu may open late: open it again
        page.get_by_role("menuitem", name="Run", exact=True).click()
        item = page.locator(".lm-Menu").get_by_text("Run All Cells", exact=True)
        try:
            item.click(timeout=20 * SECONDS)
            break
        except PlaywrightTimeout:
            if attempt == 2:
                raise
            page.keyboard.press("Escape")
    page.wait_for_function(
        """(panel) => {
            const root = document.querySelector(panel);
            if (!root) return false;
            const indicator = root.querySelector('.jp-Notebook-ExecutionIndicator');
            const prompts = [...root.querySelectorAll('.jp-InputPrompt')].map(e => e.textContent);
            return indicator && indicator.dataset.status === 'idle'
                && !prompts.some(p => p.includes('*'))
                && prompts.some(p => /\\[\\d+\\]/.test(p));
        }""",
        arg=PANEL,
        timeout=timeout * SECONDS,
    )


def error_names(page: Page) -> list[str]:
    """The exception names of the error outputs shown in the notebook."""
    texts = page.locator(
        f"{PANEL} .jp-OutputArea-output[data-mime-type='application/vnd.jupyter.stderr']"
    ).all_inner_texts()
    names = []
    for text in texts:
        if "Traceback" in text:
            header = next(line for line in text.splitlines() if "Traceback" in line)
            names.append(header.split()[0])
    return names


def validate(page: Page, timeout: float = 90) -> tuple[str, str]:
    """Press nbgrader's Validate button; return the result's class and text, close the dialog."""
    page.locator(f"{PANEL} .jp-Toolbar .validate-button").click()
    dialog = page.locator(".jp-Dialog")
    dialog.get_by_text("Validation Results").wait_for(timeout=timeout * SECONDS)
    kinds = ("validation-failed", "validation-success", "validation-changed", "validation-passed")
    body = dialog.locator(", ".join(f".jp-Dialog-body.{kind}" for kind in kinds))
    body.wait_for(timeout=timeout * SECONDS)
    kind = next(k for k in kinds if k in body.get_attribute("class").split())
    text = body.inner_text()
    dialog.locator(".jp-mod-accept").click()
    dialog.wait_for(state="detached")
    return kind, text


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


# The lecture site, opened from disk with every request that is not a file refused.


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
