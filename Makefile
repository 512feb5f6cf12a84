# The README's two commands: `make run` and `make test`. Both create .venv on first use.
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin

.PHONY: run test lint type bench chromium browser clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $@

run: $(BIN)/.installed
	$(BIN)/fieldc build machines/thor.yaml

test: $(BIN)/.installed browser
	$(BIN)/python -m pytest -q

lint: $(BIN)/.installed
	$(BIN)/ruff check fieldc tests
	$(BIN)/ruff format --check fieldc tests

type: $(BIN)/.installed
	$(BIN)/mypy

bench: $(BIN)/.installed
	$(BIN)/python -m pytest -q -s tests/bench

# Debian's chromium, for the report's browser test (tests/report/test_report_chromium.py
# skips without it). Needs root and the network, once.
chromium:
	command -v chromium || (apt-get update && apt-get install -y chromium)

# `make test` tries to install it (best effort: without it the browser test is skipped
# with a message naming `make chromium`).
browser:
	@command -v chromium >/dev/null 2>&1 || ($(MAKE) --no-print-directory chromium >/dev/null 2>&1) \
	  || echo "chromium could not be installed: the report's browser test will be skipped"

clean:
	rm -rf $(VENV) out
