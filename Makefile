# The two commands of the README.  Each creates .venv on first use and installs
# what it needs, so they work on a fresh machine.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
# Everything the installed package is built from: a change reinstalls it.
SOURCES := pyproject.toml CMakeLists.txt $(shell find src -type f -not -path '*/__pycache__/*') \
           $(wildcard web/*.js web/*.html web/*.css web/src/*.js web/adapters/*.js)

.PHONY: demo test cpptest build lint bench clean chromium fuzz

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

# The package itself, compiled core included (a plain `pip install .`).
$(VENV)/.installed: $(BIN)/python $(SOURCES)
	$(BIN)/pip install --quiet .
	touch $@

$(VENV)/.installed-demo: $(BIN)/python $(SOURCES)
	$(BIN)/pip install --quiet ".[demo]"
	touch $@ $(VENV)/.installed

$(VENV)/.installed-test: $(BIN)/python $(SOURCES)
	$(BIN)/pip install --quiet ".[test]"
	touch $@ $(VENV)/.installed $(VENV)/.installed-demo

demo: $(VENV)/.installed-demo
	$(BIN)/pmcdt demo

web/node_modules/.installed: web/package.json web/package-lock.json
	cd web && npm ci --silent
	touch $@

# Browser tests drive Debian's chromium (Playwright cannot download a browser here).
chromium:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then apt-get update -qq && apt-get install -y -qq chromium >/dev/null; \
	  else echo "chromium is missing: install Debian's chromium (browser tests will fail)"; fi; }

# The C++ unit tests of the core (tests/cpp), compiled without Python.
CXX ?= g++
CORE := src/pmcdt/_core
CORE_CPP := $(filter-out $(CORE)/bind%.cpp,$(wildcard $(CORE)/*.cpp))
build/test_core: tests/cpp/test_core.cpp $(CORE_CPP) $(wildcard $(CORE)/*.hpp)
	mkdir -p build
	$(CXX) -std=c++17 -O1 -Wall -Wextra -I$(CORE) tests/cpp/test_core.cpp $(CORE_CPP) -o $@

cpptest: build/test_core
	build/test_core

test: $(VENV)/.installed-test web/node_modules/.installed chromium cpptest
	$(BIN)/ruff check src tests bench
	cd web && PMCDT_PYTHON=../$(BIN)/python node --test
	PMCDT_NO_SKIPS=1 $(BIN)/python -m pytest -q --doctest-modules --pyargs pmcdt $(CURDIR)/tests

# Longer fuzzing of both stream decoders than `make test` does: FUZZ_SECONDS of coverage-guided
# atheris on the Python decoder, then long runs of the hypothesis, differential and node targets.
FUZZ_SECONDS ?= 600
fuzz: $(VENV)/.installed-test web/node_modules/.installed
	$(BIN)/pip install --quiet ".[fuzz]"
	$(BIN)/python tests/fuzz_streams.py -max_total_time=$(FUZZ_SECONDS)
	PMCDT_FUZZ_EXAMPLES=5000 PMCDT_FUZZ_CORPUS=5000 $(BIN)/python -m pytest -q tests/test_fuzz_streams.py
	cd web && PMCDT_PYTHON=../$(BIN)/python PMCDT_FUZZ_ITERS=20000 node --test test/fuzz.test.js

# Developer build: editable, no isolation (fast rebuilds).
build: $(BIN)/python
	$(BIN)/pip install --quiet scikit-build-core nanobind numpy
	$(BIN)/pip install --quiet --no-build-isolation -e ".[test]"

# Every benchmark, one after another (about 25 minutes); each rewrites its own section of
# docs/benchmarks.md.  Run on a quiet machine: other load inflates the timings.
bench: $(VENV)/.installed-test web/node_modules/.installed chromium
	$(BIN)/pip install --quiet ".[test,bench]"
	cd bench/js && npm ci --silent
	$(BIN)/python bench/delaunay.py
	$(BIN)/python bench/conforming.py
	$(BIN)/python bench/fans.py
	$(BIN)/python bench/sizes.py
	$(BIN)/python bench/codec.py
	$(BIN)/python bench/load.py
	$(BIN)/python bench/browser.py
	$(BIN)/python bench/node_coding.py
	$(BIN)/python bench/levels.py

clean:
	rm -rf $(VENV) build
