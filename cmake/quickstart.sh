#!/usr/bin/env bash
# First command for a new user: install what is missing, obtain LAMMPS,
# build LAMMPS + SPH_SLIP, run the flagship example and print its result.
# Run again, it reuses the build.
set -euo pipefail
source "$(dirname "$0")/common.sh"
"$SPH_SLIP_ROOT/cmake/deps.sh"
"$SPH_SLIP_ROOT/cmake/build.sh"
source "$SPH_SLIP_BUILD/env.sh"
run=$SPH_SLIP_BUILD/run/taylor_green
mkdir -p "$run"
say "running examples/taylor_green/in.taylor_green on 2 MPI ranks (output in $run)"
cd "$run"
mpirun -np 2 "$SPH_SLIP_LMP" -in "$SPH_SLIP_ROOT/examples/taylor_green/in.taylor_green" -log log.lammps \
  | grep -E "^(Taylor-Green|fix sph/tvf|Loop time|Performance)"
