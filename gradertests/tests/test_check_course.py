"""make check-course with real unix users: what it computes is what the kernel grants, and it
refuses what the exchange does not allow (a listable inbound, a classmate's entry a student can
rename, an exchange root without its sticky bit, an ACL that opens a staff file)."""

from __future__ import annotations

import os
import stat
import struct
import subprocess
from pathlib import Path

import pytest

from gradertests.course.check import (
    ACL_XATTR,
    GROUP_OBJ,
    MASK,
    OTHER,
    USER,
    USER_OBJ,
    Access,
    Account,
    granted,
)
from gradertests.course.layout import REPO_ROOT
from gradertests.tests.unix_users import make_user, open_folder, remove_user, run_as, unavailable

pytestmark = pytest.mark.skipif(unavailable() is not None, reason=str(unavailable()))


@pytest.fixture(scope="module")
def people():
    """A student, a classmate and a member of staff: real unix users, removed at the end."""
    made = [make_user() for _ in range(3)]
    try:
        yield made
    finally:
        for name in made:
            remove_user(name)


def _course(base: Path, staff: str, inbound_mode: int = 0o2733, root_mode: int = 0o1777):
    """A course folder (staff's, 0700) and its exchange as nbgrader lays it out."""
    course = base / "course"
    (course / "submitted").mkdir(parents=True)
    (course / "nbgrader_config.py").write_text(
        (REPO_ROOT / "nbgrader_config.py").read_text()
        + f"\nc.Exchange.root = {str(base / 'exchange')!r}\n"
    )
    (course / "gradebook.db").write_text("")
    exchange = base / "exchange" / "graspkit"
    for folder, mode in (("outbound/01", 0o755), ("inbound", inbound_mode), ("feedback", 0o711)):
        (exchange / folder).mkdir(parents=True)
        (exchange / folder).chmod(mode)
    (exchange / "outbound" / "01" / "01.ipynb").write_text("{}")
    (exchange / "feedback" / "0123abcd.html").write_text("<p>feedback</p>")
    subprocess.run(["chown", "-R", staff, str(course), str(exchange)], check=True)
    for path in (
        exchange / "outbound" / "01" / "01.ipynb",
        exchange / "feedback" / "0123abcd.html",
    ):
        path.chmod(0o644)
    course.chmod(0o700)
    exchange.chmod(0o755)
    (base / "exchange").chmod(root_mode)
    return course, exchange


def _entry(exchange: Path, owner: str, name: str, mode: int = 0o755) -> Path:
    entry = exchange / "inbound" / f"{name}+01+2026-12-01 12:00:00.000000 UTC+abc"
    entry.mkdir()
    (entry / "01.ipynb").write_text("{}")
    subprocess.run(["chown", "-R", owner, str(entry)], check=True)
    entry.chmod(mode)
    return entry


def _check(python: Path, course: Path, student: str, staff: str) -> tuple[int, str]:
    """``make check-course``'s module, run as the member of staff (not root)."""
    argv = [python, "-m", "gradertests.course.check", "--course", course, student]
    result = run_as(staff, argv)
    return result.returncode, result.stdout + result.stderr


def _refused(said: str) -> list[str]:
    return [line for line in said.splitlines() if line.strip().startswith("REFUSED")]


def test_an_exchange_as_the_policy_wants_it_passes_and_each_loosened_mode_fails(people, kit_python):
    student, classmate, staff = people
    with open_folder("graspkit-check-") as base:
        course, exchange = _course(base, staff, inbound_mode=0o3733)  # inbound sticky
        _entry(exchange, student, student)
        theirs = _entry(exchange, classmate, classmate, mode=0o700)
        status, said = _check(kit_python, course, student, staff)
        assert status == 0, said
        assert "check-course passes" in said and _refused(said) == []
        assert f"allowed {exchange}/feedback/0123abcd.html: read" in said
        assert f"allowed {exchange}/outbound/" in said

        loosened = [
            (exchange / "inbound", 0o3737, "inbound/: search, read, write"),  # listable
            (base / "exchange", 0o777, f"{exchange}/: search, read, rename"),  # not sticky
            (exchange / "feedback", 0o715, "feedback/: search, read"),  # listable
            (course, 0o701, "gradebook.db"),  # searchable, with gradebook.db 0604 below
            (theirs, 0o755, f"{theirs}/"),  # a classmate's submission others may read
        ]
        (course / "gradebook.db").chmod(0o604)
        for path, mode, named in loosened:
            before = path.stat().st_mode
            path.chmod(mode)
            status, said = _check(kit_python, course, student, staff)
            path.chmod(before)
            assert status == 1, said
            assert any(named in line for line in _refused(said)), (named, said)


def test_a_classmates_entry_in_an_inbound_without_the_sticky_bit_is_refused(people, kit_python):
    student, classmate, staff = people
    with open_folder("graspkit-check-") as base:
        course, exchange = _course(base, staff, inbound_mode=0o2733)  # nbgrader's inbound
        _entry(exchange, student, student)
        theirs = _entry(exchange, classmate, classmate, mode=0o700)
        status, said = _check(kit_python, course, student, staff)
        assert status == 1, said
        assert [line for line in _refused(said) if str(theirs) in line and "rename" in line]
        assert not [line for line in _refused(said) if f"{student}+01" in line]  # her own

        theirs.chmod(0o711)  # she may search it, staff may not list it: nothing is vouched for
        status, said = _check(kit_python, course, student, staff)
        assert status == 1, said
        assert f"NOT CHECKED {theirs}: Permission denied" in said, said


def _acl(entries: list[tuple[int, int, int]]) -> bytes:
    return struct.pack("<I", 2) + b"".join(struct.pack("<HHI", *entry) for entry in entries)


def test_access_is_what_the_kernel_grants_the_account_modes_and_acls_alike(people):
    student, _, staff = people
    account = Account.of(student)
    anyone = 0xFFFFFFFF  # the id of an ACL entry that names no one
    with open_folder("graspkit-check-") as base:
        cases = {
            "0600": (0o600, None),
            "0604": (0o604, None),
            "0606": (0o606, None),
            "acl: the student may read": (
                0o600,
                [(USER_OBJ, 6, anyone), (USER, 4, account.uid), (GROUP_OBJ, 0, anyone)]
                + [(MASK, 4, anyone), (OTHER, 0, anyone)],
            ),
            "acl: the mask forbids it": (
                0o600,
                [(USER_OBJ, 6, anyone), (USER, 6, account.uid), (GROUP_OBJ, 0, anyone)]
                + [(MASK, 0, anyone), (OTHER, 0, anyone)],
            ),
        }
        for name, (mode, acl) in cases.items():
            path = base / name.replace(" ", "_").replace(":", "")
            path.write_text("a secret")
            subprocess.run(["chown", staff, str(path)], check=True)
            path.chmod(mode)
            if acl is not None:
                os.setxattr(path, ACL_XATTR, _acl(acl))
            computed = granted(account, path)
            reads = run_as(student, ["/usr/bin/test", "-r", path]).returncode == 0
            writes = run_as(student, ["/usr/bin/test", "-w", path]).returncode == 0
            assert (Access.READ in computed, Access.WRITE in computed) == (reads, writes), name
        assert reads is False and writes is False  # the last case: masked


def test_the_staff_only_pass_fixes_what_staff_own_and_names_what_it_cannot(people, kit_python):
    student, _, staff = people
    with open_folder("graspkit-check-") as base:
        course, _ = _course(base, staff)
        mine = course / "submitted" / student / "01"
        mine.mkdir(parents=True)
        (mine / "01.ipynb").write_text("{}")
        theirs = course / "grades.csv"
        theirs.write_text("a grade")
        subprocess.run(["chown", "-R", staff, str(course / "submitted")], check=True)
        subprocess.run(["chown", student, str(theirs)], check=True)
        for path in (mine, mine / "01.ipynb", theirs):
            path.chmod(0o777)
        script = "import sys; from gradertests.course.permissions import make_staff_only; "
        script += "print('\\n'.join(make_staff_only(sys.argv[1])))"
        said = run_as(staff, [kit_python, "-c", script, course])
        assert said.returncode == 0, said.stderr
        assert [line for line in said.stdout.splitlines() if line] == [
            f"{theirs}: owned by {student}, mode 0o777; it should be 0o600"
        ]
        modes = {p: stat.S_IMODE(p.stat().st_mode) for p in (mine, mine / "01.ipynb", theirs)}
        assert modes == {mine: 0o700, mine / "01.ipynb": 0o600, theirs: 0o777}
