"""``make lectures``: the solved notebooks as a static site for the lecture hall.

Every solution notebook (``gradertests.course.present_assignments()``) goes through one
declared pipeline of nbconvert preprocessors, then nbconvert's ``HTMLExporter``:

1. :class:`~nbgrader.preprocessors.ClearHiddenTests` removes the hidden-test regions and
   :class:`DropEmptyTestCells` drops the graded cells left with nothing but comments;
2. :class:`ShowSolutions` keeps the solution code and removes its ``### BEGIN SOLUTION``
   / ``### END SOLUTION`` marker lines;
3. :class:`ClearRubrics` cuts the rubric (a line ``---`` then ``**Rubric``...) off every
   written answer, keeping the model answer;
4. :class:`ExecuteInFreshKernel` runs the notebook top to bottom in a new kernel (nbclient,
   errors fatal, widget state stored so ipywidgets render without a kernel), with the
   repository root on ``PYTHONPATH`` and ``MPLBACKEND`` unset, so figures come from the
   kernel's inline backend and are embedded in the page as base64 PNG.

The site, ``build/lectures/`` by default, has an ``index.html`` listing one page per
walkthrough under the title of its first heading. Nothing is fetched while building.
Math is typeset by MathJax when a page is viewed: from a copy shipped next to the pages
(``mathjax/``, taken from the ``jupyter-server-mathjax`` package) when that package is
installed, else from the public CDN nbconvert uses by default. Pages that hold
ipywidgets load the widget renderer from its CDN when viewed; their figures are plain
PNG outputs and show without it.
"""

from __future__ import annotations

import argparse
import html
import os
import re
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import nbformat
from nbclient import NotebookClient
from nbconvert import HTMLExporter
from nbconvert.preprocessors import Preprocessor
from nbgrader.preprocessors import ClearHiddenTests
from traitlets import Integer, Unicode

from gradertests.course import REPO_ROOT, notebook_path, present_assignments

__all__ = [
    "ClearRubrics",
    "DropEmptyTestCells",
    "ExecuteInFreshKernel",
    "Lecture",
    "ShowSolutions",
    "build_lectures",
    "lecture_exporter",
    "lecture_notebook",
    "lecture_preprocessors",
    "main",
    "title_of",
]

DEFAULT_TARGET = REPO_ROOT / "build" / "lectures"
CDN_MATHJAX = (
    "https://cdnjs.cloudflare.com/ajax/libs/mathjax/2.7.7/latest.js?config=TeX-AMS_CHTML-full,Safe"
)
# jupyter-server-mathjax ships MathJax 2.7 with this combined configuration.
LOCAL_MATHJAX = "mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full,Safe"
RUBRIC = re.compile(r"^---[ \t]*\n\*\*Rubric.*\Z", re.M | re.S)


def _nbgrader(cell: nbformat.NotebookNode) -> dict:
    return cell.metadata.get("nbgrader", {})


class DropEmptyTestCells(Preprocessor):
    """Drop the graded test cells that hold only comments and blank lines.

    Run after :class:`~nbgrader.preprocessors.ClearHiddenTests`: a hidden-test cell is
    then left with its header comment alone, which says nothing in a lecture.
    """

    def preprocess(self, nb, resources):
        """Keep every cell but the comment-only graded code cells."""

        def empty(cell) -> bool:
            meta = _nbgrader(cell)
            code = [
                line
                for line in cell.source.splitlines()
                if line.strip() and not line.lstrip().startswith("#")
            ]
            return cell.cell_type == "code" and meta.get("grade") and not code

        nb.cells = [cell for cell in nb.cells if not empty(cell)]
        return nb, resources


class ShowSolutions(Preprocessor):
    """Keep the solution code of answer cells and remove the solution marker lines."""

    begin = Unicode("### BEGIN SOLUTION", help="The line that opens a solution region.").tag(
        config=True
    )
    end = Unicode("### END SOLUTION", help="The line that closes a solution region.").tag(
        config=True
    )

    def preprocess_cell(self, cell, resources, index):
        """Drop the marker lines of one cell; everything between them stays."""
        markers = (self.begin, self.end)
        lines = cell.source.split("\n")
        cell.source = "\n".join(line for line in lines if line.strip() not in markers)
        return cell, resources


class ClearRubrics(Preprocessor):
    """Cut the rubric off every written answer: from a line ``---`` then ``**Rubric`` on."""

    def preprocess_cell(self, cell, resources, index):
        """Keep the model answer of a manually graded markdown cell, drop its rubric."""
        if cell.cell_type == "markdown" and _nbgrader(cell).get("solution"):
            cell.source = RUBRIC.sub("", cell.source).rstrip()
        return cell, resources


class ExecuteInFreshKernel(Preprocessor):
    """Run the notebook in a new kernel with nbclient; any error stops the build.

    The kernel runs in the notebook's folder with the repository root on ``PYTHONPATH``
    and without ``MPLBACKEND``, so matplotlib uses the kernel's inline backend.
    """

    timeout = Integer(120, help="Seconds a cell may run.").tag(config=True)
    kernel_name = Unicode("python3", help="The kernel to run the notebook in.").tag(config=True)

    def preprocess(self, nb, resources):
        """Execute every cell, store the widget state in the notebook's metadata."""
        env = dict(os.environ)
        env.pop("MPLBACKEND", None)
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO_ROOT), env.get("PYTHONPATH")]))
        client = NotebookClient(
            nb,
            timeout=self.timeout,
            kernel_name=self.kernel_name,
            allow_errors=False,
            store_widget_state=True,
            record_timing=False,
            resources={"metadata": {"path": resources.get("metadata", {}).get("path", ".")}},
        )
        client.execute(env=env)
        return nb, resources


def lecture_preprocessors() -> list[Preprocessor]:
    """The lecture pipeline, in the order it runs (see the module docstring)."""
    return [
        ClearHiddenTests(enabled=True),
        DropEmptyTestCells(enabled=True),
        ShowSolutions(enabled=True),
        ClearRubrics(enabled=True),
        ExecuteInFreshKernel(enabled=True),
    ]


def lecture_notebook(source: Path) -> nbformat.NotebookNode:
    """Read the instructor notebook at ``source`` and run the lecture pipeline on it."""
    notebook = nbformat.read(source, as_version=4)
    resources = {"metadata": {"path": str(Path(source).parent)}}
    for preprocessor in lecture_preprocessors():
        notebook, resources = preprocessor(notebook, resources)
    notebook.metadata["title"] = title_of(notebook)
    return notebook


def lecture_exporter(mathjax_url: str = CDN_MATHJAX) -> HTMLExporter:
    """The ``HTMLExporter`` of nbconvert (lab template), typesetting math from ``mathjax_url``."""
    exporter = HTMLExporter(template_name="lab")
    exporter.mathjax_url = mathjax_url
    return exporter


def title_of(notebook: nbformat.NotebookNode) -> str:
    """The text of the first markdown heading of ``notebook`` (its id when it has none)."""
    for cell in notebook.cells:
        if cell.cell_type != "markdown":
            continue
        for line in cell.source.splitlines():
            heading = re.match(r"#+\s+(.*\S)", line)
            if heading:
                return heading.group(1).strip()
    return str(notebook.metadata.get("title", "untitled"))


@dataclass(frozen=True)
class Lecture:
    """One page of the site: an assignment's walkthrough, executed and exported."""

    assignment: str
    title: str
    page: Path
    notebook: nbformat.NotebookNode
    seconds: float


def _local_mathjax(target: Path) -> str | None:
    """Copy the MathJax of ``jupyter-server-mathjax`` under ``target``; its URL, or None."""
    try:
        import jupyter_server_mathjax
    except ImportError:
        return None
    static = Path(jupyter_server_mathjax.__file__).parent / "static"
    if not (static / "MathJax.js").exists():
        return None
    shutil.copytree(static, target / "mathjax", dirs_exist_ok=True)
    return LOCAL_MATHJAX


def _index(lectures: list[Lecture]) -> str:
    items = "\n".join(
        f'  <li><a href="{html.escape(lecture.page.name)}">{html.escape(lecture.title)}</a>'
        f" <code>{html.escape(lecture.assignment)}</code></li>"
        for lecture in lectures
    )
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>graspkit lectures</title>
<style>
body {{ font-family: sans-serif; max-width: 46em; margin: 2em auto; line-height: 1.5; }}
code {{ color: #555; }}
</style>
</head>
<body>
<h1>graspkit lectures</h1>
<p>The solved walkthroughs of the course, run top to bottom: convex optimization first,
then wrenches, grasp maps, friction cones and contact forces.</p>
<ol>
{items}
</ol>
</body>
</html>
"""


def build_lectures(
    target: Path = DEFAULT_TARGET,
    assignments: list[str] | None = None,
    solutions: Path = REPO_ROOT / "solutions",
) -> list[Lecture]:
    """Execute and export every walkthrough into ``target``; write its ``index.html``.

    Parameters
    ----------
    target : path
        The site folder; created when missing, pages in it are overwritten.
    assignments : list of str, optional
        The assignment ids, in order; all present ones by default.
    solutions : path
        The folder of the instructor notebooks.

    Returns
    -------
    list of Lecture
        One per page, in the order of the index.

    Raises
    ------
    nbclient.exceptions.CellExecutionError
        If a cell of a walkthrough raises.
    """
    target = Path(target)
    target.mkdir(parents=True, exist_ok=True)
    assignments = present_assignments() if assignments is None else list(assignments)
    exporter = lecture_exporter(_local_mathjax(target) or CDN_MATHJAX)
    lectures = []
    for assignment in assignments:
        start = time.perf_counter()
        notebook = lecture_notebook(notebook_path(solutions, assignment))
        body, _ = exporter.from_notebook_node(
            notebook, resources={"metadata": {"name": assignment}}
        )
        page = target / f"{assignment}.html"
        page.write_text(body, encoding="utf-8")
        seconds = time.perf_counter() - start
        lectures.append(Lecture(assignment, notebook.metadata["title"], page, notebook, seconds))
    (target / "index.html").write_text(_index(lectures), encoding="utf-8")
    return lectures


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point: ``python -m gradertests.lectures [ASSIGNMENT ...]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("assignments", nargs="*", help="assignment ids (default: all present)")
    parser.add_argument("--to", type=Path, default=DEFAULT_TARGET, help="site folder")
    args = parser.parse_args(argv)
    for lecture in build_lectures(args.to, args.assignments or None):
        print(f"lecture {lecture.assignment}: {lecture.page} ({lecture.seconds:.1f} s)")
    print(f"index: {Path(args.to) / 'index.html'}")


if __name__ == "__main__":
    main()
