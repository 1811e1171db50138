#!/bin/bash
# One `smap bench run-one` per array task: task i runs line i of the job file written by
#   smap bench --emit-jobs jobs.txt [sweep options]
# Submit (N = the number of lines, `wc -l < jobs.txt`):
#   sbatch --array=1-N bench/slurm/smap-bench.sbatch /abs/path/jobs.txt
# Throttle with --array=1-N%K (at most K at once). Every line is self-contained (absolute
# smap, absolute dataset, every option, its own record file), so the cluster nodes need
# the same paths (a shared file system) and nothing else. Afterwards:
#   smap bench merge JOBS.results --out DIR
# which lists any task whose record is missing. docs/BENCH.md has the details.
#SBATCH --job-name=smap-bench
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=2
#SBATCH --mem=8G
#SBATCH --time=01:00:00
#SBATCH --output=smap-bench-%A_%a.out
set -euo pipefail

jobs=${1:?usage: sbatch --array=1-N smap-bench.sbatch JOBS_FILE}
task=${SLURM_ARRAY_TASK_ID:?not running as a Slurm array task (sbatch --array=1-N)}
[ -r "$jobs" ] || { echo "smap-bench.sbatch: cannot read job file $jobs" >&2; exit 2; }
line=$(sed -n "${task}p" "$jobs")
[ -n "$line" ] || { echo "smap-bench.sbatch: $jobs has no line $task" >&2; exit 2; }
echo "smap-bench.sbatch: task $task on $(hostname): $line" >&2
exec bash -c "$line"
