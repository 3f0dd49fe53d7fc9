#!/usr/bin/env bash
# The test tables of w2m-cascade-2 (docs/benchmarks.md, "Cascade v2: the shipped models"): every
# method and trivial rule, end to end (walk in, plan in the walk's frame out), per walk behaviour, on
# the project's own test splits, the real ILC footprints and the independent generator.
#
# Usage: bash benchmarks/eval_cascade_v2.sh [WORK]   (WORK: where the test sets are made, /tmp/w2m-eval)
# The training sets must exist (make data). About 40 minutes on this 2-core CPU.
set -euo pipefail
W=${1:-/tmp/w2m-eval}
BIN=.venv/bin
mkdir -p "$W"
[ -f "$W/complex/manifest.json" ] || $BIN/w2m data make --family complex --n 5000 --seed 0 --splits test --out "$W/complex"
[ -f "$W/measured/manifest.json" ] || $BIN/w2m data make --family complex --n 5000 --seed 2 --noise measured --splits test --out "$W/measured"
[ -f "$W/real/manifest.json" ] || $BIN/w2m data make --family real --n 5000 --seed 3 --splits test --out "$W/real"
for b in tour visits wander; do
  $BIN/w2m eval --data data/v2/complex --split test --n 1200 --method rules --behaviour "$b"
done
for b in tour visits wander; do
  $BIN/w2m eval --data data/v2/measured --split test --n 800 --method rules --behaviour "$b" --align bbox_centre
done
$BIN/w2m eval --data "$W/complex" --split test --n 500 --method rules
$BIN/w2m eval --data "$W/measured" --split test --n 500 --method rules --align bbox_centre
$BIN/w2m eval --data "$W/real" --split test --n 500 --method rules
for b in tour visits wander; do
  $BIN/w2m eval --data "$W/real" --split test --n 500 --method rules --behaviour "$b"
done
$BIN/python benchmarks/eval_independent.py --rooms 500 --seed 0 --work "$W/independent"
