# Two entry points for a fresh machine: `make demo` and `make test`.
# pyproject.toml declares every dependency with the ranges driveby's users need: the core
# library (numpy, scipy, numba, threadpoolctl, xarray), [app] for the command line and
# reports, [test] for the tests. Both targets install through constraints.txt: the exact
# versions the checks were last green with, so a release elsewhere cannot break them.
# Nothing outside this directory is changed (the browser test of report.html uses a
# Chromium that is there, and is skipped with its reason where none is; .ci/run installs
# one in CI's own machine).
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out
PIP := $(BIN)/python -m pip install --quiet -c constraints.txt

.PHONY: demo test lint bench clean pins

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(VENV)/.installed: $(BIN)/python pyproject.toml constraints.txt
	$(PIP) pip setuptools wheel
	$(PIP) --no-build-isolation -e ".[app,test]"
	touch $@

demo: $(VENV)/.installed
	$(BIN)/driveby reproduce --out $(OUT) --force

test: $(VENV)/.installed
	$(BIN)/python tools/pins.py check
	$(BIN)/python -m ruff check src tests bench tools examples
	$(BIN)/python -m mypy
	$(BIN)/python -m pytest

# constraints.txt from the .venv as it is (run after a green `make test` with new versions)
pins: $(VENV)/.installed
	$(BIN)/python tools/pins.py freeze

bench: $(VENV)/.installed
	$(BIN)/python bench/bench_case1.py

clean:
	rm -rf $(VENV) $(OUT) build src/*.egg-info
