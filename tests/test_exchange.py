"""The kit's exchange classes, run in this process on a scratch course and exchange.

Every refusal has a case that refuses and a case that accepts. The tests run as one user;
where an entry must belong to someone else, they give it to the system user ``daemon``
(which needs root; those tests skip without it). The round trip with real students is
``gradertests/tests/test_exchange_users.py``.
"""

from __future__ import annotations

import functools
import getpass
import grp
import hashlib
import json
import logging
import os
import pwd
import re
import secrets
import shutil
import stat
import sys
from datetime import UTC, datetime, timedelta
from pathlib import Path

import nbgrader.api
import pytest
from nbgrader.auth import Authenticator
from nbgrader.coursedir import CourseDirectory
from nbgrader.exchange import ExchangeError

from graspkit.exchange import (
    PrivateList,
    PrivateSubmit,
    SafeCollect,
    SafeReleaseAssignment,
    SafeReleaseFeedback,
)
from graspkit.exchange import entry as entry_module

ID = "ps1"
ME = getpass.getuser()
KEY = "THE ANSWER KEY"
FORMAT = "%Y-%m-%d %H:%M:%S.%f %Z"

_alembic_version = functools.cache(nbgrader.api.get_alembic_version)

as_root = pytest.mark.skipif(os.geteuid() != 0, reason="giving a file to another user needs root")


def _notebook(text: str) -> str:
    return json.dumps({"cells": [], "metadata": {"text": text}, "nbformat": 4, "nbformat_minor": 5})


@pytest.fixture
def course(tmp_path, monkeypatch):
    """A course folder with a release and a key, and a path for the exchange root."""
    root = tmp_path / "course"
    for step, text in (("notebooks", "the release"), ("solutions", KEY)):
        (root / step / ID).mkdir(parents=True)
        (root / step / ID / f"{ID}.ipynb").write_text(_notebook(text))
    monkeypatch.chdir(root)  # as under make collect: /proc/self/cwd is the course
    # a new gradebook runs alembic, a script of this venv (2 s: once per session here)
    monkeypatch.setenv("PATH", f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    monkeypatch.setattr(nbgrader.api, "get_alembic_version", _alembic_version)
    return root


def _run(cls, course: Path, **traits):
    coursedir = CourseDirectory(
        root=str(course),
        course_id="graspkit",
        assignment_id=ID,
        source_directory="solutions",
        release_directory="notebooks",
    )
    for name in ("max_file_size", "max_dir_size", "groupshared"):
        if name in traits:
            setattr(coursedir, name, traits.pop(name))
    exchange = cls(
        coursedir=coursedir, authenticator=Authenticator(), root=str(_root(course)), **traits
    )
    exchange.start()
    return exchange


def _root(course: Path) -> Path:
    return course.parent / "srv" / "exchange"


def _inbound(course: Path) -> Path:
    return _root(course) / "graspkit" / "inbound"


def _submit(course: Path, text: str) -> Path:
    """Submit ``text`` as this user with the kit's submit; the new inbound entry."""
    work = course.parent / "work"
    (work / ID).mkdir(parents=True, exist_ok=True)
    (work / ID / f"{ID}.ipynb").write_text(_notebook(text))
    before = set(os.listdir(_inbound(course)))
    _run(PrivateSubmit, course, assignment_dir=str(work), cache=str(course.parent / "cache"))
    (name,) = set(os.listdir(_inbound(course))) - before
    return _inbound(course) / name


def _forge(entry: Path, student: str, later: float = 1.0, **files) -> Path:
    """A copy of ``entry`` under ``student``'s name, ``later`` seconds later, with ``files``."""
    stamp = datetime.now(UTC) + timedelta(seconds=later)
    text = stamp.strftime(FORMAT)
    forged = entry.with_name(f"{student}+{ID}+{text}+{secrets.token_urlsafe(9)}")
    shutil.copytree(entry, forged)
    (forged / "timestamp.txt").write_text(text)
    for name, content in files.items():
        path = forged / name.replace("__", "/")
        if path.exists() or path.is_symlink():
            path.unlink()
        if callable(content):
            content(path)
        else:
            path.write_text(content)
    return forged


def _collect(course: Path, **traits) -> SafeCollect:
    return _run(SafeCollect, course, update=True, **traits)


def _collected(course: Path, student: str = ME) -> str:
    return (course / "submitted" / student / ID / f"{ID}.ipynb").read_text()


def _chown(path: Path, user: str) -> None:
    uid = pwd.getpwnam(user).pw_uid
    for folder, _, files in os.walk(path):
        os.lchown(folder, uid, -1)
        for name in files:
            os.lchown(os.path.join(folder, name), uid, -1)


@pytest.fixture
def released(course):
    _run(SafeReleaseAssignment, course)
    return course


# --- release --------------------------------------------------------------------------


def test_release_creates_the_exchange_with_the_kits_modes(course):
    _run(SafeReleaseAssignment, course)
    modes = {
        path: stat.S_IMODE(os.lstat(_root(course) / path).st_mode)
        for path in ("", "graspkit", "graspkit/inbound", "graspkit/outbound")
    }
    assert modes == {
        "": 0o1777,
        "graspkit": 0o755,
        "graspkit/inbound": 0o3733,
        "graspkit/outbound": 0o755,
    }
    assert (_root(course) / "graspkit" / "outbound" / ID / f"{ID}.ipynb").exists()


def test_release_refuses_a_root_without_the_sticky_bit_and_names_the_fix(course):
    _root(course).mkdir(parents=True)
    _root(course).chmod(0o777)
    with pytest.raises(ExchangeError, match=rf"{_root(course)} \(mode 0777.*chmod 1777 "):
        _run(SafeReleaseAssignment, course)
    assert not (_root(course) / "graspkit").exists()
    _root(course).chmod(0o1777)
    _run(SafeReleaseAssignment, course)
    assert (_root(course) / "graspkit" / "outbound" / ID).is_dir()


def test_release_gives_a_safe_root_of_its_own_the_mode_students_need(course):
    _root(course).mkdir(parents=True)
    _root(course).chmod(0o755)
    _run(SafeReleaseAssignment, course)
    assert stat.S_IMODE(_root(course).stat().st_mode) == 0o1777


def test_release_refuses_an_unsafe_folder_above_the_root(course):
    (course.parent / "srv").mkdir()
    (course.parent / "srv").chmod(0o777)
    with pytest.raises(ExchangeError, match=r"srv \(mode 0777.*fix: chmod go-w .*srv"):
        _run(SafeReleaseAssignment, course)
    (course.parent / "srv").chmod(0o755)
    _run(SafeReleaseAssignment, course)


def test_release_refuses_a_course_folder_others_may_write(course):
    (_root(course) / "graspkit").mkdir(parents=True)
    _root(course).chmod(0o1777)
    (_root(course) / "graspkit").chmod(0o1777)
    with pytest.raises(ExchangeError, match=r"graspkit \(mode 1777.*written by others.*chmod 755"):
        _run(SafeReleaseAssignment, course)
    assert not (_root(course) / "graspkit" / "outbound").exists()


@as_root
def test_release_trusts_the_course_group_to_write_only_when_groupshared(course, monkeypatch):
    (_root(course) / "graspkit").mkdir(parents=True)
    _root(course).chmod(0o1777)
    os.chown(_root(course) / "graspkit", -1, grp.getgrnam("daemon").gr_gid)
    (_root(course) / "graspkit").chmod(0o2775)
    monkeypatch.setattr(os, "getgroups", lambda: [0, grp.getgrnam("daemon").gr_gid])
    with pytest.raises(ExchangeError, match=r"graspkit \(mode 2775.*may be written by others"):
        _run(SafeReleaseAssignment, course)
    _run(SafeReleaseAssignment, course, groupshared=True)  # staff's group: members are staff
    assert (_root(course) / "graspkit" / "outbound" / ID).is_dir()


@as_root
def test_release_refuses_a_course_folder_a_student_made(course):
    (_root(course) / "graspkit").mkdir(parents=True)
    _root(course).chmod(0o1777)
    _chown(_root(course) / "graspkit", "daemon")
    with pytest.raises(ExchangeError, match=r"owned by daemon, not by .*rm -r .*graspkit"):
        _run(SafeReleaseAssignment, course)
    assert not (_root(course) / "graspkit" / "outbound").exists()


def test_release_refuses_an_inbound_folder_without_the_sticky_bit(released):
    (_inbound(released)).chmod(0o2733)  # nbgrader's own mode
    with pytest.raises(ExchangeError, match=r"inbound \(mode 2733.*fix: chmod 3733"):
        _run(SafeReleaseAssignment, released, force=True)


# --- submit ---------------------------------------------------------------------------


def test_submit_keeps_the_cache_private_and_the_entry_closed_to_others(released):
    cache = released.parent / "cache"
    cache.mkdir(mode=0o755)
    cache.chmod(0o755)
    entry = _submit(released, "mine")
    assert stat.S_IMODE(cache.stat().st_mode) == 0o700
    modes = {stat.S_IMODE(p.stat().st_mode) for p in [entry, *entry.rglob("*")]}
    assert modes and not any(mode & 0o002 for mode in modes), modes
    assert (entry / "submission_secret.txt").read_text() == next(
        cache.rglob("submission_secret.txt")
    ).read_text()


def test_the_assignment_list_closes_a_cache_left_open_and_makes_none(released):
    cache = released.parent / "cache"
    _run(PrivateList, released, cache=str(cache))
    assert not cache.exists()
    cache.mkdir(mode=0o755)
    cache.chmod(0o755)
    _run(PrivateList, released, cache=str(cache))
    assert stat.S_IMODE(cache.stat().st_mode) == 0o700


# --- collect --------------------------------------------------------------------------


def test_collect_takes_an_honest_submission_with_staff_only_modes(released):
    _submit(released, "my answer")
    _collect(released)
    assert json.loads(_collected(released))["metadata"]["text"] == "my answer"
    folder = released / "submitted" / ME / ID
    modes = {stat.S_IMODE(p.stat().st_mode) for p in [folder, *folder.rglob("*")]}
    assert modes == {0o700, 0o600}


@as_root
def test_collect_gives_copies_to_a_staff_group_and_refuses_an_unknown_one(released):
    _submit(released, "my answer")
    with pytest.raises(ExchangeError, match=r"SafeCollect.staff_group: no unix group named"):
        _collect(released, staff_group="gk-no-such-group")
    assert not (released / "submitted" / ME / ID).exists()
    _collect(released, staff_group="daemon")
    folder = released / "submitted" / ME / ID
    parts = [folder.parent, folder, *folder.rglob("*")]
    assert {(stat.S_IMODE(p.stat().st_mode), p.group()) for p in parts} == {
        (0o2770, "daemon"),
        (0o660, "daemon"),
    }


def test_collect_refuses_a_link_to_the_key_and_keeps_the_earlier_submission(released):
    honest = _submit(released, "my answer")
    _collect(released)
    link = f"/proc/self/cwd/solutions/{ID}/{ID}.ipynb"
    linked = _forge(honest, ME, **{f"{ID}.ipynb": lambda path: path.symlink_to(link)})
    shutil.rmtree(honest)  # she may delete her own entry: only the linked one is left
    with pytest.raises(ExchangeError, match=rf"{ID}.ipynb is a symbolic link"):
        _collect(released)
    assert KEY not in _collected(released) and "my answer" in _collected(released)
    # a newer entry without the link is collected (the linked one is older: not read)
    _forge(linked, ME, later=2.0, **{f"{ID}.ipynb": _notebook("my second answer")})
    assert _collect(released).refused == []
    assert "my second answer" in _collected(released)


def test_collect_refuses_a_link_to_a_folder(released):
    honest = _submit(released, "my answer")
    _forge(honest, ME, extra=lambda path: path.symlink_to(released / "solutions"))
    collect = _collect(released, fail_on_refusal=False)
    (name, reason), *others = collect.refused
    assert not others
    assert reason == f"{name}/extra is a symbolic link: only regular files and folders are taken"
    assert "my answer" in _collected(released)  # the earlier entry, taken instead


def test_collect_refuses_a_fifo_without_opening_it(released):
    honest = _submit(released, "my answer")
    _forge(honest, ME, pipe=lambda path: os.mkfifo(path))
    collect = _collect(released, fail_on_refusal=False)
    assert "is a fifo" in collect.refused[0][1]


def test_collect_refuses_a_link_swapped_in_after_the_check(released, monkeypatch):
    honest = _submit(released, "my answer")
    forged = _forge(honest, ME, **{f"{ID}.ipynb": _notebook("swapped")})
    look = entry_module._look

    def look_then_swap(folder, name, where):
        seen = look(folder, name, where)
        if where == f"{forged.name}/{ID}.ipynb":  # the student's swap, after the check
            os.unlink(name, dir_fd=folder)
            os.symlink(str(released / "solutions" / ID / f"{ID}.ipynb"), name, dir_fd=folder)
        return seen

    monkeypatch.setattr(entry_module, "_look", look_then_swap)
    collect = _collect(released, fail_on_refusal=False)
    assert collect.refused == [
        (forged.name, f"{forged.name}/{ID}.ipynb changed while it was being read")
    ]
    assert "my answer" in _collected(released)


@as_root
def test_collect_refuses_an_entry_in_a_classmates_name(released):
    theirs = _submit(released, "daemon's answer")
    theirs = theirs.rename(theirs.with_name(theirs.name.replace(f"{ME}+", "daemon+", 1)))
    _chown(theirs, "daemon")
    _collect(released)
    assert "daemon's answer" in _collected(released, "daemon")
    forged = _forge(theirs, "daemon", **{f"{ID}.ipynb": _notebook("zero for daemon")})
    _chown(forged, ME)
    with pytest.raises(
        ExchangeError, match=re.escape(f"{forged.name} is owned by {ME}, not by daemon")
    ):
        _collect(released)
    assert "daemon's answer" in _collected(released, "daemon")


@as_root
def test_collect_refuses_a_hard_link_to_a_file_of_someone_else(released):
    honest = _submit(released, "my answer")
    theirs = released.parent / "theirs.txt"
    theirs.write_text("not mine")
    os.chown(theirs, pwd.getpwnam("daemon").pw_uid, -1)
    _forge(honest, ME, notes=lambda path: os.link(theirs, path))
    collect = _collect(released, fail_on_refusal=False)
    assert collect.refused[0][1].endswith("/notes is owned by daemon, not by root")


def test_collect_refuses_entries_beyond_the_limits(released):
    honest = _submit(released, "my answer")
    _forge(honest, ME, a="1", b="2", c="3")
    collect = _collect(released, max_files=4, fail_on_refusal=False)
    assert "holds more than 4 files and folders" in collect.refused[0][1]
    _collect(released, max_files=6)  # the same entry, within the count
    assert (released / "submitted" / ME / ID / "c").exists()
    _forge(honest, ME, later=2.0, big="x" * 3000)
    collect = _collect(released, max_file_size=2, fail_on_refusal=False)
    assert "big is larger than 2000 bytes" in collect.refused[0][1]
    _forge(honest, ME, later=3.0, deep__er=lambda path: path.parent.mkdir() or path.write_text("x"))
    assert (
        _collect(released, max_depth=1, fail_on_refusal=False)
        .refused[0][1]
        .endswith("deep is more than 1 folders deep")
    )


def test_collect_refuses_malformed_names_and_goes_on(released):
    _submit(released, "my answer")
    (_inbound(released) / f"{ME}+{ID}+yesterday+AAAAAAAAAAAA").mkdir()
    (_inbound(released) / f"{ME}+other_assignment+garbage").mkdir()  # not this assignment
    collect = _collect(released, fail_on_refusal=False)
    assert [name for name, _ in collect.refused] == [f"{ME}+{ID}+yesterday+AAAAAAAAAAAA"]
    assert "my answer" in _collected(released)


@pytest.mark.parametrize(
    ("files", "reason"),
    [
        ({"submission_secret.txt": "0" * 127}, "submission_secret.txt is not what nbgrader"),
        ({"submission_secret.txt": secrets.token_hex(64) + "\n"}, "is not what nbgrader"),
        ({"timestamp.txt": "2020-01-01 00:00:00 UTC"}, "timestamp.txt says"),
    ],
)
def test_collect_refuses_what_nbgraders_submit_does_not_write(released, files, reason):
    honest = _submit(released, "my answer")
    _forge(honest, ME, **files, **{f"{ID}.ipynb": _notebook("forged")})
    collect = _collect(released, fail_on_refusal=False)
    assert reason in collect.refused[0][1]
    assert "my answer" in _collected(released)


def test_collect_refuses_a_back_dated_entry(released):
    honest = _submit(released, "my answer")
    _forge(honest, ME, later=-3600, **{f"{ID}.ipynb": _notebook("late work")})
    shutil.rmtree(honest)
    collect = _collect(released, fail_on_refusal=False)
    assert "changed 3600 s after the time it claims" in collect.refused[0][1]
    assert not (released / "submitted" / ME / ID).exists()
    _collect(released, max_submit_seconds=7200)  # a network filesystem with another clock
    assert "late work" in _collected(released)


def test_collect_refuses_an_unsafe_inbound_folder(released):
    _submit(released, "my answer")
    _inbound(released).chmod(0o777)
    with pytest.raises(ExchangeError, match=r"inbound \(mode 0777.*chmod 3733"):
        _collect(released)
    assert not (released / "submitted").exists()


# --- release feedback -----------------------------------------------------------------


def _feedback(course: Path, student: str, text: str) -> Path:
    """A fake page as nbgrader's generate_feedback lays it out, from the submission."""
    folder = course / "feedback" / student / ID
    folder.mkdir(parents=True)
    for name in ("timestamp.txt", "submission_secret.txt"):
        shutil.copy(course / "submitted" / student / ID / name, folder / name)
    (folder / f"{ID}.html").write_text(f"<p>{text}</p>")
    return folder


def _page_of(course: Path, student: str) -> Path:
    secret = (course / "submitted" / student / ID / "submission_secret.txt").read_text()
    name = hashlib.md5((secret + ID).encode()).hexdigest()
    return _root(course) / "graspkit" / "feedback" / f"{name}.html"


@as_root
def test_feedback_reaches_its_student_by_the_secret_in_a_folder_no_one_lists(released):
    theirs = _submit(released, "daemon's answer")
    theirs.rename(theirs.with_name(theirs.name.replace(f"{ME}+", "daemon+", 1)))
    _chown(_inbound(released), "root")
    _chown(next(_inbound(released).glob("daemon+*")), "daemon")
    _submit(released, "my answer")
    _collect(released)
    for student in (ME, "daemon"):
        _feedback(released, student, f"feedback of {student}")
    _run(SafeReleaseFeedback, released)
    pages = {student: _page_of(released, student) for student in (ME, "daemon")}
    assert {s: p.read_text() for s, p in pages.items()} == {
        s: f"<p>feedback of {s}</p>" for s in pages
    }
    assert {stat.S_IMODE(p.stat().st_mode) for p in pages.values()} == {0o644}
    folder = _root(released) / "graspkit" / "feedback"
    assert stat.S_IMODE(folder.stat().st_mode) == 0o711
    assert sorted(os.listdir(folder)) == sorted(p.name for p in pages.values())  # no leftovers


@as_root
def test_feedback_refuses_a_secret_two_students_share(released):
    theirs = _submit(released, "daemon's answer")
    theirs = theirs.rename(theirs.with_name(theirs.name.replace(f"{ME}+", "daemon+", 1)))
    _chown(theirs, "daemon")
    mine = _forge(theirs, ME, **{f"{ID}.ipynb": _notebook("copied secret")})
    _chown(mine, ME)
    _collect(released)
    for student in (ME, "daemon"):
        _feedback(released, student, f"feedback of {student}")
    with pytest.raises(ExchangeError, match=r"secret is also in the submission of daemon"):
        _run(SafeReleaseFeedback, released)
    assert os.listdir(_root(released) / "graspkit" / "feedback") == []


def test_feedback_refuses_an_ill_formed_secret(released):
    _submit(released, "my answer")
    _collect(released)
    folder = _feedback(released, ME, "mine")
    (folder / "submission_secret.txt").write_text("")
    with pytest.raises(ExchangeError, match=r"submission_secret.txt is not what nbgrader"):
        _run(SafeReleaseFeedback, released)
    (folder / "submission_secret.txt").write_text(
        (released / "submitted" / ME / ID / "submission_secret.txt").read_text()
    )
    _run(SafeReleaseFeedback, released)
    assert _page_of(released, ME).read_text() == "<p>mine</p>"


def test_feedback_refuses_a_page_name_another_page_has(released):
    _submit(released, "my answer")
    _collect(released)
    _feedback(released, ME, "mine")
    _run(SafeReleaseFeedback, released)
    other = released / "feedback" / ME / "ps2"  # another assignment, same notebook name
    shutil.copytree(released / "feedback" / ME / ID, other)
    with pytest.raises(
        ExchangeError, match=re.escape(f"name is also that of ('{ME}', 'ps2', 'ps1')")
    ):
        _run(SafeReleaseFeedback, released)
    shutil.rmtree(other)
    _run(SafeReleaseFeedback, released)


def test_the_logger_is_quiet_about_nothing_refused(released, caplog):
    _submit(released, "my answer")
    with caplog.at_level(logging.INFO):
        _collect(released)
    assert "REFUSED" not in caplog.text and "Collecting submission" in caplog.text


def test_collect_takes_the_courses_staff_group_unless_given_its_own():
    from traitlets.config import Config

    course = Config({"GraspkitCourse": {"staff_group": "graspkit-staff"}})
    args = {"coursedir": CourseDirectory(), "authenticator": Authenticator()}
    assert SafeCollect(config=course, **args).staff_group == "graspkit-staff"
    assert SafeCollect(config=Config(), **args).staff_group == ""
    course.SafeCollect.staff_group = "other"
    assert SafeCollect(config=course, **args).staff_group == "other"
