"""The kit's venv and pins: they install on the oldest Python the kit supports, and make
remakes a venv that another Python made."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from importlib.metadata import distributions
from pathlib import Path

from packaging.requirements import Requirement
from packaging.specifiers import SpecifierSet
from packaging.utils import canonicalize_name

from gradertests.course.layout import REPO_ROOT


def oldest_python() -> str:
    """The ``LOCK_PYTHON_VERSION`` of the Makefile: the Python ``make lock`` resolves for."""
    found = re.search(
        r"^LOCK_PYTHON_VERSION \?= (\S+)$", (REPO_ROOT / "Makefile").read_text(), re.M
    )
    assert found, "the Makefile sets no LOCK_PYTHON_VERSION"
    return found.group(1)


def pins(text: str) -> dict[str, str]:
    """The pinned versions of a constraints file, by normalized name."""
    lines = [line.split("#")[0].strip() for line in text.splitlines()]
    found = [Requirement(line) for line in lines if line]
    return {canonicalize_name(r.name): str(r.specifier).removeprefix("==") for r in found}


def too_new(pinned: dict[str, str], requires: dict[str, tuple[str, str]], python: str) -> list:
    """The pins whose release (version, Requires-Python) does not install on ``python``."""
    return [
        (name, version, requires[name][1])
        for name, version in pinned.items()
        if name in requires
        and requires[name][0] == version
        and not SpecifierSet(requires[name][1]).contains(python)
    ]


def _names(listing: Path) -> list[str]:
    lines = [line.split("#")[0].strip() for line in listing.read_text().splitlines()]
    return [line for line in lines if line]


def test_the_pins_install_on_the_oldest_supported_python():
    python = oldest_python()
    assert SpecifierSet(">=3.11").contains(python)
    pinned = pins((REPO_ROOT / "constraints.txt").read_text())
    installed = {
        canonicalize_name(d.metadata["Name"]): (d.version, d.metadata.get("Requires-Python") or "")
        for d in distributions()
    }
    unneeded = {canonicalize_name(n) for n in _names(REPO_ROOT / "unneeded.txt")}
    checked = [n for n in pinned if n in installed and installed[n][0] == pinned[n]]
    assert set(pinned) - set(checked) <= unneeded, "pins this venv does not hold"
    assert too_new(pinned, installed, python) == []
    assert f"resolved for Python {python}" in (REPO_ROOT / "constraints.txt").read_text()


def test_a_pin_that_needs_a_newer_python_is_found():
    requires = {"soupsieve": ("4.1.5", ">=3.11.5"), "numpy": ("2.0.0", ">=3.10")}
    pinned = {"soupsieve": "4.1.5", "numpy": "2.0.0"}
    assert too_new(pinned, requires, "3.11.2") == [("soupsieve", "4.1.5", ">=3.11.5")]
    assert too_new(pinned, requires, "3.11.7") == []


def _make_venv_plan(folder: Path) -> str:
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "PYTHON")}
    done = subprocess.run(
        ["make", "--no-print-directory", "-n", "venv", f"PYTHON={sys.executable}"],
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return done.stdout


def test_make_remakes_a_venv_that_another_python_made(tmp_path):
    for name in ("Makefile", "pyproject.toml", "constraints.txt", "unneeded.txt"):
        shutil.copy(REPO_ROOT / name, tmp_path / name)
    planned = _make_venv_plan(tmp_path)
    assert f"{sys.executable} -m venv --clear .venv" in planned  # none yet
    assert "made by another Python" not in planned
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", tmp_path / ".venv"], check=True)
    (tmp_path / ".venv" / ".installed").touch()
    assert "Nothing to be done" in _make_venv_plan(tmp_path)  # this Python made it
    config = tmp_path / ".venv" / "pyvenv.cfg"
    for line in ("version = 3.99.0", f"executable = {tmp_path / 'python3'}"):
        key = line.split(" = ")[0]
        kept = config.read_text()
        config.write_text(re.sub(rf"^{key} = .*$", line, kept, flags=re.M))
        planned = _make_venv_plan(tmp_path)
        assert "made by another Python" in planned, line
        assert f"{sys.executable} -m venv --clear .venv" in planned, line
        config.write_text(kept)
    assert "Nothing to be done" in _make_venv_plan(tmp_path)
