#!/bin/sh
# One cell of a camsonar study as one task of a Slurm job array (docs/study.md):
#   camsonar study --spec=study.yaml --out=/shared/study --plan > study.plan
#   sbatch --array=1-$(wc -l < study.plan) scripts/study-slurm.sh study.plan
#   camsonar study --spec=study.yaml --out=/shared/study --aggregate    # once the array is done
# Task N runs line N of the plan. The study directory must be on a file system every node sees;
# cells that share a simulated run wait for each other through a lock file there.
#SBATCH --job-name=camsonar-study
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=00:30:00
#SBATCH --output=camsonar-study-%A_%a.log
set -eu
plan=${1:?usage: sbatch --array=1-N scripts/study-slurm.sh PLAN}
task=${SLURM_ARRAY_TASK_ID:?not inside a Slurm array job (set SLURM_ARRAY_TASK_ID=N to run line N by hand)}
case $task in
  '' | *[!0-9]*) echo "study-slurm.sh: SLURM_ARRAY_TASK_ID=$task is not a line number" >&2; exit 2 ;;
esac
line=$(sed -n "${task}p" "$plan")
if [ -z "$line" ]; then
  echo "study-slurm.sh: $plan has no line $task" >&2
  exit 2
fi
exec sh -c "$line"
