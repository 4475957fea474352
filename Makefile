# pidob_design: `make report` and `make test` are the whole set-up on a fresh machine.
SHELL := /bin/sh
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
CHROMIUM := /usr/bin/chromium
PYTEST_FLAGS ?=

.PHONY: install report test test-fast lint format bench clean chromium

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --upgrade pip
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[dev]'
	touch $(STAMP)

report: install
	$(BIN)/pidob report analysis/*.toml --out reports

chromium:
	@if [ ! -x $(CHROMIUM) ]; then \
	  if [ "$$(id -u)" = "0" ]; then \
	    echo "installing Chromium for the browser tests"; \
	    apt-get update -qq && apt-get install -y -qq --no-install-recommends chromium >/dev/null || exit 1; \
	  else \
	    echo "error: browser tests need $(CHROMIUM); run: sudo apt-get update && sudo apt-get install -y --no-install-recommends chromium"; \
	    exit 1; \
	  fi; \
	fi

test: install chromium
	$(BIN)/python -m pytest $(PYTEST_FLAGS)

test-fast: install
	$(BIN)/python -m pytest -m "not slow and not browser" $(PYTEST_FLAGS)

lint: install
	$(BIN)/ruff check pidob_design tests benchmarks
	$(BIN)/ruff format --check pidob_design tests benchmarks

format: install
	$(BIN)/ruff format pidob_design tests benchmarks
	$(BIN)/ruff check --fix pidob_design tests benchmarks

bench: install
	$(BIN)/python -m benchmarks

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache build dist *.egg-info .bench
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
	find reports -mindepth 1 ! -name README.md -prune -exec rm -rf {} +
