"""The browser tests' kit: JupyterLab on loopback, Debian's Chromium through Playwright.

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
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import nbformat
import pytest

from gradertests.course.layout import REPO_ROOT
from gradertests.tests.servers import free_port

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


def why_no_browser() -> str | None:
    """Why the browser tests cannot run here, or None when they can."""
    if not CHROMIUM.exists():
        return "no /usr/bin/chromium (apt-get install chromium; .ci/run installs it)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "the playwright package is missing (pip install -e '.[dev]')"
    return None


#: Every browser test module's marks: one xdist group, skipped where there is no browser.
MARKS = [
    pytest.mark.xdist_group("browser"),
    pytest.mark.skipif(why_no_browser() is not None, reason=str(why_no_browser())),
]

os.environ["PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD"] = "1"
try:
    from playwright.sync_api import Page, sync_playwright
    from playwright.sync_api import TimeoutError as PlaywrightTimeout
except ImportError:  # the tests are skipped (MARKS); the names stay importable
    Page = PlaywrightTimeout = sync_playwright = None


class Lab:
    """A JupyterLab server on 127.0.0.1 serving a scratch folder.

    With a ``launcher`` (a command line that ends in ``--`` and takes JupyterLab's
    arguments after it, such as ``python -m gradertests.course.lab ... --``) the server is
    started through it, and it serves the folder the launcher names.
    """

    def __init__(self, root: Path, launcher: list[str] | None = None) -> None:
        self.root = root
        self.launcher = launcher
        self.port = free_port()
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
