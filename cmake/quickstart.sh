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
# the flagship scene at beta 2.0, Re 10, b/dx 5, started near its equilibrium
# (Y0 = 0.33 d): the tooling runs it in segments and stops once two windows of
# two whole half turns agree within 0.005 (Y/d, orientation, Omega), then
# prints the motion type, period, Y/d and the health check (doc/howto_sweep.rst)
say "running the flagship scene on 2 MPI ranks until it is steady (output in $run)"
mpirun -np 2 "$SPH_SLIP_PYTHON" -m sph_slip run --mpi -p beta=2.0 -p Re=10 -p res=5 -p Y0=0.33 \
  -p tend=20 --steady 4 0.005 -o "$run" | grep -E "^ellipse:"
say "trajectory (time X/d Y/d theta U V Omega gaps flags): $run/traj.dat; result: $run/result.json"
say "the deck itself: mpirun -np 2 lmp -in examples/ellipse/in.ellipse -var common examples/common/ellipse_channel.lmp"
