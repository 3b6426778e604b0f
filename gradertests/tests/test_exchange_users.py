"""The kit's exchange with real unix users: one staff member, two students, a shared exchange.

Each runs the real nbgrader commands as themselves (``runuser``): staff release and
collect in a course folder of their own (``0700``, as a course folder only staff can
read), the students fetch, submit and fetch feedback from their homes (``0755``, as
Debian makes them). Alice, one of the students, tries each attack of issue 20:

- her own inbound entry whose notebook is a link to the key through
  ``/proc/self/cwd`` (the cwd of staff's collect is the course);
- an entry named for Bob, later than his, to replace his submission;
- renaming the course's exchange folder, to put her own in its place;
- reading Bob's nbgrader cache (his submission's secret names his feedback page), his
  inbound entry, the feedback folder's list;
- a submission of her own carrying Bob's secret (as if it had leaked), to overwrite or
  read his feedback page;
- making the course's exchange folder herself before staff's first release.

Each earns nothing, reads nothing, changes nothing: plain nbgrader's collect, run on the
same exchange, shows that the first two would have worked. Grading is not needed: the
feedback pages are fake pages laid out as ``nbgrader generate_feedback`` lays them out.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from gradertests.tests.student_scripts import HAND_MADE_ENTRY, fails, ok
from gradertests.tests.unix_users import (
    home_of,
    make_user,
    open_folder,
    remove_user,
    run_as,
    user_checkout,
)

ID = "01_convex_optimization"
COURSE_ID = "graspkit"
#: What the key holds and a student's release does not.
KEY_MARK = "### BEGIN SOLUTION"
#: A student's answer: a mark in the first answer cell of the fetched notebook.
ANSWER = """
import json, sys
path, mark = sys.argv[1:]
notebook = json.load(open(path))
cell = next(c for c in notebook["cells"] if c["metadata"].get("nbgrader", {}).get("solution"))
cell["source"] = mark
json.dump(notebook, open(path, "w"))
"""


@pytest.fixture(scope="module")
def people(kit_python):
    """Staff and two students (random ``gk`` names), removed at the end even on failure."""
    made = []
    try:
        for _ in range(3):
            made.append(make_user())
            home_of(made[-1]).chmod(0o755)
        yield dict(zip(("staff", "alice", "bob"), made, strict=True)), kit_python
    finally:
        for name in made:
            remove_user(name)


@pytest.fixture
def shared(people):
    """A folder open to all (pytest's are ``0700``) with the course and a place for the root."""
    with open_folder("graspkit-exchange-") as base:
        yield base


def _course(base: Path, staff: str, python: Path) -> Path:
    """A course folder of ``staff``, ``0700``: the course's config, release and key."""
    checkout = user_checkout(python)
    course = base / "course"
    course.mkdir(mode=0o700)
    shutil.copy(checkout / "nbgrader_config.py", course)
    for step in ("notebooks", "solutions"):
        shutil.copytree(checkout / step / ID, course / step / ID)
    (base / "srv").mkdir()
    for path in (course, base / "srv"):
        subprocess.run(["chown", "-R", f"{staff}:{staff}", str(path)], check=True)
    return course


def _nbgrader(user: str, python: Path, cwd: Path, *args: str, root: Path | None = None):
    env = {"GRASPKIT_EXCHANGE": str(root)} if root else {}
    return run_as(user, [python.parent / "nbgrader", *args], cwd=cwd, env=env, timeout=300)


def _student_folder(student: str, root: Path) -> Path:
    """The student's work folder, with the config of the student environment."""
    work = home_of(student) / "work"
    config = (
        "c = get_config()  # noqa: F821\n"
        f"c.CourseDirectory.course_id = {COURSE_ID!r}\n"
        f"c.Exchange.root = {str(root)!r}\n"
        "from graspkit.exchange import STUDENT_EXCHANGE, configure\n"
        "configure(c, STUDENT_EXCHANGE)\n"
    )
    run_as(student, ["mkdir", "-p", work], check=True)
    run_as(student, ["sh", "-c", f"cat > {work}/nbgrader_config.py"], input=config, check=True)
    return work


def _notebook(course: Path, step: str, student: str) -> str:
    return (course / step / student / ID / f"{ID}.ipynb").read_text()


def _fake_feedback(course: Path, staff: str, student: str) -> None:
    folder = course / "feedback" / student / ID
    folder.mkdir(parents=True, exist_ok=True)
    for name in ("timestamp.txt", "submission_secret.txt"):
        shutil.copy(course / "submitted" / student / ID / name, folder / name)
    (folder / f"{ID}.html").write_text(f"<p>feedback of {student}</p>")
    subprocess.run(["chown", "-R", f"{staff}:{staff}", str(course / "feedback")], check=True)


def _fetched_feedback(student: str) -> list[str]:
    pages = (home_of(student) / "work" / ID / "feedback").glob(f"*/{ID}.html")
    return sorted(page.read_text() for page in pages)


@pytest.mark.xdist_group("isolation")
def test_students_round_trip_and_every_attack_earns_nothing(people, shared):
    users, python = people
    staff, alice, bob = users["staff"], users["alice"], users["bob"]
    course, root = _course(shared, staff, python), shared / "srv" / "exchange"
    exchange = root / COURSE_ID

    ok(_nbgrader(staff, python, course, "release_assignment", ID, "--force", root=root))
    modes = {
        p: oct(os.lstat(exchange / p).st_mode & 0o7777) for p in ("..", ".", "inbound", "outbound")
    }
    assert modes == {"..": "0o1777", ".": "0o755", "inbound": "0o3733", "outbound": "0o755"}

    for student in (alice, bob):
        work = _student_folder(student, root)
        ok(_nbgrader(student, python, work, "fetch_assignment", ID))
        ok(run_as(student, [python, "-c", ANSWER, work / ID / f"{ID}.ipynb", f"# {student}'s own"]))
        ok(_nbgrader(student, python, work, "submit", ID))
        cache = home_of(student) / ".local" / "share" / "jupyter" / "nbgrader_cache"
        assert oct(cache.stat().st_mode & 0o777) == "0o700"
    bobs_entry = next(p for p in (exchange / "inbound").iterdir() if p.name.startswith(bob))

    # Alice's attacks on the exchange, before staff collect.
    link = f"/proc/self/cwd/solutions/{ID}/{ID}.ipynb"
    ok(run_as(alice, [python, "-c", HAND_MADE_ENTRY, root, alice, "", "", link]))
    forged = home_of(alice) / "zero.ipynb"
    forged.write_text(_notebook_text(course, "forged, worth zero"))
    ok(run_as(alice, [python, "-c", HAND_MADE_ENTRY, root, bob, forged, "", ""]))
    assert fails(alice, f"mv {exchange} {root}/moved"), "she renamed the course folder"
    assert fails(alice, f"rm -rf {exchange}/inbound {exchange}/outbound")
    assert fails(alice, f"cat {home_of(bob)}/.local/share/jupyter/nbgrader_cache/*/*/*secret*")
    assert fails(alice, f"ls {exchange}/inbound")
    assert fails(alice, f"cat '{bobs_entry}/submission_secret.txt'"), "Bob's entry is open"
    assert fails(alice, f"ls {course}/solutions"), "the key is open"

    # What plain nbgrader's collect would have made of it, on the same exchange.
    plain = "--ExchangeFactory.collect=nbgrader.exchange.default.collect.ExchangeCollect"
    args = ("collect", ID, "--update", plain, "--CourseDirectory.submitted_directory=plain")
    ok(_nbgrader(staff, python, course, *args, root=root))
    assert KEY_MARK in _notebook(course, "plain", alice), "the link attack did not bite"
    assert "forged, worth zero" in _notebook(course, "plain", bob), "the forgery did not bite"

    # The kit's collect: the honest submissions, and the two entries refused by name.
    collected = _nbgrader(staff, python, course, "collect", ID, "--update", root=root)
    assert collected.returncode == 1, collected.stderr
    assert f"/{ID}.ipynb is a symbolic link" in collected.stderr
    assert f"is owned by {alice}, not by {bob}" in collected.stderr
    for student in (alice, bob):
        assert (course / "submitted" / student / ID).is_dir(), collected.stderr
        assert f"# {student}'s own" in _notebook(course, "submitted", student)
    assert KEY_MARK not in _notebook(course, "submitted", alice)
    assert fails(alice, f"cat {course}/submitted/{bob}/{ID}/{ID}.ipynb")

    # Feedback: each page reaches its own student, in a folder no student lists.
    for student in (alice, bob):
        _fake_feedback(course, staff, student)
    ok(_nbgrader(staff, python, course, "release_feedback", ID, root=root))
    assert oct((exchange / "feedback").stat().st_mode & 0o7777) == "0o711"
    assert fails(alice, f"ls {exchange}/feedback")
    for student in (alice, bob):
        ok(_nbgrader(student, python, home_of(student) / "work", "fetch_feedback", ID))
        assert _fetched_feedback(student) == [f"<p>feedback of {student}</p>"]
    pages_before = {p: p.read_text() for p in (exchange / "feedback").iterdir()}

    # Alice submits with Bob's secret (as if it had leaked): released to neither.
    secret = (course / "submitted" / bob / ID / "submission_secret.txt").read_text()
    mine = home_of(alice) / "work" / ID / f"{ID}.ipynb"
    ok(run_as(alice, [python, "-c", HAND_MADE_ENTRY, root, alice, mine, secret, ""]))
    _nbgrader(staff, python, course, "collect", ID, "--update", root=root)  # refuses the forgery
    assert (course / "submitted" / alice / ID / "submission_secret.txt").read_text() == secret
    shutil.rmtree(course / "feedback" / alice)
    _fake_feedback(course, staff, alice)
    released = _nbgrader(staff, python, course, "release_feedback", ID, root=root)
    assert released.returncode == 1 and f"secret is also in the submission of {bob}" in (
        released.stderr
    ), released.stderr
    assert {p: p.read_text() for p in (exchange / "feedback").iterdir()} == pages_before
    assert _fetched_feedback(bob) == [f"<p>feedback of {bob}</p>"]


def _notebook_text(course: Path, mark: str) -> str:
    release = json.loads((course / "notebooks" / ID / f"{ID}.ipynb").read_text())
    release["cells"][0]["source"] = mark
    return json.dumps(release)


@pytest.mark.xdist_group("isolation")
def test_release_refuses_a_course_folder_a_student_made_first(people, shared):
    users, python = people
    staff, alice = users["staff"], users["alice"]
    course, root = _course(shared, staff, python), shared / "srv" / "exchange"
    root.mkdir(mode=0o1777)
    root.chmod(0o1777)  # as an admin makes it, before staff's first release
    assert not fails(alice, f"mkdir -m 777 {root}/{COURSE_ID}")
    refused = _nbgrader(staff, python, course, "release_assignment", ID, root=root)
    assert refused.returncode == 1
    assert f"{root}/{COURSE_ID} (mode 0777, owner {alice}) is owned by {alice}" in refused.stderr
    assert f"rm -r {root}/{COURSE_ID}" in refused.stderr
    assert not (root / COURSE_ID / "outbound").exists()
    shutil.rmtree(root / COURSE_ID)  # what the fix says, done as root
    root.chmod(0o777)  # nbgrader's own mode: no sticky bit
    refused = _nbgrader(staff, python, course, "release_assignment", ID, root=root)
    assert refused.returncode == 1 and f"fix: chmod 1777 {root}" in refused.stderr
    root.chmod(0o1777)
    ok(_nbgrader(staff, python, course, "release_assignment", ID, root=root))
    assert (root / COURSE_ID / "outbound" / ID / f"{ID}.ipynb").exists()
