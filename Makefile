# graspkit: every command creates .venv and installs the kit into it when needed,
# so a fresh machine needs only python3.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
LAB_DIR ?= notebooks

.PHONY: help venv release demo test lint lab clean

help:
	@echo "make demo     release the notebooks, grade the sample class, print the scores"
	@echo "make test     the whole suite: ruff, doctests, tests/, gradertests"
	@echo "make release  regenerate notebooks/ from solutions/ with nbgrader"
	@echo "make lab      open JupyterLab on the student notebooks (LAB_DIR=solutions for staff)"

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

lab: $(STAMP)
	PYTHONPATH=$(CURDIR) $(VENV)/bin/jupyter lab $(LAB_DIR)

clean:
	rm -rf build dist reports .pytest_cache .ruff_cache
