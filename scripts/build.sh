#!/bin/sh
# Configures and builds camsonar in Release into build/ (or $CAMSONAR_BUILD_DIR), with any extra
# CMake arguments in $CAMSONAR_CMAKE_ARGS.
set -eu
cd "$(dirname "$0")/.."
BUILD_DIR="${CAMSONAR_BUILD_DIR:-build}"
# shellcheck disable=SC2086
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release ${CAMSONAR_CMAKE_ARGS:-} >/dev/null
# CAMSONAR_JOBS overrides the parallel build (default: every core).
cmake --build "$BUILD_DIR" -j"${CAMSONAR_JOBS:-$(nproc)}"
