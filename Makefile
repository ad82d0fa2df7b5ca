# Two entry points for a fresh machine: `make demo` and `make test`.
# pyproject.toml declares every dependency: the core library (numpy, scipy, numba,
# threadpoolctl, xarray), [app] for the command line and reports, [test] for the tests.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out

.PHONY: demo test lint bench clean browser

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed: $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e ".[app,test]"
	touch $@

demo: $(VENV)/.installed
	$(BIN)/driveby reproduce --out $(OUT) --force

# report.html is checked in headless Chromium (Debian's package), installed where it can be
# (as root); otherwise the browser test is skipped with a line saying how to enable it
browser:
	@if command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ]; then apt-get update -qq && \
		DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	else echo "make test: Chromium is absent and installing it needs root; the browser test of report.html is skipped (sudo apt-get install chromium to run it)."; fi

test: $(VENV)/.installed browser
	$(BIN)/python -m ruff check src tests bench
	$(BIN)/python -m mypy
	$(BIN)/python -m pytest

bench: $(VENV)/.installed
	$(BIN)/python bench/bench_case1.py

clean:
	rm -rf $(VENV) $(OUT) build src/*.egg-info
