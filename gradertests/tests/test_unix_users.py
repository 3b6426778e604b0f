"""The real-users helper: users and groups made and removed, commands run as them, and a
Python they can run with the kit when the checkout and the kit's venv are closed to them."""

from __future__ import annotations

import grp
import os
import pwd
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from gradertests.course.layout import REPO_ROOT
from gradertests.tests.unix_users import (
    SITE,
    home_of,
    make_group,
    make_user,
    open_folder,
    remove_group,
    remove_user,
    run_as,
    unavailable,
    unix_user,
    user_python,
)

needs_users = pytest.mark.skipif(bool(unavailable()), reason=str(unavailable()))


@pytest.mark.parametrize("prefix", ["", "GK", "gk-x", "1gk", "g" * 17, 7])
def test_make_user_refuses_a_prefix_that_is_not_a_short_lowercase_word(prefix):
    with pytest.raises(ValueError, match="prefix must be"):
        make_user(prefix)


def test_make_user_refuses_groups_given_as_one_string():
    with pytest.raises(TypeError, match="groups must be a sequence"):
        make_user("gk", groups="staff")


def test_run_as_refuses_a_command_line_given_as_one_string_and_an_unknown_user():
    with pytest.raises(TypeError, match="argv must be"):
        run_as("nobody", "id -u")
    with pytest.raises(ValueError, match="user must name an existing user"):
        run_as("gk-no-such-user", ["id"])


@needs_users
def test_a_user_is_made_in_its_groups_and_removed_with_its_home_and_processes():
    staff = make_group("gkstaff")
    try:
        name = make_user("gktest", groups=[staff])
        try:
            home = home_of(name)
            assert home.is_dir() and home.owner() == name
            assert staff in run_as(name, ["id", "-Gn"]).stdout.split()
            sleeper = subprocess.Popen(["runuser", "-u", name, "--", "sleep", "300"])
            time.sleep(0.2)
        finally:
            remove_user(name)
        assert sleeper.wait(timeout=10) != 0  # killed, not finished
        with pytest.raises(KeyError):
            pwd.getpwnam(name)
        assert not home.exists()
        remove_user(name)  # gone already: nothing to do
    finally:
        remove_group(staff)
    with pytest.raises(KeyError):
        grp.getgrnam(staff)


@needs_users
def test_unix_user_is_removed_when_the_block_fails():
    with pytest.raises(RuntimeError, match="the test failed"), unix_user() as name:
        assert pwd.getpwnam(name)
        raise RuntimeError("the test failed")
    with pytest.raises(KeyError):
        pwd.getpwnam(name)


@needs_users
def test_run_as_runs_as_the_user_in_its_home_with_a_clean_environment(monkeypatch):
    monkeypatch.setenv("GRASPKIT_ROOTS_SECRET", "leaked")
    with unix_user() as name:
        done = run_as(name, ["sh", "-c", "id -un; pwd; env"], env={"EXTRA": "given"})
        said = done.stdout.splitlines()
        assert said[:2] == [name, str(home_of(name))]
        assert "EXTRA=given" in said and f"HOME={home_of(name)}" in said
        assert not [line for line in said if "GRASPKIT_ROOTS_SECRET" in line]
        assert run_as(name, ["sh", "-c", "exit 3"]).returncode == 3


@needs_users
def test_user_python_refuses_a_folder_closed_to_others_or_not_empty():
    with tempfile.TemporaryDirectory() as closed:  # mode 0700
        (Path(closed) / "root").mkdir(mode=0o755)
        with pytest.raises(ValueError, match="root must lie in folders every user may enter"):
            user_python(Path(closed) / "root")
        Path(closed).chmod(0o755)
        (Path(closed) / "root" / "something").touch()
        with pytest.raises(ValueError, match="root must be an existing empty folder"):
            user_python(Path(closed) / "root")


PROBE = """
import json, sys, graspkit, gradertests, nbgrader, nbconvert, jupyter_core.paths
print(json.dumps({
    "files": [graspkit.__file__, gradertests.__file__, nbgrader.__file__, nbconvert.__file__],
    "path": sys.path,
    "jupyter": jupyter_core.paths.jupyter_path(),
}))
"""


@needs_users
@pytest.mark.xdist_group("isolation")  # the worker that builds kit_python for the isolation tests
def test_user_python_runs_the_kit_for_a_user_without_reaching_the_checkout(kit_python):
    import json

    root = kit_python.parents[2]
    private = [str(REPO_ROOT.resolve()), str(Path(sys.prefix).resolve())]
    with unix_user() as name:
        probe = run_as(name, [kit_python, "-c", PROBE])
        assert probe.returncode == 0, probe.stderr
        found = json.loads(probe.stdout)
        for path in found["files"] + found["path"]:
            assert not any(path.startswith(p) for p in private), path
        assert all(path.startswith(str(root)) for path in found["files"]), found["files"]
        assert str(root / "venv" / "share" / "jupyter") in found["jupyter"]
        for script in (["nbgrader", "--version"], ["alembic", "--help"], ["jupyter", "--paths"]):
            done = run_as(name, [kit_python.parent / script[0], *script[1:]])
            assert done.returncode == 0, (script, done.stderr)
        planted = run_as(name, ["touch", str(root / "venv" / SITE / "planted.pth")])
        assert planted.returncode != 0  # root's files, not the user's
        assert (root / "checkout" / "gradertests" / "__init__.py").stat().st_uid == 0
        assert os.access(root / "checkout" / ".git", os.F_OK)


@needs_users
def test_user_python_opens_a_checkout_made_with_a_strict_umask(tmp_path):
    checkout = tmp_path / "checkout"  # not a git work tree: its folders are copied
    (checkout / "gradertests" / "secretive").mkdir(parents=True, mode=0o700)
    key = checkout / "gradertests" / "secretive" / "module.py"
    key.write_text("ANSWER = 42\n")
    key.chmod(0o600)
    with open_folder("graspkit-python-") as root:
        python = user_python(root, checkout=checkout)
        with unix_user() as name:
            read = run_as(
                name, [python, "-c", "import gradertests.secretive.module as m; print(m.ANSWER)"]
            )
            assert (read.returncode, read.stdout) == (0, "42\n"), read.stderr
        assert stat.S_IMODE(key.stat().st_mode) == 0o600  # the original is left as it was
