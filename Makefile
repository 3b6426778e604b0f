# graspkit: every command creates .venv and installs the kit into it when needed,
# so a fresh machine needs only python3.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
LAB_DIR ?= notebooks
COURSE ?= $(CURDIR)

.PHONY: help venv release demo test lint lab lectures grade gradescope bench clean

help:
	@echo "make demo     release the notebooks, grade the sample class, print the scores"
	@echo "make test     the whole suite: ruff, doctests, tests/, gradertests"
	@echo "make release  regenerate notebooks/ from solutions/ with nbgrader"
	@echo "make lab      open JupyterLab on the student notebooks (LAB_DIR=solutions for staff)"
	@echo "make lectures run the solved walkthroughs into a static site, build/lectures/"
	@echo "make grade    grade every submission in COURSE/submitted/ (GRADE_ARGS='--jobs 4 ...')"
	@echo "make gradescope  dist/gradescope/autograder.zip for Gradescope (GRADESCOPE_ARGS='--assignment ID')"
	@echo "make bench    benchmarks: class grading against plain nbgrader, notebook and import times"

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $@

venv: $(STAMP)

release: $(STAMP)
	$(PY) -m gradertests.release

demo: release
	$(PY) -m gradertests.demo

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

test: lint
	PYTHONPATH=$(CURDIR) MPLBACKEND=Agg $(PY) -m pytest -n $(JOBS) --dist loadgroup

grade: $(STAMP)
	PYTHONPATH=$(CURDIR) $(PY) -m gradertests.grade --course $(COURSE) $(GRADE_ARGS)

gradescope: $(STAMP)
	$(PY) -m gradertests.gradescope build $(GRADESCOPE_ARGS)

bench: $(STAMP)
	PYTHONPATH=$(CURDIR) $(PY) -m gradertests.bench_grading $(BENCH_ARGS)
	PYTHONPATH=$(CURDIR) $(PY) -m gradertests.bench_notebooks

lab: $(STAMP)
	PYTHONPATH=$(CURDIR) $(VENV)/bin/jupyter lab $(LAB_DIR)

lectures: $(STAMP)
	$(PY) -m gradertests.lectures

clean:
	rm -rf build dist reports .pytest_cache .ruff_cache
