# Every target sets up .venv itself on first use, so a fresh machine needs only python3.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: setup derive test test-all demo identify-demo bench lint clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip setuptools
	$(BIN)/python -m pip install -q -e '.[dev]'
	touch $(STAMP)

derive: $(STAMP)
	$(BIN)/python -m derive

# Lint first, so that pytest's summary is the run's closing line.
test: $(STAMP) lint
	$(BIN)/python -m pytest -q -m "not slow" -n auto

test-all: $(STAMP)
	HYPOTHESIS_PROFILE=thorough $(BIN)/python -m pytest -q -n auto

demo: $(STAMP)
	$(BIN)/cablesim reproduce --out results/paper

# Excite, simulate with sensor noise, identify by every method, compare with the truth.
identify-demo: $(STAMP)
	$(BIN)/python tools/identify_demo.py --out results/identify-demo

bench: $(STAMP)
	$(BIN)/python -m bench

lint: $(STAMP)
	$(BIN)/ruff check cablesim derive tests bench tools
	$(BIN)/mypy

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .mypy_cache .ruff_cache
