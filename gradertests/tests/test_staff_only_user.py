"""A course on a shared server, with real unix users: after a publish, fetch, submit, collect,
grade and release-feedback round, the course's records are the staff group's only (folders
2770, files 0660) and ``make check-course`` passes for the student; opened up, it fails."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
from pathlib import Path

import pytest

from gradertests.course.layout import REPO_ROOT, Course
from gradertests.tests.users import (
    make_group,
    make_user,
    remove_group,
    remove_user,
    run_as,
    scratch_folder,
    user_python,
)

ASSIGNMENT = "01_convex_optimization"
pytestmark = pytest.mark.skipif(os.geteuid() != 0, reason="creating users needs root")


@pytest.fixture(scope="module")
def server():
    """A staff group with one member, a student, a course folder and a shared exchange."""
    group = make_group()
    staff, student = make_user(groups=(group,)), make_user()
    try:
        with scratch_folder() as base:
            course = base / "course"
            shutil.copytree(REPO_ROOT / "notebooks" / ASSIGNMENT, course / "notebooks" / ASSIGNMENT)
            Course.create(course)
            with (course / "nbgrader_config.py").open("a") as config:
                config.write(f"\nc.GraspkitCourse.staff_group = {group!r}\n")
            subprocess.run(["chown", "-R", f"{staff}:{group}", str(course)], check=True)
            course.chmod(0o2770)
            exchange = base / "exchange"
            exchange.mkdir()
            exchange.chmod(0o1777)  # what the README's set-up makes
            for user in (staff, student):  # their homes: 0700, as the README's set-up makes
                (base / user).mkdir()
                subprocess.run(["chown", user, str(base / user)], check=True)
                (base / user).chmod(0o700)
            yield {"group": group, "staff": staff, "student": student, "base": base}
    finally:
        remove_user(staff)
        remove_user(student)
        remove_group(group)


def _run(user: str, base: Path, *argv: str):
    """Run the kit's Python (or a script of its venv) as ``user``, in the user's home."""
    python = user_python(base)
    env = {"GRASPKIT_EXCHANGE": str(base / "exchange")}
    result = run_as(user, str(python), *argv, env=env, cwd=base / user)
    assert result.returncode == 0, f"{argv}:\n{result.stdout[-2000:]}\n{result.stderr[-3000:]}"
    return result


def _round(server: dict) -> None:
    """Publish, fetch, submit (the student), collect, grade, feedback, release-feedback."""
    staff, student, base = server["staff"], server["student"], server["base"]
    course = base / "course"
    _run(staff, base, "-m", "gradertests.course.publish", ASSIGNMENT, "--course", str(course))
    exchange = ["--course=graspkit", f"--Exchange.root={base / 'exchange'}"]
    nbgrader = str(user_python(base).parent / "nbgrader")
    for step in ("fetch_assignment", "submit"):
        _run(student, base, nbgrader, step, ASSIGNMENT, *exchange)
    staff_only = ["-m", "gradertests.course.permissions", "--course", str(course), "nbgrader"]
    _run(staff, base, *staff_only, "collect", ASSIGNMENT, "--update")
    grade = ["-m", "gradertests.grading", "--course", str(course), "--jobs", "1"]
    # Debian's Python 3.11.2 cannot render the pages (see test_isolation_user._as_user): root
    # renders them with the kit's Python and umask 022, and release-feedback's pass fixes them.
    _run(staff, base, *grade, "--no-feedback", "--cell-timeout", "60")
    Course(course).generate_feedback(ASSIGNMENT)
    subprocess.run(["chown", "-R", f"{staff}:{server['group']}", str(course)], check=True)
    _run(staff, base, *staff_only, "release_feedback", ASSIGNMENT)


def _records(course: Path) -> list[Path]:
    tops = [course / name for name in ("submitted", "autograded", "feedback", "reports")]
    found = [course / "gradebook.db", course / "grades.csv", *tops]
    for top in tops:
        found += sorted(top.rglob("*"))
    return found


def _check(server: dict) -> subprocess.CompletedProcess:
    course = server["base"] / "course"
    python = user_python(server["base"])
    argv = [str(python), "-m", "gradertests.course.check", "--course", str(course)]
    env = {"GRASPKIT_EXCHANGE": str(server["base"] / "exchange")}
    return run_as(
        server["staff"], *argv, server["student"], env=env, cwd=server["base"] / server["staff"]
    )


@pytest.mark.xdist_group("isolation")
def test_after_a_round_the_records_are_staff_only_and_check_course_passes(server):
    _round(server)
    course = server["base"] / "course"
    gid = int(
        subprocess.run(
            ["getent", "group", server["group"]], capture_output=True, text=True, check=True
        ).stdout.split(":")[2]
    )
    records = _records(course)
    assert (course / "feedback").exists() and list((course / "submitted").rglob("*.ipynb"))
    loose = []
    for path in records:
        found = path.lstat()
        wanted = 0o2770 if stat.S_ISDIR(found.st_mode) else 0o660
        if stat.S_IMODE(found.st_mode) != wanted or found.st_gid != gid:
            loose.append(f"{path}: {oct(stat.S_IMODE(found.st_mode))} gid {found.st_gid}")
    assert loose == [], loose

    checked = _check(server)
    print(checked.stdout)  # what the README shows
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert "check-course passes" in checked.stdout and "REFUSED" not in checked.stdout
    assert "feedback/" in checked.stdout  # the released page, allowed

    gradebook = course / "gradebook.db"
    run_as(server["staff"], "/bin/chmod", "o+x", str(course))
    run_as(server["staff"], "/bin/chmod", "o+r", str(gradebook))
    try:
        checked = _check(server)
    finally:
        run_as(server["staff"], "/bin/chmod", "o-x", str(course))
        run_as(server["staff"], "/bin/chmod", "o-r", str(gradebook))
    print(checked.stdout)
    refused = [line for line in checked.stdout.splitlines() if "REFUSED" in line]
    assert checked.returncode == 1, checked.stdout
    assert [line for line in refused if f"{gradebook}: read" in line], checked.stdout
    for private in ("submitted", "autograded", "feedback", "grades.csv"):
        assert not [line for line in refused if f"{course}/{private}" in line], checked.stdout
