"""nbgrader configuration of the graspkit course (read by every nbgrader command run here)."""

import importlib.util
import os

c = get_config()  # noqa: F821 -- injected by nbgrader's config loader

c.CourseDirectory.course_id = "graspkit"
c.CourseDirectory.source_directory = "solutions"
c.CourseDirectory.release_directory = "notebooks"
c.CourseDirectory.submitted_directory = "submitted"
c.CourseDirectory.autograded_directory = "autograded"
c.CourseDirectory.feedback_directory = "feedback"
# The default gradebook: SQLite, in gradebook.db at the course root.

# The course's assignments, in teaching order. nbgrader itself learns of an assignment
# when `nbgrader generate_assignment` first runs on it; the kit's commands read this list.
ASSIGNMENTS = [
    "01_convex_optimization",
    "02_wrenches",
    "03_grasp_map",
    "04_friction_cones",
    "05_contact_forces",
]

# cvxpy problems and the first import of cvxpy take longer than nbgrader's 30 s default
# on a slow machine; a cell that needs more than two minutes is a runaway.
c.Execute.timeout = 120
# Solution regions and hidden tests use nbgrader's default markers:
#   ### BEGIN SOLUTION / ### END SOLUTION, ### BEGIN HIDDEN TESTS / ### END HIDDEN TESTS.

# A student who deletes a graded cell gains nothing: autograde puts the cell back from the
# source (test cells with their hidden tests, answer cells empty) and grades it.
c.OverwriteCells.add_missing_cells = True

# Feedback pages (gradertests/feedback.py says what each step does): a table of the graded
# questions on top (points, and "passed", the check's one-sentence reason or "awaiting hand
# grading"), the test cells' output but not the hidden tests' source (which nbgrader 0.9.6
# otherwise copies into the page), and MathJax inline so the page typesets math offline.
# The steps and the template come with `gradertests`, which only staff have: a student's
# Lab reads this file too and never generates feedback.
c.GenerateFeedback.preprocessors = [
    "gradertests.feedback.GetGradesForFeedback",
    "nbgrader.preprocessors.ClearHiddenTests",
    "gradertests.feedback.QuestionTable",
    "gradertests.feedback.InlineMathJax",
    "nbconvert.preprocessors.CSSHTMLHeaderPreprocessor",
]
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
