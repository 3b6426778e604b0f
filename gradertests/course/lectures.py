"""``make lectures``: the solved notebooks as a static site for the lecture hall.

Every solution notebook (``gradertests.course.layout.present_assignments()``) goes through one
declared pipeline of nbconvert preprocessors, then nbconvert's ``HTMLExporter``:

1. :class:`~nbgrader.preprocessors.ClearHiddenTests` removes the hidden-test regions and
   :class:`DropEmptyTestCells` drops the graded cells left with nothing but comments;
2. :class:`ShowSolutions` keeps the solution code and removes its ``### BEGIN SOLUTION``
   / ``### END SOLUTION`` marker lines;
3. :class:`ClearRubrics` cuts the rubric (a line ``---`` then ``**Rubric``...) off every
   written answer, keeping the model answer;
4. :class:`SiteLinks` points the notebooks' links to ``conventions.md`` (the copy beside
   each notebook) at the site's ``conventions.html``;
5. :class:`ExecuteInFreshKernel` runs the notebook top to bottom in a new kernel (nbclient,
   errors fatal, widget state stored in the notebook), with the repository root on
   ``PYTHONPATH`` and ``MPLBACKEND`` unset, so figures come from the kernel's inline
   backend and are embedded in the page as base64 PNG.

The site, ``build/lectures/`` by default, is one page per walkthrough (under the title
of its first heading) between an ``index.html`` and ``conventions.html`` (the course's
``docs/conventions.md``, the page every notebook links to); every page has a contents
bar and previous/next links (template ``templates/graspkit_lecture``). Nothing is
fetched while building or viewing: math is typeset by the MathJax copied beside the
pages with its TeX fonts (:func:`gradertests.course.offline_math.ship_mathjax`); the figures
of the interactive explorers are in the pages, their sliders need a kernel (no widget
renderer is loaded).
"""

from __future__ import annotations

import argparse
import functools
import os
import re
import time
from dataclasses import dataclass
from pathlib import Path

import nbformat
from nbclient import NotebookClient
from nbconvert import HTMLExporter
from nbconvert.preprocessors import Preprocessor
from nbgrader.preprocessors import ClearHiddenTests
from traitlets import Integer, Unicode, default

from gradertests.course.config import load_config
from gradertests.course.layout import REPO_ROOT, notebook_path, present_assignments
from gradertests.course.markers import Markers, markers, strip_rubric
from gradertests.course.offline_math import ship_mathjax
from gradertests.grading.feedback import TEMPLATES

__all__ = [
    "ClearRubrics",
    "DropEmptyTestCells",
    "ExecuteInFreshKernel",
    "Lecture",
    "ShowSolutions",
    "SiteLinks",
    "build_lectures",
    "lecture_exporter",
    "lecture_notebook",
    "lecture_preprocessors",
    "main",
    "title_of",
]

DEFAULT_TARGET = REPO_ROOT / "build" / "lectures"
CONVENTIONS = REPO_ROOT / "docs" / "conventions.md"
TEMPLATE_NAME = "graspkit_lecture"
SITE_TITLE = "graspkit lectures"
# A notebook links the copy of the conventions beside it; the site has it as a page.
PAGES_OF_FILES = {"conventions.md": "conventions.html"}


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
    """Keep the solution code of answer cells and remove the solution marker lines.

    The markers are nbgrader's ``ClearSolutions`` delimiters (:mod:`gradertests.course.markers`).
    """

    @functools.cached_property
    def _markers(self) -> Markers:
        return markers(self.config)

    def preprocess_cell(self, cell, resources, index):
        """Drop the marker lines of one cell; everything between them stays."""
        cell.source = self._markers.without_solution_markers(cell.source)
        return cell, resources


class ClearRubrics(Preprocessor):
    """Cut the rubric off every written answer: from a line ``---`` then ``**Rubric`` on."""

    def preprocess_cell(self, cell, resources, index):
        """Keep the model answer of a manually graded markdown cell, drop its rubric."""
        if cell.cell_type == "markdown" and _nbgrader(cell).get("solution"):
            cell.source = strip_rubric(cell.source)
        return cell, resources


class ExecuteInFreshKernel(Preprocessor):
    """Run the notebook in a new kernel with nbclient; any error stops the build.

    The kernel runs in the notebook's folder with the repository root on ``PYTHONPATH``
    and without ``MPLBACKEND``, so matplotlib uses the kernel's inline backend.
    """

    timeout = Integer(help="Seconds a cell may run (default: the course's c.Execute.timeout).").tag(
        config=True
    )
    kernel_name = Unicode("python3", help="The kernel to run the notebook in.").tag(config=True)

    @default("timeout")
    def _course_timeout(self) -> int:
        from nbgrader.preprocessors import Execute

        return Execute(config=load_config(REPO_ROOT)).timeout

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


class SiteLinks(Preprocessor):
    """Point the markdown links to files that are pages of the site at those pages."""

    def preprocess_cell(self, cell, resources, index):
        """Rewrite ``](conventions.md)`` to ``](conventions.html)``, and so on."""
        if cell.cell_type == "markdown":
            for name, page in PAGES_OF_FILES.items():
                cell.source = cell.source.replace(f"]({name})", f"]({page})")
        return cell, resources


def lecture_preprocessors() -> list[Preprocessor]:
    """The lecture pipeline, in the order it runs (see the module docstring)."""
    return [
        ClearHiddenTests(enabled=True),
        DropEmptyTestCells(enabled=True),
        ShowSolutions(enabled=True),
        ClearRubrics(enabled=True),
        SiteLinks(enabled=True),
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


def lecture_exporter() -> HTMLExporter:
    """The ``HTMLExporter`` of nbconvert with the site's template (the lab one, extended)."""
    return HTMLExporter(template_name=TEMPLATE_NAME, extra_template_basedirs=[str(TEMPLATES)])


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


def _markdown_page(title: str, markdown: str) -> nbformat.NotebookNode:
    """A page of the site that is not a walkthrough: one markdown cell."""
    cell = nbformat.v4.new_markdown_cell(markdown)
    return nbformat.v4.new_notebook(cells=[cell], metadata={"title": title})


def _index(lectures: list[Lecture]) -> nbformat.NotebookNode:
    items = "\n".join(
        f"{n}. [{lecture.title}]({lecture.page.name}) (`{lecture.assignment}`)"
        for n, lecture in enumerate(lectures, 1)
    )
    text = (
        f"# {SITE_TITLE}\n\nThe solved walkthroughs of the course, run top to bottom: convex "
        "optimization first, then wrenches, grasp maps, friction cones and contact forces.\n\n"
        f"{items}\n\nThe notation of every page: [the course conventions](conventions.html)."
    )
    return _markdown_page(SITE_TITLE, text)


def _site(pages: list[tuple[str, str]], current: int) -> dict:
    """The contents bar and the previous/next links of page ``current`` of ``pages``."""
    entries = [{"href": href, "title": title} for href, title in pages]
    return {
        "pages": [dict(entry, current=i == current) for i, entry in enumerate(entries)],
        "previous": entries[current - 1] if current > 0 else None,
        "next": entries[current + 1] if current + 1 < len(entries) else None,
    }


def build_lectures(
    target: Path = DEFAULT_TARGET,
    assignments: list[str] | None = None,
    solutions: Path = REPO_ROOT / "solutions",
) -> list[Lecture]:
    """Execute and export every walkthrough into ``target``, beside an index and the conventions.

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
    lectures = []
    for assignment in assignments:
        start = time.perf_counter()
        notebook = lecture_notebook(notebook_path(solutions, assignment))
        page = target / f"{assignment}.html"
        lectures.append(
            Lecture(
                assignment, notebook.metadata["title"], page, notebook, time.perf_counter() - start
            )
        )
    conventions = _markdown_page("graspkit conventions", CONVENTIONS.read_text(encoding="utf-8"))
    pages = [("index.html", "Contents", _index(lectures))]
    pages += [(lecture.page.name, lecture.title, lecture.notebook) for lecture in lectures]
    pages += [("conventions.html", "Conventions", conventions)]
    mathjax, exporter = ship_mathjax(target), lecture_exporter()
    for current, (name, _, notebook) in enumerate(pages):
        site = _site([(href, title) for href, title, _ in pages], current)
        resources = {
            "metadata": {"name": Path(name).stem},
            "graspkit": {"site": site, "mathjax": mathjax},
        }
        body, _ = exporter.from_notebook_node(notebook, resources=resources)
        (target / name).write_text(body, encoding="utf-8")
    return lectures


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point: ``python -m gradertests.course.lectures [ASSIGNMENT ...]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("assignments", nargs="*", help="assignment ids (default: all present)")
    parser.add_argument("--to", type=Path, default=DEFAULT_TARGET, help="site folder")
    args = parser.parse_args(argv)
    for lecture in build_lectures(args.to, args.assignments or None):
        print(f"lecture {lecture.assignment}: {lecture.page} ({lecture.seconds:.1f} s)")
    print(f"index: {Path(args.to) / 'index.html'}")


if __name__ == "__main__":
    main()
