#!/usr/bin/env bash
# Build LAMMPS with SPH_SLIP (+ SPH, PLUGIN, MPI, shared lib, exceptions) in
# $SPH_SLIP_BUILD. Incremental: a second call recompiles what changed and
# re-configures only when the set of package files or styles changed.
#   LAMMPS_DIR=/path/to/lammps  build against that tree (copied, never modified)
#   SPH_SLIP_CMAKE_ARGS="..."   extra arguments for LAMMPS' CMake
set -euo pipefail
source "$(dirname "$0")/common.sh"

tree=$("$SPH_SLIP_ROOT/cmake/get_lammps.sh")
tree=$(cd "$tree" && pwd)

# LAMMPS version number (YYYYMMDD) from the tree's version.h: the key of
# src/SPH_SLIP/sph_slip_compat.h
vstr=$(sed -n 's/^#define LAMMPS_VERSION "\(.*\)"/\1/p' "$tree/src/version.h")
vnum=$(date -d "$vstr" +%Y%m%d 2>/dev/null) || die "cannot parse LAMMPS_VERSION '$vstr' in $tree/src/version.h"

# 1. private copy of the tree (once per source tree)
stamp=$LMP_COPY/.sph_slip_source
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$tree $vnum" ]; then
  say "making a private copy of $tree (LAMMPS $vstr)"
  rm -rf "$LMP_COPY" "$LMP_BUILD"
  mkdir -p "$LMP_COPY"
  for d in cmake src lib python; do cp -a "$tree/$d" "$LMP_COPY/"; done
  # a package file of the same name in top-level src/ (old make system) stops CMake
  for f in "$SPH_SLIP_ROOT"/src/SPH_SLIP/*.{cpp,h}; do
    [ -e "$f" ] && rm -f "$LMP_COPY/src/$(basename "$f")"
  done
  grep -q '^  SPH_SLIP$' "$LMP_COPY/cmake/CMakeLists.txt" || \
    sed -i 's/^  SPH$/  SPH\n  SPH_SLIP/' "$LMP_COPY/cmake/CMakeLists.txt"
  grep -q '^  SPH_SLIP$' "$LMP_COPY/cmake/CMakeLists.txt" || \
    die "could not add SPH_SLIP to the package list of $LMP_COPY/cmake/CMakeLists.txt"
  echo "$tree $vnum" > "$stamp"
fi
rm -rf "$LMP_COPY/src/SPH_SLIP"
ln -sfn "$SPH_SLIP_ROOT/src/SPH_SLIP" "$LMP_COPY/src/SPH_SLIP"

# 2. configure when new: LAMMPS globs package sources and generates style
#    headers at configure time, so a new file or style needs a re-configure
sig=$( (cd "$SPH_SLIP_ROOT/src/SPH_SLIP" && ls -1 *.cpp *.h 2>/dev/null; \
        grep -h 'Style(' ./*.h 2>/dev/null; echo "${SPH_SLIP_CMAKE_ARGS:-}") | md5sum | cut -d' ' -f1)
launcher=()
command -v ccache >/dev/null && launcher=(-D CMAKE_CXX_COMPILER_LAUNCHER=ccache)
if [ ! -f "$LMP_BUILD/CMakeCache.txt" ] || [ "$(cat "$LMP_BUILD/.sph_slip_sig" 2>/dev/null)" != "$sig" ]; then
  say "configuring LAMMPS in $LMP_BUILD"
  # shellcheck disable=SC2086
  cmake -S "$LMP_COPY/cmake" -B "$LMP_BUILD" -G "Unix Makefiles" \
    -D CMAKE_BUILD_TYPE=Release -D CMAKE_CXX_FLAGS_RELEASE="-O3 -DNDEBUG" \
    -D CMAKE_CXX_FLAGS="-DSPH_SLIP_LAMMPS_VERSION=$vnum" \
    -D BUILD_MPI=on -D BUILD_OMP=off -D BUILD_SHARED_LIBS=on -D LAMMPS_EXCEPTIONS=on \
    -D PKG_SPH=on -D PKG_SPH_SLIP=on -D PKG_PLUGIN=on \
    -D Python_EXECUTABLE="$SPH_SLIP_PYTHON" -D PYTHON_EXECUTABLE="$SPH_SLIP_PYTHON" \
    -D WITH_JPEG=off -D WITH_PNG=off -D WITH_FFMPEG=off -D WITH_GZIP=on \
    "${launcher[@]}" ${SPH_SLIP_CMAKE_ARGS:-} > "$SPH_SLIP_BUILD/configure.log" 2>&1 \
    || { tail -n 30 "$SPH_SLIP_BUILD/configure.log"; die "LAMMPS configure failed (see $SPH_SLIP_BUILD/configure.log)"; }
  echo "$sig" > "$LMP_BUILD/.sph_slip_sig"
fi

# 3. build
say "building LAMMPS + SPH_SLIP ($SPH_SLIP_JOBS jobs)"
cmake --build "$LMP_BUILD" -j "$SPH_SLIP_JOBS" > "$SPH_SLIP_BUILD/build.log" 2>&1 \
  || { grep -E 'error|Error' -A3 "$SPH_SLIP_BUILD/build.log" | head -n 60; die "build failed (see $SPH_SLIP_BUILD/build.log)"; }

# 4. the LAMMPS Python module, next to this build's library so that Debian's
#    python3 loads it (not any other liblammps on the system)
mkdir -p "$LMP_PYDIR"
rm -rf "$LMP_PYDIR/lammps"
cp -a "$LMP_COPY/python/lammps" "$LMP_PYDIR/lammps"
ln -sfn "$LMP_BUILD/liblammps.so" "$LMP_PYDIR/lammps/liblammps.so"

cat > "$SPH_SLIP_BUILD/env.sh" <<ENV
# source this file: puts this build's lmp, liblammps and Python modules first
export PATH="$LMP_BUILD:$SPH_SLIP_ROOT/python:\$PATH"
export LD_LIBRARY_PATH="$LMP_BUILD\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
export PYTHONPATH="$LMP_PYDIR:$SPH_SLIP_ROOT/python\${PYTHONPATH:+:\$PYTHONPATH}"
export SPH_SLIP_LMP="$LMP_BUILD/lmp"
export SPH_SLIP_PYTHON="$SPH_SLIP_PYTHON"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1 OMPI_MCA_btl_vader_single_copy_mechanism=none
ENV
say "done: $LMP_BUILD/lmp (LAMMPS $vstr); source $SPH_SLIP_BUILD/env.sh to use it"
