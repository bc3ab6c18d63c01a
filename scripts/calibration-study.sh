#!/bin/sh
# The calibration study of docs/calibration.md: 2-minute measurements-only runs (exact models)
# with injected errors (3 deg rotation, 10 cm translation, offset and noise scales drawn per
# seed), calibrated with and without the truth; prints per parameter the RMS error over seeds,
# its ratio to the RMS of the per-run Cramer-Rao bounds, the RMS over runs of error / bound, the
# mean reported deviation against the observed spread, and the parameter vector's mean NEES.
# The bound differs from run to run (each draws its own walk; its spread over runs is the "bound
# cv" column), so the RMS error is compared with the RMS bound, not the mean one.
#   sh scripts/calibration-study.sh [SEEDS=20] [OUT=out/calibration-study]
set -eu
cd "$(dirname "$0")/.."
SEEDS=${1:-20}
OUT=${2:-out/calibration-study}
CAMSONAR=${CAMSONAR:-build/apps/camsonar}
PY=/usr/bin/python3
mkdir -p "$OUT"
[ -e "$OUT/.camsonar-output" ] || touch "$OUT/.camsonar-output"
seed=1
while [ "$seed" -le "$SEEDS" ]; do
  # Offset 0-100 ms and noise x0.5-x2 (log-uniform), from the seed.
  set -- $($PY -c "import random; r = random.Random($seed); print('%.4f %.4f %.4f' % (r.uniform(0, 0.1), 2 ** r.uniform(-1, 1), 2 ** r.uniform(-1, 1)))")
  run="$OUT/run$seed"
  "$CAMSONAR" simulate --measurements_only --truth_motion=random_walk --duration_s=120 \
    --seed="$seed" --perturb_extrinsics_deg=3 --perturb_extrinsics_m=0.1 --time_offset_s="$1" \
    --noise_scale_camera="$2" --noise_scale_sonar="$3" --out="$run" > /dev/null 2>&1
  for truth in ignore use; do
    "$CAMSONAR" calibrate --run="$run" --truth=$truth --out="$OUT/cal$seed-$truth" > /dev/null 2>&1 ||
      echo "calibration-study: seed $seed --truth=$truth failed" >&2
  done
  seed=$((seed + 1))
done
$PY - "$OUT" "$SEEDS" <<'PYEOF'
import json, math, sys
out, seeds = sys.argv[1], int(sys.argv[2])
names = ["rotation_x", "rotation_y", "rotation_z", "translation_x", "translation_y", "translation_z",
         "time_offset", "log_q", "log_camera_scale", "log_sonar_scale"]
for truth in ["ignore", "use"]:
    rows = []
    for s in range(1, seeds + 1):
        try:
            rows.append(json.load(open("%s/cal%d-%s/metrics.json" % (out, s, truth))))
        except OSError:
            pass
    print("\n--truth=%s: %d runs\n" % (truth, len(rows)))
    print("| parameter | estimated in | RMS error | RMS CRLB | RMS / RMS CRLB | RMS of error / CRLB | bound cv | mean reported sd | observed sd of error | sd ratio |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    nees = []
    for m in rows:
        e = [m["parameters"][n]["value"] - m["parameters"][n]["true"] for n in names
             if m["parameters"][n]["status"] == "estimated"]
        sd = [m["parameters"][n]["sd"] for n in names if m["parameters"][n]["status"] == "estimated"]
        nees.append((sum((a / b) ** 2 for a, b in zip(e, sd)), len(e)))
    for n in names:
        used = [m for m in rows if m["parameters"][n]["status"] == "estimated"]
        if not used:
            print("| %s | 0 | | | | | | | | |" % n)
            continue
        err = [m["parameters"][n]["value"] - m["parameters"][n]["true"] for m in used]
        rms = math.sqrt(sum(x * x for x in err) / len(err))
        bounds = [m["parameters"][n]["crlb"] for m in used]
        crlb = math.sqrt(sum(b * b for b in bounds) / len(bounds))
        mean_bound = sum(bounds) / len(bounds)
        cv = math.sqrt(max(0.0, crlb ** 2 - mean_bound ** 2)) / mean_bound
        normalised = math.sqrt(sum((e / b) ** 2 for e, b in zip(err, bounds)) / len(err))
        sd = sum(m["parameters"][n]["sd"] for m in used) / len(used)
        mean = sum(err) / len(err)
        spread = math.sqrt(sum((x - mean) ** 2 for x in err) / max(1, len(err) - 1))
        scale = 180 / math.pi if n.startswith("rotation") else 1
        print("| %s | %d | %.4g | %.4g | %.2f | %.2f | %.2f | %.4g | %.4g | %.2f |" % (
            n, len(used), rms * scale, crlb * scale, rms / crlb, normalised, cv, sd * scale,
            spread * scale, sd / spread if spread > 0 else float("nan")))
    tot = sum(a for a, _ in nees)
    dof = sum(b for _, b in nees)
    print("mean NEES of the parameter vector: %.2f for %.2f parameters on average" % (tot / len(nees), dof / len(nees)))
    errs = [m["errors"] for m in rows]
    def rms(k):
        return math.sqrt(sum(e[k] ** 2 for e in errs) / len(errs))
    def ratio(k):
        return max(abs(e[k] - 1) for e in errs)
    print("RMS: rotation %.3f deg, translation %.4f m, offset %.2f ms; worst noise-level error: q %.1f%%, camera %.1f%%, sonar %.1f%%" % (
        rms("rotation_deg"), rms("translation_m"), 1000 * rms("time_offset_s"), 100 * ratio("q_ratio"),
        100 * ratio("camera_scale_ratio"), 100 * ratio("sonar_scale_ratio")))
    held = {}
    for m in rows:
        for w in m["warnings"].values():
            held[w.split(":")[0]] = held.get(w.split(":")[0], 0) + 1
    print("held (runs): " + ", ".join("%s %d" % kv for kv in sorted(held.items())))
    print("time: mean %.2f s, max %.2f s" % (sum(m["seconds"] for m in rows) / len(rows), max(m["seconds"] for m in rows)))
PYEOF
