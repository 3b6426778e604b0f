"""``make check-course STUDENT=<unix user>``: what of the course a student account can reach.

It lists, for one unix account, everything of the course that account can read or write:
the course folder (``solutions/``, ``gradertests/``, ``submitted/``, ``autograded/``,
``feedback/``, ``reports/``, ``grades.csv``...), the gradebook file that
``c.CourseDirectory.db_url`` names, and the course's folder in the exchange
(``c.Exchange.root``), and exits 1 when that is more than the exchange allows. Access is
computed, not tried: from the account's uid and groups and each entry's owner, group,
mode and POSIX ACL (``system.posix_acl_access``, read with ``os.getxattr``), as seen with
``os.lstat``, every folder on the way needing search (x) permission. So staff run it as
themselves, without becoming the student (run it as a member of the staff group, or as
the course's owner: what staff cannot list is reported "not checked" and fails the check).

The policy: what the exchange allows a student, and nothing else.

==============================  ===========================================================
where                           a student may
==============================  ===========================================================
the exchange root               search it and list it; create in it only when it is
                                sticky (``1777``), so that no one renames a course's folder
``<root>/<course>/``            search and list
``.../outbound/`` and below     search and list folders, read files (the releases)
``.../inbound/``                search, create entries; not list (no one reads a classmate's
                                entry name, which holds its time)
``.../inbound/<entry>`` and     anything when the student owns the entry (her own
below                           submission); else nothing: not read, not write, not rename
``.../feedback/``               search only: not list, so a page is reached only by the
                                name only its student's secret gives
``.../feedback/<page>``         read
the course folder, below it,    search folders; nothing else (not list, read, write)
the gradebook
the folders above each of them  not rename (nor, so, replace) any of them
==============================  ===========================================================

"Rename" (or replace, or delete) is what a writable, searchable parent folder gives: it is
counted against the entry, unless the parent is sticky and the account owns neither.
Anything else in the course's exchange folder is judged like the course folder. Other
courses in the exchange are not looked at.
"""

from __future__ import annotations

import argparse
import enum
import errno
import grp
import os
import pwd
import stat
import struct
import sys
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from traitlets.config import Config

from gradertests.course.config import exchange_root, gradebook_url, load_config
from gradertests.course.permissions import gradebook_file

__all__ = [
    "Access",
    "Account",
    "Finding",
    "allowed",
    "check_course",
    "granted",
    "main",
    "report",
]


class Access(enum.Flag):
    """What an account may do with one entry.

    Examples
    --------
    >>> str(Access.READ | Access.WRITE)
    'read, write'
    >>> str(Access.NONE)
    'nothing'
    """

    NONE = 0
    SEARCH = enum.auto()  # x on a folder (execute on a file: not counted)
    READ = enum.auto()  # r: read a file, list a folder
    WRITE = enum.auto()  # w: write a file, create and delete in a folder (with x)
    RENAME = enum.auto()  # through the parent folder: rename, replace or delete the entry

    def __str__(self) -> str:
        names = [flag.name.lower() for flag in Access if flag and flag in self]
        return ", ".join(names) or "nothing"


@dataclass(frozen=True)
class Account:
    """A unix account: its name, uid and every group it is in.

    Examples
    --------
    >>> Account.of("root")
    Traceback (most recent call last):
    ...
    ValueError: STUDENT: expected a student's account, got root (uid 0), who can read everything
    >>> Account.of("no-such-user-of-graspkit")
    Traceback (most recent call last):
    ...
    ValueError: STUDENT: expected the name of a unix user, got 'no-such-user-of-graspkit'
    """

    name: str
    uid: int
    gids: frozenset[int]

    @classmethod
    def of(cls, name: str) -> Account:
        """The account named ``name`` (``ValueError`` for root or an unknown name)."""
        try:
            entry = pwd.getpwnam(name)
        except KeyError:
            raise ValueError(f"STUDENT: expected the name of a unix user, got {name!r}") from None
        if entry.pw_uid == 0:
            raise ValueError(
                f"STUDENT: expected a student's account, got {name} (uid 0), who can read "
                "everything"
            )
        return cls(name, entry.pw_uid, frozenset(os.getgrouplist(name, entry.pw_gid)))

    def __str__(self) -> str:
        groups = ", ".join(sorted(_group_name(gid) for gid in self.gids))
        return f"{self.name} (uid {self.uid}, groups {groups})"


def _group_name(gid: int) -> str:
    try:
        return grp.getgrgid(gid).gr_name
    except KeyError:
        return str(gid)


# --- what the kernel grants -----------------------------------------------------------------

# POSIX ACL entry tags (linux/posix_acl_xattr.h) and the xattr that holds them.
ACL_XATTR = "system.posix_acl_access"
USER_OBJ, USER, GROUP_OBJ, GROUP, MASK, OTHER = 0x01, 0x02, 0x04, 0x08, 0x10, 0x20


def _acl(path: Path) -> list[tuple[int, int, int]] | None:
    """The ACL entries ``(tag, perm, id)`` of ``path``, or None when it has no ACL."""
    try:
        raw = os.getxattr(path, ACL_XATTR, follow_symlinks=False)
    except OSError as error:
        if error.errno in (errno.ENODATA, errno.ENOTSUP, errno.EOPNOTSUPP):
            return None
        raise
    return [struct.unpack_from("<HHI", raw, offset) for offset in range(4, len(raw), 8)]


def _bits(account: Account, found: os.stat_result, acl: list | None) -> int:
    """The rwx bits (4, 2, 1) the kernel grants ``account`` on an entry (see acl(5))."""
    mode = found.st_mode
    if acl is None:  # the mode's three classes are the ACL's owner, group and other entries
        acl = [(USER_OBJ, mode >> 6 & 7, 0), (GROUP_OBJ, mode >> 3 & 7, 0), (OTHER, mode & 7, 0)]
    mask = next((perm for tag, perm, _ in acl if tag == MASK), 7)
    if account.uid == found.st_uid:
        return next(perm for tag, perm, _ in acl if tag == USER_OBJ)
    named = [perm for tag, perm, uid in acl if tag == USER and uid == account.uid]
    if named:
        return named[0] & mask
    groups = [
        perm
        for tag, perm, gid in acl
        if (tag == GROUP_OBJ and found.st_gid in account.gids)
        or (tag == GROUP and gid in account.gids)
    ]
    if groups:
        union = 0
        for perm in groups:
            union |= perm
        return union & mask
    return next(perm for tag, perm, _ in acl if tag == OTHER)


def granted(account: Account, path: Path, found: os.stat_result | None = None) -> Access:
    """What ``account`` may do with the entry at ``path`` itself (its parents not counted).

    Examples
    --------
    >>> import tempfile
    >>> nobody = Account("nobody", 65534, frozenset({65534}))
    >>> with tempfile.NamedTemporaryFile() as handle:
    ...     os.chmod(handle.name, 0o604)
    ...     print(granted(nobody, Path(handle.name)))
    read
    """
    found = path.lstat() if found is None else found
    bits = _bits(account, found, _acl(path))
    access = Access.READ if bits & 4 else Access.NONE
    if bits & 2:
        access |= Access.WRITE
    if bits & 1 and stat.S_ISDIR(found.st_mode):
        access |= Access.SEARCH
    return access


def _may_rename(
    account: Account, parent: os.stat_result, parent_access: Access, entry: os.stat_result
) -> bool:
    """Whether a parent folder lets ``account`` rename (so replace) an entry in it."""
    if Access.WRITE | Access.SEARCH not in parent_access:
        return False
    sticky = parent.st_mode & stat.S_ISVTX
    return not sticky or account.uid in (parent.st_uid, entry.st_uid)


# --- the policy ------------------------------------------------------------------------------

_ANY = Access.SEARCH | Access.READ | Access.WRITE | Access.RENAME


def allowed(path: Path, found: os.stat_result, exchange: Path | None) -> tuple[Access, str]:
    """What the exchange allows a student at ``path`` (``found`` is its lstat), and the rule.

    ``exchange`` is the exchange root (the course's folder is its child); for a path that is
    not in the course's exchange folder, only search is allowed.

    Examples
    --------
    >>> folder = os.stat("/")
    >>> ex = Path("/srv/exchange")
    >>> places = ["/srv/exchange/c/inbound", "/srv/exchange/c/feedback", "/srv/course/solutions"]
    >>> for where in places:
    ...     access, rule = allowed(Path(where), folder, ex)
    ...     print(f"{where}: {access} ({rule})")
    /srv/exchange/c/inbound: search, write (inbound: create a submission, not list)
    /srv/exchange/c/feedback: search (feedback: search only, not list)
    /srv/course/solutions: search (the course is staff-only)
    """
    if exchange is not None and path == exchange:
        sticky = found.st_mode & stat.S_ISVTX
        extra = Access.WRITE if sticky else Access.NONE
        return Access.SEARCH | Access.READ | extra, "exchange root: search, list; create if sticky"
    parts = path.relative_to(exchange).parts if exchange and exchange in path.parents else ()
    return _in_exchange(parts[1:], found) if parts else (Access.SEARCH, _COURSE)


_COURSE = "the course is staff-only"


def _in_exchange(parts: tuple[str, ...], found: os.stat_result) -> tuple[Access, str]:
    """The rule for a path ``<exchange>/<course>/<parts...>``."""
    folder = stat.S_ISDIR(found.st_mode)
    if not parts:
        return Access.SEARCH | Access.READ, "the course's exchange folder: search and list"
    if parts[0] == "outbound":
        return Access.SEARCH | Access.READ, "outbound: the releases, read only"
    if parts == ("inbound",):
        return Access.SEARCH | Access.WRITE, "inbound: create a submission, not list"
    if parts[0] == "inbound":
        return Access.SEARCH, "inbound: a classmate's submission"
    if parts == ("feedback",):
        return Access.SEARCH, "feedback: search only, not list"
    if parts[0] == "feedback" and len(parts) == 2 and not folder:
        return Access.READ, "feedback: a page, read only"
    return Access.SEARCH, _COURSE


# --- the walk --------------------------------------------------------------------------------


@dataclass
class Finding:
    """One entry the account can do more with than search; ``excess`` is beyond the policy."""

    path: Path
    access: Access
    excess: Access
    rule: str
    allowed: Access = Access.SEARCH
    below: int = 0  # entries below this folder with the same access, not listed one by one


@dataclass
class _Walk:
    account: Account
    exchange: Path | None
    findings: list[Finding] = field(default_factory=list)
    unchecked: list[str] = field(default_factory=list)
    shown: dict[Path, Finding] = field(default_factory=dict)
    reached: dict[Path, tuple[Access | None, os.stat_result | None]] = field(default_factory=dict)
    tops: set[Path] = field(default_factory=set)

    def judge(self, path: Path, found: os.stat_result) -> None:
        """Record what the account may do with ``path``."""
        access = self.access(path, found)
        if access is None or access & ~Access.SEARCH == Access.NONE:
            return
        rule_access, rule = allowed(path, found, self.exchange)
        if self.owns_entry(path):
            rule_access, rule = _ANY, "inbound: her own submission"
        excess = access & ~rule_access
        listed = path.parent in self.tops  # what is in a top folder is listed one by one
        for parent in [] if listed else path.parents:  # else with a folder above, if it can
            shown = self.shown.get(parent)
            if shown and shown.rule == rule and not access & ~shown.access & ~Access.SEARCH:
                shown.below += 1
                return
        finding = Finding(path, access, excess, rule, rule_access)
        self.findings.append(finding)
        if stat.S_ISDIR(found.st_mode):
            self.shown[path] = finding

    def owns_entry(self, path: Path) -> bool:
        """Whether ``path`` is in an inbound entry of the account itself (her own submission)."""
        if self.exchange is None or self.exchange not in path.parents:
            return False
        parts = path.relative_to(self.exchange).parts
        if len(parts) < 3 or parts[1] != "inbound":
            return False
        entry = self.exchange.joinpath(*parts[:3])
        return entry.lstat().st_uid == self.account.uid

    def reach(self, path: Path) -> Access | None:
        """What the account may do with the entry at ``path`` (not a link), or None.

        None when a folder above it cannot be searched; else the entry's own access, and
        rename when its parent allows it.
        """
        if path not in self.reached:
            try:
                found = path.lstat()
            except OSError as error:  # staff cannot search the folder it is in
                self.unchecked.append(f"{path}: {error.strerror}")
                self.reached[path] = (None, None)
                return None
            own: Access | None = granted(self.account, path, found)
            if path != path.parent:
                above = self.reach(path.parent)
                parent_found = self.reached[path.parent][1]
                if above is None or Access.SEARCH not in above:
                    own = None
                elif _may_rename(self.account, parent_found, above, found):
                    own |= Access.RENAME
            self.reached[path] = (own, found)
        return self.reached[path][0]

    def access(self, path: Path, found: os.stat_result) -> Access | None:
        """Like :meth:`reach`, but a link counts as its target (and is renamed as itself)."""
        own = self.reach(path)
        if own is None or not stat.S_ISLNK(found.st_mode):
            return own
        target = Path(os.path.realpath(path))
        through = self.reach(target) if target.exists() else None
        return (through or Access.NONE) | (own & Access.RENAME)


def _chain(path: Path) -> list[Path]:
    """``/``, then each folder down to ``path``."""
    return [*reversed(path.parents), path]


def _ancestors(walk: _Walk, top: Path) -> None:
    """The folders above ``top``: none may be renamed by the account (that swaps ``top``)."""
    for step in _chain(top.parent)[1:]:
        access = walk.reach(step)
        if access is not None and Access.RENAME in access:
            walk.findings.append(
                Finding(step, Access.RENAME, Access.RENAME, f"a folder above {top}: not renamed")
            )


def _entries(walk: _Walk, top: Path, skip: set[Path]) -> Iterator[tuple[Path, os.stat_result]]:
    """``top`` and what is below it that the account may reach (not below ``skip``)."""
    if not top.exists() and not top.is_symlink():
        return
    yield top, top.lstat()
    if not top.is_dir() or top.is_symlink():
        return

    def refused(error: OSError) -> None:
        walk.unchecked.append(f"{error.filename}: {error.strerror}")

    for folder, dirs, files in os.walk(top, onerror=refused):
        here = Path(folder)
        dirs.sort()
        for name in list(dirs):
            path = here / name
            access = walk.reach(path)
            found = walk.reached[path][1]
            if path not in skip and found is not None:
                yield path, found
            below = access is not None and Access.SEARCH in access and not walk.owns_entry(path)
            if path in skip or not below:
                dirs.remove(name)  # nothing below it is reachable (or it has its own walk)
        for name in sorted(files):
            walk.reach(here / name)
            found = walk.reached[here / name][1]
            if found is not None:
                yield here / name, found


def check_course(course_root: Path, account: Account, config: Config | None = None) -> _Walk:
    """Walk the course, its gradebook and its exchange folder as ``account`` would reach them."""
    from nbgrader.coursedir import CourseDirectory

    course_root = Path(course_root).resolve()
    config = load_config(course_root) if config is None else config
    exchange = exchange_root(config).resolve()
    course_id = CourseDirectory(config=config, root=str(course_root)).course_id
    walk = _Walk(account, exchange)
    tops = [course_root, exchange] + ([exchange / course_id] if course_id else [])
    database = gradebook_file(gradebook_url(config, course_root))
    if database is not None and course_root not in database.resolve().parents:
        tops.append(database.resolve())
    walk.tops = {top.parent for top in tops}
    for top in tops:
        if top != exchange / course_id:
            _ancestors(walk, top)
        skip = {exchange} if top == course_root else set()
        if top == exchange:  # only the root itself; the course's folder is the next top
            skip = set(exchange.iterdir()) if exchange.is_dir() else set()
        for path, found in _entries(walk, top, skip):
            walk.judge(path, found)
    return walk


def report(walk: _Walk, course_root: Path, stream=sys.stdout) -> bool:
    """Print what the account can reach, refused first; return whether the check passed."""
    refused = [f for f in walk.findings if f.excess]
    fine = [f for f in walk.findings if not f.excess]
    print(f"check-course: {walk.account} on the course {course_root}", file=stream)
    print(f"  exchange {walk.exchange}; modes and POSIX ACLs read, not tried", file=stream)
    for finding in refused:
        print(
            f"  REFUSED {_line(finding)} -- {finding.rule}, allowed: {finding.allowed}", file=stream
        )
    for unchecked in walk.unchecked:
        print(f"  NOT CHECKED {unchecked} (run as staff who can list it)", file=stream)
    for finding in fine:
        print(f"  allowed {_line(finding)} ({finding.rule})", file=stream)
    passed = not refused and not walk.unchecked
    verdict = "passes" if passed else "FAILS"
    print(f"check-course {verdict}: {len(refused)} refused, {len(fine)} allowed", file=stream)
    return passed


def _line(finding: Finding) -> str:
    folder = finding.path.is_dir() and not finding.path.is_symlink()
    name = f"{finding.path}{'/' if folder else ''}"
    below = f" (and {finding.below} entries below it)" if finding.below else ""
    return f"{name}{below}: {finding.access}"


def main(argv: list[str] | None = None) -> int:
    """``python -m gradertests.course.check [--course DIR] STUDENT``: 0 passes, 1 fails."""
    from gradertests.course.layout import REPO_ROOT

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("student", help="the unix user name of a student")
    parser.add_argument("--course", type=Path, default=REPO_ROOT, help="the course folder")
    args = parser.parse_args(argv)
    try:
        account = Account.of(args.student)
    except ValueError as error:
        print(error, file=sys.stderr)
        return 2
    return 0 if report(check_course(args.course, account), args.course) else 1


if __name__ == "__main__":
    sys.exit(main())
