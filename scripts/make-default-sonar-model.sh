#!/bin/sh
# Reproduces data/sonar/default_model.yaml: a calibration sweep simulated from a fixed seed in
# the indoor scene, then train-sonar. Run from a built tree (scripts/build.sh).
set -eu
cd "$(dirname "$0")/.."
BIN="${CAMSONAR_BUILD_DIR:-build}/apps/camsonar"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
"$BIN" simulate --sweep --scene=indoor --seed=1 --sweep_step=0.25 --sweep_repeats=2 --out="$TMP/sweep"
"$BIN" train-sonar --sweep_dir="$TMP/sweep" --out=data/sonar/default_model.yaml
