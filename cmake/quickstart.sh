#!/usr/bin/env bash
# First command for a new user: install what is missing, obtain LAMMPS,
# build LAMMPS + SPH_SLIP, run the flagship example and print its result.
# Run again, it reuses the build.
set -euo pipefail
source "$(dirname "$0")/common.sh"
"$SPH_SLIP_ROOT/cmake/deps.sh"
"$SPH_SLIP_ROOT/cmake/build.sh"
source "$SPH_SLIP_BUILD/env.sh"
run=$SPH_SLIP_BUILD/run/ellipse
mkdir -p "$run"
say "running the flagship examples/ellipse/in.ellipse on 2 MPI ranks (output in $run)"
cd "$run"
mpirun -np 2 "$SPH_SLIP_LMP" -in "$SPH_SLIP_ROOT/examples/ellipse/in.ellipse" -log log.lammps \
  -var common "$SPH_SLIP_ROOT/examples/common/ellipse_channel.lmp" \
  | grep -E "^(ellipse:|fix sph/tvf|Loop time|Performance)"
say "trajectory (time X/d Y/d theta U V Omega gaps flags): $run/traj.dat"
