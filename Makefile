# graspkit: every command creates .venv and installs the kit into it when needed,
# with the pinned versions of constraints.txt, so a fresh machine needs only python3.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
LOCK := constraints.txt
# The oldest Python the kit supports (pyproject.toml: >=3.11; Debian 12's is 3.11.2):
# make lock resolves for it, so the pins install there and on every newer Python.
LOCK_PYTHON_VERSION ?= 3.11.2
# The interpreter PYTHON is, as a venv's pyvenv.cfg records it: a .venv made by another one
# (another path or version) is made anew.
PYTHON_IS := $(shell $(PYTHON) -c 'import os, sys; print("version =", sys.version.split()[0]); \
	print("executable =", os.path.realpath(sys._base_executable))' 2>/dev/null)
VENV_IS := $(shell grep -E '^(version|executable) = ' $(VENV)/pyvenv.cfg 2>/dev/null)
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
COURSE ?= $(CURDIR)
# make lab: the students' folder (fetched assignments land here); LAB_DIR=solutions for staff.
LAB_DIR ?= work
LAB_MODE ?= $(if $(filter solutions solutions/,$(LAB_DIR)),staff,student)
# make wheel: the student library, dist/graspkit-<version>-py3-none-any.whl (DIST=... elsewhere).
DIST ?= dist
# make student-env: the shared, read-only student environment of a course server, in
# STUDENT_ENV, a venv of STUDENT_PYTHON (a Python every user may run), for the exchange
# COURSE_EXCHANGE (default: the course's c.Exchange.root).
STUDENT_ENV ?= /opt/graspkit-student
STUDENT_PYTHON ?= /usr/bin/python3
COURSE_EXCHANGE ?=
# ID=<assignment id>: the assignment of publish, collect and release-feedback; for
# release and demo, only that one (default: all).
ID ?=
# nbgrader's gradebook runs `alembic`, so the venv's bin goes first on PATH.
NBGRADER := PATH="$(CURDIR)/$(VENV)/bin:$$PATH" PYTHONPATH=$(CURDIR) $(VENV)/bin/nbgrader

.PHONY: help venv new-python lock release demo test lint lab lectures grade gradescope bench clean \
	publish collect release-feedback need-id check-course wheel student-env

help:
	@echo "make demo     release the notebooks, grade the sample class, print the scores"
	@echo "make test     the whole suite: ruff, doctests, tests/, gradertests"
	@echo "make lab      JupyterLab for students in work/ (LAB_DIR=solutions: staff, every tool)"
	@echo "make wheel    dist/graspkit-<version>-py3-none-any.whl: what a student installs"
	@echo "make student-env STUDENT_ENV=/opt/graspkit-student COURSE_EXCHANGE=/srv/nbgrader/exchange"
	@echo "              a shared, read-only student environment on a course server"
	@echo "make release  regenerate notebooks/ from solutions/ with nbgrader (ID=... for one)"
	@echo "make publish ID=...          put a release in the exchange for students to fetch"
	@echo "make collect ID=...          take the students' submissions from the exchange"
	@echo "make grade    grade every submission in COURSE/submitted/ (GRADE_ARGS='--jobs 4 ...')"
	@echo "make release-feedback ID=... put the feedback pages in the exchange for students"
	@echo "make check-course STUDENT=...  what that unix user can read or write of the course"
	@echo "make lectures run the solved walkthroughs into a static site, build/lectures/"
	@echo "make gradescope  dist/gradescope/autograder.zip for Gradescope (GRADESCOPE_ARGS='--assignment ID')"
	@echo "make bench    benchmarks: class grading against plain nbgrader, rejudging, notebook and import times"
	@echo "make lock     refresh constraints.txt: the newest versions that install together on Python $(LOCK_PYTHON_VERSION)"

$(STAMP): pyproject.toml $(LOCK) unneeded.txt $(if $(filter-out $(VENV_IS),$(PYTHON_IS)),new-python)
	$(PYTHON) -m venv $(if $(filter new-python,$^),--clear) $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet --constraint $(LOCK) -e '.[dev]'
	$(PY) -m pip uninstall --quiet --yes -r unneeded.txt
	touch $@

new-python:
	@$(if $(VENV_IS),echo "$(VENV) was made by another Python than $(PYTHON) ($(PYTHON_IS)): making it anew",:)

venv: $(STAMP)

# The newest releases that satisfy pyproject.toml on Python $(LOCK_PYTHON_VERSION), resolved by uv
# (installed in a scratch venv) whatever Python runs it.
lock:
	rm -rf build/lock-venv
	$(PYTHON) -m venv build/lock-venv
	build/lock-venv/bin/python -m pip install --quiet uv
	{ echo "# The pinned versions every install of the kit uses (make, CI, Gradescope)."; \
	  echo "# Refresh with 'make lock' after changing the dependencies in pyproject.toml;"; \
	  echo "# resolved for Python $(LOCK_PYTHON_VERSION), the oldest the kit supports."; \
	  build/lock-venv/bin/uv pip compile --quiet pyproject.toml --extra dev \
	    --python-version $(LOCK_PYTHON_VERSION) --no-header --no-annotate; } > $(LOCK).new
	mv $(LOCK).new $(LOCK)
	rm -rf build/lock-venv
	@echo "wrote $(LOCK); the next make command reinstalls .venv from it"

release: $(STAMP)
	$(PY) -m gradertests.course.release $(ID)

demo: release
	$(PY) -m gradertests.course.demo $(ID) $(DEMO_ARGS)

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

test: lint
	PYTHONPATH=$(CURDIR) MPLBACKEND=Agg $(PY) -m pytest -n $(JOBS) --dist loadgroup

lab: $(STAMP)
	$(PY) -m gradertests.course.lab --mode $(LAB_MODE) $(LAB_DIR) -- $(LAB_ARGS)

wheel: $(STAMP)
	$(PY) -m gradertests.course.student_env wheel --dist $(DIST)

student-env: $(STAMP)
	$(PY) -m gradertests.course.student_env env --dist $(DIST) --prefix $(STUDENT_ENV) \
		--python $(STUDENT_PYTHON) $(if $(COURSE_EXCHANGE),--exchange $(COURSE_EXCHANGE))

need-id:
	@test -n "$(ID)" || { echo "say which assignment: ID=<assignment id>, e.g. ID=01_convex_optimization"; exit 2; }

publish: need-id $(STAMP)
	PYTHONPATH=$(CURDIR) $(PY) -m gradertests.course.publish $(ID)

# collect and release-feedback: nbgrader's command under the staff umask, then every
# private record of the course (submitted/, autograded/, feedback/, the gradebook...) made
# staff-only (gradertests/course/permissions.py).
STAFF_ONLY := PYTHONPATH=$(CURDIR) $(PY) -m gradertests.course.permissions --course $(CURDIR)

collect: need-id $(STAMP)
	$(STAFF_ONLY) nbgrader collect $(ID) --update

release-feedback: need-id $(STAMP)
	$(STAFF_ONLY) nbgrader release_feedback $(ID)

# What the unix user STUDENT can read or write of the course and its exchange.
check-course: $(STAMP)
	@test -n "$(STUDENT)" || { echo "say which account: STUDENT=<unix user>, e.g. STUDENT=alice"; exit 2; }
	PYTHONPATH=$(CURDIR) $(PY) -m gradertests.course.check --course $(COURSE) $(STUDENT)

grade: $(STAMP)
	PYTHONPATH=$(CURDIR) $(PY) -m gradertests.grading --course $(COURSE) $(GRADE_ARGS)

gradescope: $(STAMP)
	$(PY) -m gradertests.gradescope build $(GRADESCOPE_ARGS)

bench: $(STAMP)
	PYTHONPATH=$(CURDIR) $(PY) -m gradertests.bench.grading $(BENCH_ARGS)
	PYTHONPATH=$(CURDIR) $(PY) -m gradertests.bench.rejudge $(BENCH_ARGS)
	PYTHONPATH=$(CURDIR) $(PY) -m gradertests.bench.notebooks

lectures: $(STAMP)
	$(PY) -m gradertests.course.lectures

clean:
	rm -rf build dist reports .pytest_cache .ruff_cache
