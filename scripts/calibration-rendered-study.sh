#!/bin/sh
# Calibration on rendered runs (docs/calibration.md): both scenes, seeds 1..N, 2-minute runs with
# the robot following and 3 deg, 10 cm and an offset drawn per seed injected; calibrate the
# extrinsics and the offset through the front ends, with and without the truth; track with and
# without each calibration. Prints per run the calibration's errors and each estimator's error
# summed over axes and NEES before and after. A run already simulated in OUT is reused.
#   sh scripts/calibration-rendered-study.sh [SEEDS=5] [OUT=out/calibration-rendered] [JOBS=2]
set -eu
cd "$(dirname "$0")/.."
SEEDS=${1:-5}
OUT=${2:-out/calibration-rendered}
JOBS=${3:-2}
CAMSONAR=${CAMSONAR:-$(pwd)/build/apps/camsonar}
PY=/usr/bin/python3
mkdir -p "$OUT"
[ -e "$OUT/.camsonar-output" ] || touch "$OUT/.camsonar-output"
export OUT CAMSONAR PY
for scene in indoor outdoor; do
  seed=1
  while [ "$seed" -le "$SEEDS" ]; do
    echo "$scene $seed"
    seed=$((seed + 1))
  done
done > "$OUT/jobs.txt"
# One job per run, JOBS at a time (xargs, POSIX), each with its log.
while read -r scene seed; do
  echo "$scene $seed"
done < "$OUT/jobs.txt" | xargs -P "$JOBS" -n 2 sh -c '
  set -eu
  run="$OUT/$0$1"
  offset=$($PY -c "import random; print(\"%.4f\" % random.Random($1).uniform(0, 0.1))")
  {
    [ -e "$run/run.yaml" ] ||
    "$CAMSONAR" simulate --scene="$0" --seed="$1" --robot=follow --duration_s=120 \
      --perturb_extrinsics_deg=3 --perturb_extrinsics_m=0.1 --time_offset_s="$offset" --out="$run"
    "$CAMSONAR" track --run="$run" --out="$run-track"
    for truth in ignore use; do
      "$CAMSONAR" calibrate --run="$run" --params=extrinsics,time_offset --truth=$truth --out="$run-cal-$truth"
      "$CAMSONAR" track --run="$run" --calibration="$run-cal-$truth/calibration.yaml" --out="$run-track-$truth"
    done
  } > "$run.log" 2>&1 || echo "calibration-rendered-study: $0 $1 failed (see $run.log)" >&2
'
$PY - "$OUT" <<'PYEOF'
import csv, json, os, sys
out = sys.argv[1]
def errors(d):
    rows = {}
    with open(os.path.join(d, "errors.csv")) as f:
        for r in csv.DictReader(f):
            rows[r["estimator"]] = (float(r["mae_x"]) + float(r["mae_y"]) + float(r["mae_z"]), float(r["nees"]))
    return rows
print("| run | calibration | rotation error deg | translation error m (along the axis; against the anchor's) | offset error ms (sd) | camera scale for NEES 3 | EKF sum MAE m (NEES) | fixed-lag | batch |")
print("|---|---|---|---|---|---|---|---|---|")
totals = {}
for line in open(os.path.join(out, "jobs.txt")):
    scene, seed = line.split()
    run = os.path.join(out, scene + seed)
    try:
        base = errors(run + "-track")
    except OSError:
        continue
    def cells(e):
        return " | ".join("%.3f (%.2f)" % e[k] for k in ("ekf", "fixed_lag", "batch"))
    print("| %s %s | none | | | | | %s |" % (scene, seed, cells(base)))
    for k in ("ekf", "fixed_lag", "batch"):
        totals.setdefault(("none", k), []).append(base[k])
    for truth in ("ignore", "use"):
        try:
            m = json.load(open(run + "-cal-%s/metrics.json" % truth))
            e = errors(run + "-track-%s" % truth)
        except OSError:
            continue
        er = m["errors"]
        sd = m["parameters"]["time_offset"]["sd"]
        sd = float("nan") if sd is None else sd
        scale = m.get("consistent_camera_scale")
        scale = float("nan") if scale is None else scale
        nan = float("nan")
        axis = er.get("translation_axis_m")
        anchored = er.get("translation_anchored_m")
        print("| %s %s | %s | %.3f | %.4f (%+.4f; %.4f) | %.1f (%.1f) | %.3g | %s |" % (
            scene, seed, "self" if truth == "ignore" else "truth", er["rotation_deg"], er["translation_m"],
            nan if axis is None else axis, nan if anchored is None else anchored,
            1000 * er["time_offset_s"], 1000 * sd, scale, cells(e)))
        for k in ("ekf", "fixed_lag", "batch"):
            totals.setdefault((truth, k), []).append(e[k])
LABELS = {"none": "none", "ignore": "self-calibrated", "use": "with the truth"}
def mean_table(title, cells, cell):
    """A row per calibration, a column per estimator: cell(list of per-run values)."""
    print()
    print("| calibration | %s | fixed-lag | batch |" % title)
    print("|---|---|---|---|")
    for cal in ("none", "ignore", "use"):
        row = []
        for k in ("ekf", "fixed_lag", "batch"):
            v = cells.get((cal, k), [])
            row.append(cell(v) if v else "")
        print("| %s | %s |" % (LABELS[cal], " | ".join(row)))
mean_table("EKF mean of sum MAE m (mean NEES)", totals,
           lambda v: "%.4f (%.2f)" % (sum(a for a, _ in v) / len(v), sum(b for _, b in v) / len(v)))
# The same over the span the three tracks of a run all estimate (from the latest first estimate
# to the earliest last one, each estimator's own): errors.csv scores each track over the
# estimates it emitted, so a track that falls silent when the person leaves the view is not
# scored there, while one that goes on (the tracker re-acquiring someone else) is.
import bisect
def estimates(track, est):
    with open(os.path.join(track, est + ".csv")) as f:
        return [(float(r["t"]), float(r["x"]), float(r["y"]), float(r["z"])) for r in csv.DictReader(f)]
def span_error(rows, t0, t1, truth_t, truth_p):
    s = n = 0
    for t, *p in rows:
        if t0 <= t <= t1:
            q = truth_p[min(bisect.bisect_left(truth_t, t), len(truth_t) - 1)]
            s += sum(abs(a - b) for a, b in zip(p, q))
            n += 1
    return s / n if n else float("nan")
span = {}
for line in open(os.path.join(out, "jobs.txt")):
    scene, seed = line.split()
    run = os.path.join(out, scene + seed)
    tracks = {"none": run + "-track", "ignore": run + "-track-ignore", "use": run + "-track-use"}
    try:
        with open(os.path.join(run, "truth.csv")) as f:
            rows = list(csv.DictReader(f))
        truth_t = [float(r["t"]) for r in rows]
        truth_p = [(float(r["x"]), float(r["y"]), float(r["z"])) for r in rows]
        for k in ("ekf", "fixed_lag", "batch"):
            e = {cal: estimates(d, k) for cal, d in tracks.items()}
            t0, t1 = max(v[0][0] for v in e.values()), min(v[-1][0] for v in e.values())
            for cal, v in e.items():
                span.setdefault((cal, k), []).append(span_error(v, t0, t1, truth_t, truth_p))
    except (OSError, IndexError):
        continue
mean_table("EKF mean of sum MAE m, the span all three tracks estimate", span,
           lambda v: "%.4f" % (sum(v) / len(v)))
PYEOF
