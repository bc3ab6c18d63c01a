#!/bin/sh
# README command (a): install what is missing, build in Release, run the main job on the
# embedded default run (simulated from a fixed seed), and print its result.
set -eu
cd "$(dirname "$0")/.."
sh scripts/install-deps.sh
sh scripts/build.sh
"${CAMSONAR_BUILD_DIR:-build}/apps/camsonar" demo "$@"
