#!/bin/sh
# README command (b): install what is missing, build, and run the whole test suite with ctest.
set -eu
cd "$(dirname "$0")/.."
sh scripts/install-deps.sh
sh scripts/build.sh
cd "${CAMSONAR_BUILD_DIR:-build}"
# A hung test fails after CAMSONAR_TEST_TIMEOUT seconds (default 600) instead of blocking CI.
ctest --output-on-failure --timeout "${CAMSONAR_TEST_TIMEOUT:-600}" -j"${CAMSONAR_JOBS:-$(nproc)}"
