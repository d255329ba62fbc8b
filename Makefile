# The two commands of the README.  Each creates .venv on first use and installs
# what it needs, so they work on a fresh machine.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test build lint bench clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

# The package itself, compiled core included (a plain `pip install .`).
$(VENV)/.installed: $(BIN)/python pyproject.toml CMakeLists.txt $(wildcard src/pmcdt/_core/*)
	$(BIN)/pip install --quiet .
	touch $@

$(VENV)/.installed-test: $(BIN)/python pyproject.toml CMakeLists.txt $(wildcard src/pmcdt/_core/*)
	$(BIN)/pip install --quiet ".[test]"
	touch $@ $(VENV)/.installed

demo: $(VENV)/.installed
	$(BIN)/pmcdt demo

test: $(VENV)/.installed-test
	$(BIN)/ruff check src tests bench
	$(BIN)/python -m pytest -q --doctest-modules src/pmcdt tests

# Developer build: editable, no isolation (fast rebuilds).
build: $(BIN)/python
	$(BIN)/pip install --quiet scikit-build-core nanobind numpy
	$(BIN)/pip install --quiet --no-build-isolation -e ".[test]"

bench: $(VENV)/.installed-test
	cd bench/js && npm ci --silent
	$(BIN)/python bench/delaunay.py

clean:
	rm -rf $(VENV) build
