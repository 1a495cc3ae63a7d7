#!/bin/bash
# A sweep as a Slurm job array: task I of N runs share I/N of the cases
# (python3 -m sph_slip sweep --chunk I/N: dealt out in turn, in the config's
# stable case order; every case has its own directory under the config's
# outdir, so all tasks write to the same outdir, and a resubmitted task
# skips the cases already finished). doc/howto_sweep.rst has the details.
#
#   sbatch --array=0-15 examples/sweep/slurm_array.sh examples/sweep/scenario1_coarse.toml
#
# Run from the repository (Slurm starts the job in the submission
# directory). DRY_RUN=1 prints the task's cases (sph_slip list) instead of
# running them, also outside Slurm:
#   SLURM_ARRAY_TASK_ID=3 SLURM_ARRAY_TASK_COUNT=16 DRY_RUN=1 bash examples/sweep/slurm_array.sh CONFIG
#SBATCH --job-name=sph_slip_sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=2
#SBATCH --time=24:00:00
#SBATCH --output=sweep_%A_%a.out
set -euo pipefail
config=${1:?usage: sbatch --array=0-N examples/sweep/slurm_array.sh CONFIG.toml}
task=${SLURM_ARRAY_TASK_ID:?not a Slurm array task (set SLURM_ARRAY_TASK_ID)}
ntasks=${SLURM_ARRAY_TASK_COUNT:?Slurm did not set SLURM_ARRAY_TASK_COUNT (Slurm < 17.11?): set it}
jobs=${SLURM_CPUS_PER_TASK:-1}
[ -f build/env.sh ] || { echo "ERROR: run from the repository after cmake/build.sh (no build/env.sh)" >&2; exit 2; }
source build/env.sh
if [ "${DRY_RUN:-0}" = 1 ]; then
  exec "$SPH_SLIP_PYTHON" -m sph_slip list "$config" --chunk "$task/$ntasks"
fi
exec "$SPH_SLIP_PYTHON" -m sph_slip sweep "$config" --chunk "$task/$ntasks" -j "$jobs" --no-progress
