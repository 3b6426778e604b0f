"""A scratch course served by staff's ``make lab LAB_DIR=solutions``, with the formgrader.

Shared by the formgrader gate tests: the one that presses the buttons in Chromium
(``browser/test_formgrader_gates.py``) and the one that sends the buttons' requests
(``test_formgrader_gates.py``).
"""

from __future__ import annotations

import contextlib
import http.cookiejar
import json
import shutil
import sys
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import nbformat

from gradertests.course.config import exchange_root, load_config
from gradertests.course.layout import REPO_ROOT, Course
from gradertests.tests.browser.kit import Lab

#: An assignment whose release hands out answers of 03 and 04 (open until their due dates),
#: one that gives nothing away, and one whose release is edited before Generate.
EARLY, SAFE, EDITED = "05_contact_forces", "01_convex_optimization", "02_wrenches"
EDIT = "A note typed into the release by hand."


@contextlib.contextmanager
def staff_lab(root: Path) -> Iterator[tuple[Course, Lab]]:
    """A course at ``root`` (its own copy of ``solutions/`` and ``notebooks/``) and staff's Lab.

    The Lab is started as ``make lab LAB_DIR=solutions`` starts it, through
    :mod:`gradertests.course.lab` in staff mode, on a free loopback port.
    """
    shutil.copytree(REPO_ROOT / "solutions", root / "solutions")  # the Lab serves it itself
    course = Course.create(root)
    shutil.copytree(REPO_ROOT / "notebooks", root / "notebooks")
    launcher = [sys.executable, "-m", "gradertests.course.lab", "--course", str(root)]
    launcher += ["--mode", "staff", str(root / "solutions"), "--"]
    lab = Lab(root, launcher=launcher)
    try:
        lab.start(timeout=180)
        yield course, lab
    finally:
        lab.stop()


def edit_release(course: Course, assignment: str) -> Path:
    """Type :data:`EDIT` into the first cell of a release notebook; return its path."""
    path = course.path("notebooks", assignment)
    notebook = nbformat.read(path, as_version=4)
    notebook.cells[0].source += f"\n\n{EDIT}"
    nbformat.write(notebook, path)
    return path


def published(course: Course, assignment: str) -> bool:
    """Whether the exchange holds a release of ``assignment`` for students to fetch."""
    exchange = exchange_root(load_config(course.root))
    return (exchange / "graspkit" / "outbound" / assignment).exists()


def kept(course: Course, assignment: str) -> list[Path]:
    """The edited notebooks of ``assignment`` that a release moved to ``kept/``."""
    return sorted((course.root / "kept" / assignment).glob("*.ipynb"))


class Formgrader:
    """The formgrader's API as its buttons call it: a session with the xsrf cookie."""

    def __init__(self, lab: Lab) -> None:
        self.lab = lab
        self.cookies = http.cookiejar.CookieJar()
        self.opener = urllib.request.build_opener(urllib.request.HTTPCookieProcessor(self.cookies))
        self.opener.open(f"{lab.base}/formgrader/manage_assignments?token={lab.token}").read()

    def press(self, assignment: str, button: str) -> dict:
        """POST ``/formgrader/api/assignment/<id>/<button>`` as the page does; its JSON."""
        xsrf = next(cookie.value for cookie in self.cookies if cookie.name == "_xsrf")
        request = urllib.request.Request(
            f"{self.lab.base}/formgrader/api/assignment/{assignment}/{button}",
            data=b"",
            method="POST",
            headers={"X-XSRFToken": xsrf},
        )
        with self.opener.open(request, timeout=600) as answer:
            return json.loads(answer.read())
