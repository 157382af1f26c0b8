# `make demo` and `make test` each build .venv from scratch when needed, on a machine with
# only Python 3.11+, then run. Nothing downloads at run time.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: demo test lint typecheck pytest reliability clean

# setup.py builds the optional C kernel of hinf_norm (afcsynth/_hinf_*.c) in the
# editable install: a change to either reinstalls, so `make test` runs the rebuilt kernel
$(STAMP): pyproject.toml setup.py $(wildcard afcsynth/_hinf_*.c) afcsynth/_hinf_small.h
	test -x /usr/bin/chromium || { if [ "$$(id -u)" = 0 ]; then apt-get update -q && apt-get install -y chromium; else sudo apt-get update -q && sudo apt-get install -y chromium; fi; }
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

DEMO_OUT := out/demo

demo: $(STAMP)
	mkdir -p $(DEMO_OUT)
	$(BIN)/afcsynth model examples/example_4_3.toml
	$(BIN)/afcsynth design examples/example_4_3.toml --method hinf --beta 0.5 --out $(DEMO_OUT)/design.json
	$(BIN)/afcsynth certify $(DEMO_OUT)/design.json
	$(BIN)/afcsynth simulate examples/example_4_3.toml --design $(DEMO_OUT)/design.json --plot $(DEMO_OUT)/error.png
	$(BIN)/afcsynth verify examples/example_4_3.toml --design $(DEMO_OUT)/design.json --samples 1000 --figures $(DEMO_OUT)

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: $(STAMP)
	$(BIN)/mypy afcsynth

pytest: $(STAMP)
	$(BIN)/python -m pytest

test: lint typecheck pytest

reliability: $(STAMP)
	$(BIN)/python -m reliability.report

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache build afcsynth/*.so
