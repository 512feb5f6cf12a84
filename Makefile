# The README's two commands: `make run` and `make test`. Both create .venv on first use.
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin

.PHONY: run test lint type bench docs figures readme-figure chromium browser clean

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
	$(BIN)/ruff check fieldc tests docsgen docs/hooks.py backend
	$(BIN)/ruff format --check fieldc tests docsgen docs/hooks.py backend

type: $(BIN)/.installed
	$(BIN)/mypy

# The docs site (mkdocs-material, in the dev extra) into site/; nothing is fetched at build
# time. The generated tables come from the code (docsgen/, run by docs/hooks.py).
docs: $(BIN)/.installed
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir site

# The docs' and README's figures (docs/img/*.svg, checked in), drawn by fieldc's report
# code from fresh builds of machines/paper-3link.yaml. readme-figure is the same target.
figures: $(BIN)/.installed
	$(BIN)/python -m docsgen.figures --machine machines/paper-3link.yaml --out docs/img
	$(BIN)/python -m docsgen.urdf_figure --machine machines/urdf/zx200.yaml --out docs/img/import-urdf.svg

readme-figure: figures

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
	rm -rf $(VENV) out site
