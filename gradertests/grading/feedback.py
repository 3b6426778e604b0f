"""Feedback pages a student understands, on both routes (``make grade`` and plain nbgrader).

``nbgrader generate_feedback`` runs the preprocessors of ``GenerateFeedback`` and then
nbconvert's ``HTMLExporter`` with the template named ``feedback``; the kit's
``nbgrader_config.py`` names the steps below and puts the kit's ``templates/`` folder,
whose ``feedback/`` template stands in for nbgrader's, first among the template folders.
``make grade`` builds its pages with the same converter and the same configuration, and
the formgrader's Generate Feedback button too:

1. :class:`GetGradesForFeedback`: nbgrader's ``GetGrades``, also noting which written
   answers still await a hand grade (nbgrader's page shows them as ``0 / points``);
2. nbgrader's ``ClearHiddenTests`` (the page must not show the hidden tests);
3. :class:`QuestionTable`: one row per graded question for the top of the page (name,
   points, and "passed", the check's one-sentence reason, or "awaiting hand grading");
   visible tests carry no points and get no row;
4. :class:`InlineMathJax`: the settings and the script of a local MathJax, inlined,
   since nbgrader's exchange hands a student the page alone;
5. nbconvert's ``CSSHTMLHeaderPreprocessor`` (the code highlighting styles).

The page itself is rendered by :class:`FeedbackExporter` (``GenerateFeedback.exporter_class``
in ``nbgrader_config.py``): nbconvert's ``HTMLExporter`` without its final BeautifulSoup pass,
which re-parsed every page (MathJax included) to add an ``alt`` attribute the kit's template
writes itself, and with the highlighted code and rendered markdown of a cell source made once
per process (the locked and test cells are the same on every student's page).
:class:`FeedbackConverter` is nbgrader's ``GenerateFeedback`` for a chosen list of
submissions, so that ``make grade`` builds the exporter and compiles the template once per
worker for the whole run (:func:`generate_feedback`), not once per page or per assignment.
"""

from __future__ import annotations

import functools
import os
import re
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

from nbconvert.exporters import HTMLExporter, TemplateExporter
from nbconvert.filters.highlight import Highlight2HTML
from nbconvert.filters.widgetsdatatypefilter import WidgetsDataTypeFilter
from nbgrader.converters import GenerateFeedback
from nbgrader.preprocessors import GetGrades, NbGraderPreprocessor
from traitlets import List, Tuple, Unicode, default

from gradertests.course.offline_math import inline_mathjax
from gradertests.grading.gradebook_steps import (
    CellLookups,
    ids_of,
    notebook_session,
    shared_gradebook,
)

try:  # jinja2 >= 3
    from jinja2 import pass_context
except ImportError:  # pragma: no cover
    from jinja2 import contextfilter as pass_context

__all__ = [
    "TEMPLATES",
    "FeedbackConverter",
    "FeedbackExporter",
    "GetGradesForFeedback",
    "InlineMathJax",
    "Question",
    "QuestionTable",
    "generate_feedback",
    "question_name",
    "reason_of",
]

#: The folder of the kit's nbconvert templates.
TEMPLATES = Path(__file__).parents[1] / "templates"
HEADING = re.compile(r"^#+\s+(.*\S)", re.M)
POINTS_NOTE = re.compile(r"\s*\([^)]*\bpoints?\b[^)]*\)\s*$")


class GetGradesForFeedback(GetGrades):
    """nbgrader's ``GetGrades``; a graded cell also learns how far its grading got.

    Sets ``needs_manual_grade`` (nbgrader's flag: a written answer nobody graded yet) and
    ``graded_by_hand`` (a grader set its score) beside nbgrader's ``score`` and
    ``points`` in the cell's ``nbgrader`` metadata. The notebook's grades and comments
    are read up front (:class:`gradertests.grading.gradebook_steps.CellLookups`), not
    with a query per cell.
    """

    def preprocess(self, nb, resources):
        """The steps of nbgrader's ``GetGrades``, on the shared gradebook (one per worker)."""
        with notebook_session(ids_of(self, resources)) as gradebook:
            notebook = gradebook.find_submission_notebook(
                self.notebook_id, self.assignment_id, self.student_id
            )
            ids = (self.notebook_id, self.assignment_id, self.student_id)
            self.gradebook = CellLookups(gradebook, *ids).with_entries(notebook)
            nb, resources = NbGraderPreprocessor.preprocess(self, nb, resources)
            late_penalty = notebook.late_submission_penalty or 0
            resources["nbgrader"]["score"] = notebook.score - late_penalty
            resources["nbgrader"]["max_score"] = notebook.max_score
            resources["nbgrader"]["late_penalty"] = late_penalty
        return nb, resources

    def _get_score(self, cell, resources) -> None:
        grade = self.gradebook.find_grade(
            cell.metadata["nbgrader"]["grade_id"],
            self.notebook_id,
            self.assignment_id,
            self.student_id,
        )
        cell.metadata.nbgrader["score"] = grade.score
        cell.metadata.nbgrader["points"] = grade.max_score
        cell.metadata.nbgrader["needs_manual_grade"] = bool(grade.needs_manual_grade)
        cell.metadata.nbgrader["graded_by_hand"] = grade.manual_score is not None


@dataclass(frozen=True)
class Question:
    """One row of the table at the top of a feedback page."""

    grade_id: str
    name: str
    points: float
    score: float
    state: str  # "passed", "failed", "graded" (by hand, partly) or "pending"
    result: str


def question_name(heading: str | None, grade_id: str) -> str:
    """A question's name: its exercise heading without backticks or points note.

    Examples
    --------
    >>> question_name("Exercise 1: `solve_lp` (3 points)", "test_solve_lp")
    'Exercise 1: solve_lp'
    >>> question_name(None, "test_solve_lp")
    'test_solve_lp'
    """
    if not heading:
        return grade_id
    return POINTS_NOTE.sub("", heading.replace("`", "")).strip() or grade_id


def reason_of(outputs: list) -> str | None:
    r"""The first line a graded cell wrote to stderr, or its error; None when it wrote neither.

    Examples
    --------
    >>> from nbformat.v4 import new_output
    >>> reason_of([new_output("stream", name="stderr", text="f: wrong sign.\n")])
    'f: wrong sign.'
    >>> reason_of([new_output("error", ename="NameError", evalue="f", traceback=[])])
    'NameError: f'
    >>> reason_of([new_output("stream", name="stdout", text="passed")]) is None
    True
    """
    for output in outputs:
        if output.output_type == "stream" and output.name == "stderr":
            lines = [line.strip() for line in output.text.splitlines() if line.strip()]
            if lines:
                return lines[0]
        if output.output_type == "error":
            return f"{output.ename}: {output.evalue}".rstrip(": ")
    return None


def _row(cell, heading: str | None) -> Question:
    meta = cell.metadata["nbgrader"]
    points, score = float(meta.get("points") or 0), float(meta.get("score") or 0)
    name = question_name(heading, meta["grade_id"])
    if meta.get("needs_manual_grade"):
        return Question(meta["grade_id"], name, points, score, "pending", "awaiting hand grading")
    if score >= points:
        return Question(meta["grade_id"], name, points, score, "passed", "passed")
    if meta.get("graded_by_hand"):
        return Question(meta["grade_id"], name, points, score, "graded", "graded by hand")
    if cell.cell_type == "markdown":  # nbgrader gives 0 to an answer left as released
        return Question(meta["grade_id"], name, points, score, "failed", "not answered")
    reason = reason_of(cell.get("outputs", [])) or "failed (the test printed no reason)"
    return Question(meta["grade_id"], name, points, score, "failed", reason)


class QuestionTable(NbGraderPreprocessor):
    """Collect one :class:`Question` per graded cell with points, in notebook order.

    Run after :class:`GetGradesForFeedback`. Writes ``resources["graspkit"]``:
    ``questions`` (a list of dicts) and ``pending_points`` (the points of the written
    answers that await a hand grade). A question is named after the closest markdown
    heading above its cell.
    """

    def preprocess(self, nb, resources):
        """Walk the cells once, remembering the latest heading."""
        heading, questions = None, []
        for cell in nb.cells:
            meta = cell.metadata.get("nbgrader", {})
            if meta.get("grade") and float(meta.get("points") or 0) > 0:
                questions.append(_row(cell, heading))
            if cell.cell_type == "markdown" and not meta.get("solution"):
                found = HEADING.findall(cell.source)
                heading = found[-1] if found else heading
        summary = resources.setdefault("graspkit", {})
        summary["questions"] = [asdict(q) for q in questions]
        summary["pending_points"] = sum(q.points for q in questions if q.state == "pending")
        return nb, resources


class InlineMathJax(NbGraderPreprocessor):
    """Put the kit's MathJax settings and script into ``resources["graspkit"]["mathjax"]``."""

    def preprocess(self, nb, resources):
        """The template writes both into ``<script>`` elements of the page."""
        resources.setdefault("graspkit", {})["mathjax"] = inline_mathjax()
        return nb, resources


#: Cell sources whose rendered HTML one process keeps (a class's locked and test cells).
MEMO_SIZE = 4096


class FeedbackExporter(HTMLExporter):
    """nbconvert's ``HTMLExporter`` minus the BeautifulSoup pass over each finished page.

    ``HTMLExporter.from_notebook_node`` parses and re-serializes every page it renders,
    to give each ``<img>`` without one an ``alt`` attribute and to make JupyterLab-style
    cells focusable; a feedback page uses the classic template, whose images get their
    ``alt`` from the kit's template, and has no such cells. The rest is nbconvert's: the
    preprocessors, the template, and the ``highlight_code`` filter (configured or
    nbconvert's), whose output, like that of ``markdown2html``, is kept per cell source
    for the life of the exporter.
    """

    @default("optimistic_validation")
    def _validate_once(self) -> bool:
        # The notebook is checked against nbformat's schema once, after the last step,
        # not after every step: the steps only add metadata and clear hidden tests.
        return True

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._highlighters: dict[str | None, object] = {}
        self._markdown_memo: dict[tuple[str, str], str] = {}

    def from_notebook_node(self, nb, resources=None, **kw):
        """Render the page with the template; no second pass over its HTML."""
        langinfo = nb.metadata.get("language_info", {})
        lexer = langinfo.get("pygments_lexer", langinfo.get("name", None))
        if lexer not in self._highlighters:
            highlight = self.filters.get(
                "highlight_code", Highlight2HTML(pygments_lexer=lexer, parent=self)
            )
            self._highlighters[lexer] = _memo_highlight(highlight)
        resources = self._init_resources(resources)
        self.register_filter("highlight_code", self._highlighters[lexer])
        self.register_filter(
            "filter_data_type",
            WidgetsDataTypeFilter(
                notebook_metadata=self._nb_metadata, parent=self, resources=resources
            ),
        )
        page, resources = TemplateExporter.from_notebook_node(self, nb, resources, **kw)
        return _plain_apostrophes(page), resources

    @pass_context
    def markdown2html(self, context, source):
        """The ``markdown2html`` of nbconvert, made once per source.

        The notebook's folder is part of the result only where nbconvert embeds the
        images it links to (``embed_images``), and only then part of the key, so a
        class's pages share the rendering of the assignment's text.
        """
        if context.get("cell", {}).get("attachments"):  # rare, and part of the result
            return super().markdown2html(context, source)
        folder = context.get("resources", {}).get("metadata", {}).get("path", "")
        key = (source, folder if self.embed_images else "")
        if key not in self._markdown_memo:
            if len(self._markdown_memo) >= MEMO_SIZE:
                self._markdown_memo.clear()
            self._markdown_memo[key] = super().markdown2html(context, source)
        return self._markdown_memo[key]


def _plain_apostrophes(page: str) -> str:
    """The page with apostrophes written as themselves, as nbconvert's last pass left them.

    nbconvert's ``escape_html`` and jinja's autoescape write ``'`` as ``&#x27;`` and
    ``&#39;``; the BeautifulSoup pass this exporter leaves out wrote them back as ``'``,
    so a reason reads the same in the page's source as on screen. A student's own text
    ``&#39;`` is escaped to ``&amp;#39;`` first, so it is not touched; every attribute of
    the templates is in double quotes.

    Examples
    --------
    >>> _plain_apostrophes("<td>raised KeyError(&#x27;x&#39;)</td> &amp;#39;")
    "<td>raised KeyError('x')</td> &amp;#39;"
    """
    return page.replace("&#x27;", "'").replace("&#39;", "'")


def _memo_highlight(highlight):
    """``highlight`` (nbconvert's filter) with its results kept per source and language.

    The cell metadata matters to nbconvert's highlighting only through its
    ``magics_language``, which is part of the key.
    """

    @functools.lru_cache(maxsize=MEMO_SIZE)
    def cached(source: str, language: str | None, magics: str | None) -> str:
        return highlight(source, language, {"magics_language": magics} if magics else None)

    def memo(source, language=None, metadata=None):
        return cached(source, language, (metadata or {}).get("magics_language"))

    return memo


class FeedbackConverter(GenerateFeedback):
    """nbgrader's ``GenerateFeedback``, for the submissions of :attr:`submissions` only.

    ``BaseConverter.start`` builds the exporter (and so compiles the templates) each
    time it runs; one ``start`` for a whole list of submissions, of any assignments,
    builds it once. Everything else (which notebooks, the destination, permissions,
    hooks, one failed page not costing the others theirs) is nbgrader's own.
    """

    submissions = List(
        Tuple(Unicode(), Unicode()),
        default_value=None,
        allow_none=True,
        help="The (assignment, student) pages to make (None: every one nbgrader finds).",
    )

    def init_notebooks(self) -> None:
        """The notebooks nbgrader finds, kept for :attr:`submissions` only."""
        super().init_notebooks()
        if self.submissions is None:
            return
        wanted = {os.path.normpath(self._format_source(a, s)) for a, s in self.submissions}
        self.assignments = {
            folder: notebooks
            for folder, notebooks in self.assignments.items()
            if os.path.normpath(folder) in wanted
        }


def _feedback_for(args: tuple) -> None:
    """One converter, one exporter and one compiled template for a chunk of submissions."""
    from nbgrader.converters.base import NbGraderException
    from nbgrader.coursedir import CourseDirectory

    root, config, submissions = args
    coursedir = CourseDirectory(config=config, root=root)
    assignments = sorted({assignment for assignment, _ in submissions})
    coursedir.assignment_id = assignments[0] if len(assignments) == 1 else "*"
    coursedir.student_id = "*"
    converter = FeedbackConverter(coursedir=coursedir, config=config, submissions=submissions)
    converter.force = True
    try:
        with shared_gradebook(coursedir.db_url):
            converter.start()
    except NbGraderException:  # nbgrader made every other page and logged this one
        print(
            f"{', '.join(assignments)}: some feedback pages could not be made (see above)",
            file=sys.stderr,
        )


def generate_feedback(root: Path, config, submissions: list[tuple[str, str]], jobs: int) -> None:
    """The feedback pages of ``submissions`` (assignment, student), ``jobs`` workers at a time.

    Each worker makes its share with one nbgrader converter (so one compiled template),
    whatever the assignments. The workers are forked from the calling process once the
    kit's feedback modules are imported; they convert graded notebooks to HTML and run no
    student code.
    """
    import multiprocessing

    submissions = sorted(submissions)
    workers = max(1, min(jobs, len(submissions) // 4))
    chunks = [submissions[i::workers] for i in range(workers)]
    work = [(str(root), config, chunk) for chunk in chunks if chunk]
    if len(work) <= 1:
        for item in work:
            _feedback_for(item)
        return
    with multiprocessing.get_context("fork").Pool(len(work)) as pool:
        pool.map(_feedback_for, work)
