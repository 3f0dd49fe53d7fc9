# walk2map: `make demo` and `make test` each do their own set-up on a fresh machine.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
JOBS ?= 2

.PHONY: all venv demo test lint typecheck pytest data eval train bench clean

all: test

$(STAMP): pyproject.toml w2m_core/recordings/_android_scan.c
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
	$(BIN)/mypy --strict w2m_core storage flows

# The storage tests run on SQLite always and on a local PostgreSQL + PostGIS server that
# deploy/dev-postgres.sh prepares (installing PostGIS when it can); without one they are skipped.
pytest: $(STAMP)
	url=$$(bash deploy/dev-postgres.sh); \
	W2M_TEST_POSTGRES_URL="$$url" $(BIN)/python -m pytest -n $(JOBS) tests w2m_core

test: lint typecheck pytest

# Training data (deterministic; about 6 minutes on 2 cores). Each set is made once.
DATASETS := data/complex/manifest.json data/simple/manifest.json data/measured/manifest.json

data/complex/manifest.json: | $(STAMP)
	$(BIN)/w2m data make --family complex --n 20000 --seed 0 --out data/complex
data/simple/manifest.json: | $(STAMP)
	$(BIN)/w2m data make --family simple --n 10000 --seed 1 --out data/simple
data/measured/manifest.json: | $(STAMP)
	$(BIN)/w2m data make --family complex --n 10000 --seed 2 --noise measured --out data/measured

data: $(DATASETS)

# The shipped models, one thread per process: the pix2pix-like baseline beside the footprint U-Net
# and its fine-tuning for several walks (fused maps, registered in two processes); then the door GCN
# (it learns on the footprint U-Net's predicted loops) and the door GCN for several walks (on the
# fused footprint network's loops, rooms registered in two processes) beside the furniture U-Net;
# then one temperature per stage is fitted on the validation split and the model card is written.
train: $(DATASETS)
	mkdir -p logs
	$(BIN)/w2m train --stage pix2pix --threads 1 > logs/train-pix2pix.log 2>&1 & pid=$$!; \
	$(BIN)/w2m train --stage footprint --threads 1 > logs/train-footprint.log 2>&1 && \
	$(BIN)/w2m train --stage footprint-fused --threads 1 > logs/train-footprint-fused.log 2>&1 && \
	{ $(BIN)/w2m train --stage doors --threads 1 > logs/train-doors.log 2>&1 & dpid=$$!; \
	  $(BIN)/w2m train --stage doors-fused --threads 1 > logs/train-doors-fused.log 2>&1 & fpid=$$!; \
	  $(BIN)/w2m train --stage furniture --threads 1 > logs/train-furniture.log 2>&1; f=$$?; \
	  wait $$dpid && wait $$fpid && [ $$f = 0 ]; }; s=$$?; \
	wait $$pid || exit 1; exit $$s
	$(BIN)/w2m train --stage calibrate --threads 2 | tee logs/train-calibrate.log

eval: $(STAMP)
	$(BIN)/w2m eval --data data/complex --split test --n 500

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_datagen.py

clean:
	rm -rf $(VENV) .mypy_cache .ruff_cache .pytest_cache
