# Shared settings for the SPH_SLIP build scripts (sourced, not run).
# Everything generated lives under $SPH_SLIP_BUILD (default: <repo>/build),
# which is git-ignored. Nothing here writes into a user's LAMMPS tree.

SPH_SLIP_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
SPH_SLIP_BUILD=${SPH_SLIP_BUILD:-$SPH_SLIP_ROOT/build}
# Debian's interpreter: a version-manager python3 earlier on PATH cannot see
# Debian's numpy/mpi4py/MDAnalysis.
SPH_SLIP_PYTHON=${SPH_SLIP_PYTHON:-/usr/bin/python3}
SPH_SLIP_JOBS=${SPH_SLIP_JOBS:-$(nproc 2>/dev/null || echo 2)}

# where a private, patched copy of the LAMMPS tree goes, and its build
LMP_COPY=$SPH_SLIP_BUILD/lammps
LMP_BUILD=$SPH_SLIP_BUILD/lammps-build
LMP_PYDIR=$SPH_SLIP_BUILD/python

export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# Open MPI in containers: no oversubscription complaints, no slow probing
export OMPI_MCA_rmaps_base_oversubscribe=1 OMPI_MCA_btl_vader_single_copy_mechanism=none

say() { printf '[sph_slip] %s\n' "$*"; }
die() { printf '[sph_slip] ERROR: %s\n' "$*" >&2; exit 1; }
