#!/bin/sh
# Configures and builds camsonar in Release into build/ (or $CAMSONAR_BUILD_DIR).
set -eu
cd "$(dirname "$0")/.."
BUILD_DIR="${CAMSONAR_BUILD_DIR:-build}"
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >/dev/null
# CAMSONAR_JOBS overrides the parallel build (default: every core).
cmake --build "$BUILD_DIR" -j"${CAMSONAR_JOBS:-$(nproc)}"
