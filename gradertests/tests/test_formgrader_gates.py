"""The formgrader's Release and Generate buttons go through the kit's gates: the requests the
buttons send, to staff's ``make lab LAB_DIR=solutions`` (the browser test presses them)."""

from __future__ import annotations

import secrets
import shutil
import stat
from datetime import UTC, datetime

import pytest

from gradertests.course.config import exchange_root, load_config
from gradertests.course.release import is_generated
from gradertests.tests.formgrader_course import (
    EARLY,
    EDIT,
    EDITED,
    SAFE,
    Formgrader,
    edit_release,
    kept,
    published,
    staff_lab,
)


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    with staff_lab(tmp_path_factory.mktemp("formgrader")) as (course, lab):
        yield course, lab


@pytest.mark.xdist_group("formgrader")
def test_release_publishes_nothing_that_make_publish_refuses(served):
    course, lab = served
    api = Formgrader(lab)
    refused = api.press(EARLY, "release")
    assert refused["success"] is False, refused
    assert "not published" in refused["log"] and "open until" in refused["log"], refused
    assert not published(course, EARLY)
    accepted = api.press(SAFE, "release")
    assert accepted["success"] is True, accepted
    assert published(course, SAFE)


@pytest.mark.xdist_group("formgrader")
def test_generate_keeps_an_edited_release_and_leaves_a_fingerprinted_one(served):
    course, lab = served
    api = Formgrader(lab)
    release = edit_release(course, EDITED)
    result = api.press(EDITED, "assign")
    assert result["success"] is True, result
    assert "KEPT" in result["log"], result["log"][-2000:]
    [moved] = kept(course, EDITED)
    assert EDIT in moved.read_text()
    assert is_generated(release) and EDIT not in release.read_text()

    unedited = course.path("notebooks", "03_grasp_map")
    result = api.press("03_grasp_map", "assign")
    assert result["success"] is True, result
    assert kept(course, "03_grasp_map") == [] and is_generated(unedited)


@pytest.mark.xdist_group("formgrader")
def test_collect_leaves_the_submission_staff_only_whatever_its_inbound_modes(served):
    course, lab = served
    inbound = exchange_root(load_config(course.root)) / "graspkit" / "inbound"
    inbound.mkdir(parents=True, exist_ok=True)
    # What nbgrader's submit writes (the kit's collect refuses anything else), now.
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S.%f %Z")
    entry = inbound / f"root+{SAFE}+{stamp}+{secrets.token_urlsafe(9)}"
    entry.mkdir()
    shutil.copy(course.path("notebooks", SAFE), entry)
    (entry / "timestamp.txt").write_text(stamp)
    (entry / "submission_secret.txt").write_text(secrets.token_hex(64))
    for path in (entry, *entry.iterdir()):
        path.chmod(0o777)  # a student's umask of 0: nbgrader's copytree carries it over
    result = Formgrader(lab).press(SAFE, "collect")
    assert result["success"] is True, result
    collected = course.path("submitted", SAFE, "root").parent
    modes = {p.name: oct(stat.S_IMODE(p.stat().st_mode)) for p in (collected, *collected.iterdir())}
    assert modes == {
        SAFE: "0o700",
        f"{SAFE}.ipynb": "0o600",
        "timestamp.txt": "0o600",
        "submission_secret.txt": "0o600",
    }, modes
