"""nbgrader configuration of the graspkit course (read by every nbgrader command run here)."""

import importlib.util
import os

c = get_config()  # noqa: F821 -- injected by nbgrader's config loader

# The course folder is the folder of this file (a copy of it makes its own course).
COURSE_ROOT = os.path.dirname(os.path.abspath(__file__))

c.CourseDirectory.course_id = "graspkit"
c.CourseDirectory.source_directory = "solutions"
c.CourseDirectory.release_directory = "notebooks"
c.CourseDirectory.submitted_directory = "submitted"
c.CourseDirectory.autograded_directory = "autograded"
c.CourseDirectory.feedback_directory = "feedback"
# The default gradebook: SQLite, in gradebook.db at the course root.

# The exchange: where `make publish` puts a release for students to fetch, where their
# submissions wait for `make collect`, and where `make release-feedback` leaves feedback.
# Default: exchange/ inside the course, created by the first `make publish` (or `make
# lab`). On a shared server, point it at a folder every student can write, for example
# "/srv/nbgrader/exchange", here or with the environment variable GRASPKIT_EXCHANGE.
c.Exchange.root = os.environ.get("GRASPKIT_EXCHANGE") or os.path.join(COURSE_ROOT, "exchange")

# The kit's exchange classes (graspkit/exchange/ says what each refuses), for every
# nbgrader command and the formgrader alike.
from graspkit.exchange import STAFF_EXCHANGE, configure  # noqa: E402

configure(c, STAFF_EXCHANGE)
# For staff (where gradertests is importable), a release goes through `make publish`'s
# gate (gradertests/course/gates.py): from `nbgrader release_assignment` and from the
# formgrader's Release button alike.
if importlib.util.find_spec("gradertests") is not None:
    c.ExchangeFactory.release_assignment = "gradertests.course.gates.GatedReleaseAssignment"

# The kit's own settings are c.GraspkitCourse.* and c.GraspkitGrade.*, each described in
# gradertests/course/config.py; the kit's commands stop on a misspelled one or a wrong type.

# The course's assignments, in teaching order. nbgrader itself learns of an assignment
# when `nbgrader generate_assignment` first runs on it; the kit's commands read this list.
c.GraspkitCourse.assignments = [
    "01_convex_optimization",
    "02_wrenches",
    "03_grasp_map",
    "04_friction_cones",
    "05_contact_forces",
    "06_grasp_quality",
]

# When each assignment is due (UTC); change the dates here, once per term. A release may
# hand out, in its locked cells, working versions of what students write in an earlier
# assignment: `make publish` refuses to publish it while any of those assignments is not
# past its due date. It finds a function of the same name as a graded function of another
# assignment by itself; gives_away declares the rest (05's soft_finger_grasp_map is the
# grasp_map of 03 for soft fingers).
c.GraspkitCourse.gives_away = {"05_contact_forces": ["03_grasp_map", "04_friction_cones"]}
c.GraspkitCourse.due = {
    "01_convex_optimization": "2027-02-05 23:59:00 UTC",
    "02_wrenches": "2027-02-19 23:59:00 UTC",
    "03_grasp_map": "2027-03-05 23:59:00 UTC",
    "04_friction_cones": "2027-03-19 23:59:00 UTC",
    "05_contact_forces": "2027-04-02 23:59:00 UTC",
    "06_grasp_quality": "2027-04-16 23:59:00 UTC",
}

# cvxpy problems and the first import of cvxpy take longer than nbgrader's 30 s default
# on a slow machine; a cell that needs more than two minutes is a runaway.
c.Execute.timeout = 120
# Solution regions and hidden tests use nbgrader's default markers:
#   ### BEGIN SOLUTION / ### END SOLUTION, ### BEGIN HIDDEN TESTS / ### END HIDDEN TESTS.

# nbgrader's release steps, and two more: every visible test cell (a test cell of 0
# points) gets the tag `raises-exception`, so Run All in a fresh release goes on past a
# test of a function not written yet (JupyterLab and nbclient honour the tag), while
# Validate still reports the failed test; and the gradebook gets the assignment's due
# date from c.GraspkitCourse.due (make grade sets it too, on every run).
c.GenerateAssignment.preprocessors = [
    "nbgrader.preprocessors.IncludeHeaderFooter",
    "nbgrader.preprocessors.InstantiateTests",
    "nbgrader.preprocessors.LockCells",
    "nbgrader.preprocessors.ClearSolutions",
    "nbgrader.preprocessors.ClearOutput",
    "nbgrader.preprocessors.CheckCellMetadata",
    "nbgrader.preprocessors.ComputeChecksums",
    "nbgrader.preprocessors.SaveCells",
    "nbgrader.preprocessors.ClearHiddenTests",
    "nbgrader.preprocessors.ClearMarkScheme",
    "nbgrader.preprocessors.ComputeChecksums",
    "nbgrader.preprocessors.CheckCellMetadata",
    "gradertests.course.release.TagVisibleTests",
    "gradertests.course.due_dates.SaveDueDate",
]

# A student who deletes a graded cell gains nothing: autograde puts the cell back from the
# source (test cells with their hidden tests, answer cells empty) and grades it.
c.OverwriteCells.add_missing_cells = True

# Feedback pages (gradertests/grading/feedback.py says what each step does): a table of the graded
# questions on top (points, and "passed", the check's one-sentence reason or "awaiting hand
# grading"), the test cells' output but not the hidden tests' source (which nbgrader 0.9.6
# otherwise copies into the page; cleared in test cells only, so markers a student types
# into an answer cell cannot stop the class's feedback), and MathJax inline so the page
# typesets math offline.
# The steps and the template come with `gradertests`, which only staff have: a student's
# Lab reads this file too and never generates feedback.
c.GenerateFeedback.preprocessors = [
    "gradertests.grading.feedback.GetGradesForFeedback",
    "gradertests.grading.preprocessors.ClearHiddenTestsOfTestCells",
    "gradertests.grading.feedback.QuestionTable",
    "gradertests.grading.feedback.InlineMathJax",
    "nbconvert.preprocessors.CSSHTMLHeaderPreprocessor",
]
# nbconvert's HTMLExporter, without its second pass over every finished page (see
# gradertests/grading/feedback.py: FeedbackExporter).
c.GenerateFeedback.exporter_class = "gradertests.grading.feedback.FeedbackExporter"
# nbgrader renders feedback with the nbconvert template named "feedback" (the formgrader's
# Generate Feedback button insists on that name) and the formgrader's grading view with
# "formgrade". The kit's "feedback" template comes first, nbgrader's folder keeps the rest.
_grader = importlib.util.find_spec("gradertests")
if _grader is not None:
    import nbgrader

    c.HTMLExporter.extra_template_basedirs = [
        os.path.join(os.path.dirname(_grader.origin), "templates"),
        os.path.join(
            os.path.dirname(nbgrader.__file__), "server_extensions", "formgrader", "templates"
        ),
    ]

# nbgrader's autograde steps, with one of the kit's before SaveAutoGrades: a value that
# the student's code displays in a test cell is never read as the cell's score (nbgrader
# would give full credit for it, or fail the whole run on a number above the points).
c.Autograde.autograde_preprocessors = [
    "nbgrader.preprocessors.Execute",
    "nbgrader.preprocessors.IgnorePattern",
    "nbconvert.preprocessors.ClearMetadataPreprocessor",
    "nbgrader.preprocessors.LimitOutput",
    "gradertests.grading.preprocessors.NoScoresFromOutputs",
    "nbgrader.preprocessors.SaveAutoGrades",
    "nbgrader.preprocessors.AssignLatePenalties",
    "nbgrader.preprocessors.CheckCellMetadata",
]
# Late work (timestamp.txt after the due date of c.GraspkitCourse.due, which the gradebook
# gets from here) is flagged, and keeps its score under nbgrader's default late-submission
# plugin. To give it zero instead (make grade and plain nbgrader alike):
# c.LateSubmissionPlugin.penalty_method = "zero"

# The course secret of `make grade` (and Gradescope's engine): a file outside the
# repository that only staff can read. With it, every student's hidden inputs are their
# own, derived from the seed written in the notebook, the student id and the secret; the
# environment variable GRASPKIT_SECRET_FILE overrides this path. Without it every student
# gets the inputs of the seed written in the notebook (as under plain `nbgrader autograde`).
# c.GraspkitGrade.secret_file = "~/.config/graspkit/course-secret"
