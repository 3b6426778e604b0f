import json
import re
from pathlib import Path

import numpy as np
import pytest

from graspkit.plotting import Layer, rotatable_figure

CHROMIUM = Path("/usr/bin/chromium")


def _figure():
    tetrahedron = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    faces = tetrahedron[[[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]]
    return rotatable_figure(
        "A tetrahedron",
        [
            Layer("faces", "#1f77b4", triangles=faces),
            Layer("corners", "#d62728", points=tetrahedron),
            Layer("", "#000000", segments=[[[0, 0, 0], [0.5, 0.5, 0.5]]]),
        ],
        labels=("f_x", "f_y", "tau"),
    )


def _data(html):
    return json.loads(re.search(r"const d = (\{.*?\}), canvas", html, re.S).group(1))


def test_the_geometry_travels_into_the_page_as_given():
    data = _data(_figure().html)
    assert data["title"] == "A tetrahedron"
    assert [layer["label"] for layer in data["layers"]] == ["faces", "corners", ""]
    assert np.shape(data["layers"][0]["triangles"]) == (4, 3, 3)
    assert np.shape(data["layers"][1]["points"]) == (4, 3)
    assert [axis["label"] for axis in data["axes"]] == ["f_x", "f_y", "tau"]
    assert data["center"] == [0.5, 0.5, 0.5]


def test_the_page_fetches_nothing_and_a_title_cannot_close_the_script():
    html = rotatable_figure("</script><b>", [Layer("p", "#000", points=[[0, 0, 0]])]).html
    assert "http" not in html and "src=" not in html
    assert html.count("</script>") == 1
    assert "&lt;/script>" in html  # in the canvas's label


def test_the_same_figure_gets_the_same_id_and_another_figure_another():
    assert _data(_figure().html)["id"] == _data(_figure().html)["id"]
    other = rotatable_figure("Other", [Layer("p", "#000", points=[[1, 2, 3]])])
    assert _data(other.html)["id"] != _data(_figure().html)["id"]


@pytest.mark.parametrize(
    ("layer", "message"),
    [
        (
            Layer("p", "#000", points=[[0, 0]]),
            r"layers\[0\].points: .* k x 3",
        ),
        (Layer("s", "#000", segments=[[0, 0, 0]]), r"layers\[0\].segments: .* k x 2 x 3"),
        (Layer("t", "#000", triangles=[[[0, 0, 0]] * 2]), r"layers\[0\].triangles: .* k x 3 x 3"),
        (Layer("nothing", "#000"), "layers: expected something to draw"),
    ],
)
def test_bad_geometry_is_named(layer, message):
    with pytest.raises(ValueError, match=message):
        rotatable_figure("bad", [layer])


def test_three_axis_names_are_required():
    with pytest.raises(ValueError, match="labels: expected three axis names, got 2"):
        rotatable_figure("bad", [Layer("p", "#000", points=[[0, 0, 0]])], labels=("x", "y"))


@pytest.mark.skipif(not CHROMIUM.exists(), reason="needs Debian's chromium")
def test_it_draws_in_a_browser_and_turns_when_dragged(tmp_path):
    sync_playwright = pytest.importorskip("playwright.sync_api").sync_playwright
    page_file = tmp_path / "figure.html"
    page_file.write_text(f"<html><body>{_figure().html}</body></html>")
    args = ["--no-sandbox", "--disable-gpu", "--disable-background-networking"]
    args += ["--disable-component-update", "--disable-sync", "--no-first-run"]
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=args)
        page = browser.new_page()
        errors = []
        page.on("pageerror", lambda error: errors.append(str(error)))
        page.goto(page_file.as_uri())
        canvas = page.locator("canvas")
        pixels = "c => c.toDataURL()"
        before = canvas.evaluate(pixels)
        box = canvas.bounding_box()
        page.mouse.move(box["x"] + 100, box["y"] + 100)
        page.mouse.down()
        page.mouse.move(box["x"] + 180, box["y"] + 130, steps=4)
        page.mouse.up()
        after = canvas.evaluate(pixels)
        blank = page.evaluate(
            "() => { const c = document.createElement('canvas');"
            " c.width = 460; c.height = 380; return c.toDataURL(); }"
        )
        browser.close()
    assert not errors, errors
    assert before != blank, "nothing was drawn"
    assert after != before, "dragging did not turn the view"
