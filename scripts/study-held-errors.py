#!/usr/bin/python3
"""Re-score a study's cells on the truth's clock (docs/scenes.md, "Scored on the truth's clock").

`camsonar track` scores each estimator over the estimates it emitted (errors.csv), so a track
that falls silent while its sensor has lost the person is not scored there, and one that goes
on is. This scores every truth sample instead, with the estimator's latest estimate at that
time (its first before it starts): what the robot believes at every instant. Cells of one run
(its sensor sets) share the truth, so their figures compare like with like.

  /usr/bin/python3 scripts/study-held-errors.py STUDY_OUT_DIR

Prints per scene and estimator the mean over runs of the mean absolute error x / y / z (m),
as emitted and on the truth's clock, for each sensor set, and the estimates per run.
"""
import bisect
import collections
import csv
import glob
import os
import sys

ESTIMATORS = ["ekf", "rts", "fixed_lag", "batch"]
SETS = ["camera+sonar", "camera", "sonar"]


class BadInput(Exception):
    pass


def load(path):
    try:
        with open(path) as f:
            return [(float(r["t"]), float(r["x"]), float(r["y"]), float(r["z"]))
                    for r in csv.DictReader(f)]
    except (OSError, KeyError, TypeError, ValueError) as e:
        raise BadInput("%s: not a trajectory with t, x, y, z columns (%s)" % (path, e))


def emitted(rows, truth):
    tt = [a[0] for a in truth]
    s = [0.0, 0.0, 0.0]
    for t, x, y, z in rows:
        a = truth[min(bisect.bisect_left(tt, t), len(tt) - 1)]
        s[0] += abs(x - a[1]); s[1] += abs(y - a[2]); s[2] += abs(z - a[3])
    return [v / len(rows) for v in s]


def held(rows, truth):
    ts = [r[0] for r in rows]
    s = [0.0, 0.0, 0.0]
    for t, x, y, z in truth:
        e = rows[max(bisect.bisect_right(ts, t) - 1, 0)]
        s[0] += abs(e[1] - x); s[1] += abs(e[2] - y); s[2] += abs(e[3] - z)
    return [v / len(truth) for v in s]


def main():
    if len(sys.argv) != 2 or not os.path.isdir(os.path.join(sys.argv[1], "cells")):
        sys.stderr.write("usage: study-held-errors.py STUDY_OUT_DIR (a folder with runs/ and cells/)\n")
        return 2
    out = sys.argv[1]
    res = collections.defaultdict(list)
    counts = collections.defaultdict(list)
    scenes = []
    for run in sorted(glob.glob(os.path.join(out, "runs", "*"))):
        truth_path = os.path.join(run, "truth.csv")
        if not os.path.isfile(truth_path):
            continue
        key = os.path.basename(run)
        scene = key.split("-seed")[0]
        if scene not in scenes:
            scenes.append(scene)
        truth = load(truth_path)
        if not truth:
            continue
        for st in SETS:
            for e in ESTIMATORS:
                p = os.path.join(out, "cells", key + "." + st, e + ".csv")
                if not os.path.isfile(p):
                    continue
                rows = load(p)
                if not rows:
                    continue
                res[(scene, st, e, "emitted")].append(emitted(rows, truth))
                res[(scene, st, e, "held")].append(held(rows, truth))
                counts[(scene, st)].append(len(rows))
    for scene in scenes:
        print("\n## %s\n" % scene)
        print("| estimator | scored | " + " | ".join(SETS) + " |")
        print("|---|---|" + "---|" * len(SETS))
        for e in ESTIMATORS:
            for kind, label in (("emitted", "as emitted"), ("held", "truth's clock")):
                cells = []
                for st in SETS:
                    v = res.get((scene, st, e, kind), [])
                    cells.append("%.3f / %.3f / %.3f" % tuple(sum(a[k] for a in v) / len(v) for k in range(3)) if v else "")
                print("| %s | %s | %s |" % (e, label, " | ".join(cells)))
        n = {st: counts[(scene, st)] for st in SETS}
        print("\nestimates per run (mean over estimators and runs): " + ", ".join(
            "%s %.0f" % (st, sum(v) / len(v)) for st, v in n.items() if v))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BadInput as e:
        sys.stderr.write("study-held-errors.py: %s\n" % e)
        sys.exit(2)
