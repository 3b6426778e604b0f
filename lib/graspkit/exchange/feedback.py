"""Staff's release of feedback: each page reaches its own student and no one else.

nbgrader names a feedback page in the exchange's ``feedback`` folder by a hash of the
submission's secret (``submission_secret.txt``, written by the student's submit) and the
notebook's name; the student's fetch finds it by the secret in her own cache. The secret
is the student's to write, so :class:`SafeReleaseFeedback` refuses a page

- whose secret is missing or not what nbgrader's submit writes (128 hex digits: then
  page names cannot collide by concatenation either);
- whose secret is also the secret of another student's submission (in ``submitted/`` or
  ``feedback/`` of any assignment): one of them copied it, to overwrite or to read the
  other's page;
- whose page name is also the name of another page of the course (another student, or
  another assignment with a notebook of the same name).

The others are written ``0644`` into the ``0711`` feedback folder (reached by name only,
never listed) atomically: a temporary file in the same folder, renamed over the page.
After writing every acceptable page, a release that refused any ends with an error
listing them and exits non-zero.
"""

from __future__ import annotations

import glob
import os
import re
import tempfile
from collections import defaultdict
from dataclasses import dataclass
from fnmatch import fnmatch
from pathlib import Path

from nbgrader.exchange.default import ExchangeReleaseFeedback
from nbgrader.utils import notebook_hash

from .folders import FEEDBACK_MODE, ensure_folder
from .release import course_groups, ensure_course
from .submission import Refused, check_secret, read_small

__all__ = ["SafeReleaseFeedback"]

PAGE_MODE = 0o644


@dataclass(frozen=True)
class Page:
    """One feedback page of the course, with the secret of its submission."""

    student: str
    assignment: str
    notebook: str
    path: Path
    secret: str | None
    problem: str | None = None

    @property
    def name(self) -> str | None:
        """Its name in the exchange (None without a good secret)."""
        if self.secret is None:
            return None
        return notebook_hash(secret=self.secret, notebook_id=self.notebook) + ".html"


def read_secret(folder: Path) -> str:
    """The secret in ``folder/submission_secret.txt``; :class:`Refused` if bad or missing."""
    path = folder / "submission_secret.txt"
    return check_secret(read_small(path, f"{path} does not exist"), str(path))


class SafeReleaseFeedback(ExchangeReleaseFeedback):
    """nbgrader's release of feedback, so that each page reaches only its own student."""

    def init_dest(self):
        """Check the exchange, make its ``feedback`` folder ``0711``."""
        if self.coursedir.course_id == "":
            self.fail("No course id specified. Re-run with --course flag.")
        ensure_course(self, groupshared=self.coursedir.groupshared)
        self.course_path = os.path.join(self.root, self.coursedir.course_id)
        self.outbound_feedback_path = os.path.join(self.course_path, "feedback")
        self.dest_path = self.outbound_feedback_path
        group = 0o2060 if self.coursedir.groupshared else 0
        ensure_folder(
            Path(self.dest_path),
            FEEDBACK_MODE | group,
            shared=False,
            log=self.log,
            groups=course_groups(self.coursedir.groupshared),
        )

    def _pages(self, assignment: str) -> list[Page]:
        """The feedback pages of ``assignment`` ("*": every assignment) in the course."""
        coursedir = self.coursedir
        pattern = coursedir.format_path(coursedir.feedback_directory, "*", assignment)
        shape = re.compile(
            coursedir.format_path(
                coursedir.feedback_directory,
                "(?P<student>[^/]+)",
                "(?P<assignment>[^/]+)",
                escape=True,
            )
            + re.escape(os.sep)
            + r"(?P<notebook>[^/]+)\.html"
        )
        pages = []
        for html in sorted(glob.glob(os.path.join(pattern, "*.html"))):
            found = shape.fullmatch(html)
            if found is None:
                continue
            folder = Path(html).parent
            try:
                secret, problem = read_secret(folder), None
            except Refused as refused:
                secret, problem = None, str(refused)
            pages.append(Page(**found.groupdict(), path=Path(html), secret=secret, problem=problem))
        return pages

    def _secret_holders(self) -> dict[str, set[str]]:
        """Secret -> the students whose submissions (collected or with feedback) hold it."""
        holders = defaultdict(set)
        for step in (self.coursedir.submitted_directory, self.coursedir.feedback_directory):
            for folder in glob.glob(self.coursedir.format_path(step, "*", "*")):
                try:
                    secret = read_secret(Path(folder))
                except (Refused, OSError):
                    continue
                holders[secret].add(Path(folder).parent.name)
        return holders

    def _problem(self, page: Page, holders: dict, names: dict) -> str | None:
        """Why ``page`` must not be released, or None."""
        if page.problem:
            return page.problem
        others = holders.get(page.secret, set()) - {page.student}
        if others:
            return (
                f"its submission's secret is also in the submission of {', '.join(sorted(others))}"
                f": one of them wrote the other's submission_secret.txt"
            )
        owners = names[page.name] - {(page.student, page.assignment, page.notebook)}
        if owners:
            return f"its page name is also that of {sorted(owners)[0]}"
        return None

    def copy_files(self):
        """Write every acceptable page of the assignment; then report the refused ones."""
        excluded = set(filter(None, self.coursedir.student_id_exclude.split(",")))
        course = self._pages("*")
        names = defaultdict(set)
        for page in course:
            if page.name is not None:
                names[page.name].add((page.student, page.assignment, page.notebook))
        holders = self._secret_holders()
        wanted = self.coursedir.student_id or "*"
        refused = []
        for page in course:
            if page.assignment != self.coursedir.assignment_id or page.student in excluded:
                continue
            if not fnmatch(page.student, wanted):
                continue
            problem = self._problem(page, holders, names)
            if problem:
                refused.append(f"{page.path}: {problem}")
                self.log.error(f"REFUSED feedback {page.path}: {problem}")
                continue
            self._write(page)
        if refused:
            self.fail(
                f"refused {len(refused)} feedback page(s), not released (the others were): "
                + "; ".join(refused)
            )

    def _write(self, page: Page) -> None:
        target = os.path.join(self.dest_path, page.name)
        self.log.info(
            f"Releasing feedback for student '{page.student}' on assignment "
            f"'{self.coursedir.course_id}/{page.assignment}/{page.notebook}'"
        )
        handle, temporary = tempfile.mkstemp(dir=self.dest_path, prefix=".", suffix=".tmp")
        try:
            with os.fdopen(handle, "wb") as out, open(page.path, "rb") as source:
                out.write(source.read())
                os.fchmod(out.fileno(), PAGE_MODE)
            os.replace(temporary, target)
        except BaseException:
            if os.path.exists(temporary):
                os.unlink(temporary)
            raise
        self.log.info(f"Feedback released to: {target}")
