"""The Gradescope autograder: ``make gradescope`` builds it, one container grades one upload.

``python -m gradertests.gradescope build|run`` (:mod:`gradertests.gradescope.__main__`).
One module per step:

- :mod:`~gradertests.gradescope.bundle`: ``autograder.zip``, its scripts rendered from
  ``templates/`` (``setup.sh``, ``run_autograder``) and the kit files it ships;
- :mod:`~gradertests.gradescope.run`: the runner in the container, on the engine of
  ``make grade``;
- :mod:`~gradertests.gradescope.identify`: which notebook of an upload, which assignment;
- :mod:`~gradertests.gradescope.lock`: folders handed to ``nobody`` while student code runs;
- :mod:`~gradertests.gradescope.results`: grade records as Gradescope's ``results.json``;
- :mod:`~gradertests.gradescope.notebooks`: notebook JSON read leniently.
"""
