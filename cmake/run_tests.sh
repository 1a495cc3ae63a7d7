#!/usr/bin/env bash
# The whole SPH_SLIP test suite: builds (incrementally) LAMMPS + SPH_SLIP,
# the C++ tests (Debian's GoogleTest) and runs everything through CTest,
# Python tests (pytest, Debian's python3) included.
#   SPH_SLIP_TEST_ARGS="-R python"   extra ctest arguments
set -euo pipefail
source "$(dirname "$0")/common.sh"

"$SPH_SLIP_ROOT/cmake/deps.sh"
"$SPH_SLIP_ROOT/cmake/build.sh"
source "$SPH_SLIP_BUILD/env.sh"

tree=$(sed -n 's/^\(.*\) [0-9]*$/\1/p' "$LMP_COPY/.sph_slip_source")
vnum=$(sed -n 's/^.* \([0-9]*\)$/\1/p' "$LMP_COPY/.sph_slip_source")
testenv="PATH=$PATH;LD_LIBRARY_PATH=$LD_LIBRARY_PATH;PYTHONPATH=$PYTHONPATH;SPH_SLIP_LMP=$SPH_SLIP_LMP;SPH_SLIP_ROOT=$SPH_SLIP_ROOT"
testenv="$testenv;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
testenv="$testenv;OMPI_MCA_btl_vader_single_copy_mechanism=none"
launcher=()
command -v ccache >/dev/null && launcher=(-D CMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S "$SPH_SLIP_ROOT/unittest" -B "$SPH_SLIP_BUILD/unittest" -D CMAKE_BUILD_TYPE=Release \
  -D LAMMPS_SOURCE_DIR="$LMP_COPY/src" -D LAMMPS_BINARY_DIR="$LMP_BUILD" \
  -D LAMMPS_VERSION_NUMBER="$vnum" -D SPH_SLIP_PYTHON="$SPH_SLIP_PYTHON" \
  -D SPH_SLIP_ENV="$testenv" "${launcher[@]}" > "$SPH_SLIP_BUILD/unittest-configure.log" \
  || { cat "$SPH_SLIP_BUILD/unittest-configure.log"; die "test configure failed"; }
cmake --build "$SPH_SLIP_BUILD/unittest" -j "$SPH_SLIP_JOBS" > "$SPH_SLIP_BUILD/unittest-build.log" 2>&1 \
  || { grep -E 'error' -A3 "$SPH_SLIP_BUILD/unittest-build.log" | head -n 40; die "test build failed"; }
say "running the test suite (LAMMPS from $tree)"
cd "$SPH_SLIP_BUILD/unittest"
# shellcheck disable=SC2086
ctest --output-on-failure ${SPH_SLIP_TEST_ARGS:-}
