"""A course on a shared server, with real unix users: after a publish, fetch, submit, collect,
grade and release-feedback round, the course's records are the staff group's only (folders
2770, files 0660) and ``make check-course`` passes for the student; opened up, it fails."""

from __future__ import annotations

import grp
import shutil
import stat
import subprocess
import tempfile
from pathlib import Path

import pytest

from gradertests.course.layout import Course
from gradertests.tests.unix_users import (
    make_group,
    make_user,
    remove_group,
    remove_user,
    run_as,
    unavailable,
    user_checkout,
)

ASSIGNMENT = "01_convex_optimization"
pytestmark = [
    pytest.mark.skipif(unavailable() is not None, reason=str(unavailable())),
    pytest.mark.xdist_group("isolation"),
]


@pytest.fixture(scope="module")
def server(kit_python):
    """A staff group with one member, a student, a course folder and a shared exchange."""
    group = make_group()
    staff, student = make_user(groups=(group,)), make_user()
    base = Path(tempfile.mkdtemp(prefix="graspkit-server-"))
    try:
        base.chmod(0o755)
        checkout = user_checkout(kit_python)
        course = base / "course"
        shutil.copytree(checkout / "notebooks" / ASSIGNMENT, course / "notebooks" / ASSIGNMENT)
        Course.create(course, checkout / "solutions", checkout)
        with (course / "nbgrader_config.py").open("a") as config:
            config.write(f"\nc.GraspkitCourse.staff_group = {group!r}\n")
        subprocess.run(["chown", "-R", f"{staff}:{group}", str(course)], check=True)
        course.chmod(0o2770)  # the README's set-up
        (base / "exchange").mkdir()
        (base / "exchange").chmod(0o1777)
        for user in (staff, student):
            Path(run_as(user, ["sh", "-c", "echo $HOME"]).stdout.strip()).chmod(0o700)
        yield {"group": group, "staff": staff, "student": student, "base": base, "py": kit_python}
    finally:
        remove_user(staff)
        remove_user(student)
        remove_group(group)
        shutil.rmtree(base, ignore_errors=True)


def _run(server: dict, user: str, *argv) -> subprocess.CompletedProcess:
    """Run the users' Python (or a script of its venv) as ``user``, in the user's home."""
    program = argv[0] if str(argv[0]).startswith("/") else server["py"]
    argv = argv[1:] if program == argv[0] else argv
    env = {"GRASPKIT_EXCHANGE": str(server["base"] / "exchange")}
    result = run_as(user, [program, *argv], env=env, timeout=900)
    assert result.returncode == 0, f"{argv}:\n{result.stdout[-2000:]}\n{result.stderr[-3000:]}"
    return result


@pytest.fixture(scope="module")
def after_a_round(server):
    """Publish, fetch and submit (the student), collect, grade, release-feedback (staff)."""
    staff, student, base = server["staff"], server["student"], server["base"]
    course = base / "course"
    _run(server, staff, "-m", "gradertests.course.publish", ASSIGNMENT, "--course", course)
    exchange = ["--course=graspkit", f"--Exchange.root={base / 'exchange'}"]
    nbgrader = server["py"].parent / "nbgrader"
    for step in ("fetch_assignment", "submit"):
        _run(server, student, nbgrader, step, ASSIGNMENT, *exchange)
    staff_only = ["-m", "gradertests.course.permissions", "--course", course, "nbgrader"]
    _run(server, staff, *staff_only, "collect", ASSIGNMENT, "--update")
    _run(server, staff, "-m", "gradertests.grading", "--course", course, "--jobs", "1")
    _run(server, staff, *staff_only, "release_feedback", ASSIGNMENT)
    return server


def _records(course: Path) -> list[Path]:
    tops = [course / name for name in ("submitted", "autograded", "feedback", "reports")]
    found = [course / "gradebook.db", course / "grades.csv", *tops]
    for top in tops:
        found += sorted(top.rglob("*"))
    return found


def _check(server: dict) -> subprocess.CompletedProcess:
    """``make check-course STUDENT=<the student>``, run by the member of staff."""
    course = server["base"] / "course"
    argv = [server["py"], "-m", "gradertests.course.check", "--course", course, server["student"]]
    env = {"GRASPKIT_EXCHANGE": str(server["base"] / "exchange")}
    return run_as(server["staff"], argv, env=env)


def test_after_a_round_the_records_are_staff_only_and_check_course_passes(after_a_round):
    server = after_a_round
    course = server["base"] / "course"
    gid = grp.getgrnam(server["group"]).gr_gid
    assert list((course / "submitted").rglob("*.ipynb")) and list(
        course.glob("feedback/*/*/*.html")
    )
    loose = []
    for path in _records(course):
        found = path.lstat()
        wanted = 0o2770 if stat.S_ISDIR(found.st_mode) else 0o660
        if stat.S_IMODE(found.st_mode) != wanted or found.st_gid != gid:
            loose.append(f"{path}: {oct(stat.S_IMODE(found.st_mode))} gid {found.st_gid}")
    assert loose == [], loose

    checked = _check(server)
    print(checked.stdout)  # what the README shows
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert "check-course passes" in checked.stdout and "REFUSED" not in checked.stdout
    assert "inbound: her own submission" in checked.stdout

    gradebook = course / "gradebook.db"
    run_as(server["staff"], ["/bin/chmod", "o+x", course])
    run_as(server["staff"], ["/bin/chmod", "o+r", gradebook])
    try:
        checked = _check(server)
    finally:
        run_as(server["staff"], ["/bin/chmod", "o-x", course])
        run_as(server["staff"], ["/bin/chmod", "o-r", gradebook])
    print(checked.stdout)
    refused = [line for line in checked.stdout.splitlines() if "REFUSED" in line]
    assert checked.returncode == 1, checked.stdout
    assert [line for line in refused if f"{gradebook}: read" in line], checked.stdout
    for private in ("submitted", "autograded", "feedback", "reports", "grades.csv"):
        assert not [line for line in refused if f"{course}/{private}" in line], checked.stdout


def test_the_student_fetches_her_feedback_page(after_a_round):
    server = after_a_round
    exchange = ["--course=graspkit", f"--Exchange.root={server['base'] / 'exchange'}"]
    nbgrader = server["py"].parent / "nbgrader"
    _run(server, server["student"], nbgrader, "fetch_feedback", ASSIGNMENT, *exchange)
