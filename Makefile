# pidob_design: `make report` and `make test` are the whole set-up on a fresh machine.
SHELL := /bin/sh
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
CHROMIUM := /usr/bin/chromium
PYTEST_FLAGS ?=

.PHONY: install report test test-fast lint format bench clean chromium font-subsetter

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --upgrade pip
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[dev]'
	touch $(STAMP)

report: install font-subsetter
	$(BIN)/pidob report analysis/*.toml --out reports

# WeasyPrint subsets the PDF's fonts with HarfBuzz when Debian's libharfbuzz-subset0 is there,
# in C; without it, it falls back to fontTools (the same PDF, about 0.7 s slower a report).
# Installed as root; otherwise the report is still printed, and the package is named.
SUBSETTER := libharfbuzz-subset.so.0
font-subsetter:
	@if [ -z "$$(ls /usr/lib/*/$(SUBSETTER) /lib/*/$(SUBSETTER) 2>/dev/null)" ]; then \
	  if [ "$$(id -u)" = "0" ]; then \
	    echo "installing libharfbuzz-subset0 for the PDF's fonts"; \
	    (apt-get install -y -qq --no-install-recommends libharfbuzz-subset0 >/dev/null 2>&1 || \
	     (apt-get update -qq && apt-get install -y -qq --no-install-recommends libharfbuzz-subset0 >/dev/null)) || \
	    echo "note: libharfbuzz-subset0 could not be installed; the PDF fonts are subset by fontTools"; \
	  else \
	    echo "note: without libharfbuzz-subset0 the PDF fonts are subset by fontTools (slower); sudo apt-get install -y libharfbuzz-subset0"; \
	  fi; \
	fi

# Browser tests need Chromium and the page-rendering checks need pdftoppm (poppler-utils),
# both from Debian. They never skip silently: missing tools are installed as root or named.
SYSTEM_PACKAGES := chromium poppler-utils
chromium:
	@if [ ! -x $(CHROMIUM) ] || ! command -v pdftoppm >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = "0" ]; then \
	    echo "installing $(SYSTEM_PACKAGES) for the browser and PDF tests"; \
	    apt-get update -qq && apt-get install -y -qq --no-install-recommends $(SYSTEM_PACKAGES) >/dev/null || exit 1; \
	  else \
	    echo "error: the tests need $(CHROMIUM) and pdftoppm; run: sudo apt-get update && sudo apt-get install -y --no-install-recommends $(SYSTEM_PACKAGES)"; \
	    exit 1; \
	  fi; \
	fi

test: install chromium font-subsetter
	$(BIN)/python -m pytest $(PYTEST_FLAGS)

test-fast: install
	$(BIN)/python -m pytest -m "not slow and not browser" $(PYTEST_FLAGS)

lint: install
	$(BIN)/ruff check pidob_design tests
	$(BIN)/ruff format --check pidob_design tests

format: install
	$(BIN)/ruff format pidob_design tests
	$(BIN)/ruff check --fix pidob_design tests

bench: install font-subsetter
	$(BIN)/python tests/benchmarks/run.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache build dist *.egg-info .bench
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
	find reports -mindepth 1 ! -name README.md -prune -exec rm -rf {} +
