# walk2map: `make demo` and `make test` each do their own set-up on a fresh machine.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
JOBS ?= 2

.PHONY: all venv demo test lint typecheck pytest data eval train bench clean

all: test

$(STAMP): pyproject.toml
	@command -v $(PYTHON) >/dev/null || { echo "need $(PYTHON) (Python 3.11) on PATH" >&2; exit 2; }
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/w2m demo

lint: $(STAMP)
	$(BIN)/ruff check w2m_core storage flows tests benchmarks
	$(BIN)/ruff format --check w2m_core storage flows tests benchmarks

typecheck: $(STAMP)
	$(BIN)/mypy --strict w2m_core storage

pytest: $(STAMP)
	$(BIN)/python -m pytest -n $(JOBS) tests w2m_core

test: lint typecheck pytest

data: $(STAMP)
	$(BIN)/w2m data make --family complex --n 20000 --seed 0 --out data/complex

eval: $(STAMP)
	$(BIN)/w2m eval --data data/complex --split test --n 500

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_datagen.py

clean:
	rm -rf $(VENV) .mypy_cache .ruff_cache .pytest_cache
