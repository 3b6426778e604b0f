"""What nbgrader's submit writes, so that anything else can be told apart and refused.

``nbgrader submit`` makes one inbound entry per submission, named
``<student>+<assignment>+<timestamp>+<random>`` (the random part, 9 random bytes in
url-safe base64, since nbgrader 0.6; without it when ``add_random_string`` is off), and
writes in it ``timestamp.txt`` (the same timestamp) and ``submission_secret.txt``
(``secrets.token_hex(64)``: 128 lowercase hex digits, no newline). The secret names the
student's feedback page in the exchange, so a secret of any other form is refused.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

from nbgrader.utils import parse_utc

__all__ = [
    "SECRET",
    "EntryName",
    "Refused",
    "check_secret",
    "entry_name",
]

#: ``secrets.token_hex(64)``, exactly.
SECRET = re.compile(r"[0-9a-f]{128}")
#: The random part of an entry name: ``base64.urlsafe_b64encode(os.urandom(9))``.
RANDOM_PART = re.compile(r"[A-Za-z0-9_-]{12}")
#: A student id: a unix user name (no ``+``, ``*`` or ``/``, not starting with ``-`` or ``.``).
STUDENT = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.@-]*\$?")


class Refused(Exception):
    """An inbound entry or a feedback page the exchange will not take; says why."""


@dataclass(frozen=True)
class EntryName:
    """The parts of an inbound entry's name."""

    name: str
    student: str
    assignment: str
    timestamp: datetime


def _timestamp(text: str, name: str) -> datetime:
    try:
        stamp = parse_utc(text)
    except (ValueError, OverflowError, TypeError) as error:
        raise Refused(f"{name!r}: the time {text!r} is not a timestamp ({error})") from None
    return stamp


def entry_name(name: str) -> EntryName:
    """The parts of the inbound entry ``name``; :class:`Refused` if it is malformed.

    Examples
    --------
    >>> entry = entry_name("alice+01_convex_optimization+2027-02-01 10:00:00.000000 UTC+AbCdEfGh_-12")
    >>> entry.student, entry.assignment, entry.timestamp.isoformat()
    ('alice', '01_convex_optimization', '2027-02-01T10:00:00')
    >>> entry_name("alice+01_convex_optimization+yesterday+AbCdEfGh_-12")
    Traceback (most recent call last):
    ...
    graspkit.exchange.submission.Refused: 'alice+01_convex_optimization+yesterday+AbCdEfGh_-12': the time 'yesterday' is not a timestamp (...)
    >>> entry_name("alice+01+2027-02-01 10:00:00 UTC+x")
    Traceback (most recent call last):
    ...
    graspkit.exchange.submission.Refused: 'alice+01+2027-02-01 10:00:00 UTC+x': not a name nbgrader's submit makes (<student>+<assignment>+<timestamp>[+<12 random characters>])
    """  # noqa: E501
    parts = name.split("+")
    if len(parts) not in (3, 4) or not all(parts[:3]) or not STUDENT.fullmatch(parts[0]):
        parts = []
    elif len(parts) == 4 and not RANDOM_PART.fullmatch(parts[3]):
        parts = []
    if not parts:
        raise Refused(
            f"{name!r}: not a name nbgrader's submit makes "
            f"(<student>+<assignment>+<timestamp>[+<12 random characters>])"
        )
    return EntryName(name, parts[0], parts[1], _timestamp(parts[2], name))


def read_small(path: Path, missing: str) -> str:
    """The start (1 KiB at most) of a small file of an entry: a time, a secret.

    A file a student wrote may be huge; only what such a file may hold is read.
    :class:`Refused`, saying ``missing``, when there is none.

    Examples
    --------
    >>> read_small(Path("/no/such/timestamp.txt"), "has no timestamp.txt")
    Traceback (most recent call last):
    ...
    graspkit.exchange.submission.Refused: has no timestamp.txt
    """
    try:
        with open(path, encoding="utf-8", errors="replace") as handle:
            return handle.read(1024)
    except FileNotFoundError:
        raise Refused(missing) from None


def check_secret(text: str, where: str) -> str:
    """``text`` if it is a submission secret as nbgrader's submit writes it, else :class:`Refused`.

    Examples
    --------
    >>> import secrets
    >>> secret = secrets.token_hex(64)
    >>> check_secret(secret, "submission_secret.txt") == secret
    True
    >>> check_secret("0" * 127 + "x", "submission_secret.txt")
    Traceback (most recent call last):
    ...
    graspkit.exchange.submission.Refused: submission_secret.txt is not what nbgrader's submit writes (128 lowercase hex digits), got 128 characters
    """  # noqa: E501
    if not SECRET.fullmatch(text):
        raise Refused(
            f"{where} is not what nbgrader's submit writes (128 lowercase hex digits), "
            f"got {len(text)} characters"
        )
    return text
