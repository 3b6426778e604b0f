"""The kit's publish gate on every route that hands a release out, the formgrader's too.

nbgrader's ``release_assignment`` (the command, and the formgrader's Release button, which
calls ``NbGraderAPI.release_assignment`` and so ``ExchangeFactory.release_assignment``) runs
the exchange class that ``nbgrader_config.py`` names. For staff that is
:class:`GatedReleaseAssignment`: the student library's safe exchange class
(:class:`graspkit.exchange.SafeReleaseAssignment`) that first applies ``make publish``'s
gate, :func:`gradertests.course.publish.check_publishable` (the release is exactly what the
release wrote, and it hands out no answer of an assignment before that one's due date). A
refused release puts nothing in the exchange; the error names the reason and the fix.
"""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

from gradertests.course.publish import PublishRefused, check_publishable
from graspkit.exchange import SafeReleaseAssignment

__all__ = ["GatedReleaseAssignment"]


class GatedReleaseAssignment(SafeReleaseAssignment):
    """nbgrader's release of an assignment, refused when ``make publish`` would refuse it."""

    def init_src(self) -> None:
        """Find the release, then apply the publish gate before anything is copied."""
        super().init_src()
        now = datetime.now(UTC).replace(tzinfo=None)
        try:
            check_publishable(self.coursedir.assignment_id, now, Path(self.coursedir.root))
        except PublishRefused as refused:
            self.fail(f"not published: {refused}")
