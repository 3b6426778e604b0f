"""Hidden seeds per student: the course secret, and the seed derived from it.

The seed written in a hidden test cell (``check_solve_lp(solve_lp, seed=1101)``) is the
same for every student and every semester. With a course secret, a staff-only file
outside the repository, each student's hidden cases come from a seed derived from the
notebook's seed, the assignment, the student id and the secret, so students can
neither share their hidden inputs nor look them up in the kit.
"""

from __future__ import annotations

import hmac
import os
from pathlib import Path

from traitlets.config import Config

from gradertests.course.config import GraspkitGrade, configured

__all__ = ["SECRET_VARIABLE", "course_secret", "hidden_seed"]

#: Where staff keep the course secret (outside the repository): this environment
#: variable, else ``c.GraspkitGrade.secret_file`` in ``nbgrader_config.py``.
SECRET_VARIABLE = "GRASPKIT_SECRET_FILE"


def course_secret(config: Config) -> bytes | None:
    """The staff-only secret that makes every student's hidden inputs their own, or None.

    Without one, every student gets the inputs of the seed written in the notebook.
    """
    path = os.environ.get(SECRET_VARIABLE) or configured(GraspkitGrade, config).secret_file
    if not path:
        return None
    secret = Path(path).expanduser().read_bytes().strip()
    if not secret:
        raise RuntimeError(f"the course secret file {path} is empty")
    return secret


def hidden_seed(seed: int, assignment: str, student: str, secret: bytes | None) -> int:
    """The seed of a student's hidden cases: the notebook's, or derived from it with the secret.

    Examples
    --------
    >>> hidden_seed(1101, "01_convex_optimization", "alex", None)
    1101
    >>> a = hidden_seed(1101, "01_convex_optimization", "alex", b"s3cret")
    >>> a == hidden_seed(1101, "01_convex_optimization", "alex", b"s3cret") != 1101
    True
    >>> a != hidden_seed(1101, "01_convex_optimization", "blair", b"s3cret")
    True
    """
    if secret is None:
        return seed
    message = f"{assignment}\0{student}\0{seed}".encode()
    return int.from_bytes(hmac.new(secret, message, "sha256").digest()[:8], "big")
