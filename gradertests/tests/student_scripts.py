"""What a student types on a course server, as scripts and shell checks for the real-user tests.

The scripts run with the student's own Python (``python -c SCRIPT ARGS`` under
``unix_users.run_as``): :data:`HAND_MADE_ENTRY` makes an inbound entry by hand (a link,
another student's name, a secret of her choosing), :data:`WRITE_ANSWERS` writes answers
into a fetched notebook. :func:`fails` tries a shell command as a user and says whether
it was refused; :func:`ok` asserts that a command succeeded.
"""

from __future__ import annotations

import subprocess

from gradertests.tests.unix_users import run_as

__all__ = ["HAND_MADE_ENTRY", "WRITE_ANSWERS", "fails", "ok"]

#: A student's own new entry, made by hand: ``python - ROOT NAME NOTEBOOK SECRET LINK``;
#: prints the entry's path.
HAND_MADE_ENTRY = """
import json, os, secrets, sys
from datetime import UTC, datetime, timedelta
root, student, notebook, secret, link = sys.argv[1:]
stamp = (datetime.now(UTC) + timedelta(seconds=1)).strftime("%Y-%m-%d %H:%M:%S.%f %Z")
entry = os.path.join(root, "graspkit", "inbound", f"{student}+01_convex_optimization+{stamp}+"
                     + secrets.token_urlsafe(9))
os.mkdir(entry)
target = os.path.join(entry, "01_convex_optimization.ipynb")
if link:
    os.symlink(link, target)
else:
    open(target, "w").write(open(notebook).read())
open(os.path.join(entry, "timestamp.txt"), "w").write(stamp)
open(os.path.join(entry, "submission_secret.txt"), "w").write(secret or secrets.token_hex(64))
print(entry)
"""
#: Answers into a notebook: ``python - ANSWERS.json NOTEBOOK`` ({grade id: source}).
WRITE_ANSWERS = """
import json, sys
import nbformat
answers = json.load(open(sys.argv[1]))
notebook = nbformat.read(sys.argv[2], as_version=4)
for cell in notebook.cells:
    grade_id = cell.metadata.get("nbgrader", {}).get("grade_id")
    if grade_id in answers:
        cell.source = answers[grade_id]
nbformat.write(notebook, sys.argv[2])
"""


def fails(user: str, command: str) -> bool:
    """True when ``command`` (sh) run as ``user`` fails (its output may be binary)."""
    return run_as(user, ["sh", "-c", command], text=False).returncode != 0


def ok(done: subprocess.CompletedProcess) -> subprocess.CompletedProcess:
    """``done``, asserting that it succeeded (its output is the assertion's message)."""
    assert done.returncode == 0, done.stdout + done.stderr
    return done
