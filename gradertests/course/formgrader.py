"""The formgrader of staff's ``make lab LAB_DIR=solutions``: nbgrader's, through the kit's gates.

A Jupyter server extension (``gradertests.course.formgrader``) that staff mode of
:mod:`gradertests.course.lab` loads instead of nbgrader's
``nbgrader.server_extensions.formgrader``. It serves nbgrader's formgrader unchanged but
for these buttons:

- **Generate** (``/formgrader/api/assignment/<id>/assign``): nbgrader's
  ``generate_assignment`` writes into a scratch folder (its ``--force`` would delete
  ``notebooks/<id>/`` first), and the result is installed with ``make release``'s safety
  (:func:`gradertests.course.release.install_release`): an edited release notebook is
  moved to ``kept/<id>/`` and every notebook written carries its fingerprint. The gradebook
  learns the assignment as under nbgrader's button.
- **Release** (``.../release``) is gated where every release is, in the exchange class
  (:class:`gradertests.course.gates.GatedReleaseAssignment`, set in
  ``nbgrader_config.py``): refused, with the reason in its error window, when ``make
  publish`` would refuse it.
- **Collect**, **Generate Feedback** and **Release Feedback** run under the staff umask and
  end with the staff-only pass of :mod:`gradertests.course.permissions`, as ``make collect``
  and ``make release-feedback`` do.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from nbgrader.server_extensions.formgrader import apihandlers, handlers
from nbgrader.server_extensions.formgrader.base import check_notebook_dir, check_xsrf
from nbgrader.server_extensions.formgrader.formgrader import FormgradeExtension
from nbgrader.utils import temp_attrs
from tornado import web

from gradertests.course.permissions import make_staff_only, say_problems, staff_modes
from gradertests.course.release import install_release, kept_lines

__all__ = ["KitFormgrader", "generate"]


def generate(api, assignment_id: str) -> dict:
    """The Generate button: ``api.generate_assignment`` into a scratch folder, then installed.

    ``api`` is the formgrader's :class:`nbgrader.apps.api.NbGraderAPI`; the result is its
    result (``success``, ``log``, ``error``), the log saying what was kept.
    """
    coursedir = api.coursedir
    destination = Path(coursedir.format_path(coursedir.release_directory, ".", assignment_id))
    with tempfile.TemporaryDirectory(prefix="graspkit-generate-") as scratch:
        with temp_attrs(coursedir, release_directory=scratch):
            result = api.generate_assignment(assignment_id)
        if result["success"]:
            fresh = Path(scratch) / assignment_id
            released = install_release(fresh, Path(os.path.normpath(destination)))
            lines = [f"[INFO] Released {path}" for path in released] + [
                f"[WARNING] {line}" for line in kept_lines(released)
            ]
            result["log"] = result.get("log", "") + "\n".join(lines) + "\n"
    return result


class AssignHandler(apihandlers.AssignHandler):
    """The Generate button, with ``make release``'s safety (:func:`generate`)."""

    @web.authenticated
    @check_xsrf
    @check_notebook_dir
    def post(self, assignment_id):
        """Generate the release of ``assignment_id``; answer nbgrader's result as JSON."""
        self.write(json.dumps(generate(self.api, assignment_id)))


class _StaffOnly:
    """A formgrader button that writes the course's records, leaving them staff-only."""

    def post(self, *args):
        """Run nbgrader's button under the staff umask, then the staff-only pass."""
        root = Path(self.coursedir.root)
        config = self.settings["nbgrader_formgrader"].config
        previous = os.umask(staff_modes(config).umask)
        try:
            super().post(*args)
        finally:
            os.umask(previous)
            say_problems(make_staff_only(root))


def _staff_only(handler: type) -> type:
    return type(handler.__name__, (_StaffOnly, handler), {"__doc__": handler.__doc__})


#: nbgrader's handler -> the kit's, for the buttons the kit changes.
REPLACED = {
    apihandlers.AssignHandler: AssignHandler,
    **{
        handler: _staff_only(handler)
        for handler in (
            apihandlers.CollectHandler,
            apihandlers.GenerateAllFeedbackHandler,
            apihandlers.GenerateFeedbackHandler,
            apihandlers.ReleaseAllFeedbackHandler,
            apihandlers.ReleaseFeedbackHandler,
        )
    },
}


class KitFormgrader(FormgradeExtension):
    """nbgrader's formgrader extension with the kit's handlers for :data:`REPLACED`."""

    def init_handlers(self, webapp) -> None:
        """Add nbgrader's handlers (``FormgradeExtension.init_handlers``), some the kit's."""
        from jupyter_server.utils import url_path_join

        api = [
            (rule[0], REPLACED.get(rule[1], rule[1]), *rule[2:])
            for rule in apihandlers.default_handlers
        ]
        rules = [
            *handlers.default_handlers,
            *api,
            (r"/formgrader/static/(.*)", web.StaticFileHandler, {"path": handlers.static_path}),
            (r"/formgrader/.*", handlers.Template404),
        ]
        base = webapp.settings["base_url"]
        webapp.add_handlers(
            ".*$", [(url_path_join(base, rule[0].lstrip("/")), *rule[1:]) for rule in rules]
        )


def _jupyter_server_extension_points() -> list[dict]:
    return [{"module": "gradertests.course.formgrader"}]


def _load_jupyter_server_extension(serverapp) -> None:
    """Load the kit's formgrader, as nbgrader's ``load_jupyter_server_extension`` does its own."""
    serverapp.log.info("Loading the kit's formgrader (nbgrader's, through the kit's gates)")
    formgrader = KitFormgrader(parent=serverapp)
    formgrader.root_dir = serverapp.root_dir
    formgrader.log = serverapp.log
    formgrader.initialize([])
    formgrader.init_tornado_settings(serverapp.web_app)
    formgrader.init_handlers(serverapp.web_app)
