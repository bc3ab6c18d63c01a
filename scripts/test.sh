#!/bin/sh
# README command (b): install what is missing, build, and run the whole test suite with ctest.
#   --sanitize    the same suite built with AddressSanitizer and UndefinedBehaviorSanitizer in
#                 build-asan/ (any report fails the test that triggered it)
#   --fuzz-smoke  after the suite, each libFuzzer target for 60 s (scripts/fuzz.sh)
set -eu
cd "$(dirname "$0")/.."
SANITIZE=0
FUZZ=0
for arg in "$@"; do
  case "$arg" in
    --sanitize) SANITIZE=1 ;;
    --fuzz-smoke) FUZZ=1 ;;
    *) echo "test.sh: unknown option $arg (--sanitize, --fuzz-smoke)" >&2; exit 2 ;;
  esac
done
sh scripts/install-deps.sh
if [ "$SANITIZE" -eq 1 ]; then
  CAMSONAR_BUILD_DIR="${CAMSONAR_BUILD_DIR:-build-asan}"
  # Benchmarks are not run here: they are timed on the normal build.
  CAMSONAR_CMAKE_ARGS="-DCAMSONAR_SANITIZE=ON -DCAMSONAR_BUILD_BENCHMARKS=OFF"
  export CAMSONAR_BUILD_DIR CAMSONAR_CMAKE_ARGS
  # Stop at the first report, with a stack, and count leaks too.
  ASAN_OPTIONS="abort_on_error=1:detect_leaks=1:strict_string_checks=1"
  UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
  # OpenCV's gPhoto2 camera backend, probed on every video open, leaks libgphoto2's USB device
  # lists (not ours, and no camera here): it is switched off for these runs.
  OPENCV_VIDEOIO_PRIORITY_GPHOTO2=0
  export ASAN_OPTIONS UBSAN_OPTIONS OPENCV_VIDEOIO_PRIORITY_GPHOTO2
fi
sh scripts/build.sh
# The real-footage tests (PETS 2009's vtest.avi, from Debian's opencv-doc package) skip without it.
CAMSONAR_VTEST="$(sh scripts/fetch-vtest.sh "${CAMSONAR_BUILD_DIR:-build}/test-data")"
export CAMSONAR_VTEST
(
  cd "${CAMSONAR_BUILD_DIR:-build}"
  # A hung test fails after CAMSONAR_TEST_TIMEOUT seconds (default 600) instead of blocking CI.
  ctest --output-on-failure --timeout "${CAMSONAR_TEST_TIMEOUT:-600}" -j"${CAMSONAR_JOBS:-$(nproc)}"
)
if [ "$FUZZ" -eq 1 ]; then
  sh scripts/fuzz.sh 60
fi
