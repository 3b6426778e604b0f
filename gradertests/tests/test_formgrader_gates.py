"""The formgrader's Release and Generate buttons go through the kit's gates: the requests the
buttons send, to staff's ``make lab LAB_DIR=solutions`` (the browser test presses them)."""

from __future__ import annotations

import pytest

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
