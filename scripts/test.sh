#!/bin/sh
# README command (b): install what is missing, build, and run the whole test suite with ctest.
set -eu
cd "$(dirname "$0")/.."
sh scripts/install-deps.sh
sh scripts/build.sh
cd "${CAMSONAR_BUILD_DIR:-build}"
ctest --output-on-failure -j"$(nproc)"
