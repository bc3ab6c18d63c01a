#!/bin/sh
# Builds the libFuzzer targets (tests/fuzz, clang with AddressSanitizer and UBSan) in
# build-fuzz/ and runs each for SECONDS (default 60) on a corpus seeded from the shipped data
# and a freshly simulated run. A crash leaves its input in build-fuzz/artifacts/READER/ and
# makes the script exit 1; turn it into a regression test (tests/run_format_test.cc and
# friends) before fixing it. Usage: scripts/fuzz.sh [SECONDS] [READER...]; CAMSONAR_FUZZ_BUILD
# names another build folder (to fuzz while build-fuzz/ is busy).
set -eu
cd "$(dirname "$0")/.."
SECONDS_EACH="${1:-60}"
[ $# -gt 0 ] && shift
sh scripts/install-deps.sh clang libclang-rt-14-dev
BUILD="${CAMSONAR_FUZZ_BUILD:-build-fuzz}"
CXX=clang++ cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCAMSONAR_FUZZ=ON \
  -DCAMSONAR_BUILD_TESTS=OFF >/dev/null
cmake --build "$BUILD" -j"${CAMSONAR_JOBS:-$(nproc)}"
READERS="${*:-run_yaml frames_csv sonar_csv truth_csv sweep_csv measurement_log scene sonar_model tracker_options mot otb topics_yaml bag study_spec calibration}"

# Seeds: what camsonar itself writes, and the shipped scenes and sonar model.
SEEDS="$BUILD/seeds"
rm -rf "$SEEDS"
mkdir -p "$SEEDS"
"$BUILD/apps/camsonar" simulate --duration_s=2 --seed=1 --out="$SEEDS/run" >/dev/null
"$BUILD/apps/camsonar" simulate --sweep --sweep_step=1 --out="$SEEDS/sweep" >/dev/null
"$BUILD/apps/camsonar" simulate --measurements_only --duration_s=3 --time_offset_s=0.05 \
  --perturb_extrinsics_deg=2 --out="$SEEDS/m" >/dev/null
seed() {  # reader -> seed files
  case "$1" in
    run_yaml) echo "$SEEDS/run/run.yaml $SEEDS/m/run.yaml" ;;
    frames_csv) echo "$SEEDS/run/frames.csv" ;;
    sonar_csv) echo "$SEEDS/run/sonar.csv" ;;
    truth_csv) echo "$SEEDS/run/truth.csv" ;;
    sweep_csv) echo "$SEEDS/sweep/sweep.csv" ;;
    measurement_log) echo "$SEEDS/m/measurements.csv" ;;
    scene) echo "data/scenes/indoor.yaml data/scenes/outdoor.yaml data/scenes/indoor-hard.yaml data/scenes/outdoor-hard.yaml" ;;
    sonar_model) echo "data/sonar/default_model.yaml" ;;
    tracker_options)
      printf '%%YAML:1.0\ncell: 4\npadding: 1.0\ncolor_names_reduction: "pca_init"\npeople_detector: 1\n' \
        >"$SEEDS/tracker.yaml"
      echo "$SEEDS/tracker.yaml" ;;
    mot) printf '1,1,633,242,42,81,1,-9,-12,0\n2,1,627,242,42,81,0,-9,-12,0\n' >"$SEEDS/gt.txt"
      echo "$SEEDS/gt.txt" ;;
    otb) printf '10,20,30,40\nNaN,NaN,NaN,NaN\n' >"$SEEDS/otb.txt"; echo "$SEEDS/otb.txt" ;;
    topics_yaml) echo "data/rosbag/topics.yaml" ;;
    study_spec) echo "data/studies/table1.yaml data/studies/lag.yaml" ;;
    calibration) echo "$SEEDS/m/calibration_truth.yaml" ;;
    bag) /usr/bin/python3 tests/fuzz/make_seed_bag.py "$SEEDS/seed.bag" && echo "$SEEDS/seed.bag" ;;
  esac
}
failed=""
for r in $READERS; do
  corpus="$BUILD/corpus/$r"
  artifacts="$BUILD/artifacts/$r"
  mkdir -p "$corpus" "$artifacts"
  for f in $(seed "$r"); do [ -f "$f" ] && cp "$f" "$corpus/seed-$(basename "$f")"; done
  echo "fuzz: $r for ${SECONDS_EACH}s"
  if ! env LSAN_OPTIONS="suppressions=$PWD/tests/fuzz/lsan.supp" \
    "$BUILD/tests/fuzz/fuzz_$r" -max_total_time="$SECONDS_EACH" -max_len=65536 \
    -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 -artifact_prefix="$artifacts/" \
    "$corpus" >"$BUILD/fuzz-$r.log" 2>&1; then
    failed="$failed $r"
    tail -40 "$BUILD/fuzz-$r.log"
  fi
  grep -E "^stat::number_of_executed_units|^#[0-9]+ +DONE" "$BUILD/fuzz-$r.log" | tail -2 || true
done
if [ -n "$failed" ]; then
  echo "fuzz: findings in:$failed (inputs in $BUILD/artifacts/)" >&2
  exit 1
fi
echo "fuzz: no findings"
