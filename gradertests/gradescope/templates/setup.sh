#!/usr/bin/env bash
# Gradescope runs this once, as root, when it builds the autograder image:
# a Python >= 3.11 (installed with apt if the image has none), a venv, the kit in it.
# Rendered by gradertests/gradescope/bundle.py from gradertests/gradescope/templates/setup.sh.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
VENV="{{ venv }}"
python=""
for candidate in python3.13 python3.12 python3.11 python3; do
  if command -v "$candidate" >/dev/null 2>&1 &&
     "$candidate" -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
    python="$candidate"
    break
  fi
done
if [ -z "$python" ]; then
  apt-get update
  apt-get install -y --no-install-recommends python3.11 python3.11-venv
  python=python3.11
fi
if ! "$python" -c 'import ensurepip, venv' >/dev/null 2>&1; then
  apt-get update
  apt-get install -y --no-install-recommends python3-pip \
    "$("$python" -c 'import sys; print("python%d.%d-venv" % sys.version_info[:2])')"
fi
"$python" -m venv "$VENV"
"$VENV/bin/python" -m pip install --upgrade pip
# The same pinned versions as every other install of the kit (make, CI): constraints.txt.
"$VENV/bin/python" -m pip install /autograder/source --constraint /autograder/source/constraints.txt
# What pip installs and the kit never uses (it slows every start of nbgrader): unneeded.txt.
"$VENV/bin/python" -m pip uninstall --yes -r /autograder/source/unneeded.txt
"$VENV/bin/python" -c 'import graspkit, nbgrader, cvxpy'
