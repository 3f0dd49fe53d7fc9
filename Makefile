# walk2map: `make demo` and `make test` each do their own set-up on a fresh machine.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
JOBS ?= 2

.PHONY: all venv demo test lint typecheck pytest data eval train bench clean

all: test

# dev pulls in the postgres and dask extras; constraints.txt pins torch to the release of our models
$(STAMP): pyproject.toml setup.py constraints.txt w2m_core/recordings/_android_scan.c
	@command -v $(PYTHON) >/dev/null || { echo "need $(PYTHON) (Python 3.11) on PATH" >&2; exit 2; }
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[dev]'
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
# The viewer's browser test drives Debian's Chromium, which deploy/dev-browser.sh installs when missing.
pytest: $(STAMP)
	url=$$(bash deploy/dev-postgres.sh); browser=$$(bash deploy/dev-browser.sh); \
	W2M_TEST_POSTGRES_URL="$$url" W2M_TEST_BROWSER="$$browser" $(BIN)/python -m pytest -n $(JOBS) tests w2m_core

test: lint typecheck pytest

# Training data of w2m-cascade-2 (deterministic; about 12 minutes on 2 cores). Walk ends vary: on the
# door line, further inside, or mid-room (`--vary-ends`). Each set is made once.
DATASETS := data/v2/complex/manifest.json data/v2/simple/manifest.json data/v2/measured/manifest.json

data/v2/complex/manifest.json: | $(STAMP)
	$(BIN)/w2m data make --family complex --n 12000 --seed 0 --vary-ends --out data/v2/complex
data/v2/simple/manifest.json: | $(STAMP)
	$(BIN)/w2m data make --family simple --n 4000 --seed 1 --vary-ends --out data/v2/simple
data/v2/measured/manifest.json: | $(STAMP)
	$(BIN)/w2m data make --family complex --n 8000 --seed 2 --noise measured --vary-ends --out data/v2/measured

data: $(DATASETS)

# The shipped models (w2m-cascade-2.1), one thread per process: the furniture U-Net beside the footprint
# U-Net; then the door GCN (it learns on the footprint U-Net's predicted loops) beside the pix2pix-like
# baseline; then the footprint network for rooms of several walks is fine-tuned from the footprint
# U-Net on fused walk channels; then one temperature per stage is fitted on the validation split and the model card is
# written. Every epoch is checkpointed in checkpoints/ (ignored): run `make train` again after an
# interruption and each stage resumes from its last finished epoch.
train: $(DATASETS)
	mkdir -p logs
	$(BIN)/w2m train --stage furniture --data data/v2 --threads 1 > logs/train-furniture.log 2>&1 & fpid=$$!; \
	$(BIN)/w2m train --stage footprint --data data/v2 --threads 1 > logs/train-footprint.log 2>&1; s=$$?; \
	wait $$fpid && [ $$s = 0 ] || exit 1; \
	$(BIN)/w2m train --stage pix2pix --data data/v2 --threads 1 > logs/train-pix2pix.log 2>&1 & ppid=$$!; \
	$(BIN)/w2m train --stage doors --data data/v2 --threads 1 > logs/train-doors.log 2>&1; s=$$?; \
	wait $$ppid && [ $$s = 0 ] || exit 1
	$(BIN)/w2m train --stage footprint-fused --data data/v2 --threads 2 > logs/train-footprint-fused.log 2>&1
	$(BIN)/w2m train --stage calibrate --data data/v2 --threads 2 | tee logs/train-calibrate.log

eval: $(STAMP)
	$(BIN)/w2m eval --data data/v2/complex --split test --n 500

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_datagen.py

clean:
	rm -rf $(VENV) .mypy_cache .ruff_cache .pytest_cache
