"""gradertests: instructor-only grading for the graspkit course.

Not part of the installed package: students get ``graspkit``; only staff have this
folder. The grading commands and the test suite put the repository root on
``sys.path`` (through ``PYTHONPATH``) so that hidden test cells can import it.

- :mod:`gradertests.harness` -- cases, evaluation and pure judges: the shape of every check.
- one module per assignment (``convex_optimization``, ...) -- the checks hidden cells call.
- :mod:`gradertests.reference` -- independent reference solutions the judges compare against.
- :mod:`gradertests.course.layout` -- running the real nbgrader commands on a course directory.
- :mod:`gradertests.fixtures` -- sample and wrong-answer submissions.
- ``tests/`` -- the pytest suite that proves the grading works.
"""
