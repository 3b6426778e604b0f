"""Staff's collect: take each student's newest submission that is what it claims to be.

:class:`SafeCollect` is nbgrader's ``collect`` (same options: ``--update``,
``--before-duedate``, ``--student``), except that it refuses, with an error naming the
entry and the reason, any inbound entry

- whose name is not one nbgrader's submit makes, or is of a student that has no unix user;
- that is not a folder owned (``lstat``) by the student its name claims, or holds anything
  but regular files and folders owned by that student (links are never followed:
  :func:`~graspkit.exchange.entry.copy_entry`);
- beyond the limits: nbgrader's ``CourseDirectory.max_file_size`` and ``max_dir_size``
  (kilobytes) and :attr:`SafeCollect.max_files`, :attr:`SafeCollect.max_depth`;
- whose ``timestamp.txt`` is missing or differs from its name, or which was changed
  (``st_ctime``, which no user can set) more than :attr:`SafeCollect.max_submit_seconds`
  after the time it claims (a back-dated entry, or one edited after it was submitted);
- whose ``submission_secret.txt`` is missing or not what nbgrader's submit writes.

A refused entry is never copied, and never replaces a submission: each entry is copied
into a hidden folder beside ``submitted/<student>/<assignment>`` and moved in place only
once all of it passed. When a student's newest entry is refused, her newest earlier one
that passes (and is newer than what was collected before) is taken. Copies get
staff-only modes (folders ``0700``, files ``0600``; with :attr:`SafeCollect.staff_group`,
that group and ``2770``/``0660``, as the course's staff-only records). After every
acceptable entry is collected, a collect that refused any ends with an error listing
them and exits non-zero
(:attr:`SafeCollect.fail_on_refusal`). The owner is always checked:
``CollectApp.check_owner`` is not read.
"""

from __future__ import annotations

import grp
import os
import secrets
import shutil
import time
from datetime import UTC
from fnmatch import fnmatch
from pathlib import Path

from nbgrader.api import Gradebook, MissingEntry
from nbgrader.exchange.default import ExchangeCollect
from nbgrader.utils import parse_utc
from traitlets import Bool, Float, Integer, Unicode, default

from .entry import Limits, copy_entry, student_uid
from .folders import COURSE_MODE, INBOUND_MODE, UnsafeFolder, check_folder
from .release import course_groups
from .submission import EntryName, Refused, check_secret, entry_name, read_small

SECRET_FILE = "submission_secret.txt"

__all__ = ["SafeCollect"]


class SafeCollect(ExchangeCollect):
    """nbgrader's collect, refusing any inbound entry a student could have forged."""

    max_files = Integer(
        1000, help="The most files and folders one inbound entry may hold; more is refused."
    ).tag(config=True)
    max_depth = Integer(
        10, help="The most nested folders one inbound entry may hold; deeper is refused."
    ).tag(config=True)
    max_submit_seconds = Float(
        600.0,
        help="How long after the time an inbound entry claims (its name, timestamp.txt) "
        "anything in it may have last changed (st_ctime). nbgrader's submit takes seconds; "
        "an entry changed later was back-dated or edited after it was submitted. Raise it "
        "when the exchange is on a network filesystem whose clock differs.",
    ).tag(config=True)
    staff_group = Unicode(
        help="The unix group of staff that reads and writes collected submissions (folders "
        "2770, files 0660); empty: the owner's only (0700/0600). Default: the course's "
        "c.GraspkitCourse.staff_group, the one place a course names its staff group.",
    ).tag(config=True)

    @default("staff_group")
    def _course_staff_group(self) -> str:
        return self.config.get("GraspkitCourse", {}).get("staff_group", "")

    fail_on_refusal = Bool(
        True,
        help="End a collect that refused an entry with an error (exit status 1), after "
        "collecting every acceptable one; else only log the refusals.",
    ).tag(config=True)

    def init_src(self):
        """Check the course's folders, read the inbound entry names, order them."""
        if self.coursedir.course_id == "":
            self.fail("No course id specified. Re-run with --course flag.")
        self.course_path = os.path.join(self.root, self.coursedir.course_id)
        self.inbound_path = os.path.join(self.course_path, "inbound")
        if not os.path.isdir(self.inbound_path):
            self.fail(f"Course not found: {self.inbound_path}")
        try:
            groups = course_groups(self.coursedir.groupshared)
            check_folder(Path(self.course_path), COURSE_MODE, shared=False, groups=groups)
            check_folder(Path(self.inbound_path), INBOUND_MODE, shared=True, groups=groups)
        except UnsafeFolder as unsafe:
            self.fail(f"not collecting from an unsafe exchange: {unsafe}")
        self.refused: list[tuple[str, str]] = []
        with Gradebook(self.coursedir.db_url, self.coursedir.course_id) as gradebook:
            try:
                self.duedate = gradebook.find_assignment(self.coursedir.assignment_id).duedate
            except MissingEntry:
                self.duedate = None
        self.src_records = {
            student: self._in_turn(entries) for student, entries in self._entries().items()
        }

    def _entries(self) -> dict[str, list[EntryName]]:
        """The well-named entries of this assignment, by the student they claim."""
        wanted = self.coursedir.student_id or "*"
        entries: dict[str, list[EntryName]] = {}
        for name in sorted(os.listdir(self.inbound_path)):
            parts = name.split("+")
            if name.startswith(".") or parts[1:2] != [self.coursedir.assignment_id]:
                continue
            if not fnmatch(parts[0], wanted):
                continue
            try:
                entry = entry_name(name)
            except Refused as refused:
                self._refuse(name, refused)
                continue
            entries.setdefault(entry.student, []).append(entry)
        return entries

    def _in_turn(self, entries: list[EntryName]) -> list[EntryName]:
        """The order to try a student's entries in: nbgrader's choice first."""
        newest = sorted(entries, key=lambda entry: entry.timestamp, reverse=True)
        if self.duedate is None or not self.before_duedate:
            return newest
        in_time = [entry for entry in newest if entry.timestamp <= self.duedate]
        return in_time + [entry for entry in newest if entry not in in_time]

    def init_dest(self):
        """Nothing to prepare: each student's folder is made when it is collected."""

    def copy_files(self):
        """Collect each student's first acceptable entry, then report the refused ones."""
        if not self.src_records:
            self.log.warning(
                f"No submissions of '{self.coursedir.assignment_id}' for course "
                f"'{self.coursedir.course_id}' to collect"
            )
        for student, entries in sorted(self.src_records.items()):
            self._collect(student, entries)
        if self.refused:
            summary = "; ".join(f"{name}: {reason}" for name, reason in self.refused)
            message = (
                f"refused {len(self.refused)} inbound entr"
                f"{'y' if len(self.refused) == 1 else 'ies'} of {self.inbound_path} "
                f"(nothing of them was collected): {summary}. A refused entry stays in the "
                f"exchange; to stop this message, move it aside as the course's owner "
                f"(mv {self.inbound_path}/NAME {self.inbound_path}/.refused-NAME) or as root"
            )
            if self.fail_on_refusal:
                self.fail(message)
            self.log.error(message)

    def _collect(self, student: str, entries: list[EntryName]) -> None:
        assignment = self.coursedir.assignment_id
        dest = Path(
            self.coursedir.format_path(self.coursedir.submitted_directory, student, assignment)
        )
        for entry in entries:
            if dest.is_dir() and not self._replaces(entry, dest):
                return
            try:
                staged = self._stage(entry, dest)
            except Refused as refused:
                self._refuse(entry.name, refused)
                continue
            verb = "Updating" if dest.is_dir() else "Collecting"
            self.log.info(f"{verb} submission: {student} {assignment} ({entry.name})")
            self._install(staged, dest)
            return

    def _replaces(self, entry: EntryName, dest: Path) -> bool:
        """Whether ``entry`` replaces the submission in ``dest``, by nbgrader's rule."""
        existing = self.coursedir.get_existing_timestamp(str(dest))
        if self.update and (existing is None or entry.timestamp > existing):
            return True
        if self.before_duedate and existing != entry.timestamp:
            return True
        what = (
            "No newer submission to collect"
            if self.update
            else ("Submission already exists, use --update to update")
        )
        self.log.info(f"{what}: {entry.student} {self.coursedir.assignment_id}")
        return False

    def _refuse(self, name: str, reason: Refused) -> None:
        self.refused.append((name, str(reason)))
        self.log.error(f"REFUSED {os.path.join(self.inbound_path, name)}: {reason}")

    def limits(self) -> Limits:
        """The limits of one entry: nbgrader's course settings and this class's."""
        return Limits(
            max_file_bytes=1000 * self.coursedir.max_file_size,
            max_total_bytes=1000 * self.coursedir.max_dir_size,
            max_files=self.max_files,
            max_depth=self.max_depth,
            ignore=tuple(self.coursedir.ignore),
            include=tuple(self.coursedir.include),
        )

    def _stage(self, entry: EntryName, dest: Path) -> Path:
        """A checked, staff-only copy of ``entry`` in a hidden folder beside ``dest``."""
        student_uid(entry.student)
        self._make_folders(dest.parent)
        staged = dest.with_name(f".{dest.name}.incoming-{secrets.token_hex(8)}")
        try:
            try:
                changed = copy_entry(
                    Path(self.inbound_path), entry.name, staged, entry.student, self.limits()
                )
            except OSError as error:
                raise Refused(f"could not be copied ({error})") from None
            self._check_time(entry, staged, changed)
            secret = read_small(staged / SECRET_FILE, f"has no {SECRET_FILE}")
            check_secret(secret, SECRET_FILE)
            self._set_modes(staged)
        except BaseException:
            shutil.rmtree(staged, ignore_errors=True)
            raise
        return staged

    def _check_time(self, entry: EntryName, staged: Path, changed: float) -> None:
        text = read_small(staged / "timestamp.txt", "has no timestamp.txt").strip()
        try:
            written = parse_utc(text)
        except (ValueError, OverflowError):
            written = None
        if written != entry.timestamp:
            raise Refused(f"its timestamp.txt says {text[:40]!r}, not the time of its name")
        claimed = entry.timestamp.replace(tzinfo=UTC).timestamp()
        if changed - claimed > self.max_submit_seconds:
            raise Refused(
                f"it was changed {changed - claimed:.0f} s after the time it claims "
                f"({entry.timestamp} UTC; SafeCollect.max_submit_seconds is "
                f"{self.max_submit_seconds:.0f}): back-dated, or edited after it was submitted"
            )
        if claimed - time.time() > self.max_submit_seconds:
            raise Refused(f"it claims a time in the future ({entry.timestamp} UTC)")

    def _modes(self) -> tuple[int, int, int]:
        """(folder mode, file mode, group id or -1) of what collect writes."""
        if not self.staff_group:
            return 0o700, 0o600, -1
        try:
            gid = grp.getgrnam(self.staff_group).gr_gid
        except KeyError:
            self.fail(f"SafeCollect.staff_group: no unix group named {self.staff_group!r}")
        return 0o2770, 0o660, gid

    def _set_modes(self, staged: Path) -> None:
        folder_mode, file_mode, gid = self._modes()
        for folder, _, files in os.walk(staged):
            for name in files:
                os.chown(os.path.join(folder, name), -1, gid)
                os.chmod(os.path.join(folder, name), file_mode)
            os.chown(folder, -1, gid)
            os.chmod(folder, folder_mode)

    def _make_folders(self, folder: Path) -> None:
        """``folder`` and its missing parents, with collect's folder mode."""
        if folder.is_dir():
            return
        self._make_folders(folder.parent)
        folder_mode, _, gid = self._modes()
        os.mkdir(folder, 0o700)
        os.chown(folder, -1, gid)
        os.chmod(folder, folder_mode)

    def _install(self, staged: Path, dest: Path) -> None:
        if not dest.is_dir():
            os.rename(staged, dest)
            return
        old = dest.with_name(f".{dest.name}.replaced-{secrets.token_hex(8)}")
        os.rename(dest, old)
        os.rename(staged, dest)
        shutil.rmtree(old)
