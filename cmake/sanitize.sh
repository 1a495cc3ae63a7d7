#!/usr/bin/env bash
# Build LAMMPS + SPH_SLIP with AddressSanitizer and UndefinedBehaviorSanitizer
# (-fsanitize=address,undefined -fno-omit-frame-pointer -O1 -g) in its own
# build directory, by calling cmake/build.sh, and write an env file for it.
#   SPH_SLIP_ASAN_BUILD=dir   build directory (default: <repo>/build-asan)
#   LAMMPS_DIR=/path/to/lammps  as for build.sh; by default the Debian tree
#                               already unpacked by the normal build is reused
#   SPH_SLIP_JOBS=n           parallel compile jobs
#   cmake/sanitize.sh         build only
#   cmake/sanitize.sh run     build, then run the example decks (short end
#                             times), the test decks, on 1 and 2 ranks, the C++
#                             tests and the Python bad-input tests; logs and a
#                             summary in <dir>/san-logs (SAN_CASES=regex: only
#                             the matching case names; SAN_PYTESTS="test_a
#                             test_b": other Python test files)
#   cmake/sanitize.sh suite   build, then the whole test suite (the CTest
#                             entries of cmake/run_tests.sh: GoogleTest and
#                             every unittest/python/test_*.py), one entry at a
#                             time, under the sanitizers; see
#                             cmake/sanitize_suite.sh for its variables
# Afterwards:  source <dir>/env-asan.sh  (lmp, liblammps, Python module,
# ASAN_OPTIONS/UBSAN_OPTIONS; SPH_SLIP_SAN_PRELOAD for python3, see below)
# See doc/sanitizers.rst.
set -euo pipefail
# the whole script is one block: bash reads it completely before running it, so
# editing this file while a run is going does not change that run
{
root=$(cd "$(dirname "$0")/.." && pwd)
SPH_SLIP_PYTHON=${SPH_SLIP_PYTHON:-/usr/bin/python3}
export SPH_SLIP_BUILD=${SPH_SLIP_ASAN_BUILD:-$root/build-asan}
mkdir -p "$SPH_SLIP_BUILD"

# The 29 Sep 2021 tree's CMake has no ENABLE_SANITIZER option (later versions
# do), so the flags go in through an initial-cache file: build.sh word-splits
# SPH_SLIP_CMAKE_ARGS, and the flags contain spaces. FORCE, because build.sh
# sets CMAKE_CXX_FLAGS_RELEASE on the command line before our -C. The -D
# SPH_SLIP_LAMMPS_VERSION define of build.sh lives in CMAKE_CXX_FLAGS, which
# is left alone.
san="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
cache=$SPH_SLIP_BUILD/sanitize-cache.cmake
cat > "$cache" <<CACHE
set(CMAKE_CXX_FLAGS_RELEASE "-O1 -g $san" CACHE STRING "" FORCE)
set(CMAKE_C_FLAGS_RELEASE "-O1 -g $san" CACHE STRING "" FORCE)
set(CMAKE_EXE_LINKER_FLAGS "$san" CACHE STRING "" FORCE)
set(CMAKE_SHARED_LINKER_FLAGS "$san" CACHE STRING "" FORCE)
CACHE
# the cache file's content is part of build.sh's configure signature this way
export SPH_SLIP_CMAKE_ARGS="-C $cache -D SPH_SLIP_SANITIZE=$(md5sum < "$cache" | cut -c1-8) ${SPH_SLIP_CMAKE_ARGS:-}"

# the LAMMPS tree: the one this build directory was made from (its stamp), else
# the Debian tree the normal build has unpacked; a different tree would make
# build.sh start the copy (and a 40-minute build) afresh
stamp_tree=$(sed -n 's/^\(.*\) [0-9]*$/\1/p' "$SPH_SLIP_BUILD/lammps/.sph_slip_source" 2>/dev/null || true)
if [ -z "${LAMMPS_DIR:-}" ] && [ -n "$stamp_tree" ] && [ -f "$stamp_tree/src/version.h" ]; then
  export LAMMPS_DIR=$stamp_tree
elif [ -z "${LAMMPS_DIR:-}" ] && [ -f "$root/build/lammps-debian/tree/src/version.h" ]; then
  export LAMMPS_DIR=$root/build/lammps-debian/tree   # read only, never changed
fi
"$root/cmake/build.sh"

libasan=$(${CXX:-c++} -print-file-name=libasan.so)
[ -f "$libasan" ] || { echo "[sph_slip] ERROR: libasan.so not found ($libasan)" >&2; exit 1; }
# libstdc++ preloaded too: python3 is not a C++ program, and without it ASan's
# __cxa_throw interceptor finds no real __cxa_throw and stops the first LAMMPS
# error with "CHECK failed: asan_interceptors.cpp:320 real___cxa_throw != 0"
libstdcxx=$(${CXX:-c++} -print-file-name=libstdc++.so)
cat > "$SPH_SLIP_BUILD/env-asan.sh" <<ENV
# source this file: the sanitized build first on the paths, sanitizer options set
source "$SPH_SLIP_BUILD/env.sh"
# Open MPI and Python leak by design: no leak checking; any ASan or UBSan
# report stops the process (exit 1) with a stack trace
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=0:halt_on_error=1:detect_stack_use_after_return=0:strict_string_checks=0:check_initialization_order=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# the unsanitized python3 needs the ASan runtime (and libstdc++) loaded first:
#   LD_PRELOAD="\$SPH_SLIP_SAN_PRELOAD" \$SPH_SLIP_PYTHON -m pytest -s ...
# (only for Python; lmp links libasan itself; -s: a report that stops the
# interpreter is not swallowed by pytest's output capture)
export SPH_SLIP_SAN_PRELOAD="$libasan $libstdcxx"
ENV
echo "[sph_slip] sanitized build ready: source $SPH_SLIP_BUILD/env-asan.sh"

case "${1:-}" in
  run|suite) ;;
  *) exit 0 ;;
esac
if [ "$1" = suite ]; then
# ---------------------------------------------------------------------------
# the whole suite: the CTest entries of cmake/run_tests.sh (the same
# unittest/CMakeLists.txt, configured in <dir>/unittest against the sanitized
# build), run one at a time with ctest -R '^entry$' -V. The entries' environment
# adds to run_tests.sh's: ASAN_OPTIONS of env-asan.sh with log_path, so that an
# ASan report of any process (the pytest process, an lmp subprocess whose
# output a test captures, an mpirun rank) lands in a file
# <dir>/san-suite/reports/<entry>/asan.<pid>; UBSAN_OPTIONS of env-asan.sh
# (GCC 12's ASan+UBSan runtime prints UBSan reports on stderr whatever
# log_path says: in the entry's log for the pytest process, in what the test
# captures for a subprocess, which then stops with exit code 1); LD_PRELOAD
# (libasan, libstdc++) for the unsanitized python3; PYTEST_ADDOPTS="-s -rfEs"
# (no output capture: a report that stops the interpreter is not swallowed).
#   SAN_SUITE=regex        only the entries matching it (ctest names, e.g.
#                          'python\.(ellipse|hardening)$'); the summary is appended to
#   SAN_SUITE_SKIP=regex   leave out the entries matching it
#   SAN_SUITE_TIMEOUT=s    per-entry CTest timeout (default 12000: the
#                          CMakeLists' 3000 s are sized for the optimised
#                          build; set in the generated CTestTestfile.cmake)
#   touch <dir>/san-suite/STOP   stop before the next entry
# Summary: <dir>/san-suite/summary.txt, one line per entry: passed, failed,
# skipped, errors, wall seconds, ctest's result, sanitizer reports.
source "$SPH_SLIP_BUILD/env-asan.sh"
out=$SPH_SLIP_BUILD/san-suite
mkdir -p "$out/reports"
rm -f "$out/STOP"
summary=$out/summary.txt
commit=$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo '?')
dirty=$(git -C "$root" status --porcelain --untracked-files=no 2>/dev/null | head -c1)
vnum=$(sed -n 's/^.* \([0-9]*\)$/\1/p' "$SPH_SLIP_BUILD/lammps/.sph_slip_source")
ut=$SPH_SLIP_BUILD/unittest
tree_env="PATH=$PATH;LD_LIBRARY_PATH=$LD_LIBRARY_PATH;PYTHONPATH=$PYTHONPATH;SPH_SLIP_LMP=$SPH_SLIP_LMP;SPH_SLIP_ROOT=$root"
tree_env="$tree_env;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
tree_env="$tree_env;OMPI_MCA_btl_vader_single_copy_mechanism=none"
# the report directory of an entry is set per entry below (@ENTRY@)
tree_env="$tree_env;ASAN_OPTIONS=$ASAN_OPTIONS:log_path=$out/reports/@ENTRY@/asan"
tree_env="$tree_env;UBSAN_OPTIONS=$UBSAN_OPTIONS"
tree_env="$tree_env;LD_PRELOAD=$SPH_SLIP_SAN_PRELOAD;PYTEST_ADDOPTS=-s -rfEs"
# a test build configured from another checkout's unittest/ is generated: redo it
if [ -f "$ut/CMakeCache.txt" ] && ! grep -qx "CMAKE_HOME_DIRECTORY:INTERNAL=$root/unittest" "$ut/CMakeCache.txt"; then
  rm -rf "$ut"
fi
launcher=()
command -v ccache >/dev/null && launcher=(-D CMAKE_CXX_COMPILER_LAUNCHER=ccache)
{ cmake -S "$root/unittest" -B "$ut" -D CMAKE_BUILD_TYPE=Release \
    -D CMAKE_CXX_FLAGS_RELEASE="-O1 -g $san" -D CMAKE_EXE_LINKER_FLAGS="$san" \
    -D LAMMPS_SOURCE_DIR="$SPH_SLIP_BUILD/lammps/src" -D LAMMPS_BINARY_DIR="$SPH_SLIP_BUILD/lammps-build" \
    -D LAMMPS_VERSION_NUMBER="$vnum" -D SPH_SLIP_PYTHON="$SPH_SLIP_PYTHON" \
    -D SPH_SLIP_ENV="$tree_env" "${launcher[@]}" &&
  cmake --build "$ut" -j "${SPH_SLIP_JOBS:-1}"; } > "$out/unittest-build.log" 2>&1 \
  || { tail -n 30 "$out/unittest-build.log"; echo "[sph_slip] ERROR: test build failed" >&2; exit 1; }
# per entry: its own report directory; the timeout raised for -O1 + ASan
python_timeout=${SAN_SUITE_TIMEOUT:-12000}
ctf=$ut/CTestTestfile.cmake
sed -i -e "s/TIMEOUT \"[0-9]*\"/TIMEOUT \"$python_timeout\"/" "$ctf"
mapfile -t entries < <(cd "$ut" && ctest -N | sed -n 's/^ *Test *#[0-9]*: *//p')
{ echo "# $(date -u '+%F %T') commit $commit${dirty:+ (working tree changed)}${SAN_SUITE:+ SAN_SUITE=$SAN_SUITE}${SAN_SUITE_SKIP:+ SAN_SUITE_SKIP=$SAN_SUITE_SKIP}, timeout ${python_timeout} s"
  printf '%-32s %6s %6s %7s %6s %8s  %-8s %s\n' entry passed failed skipped errors wall_s ctest sanitizer; } >> "$summary"
nbad=0
set +e +o pipefail     # the greps below find nothing in many logs
for e in "${entries[@]}"; do
  [ -n "${SAN_SUITE:-}" ] && ! [[ $e =~ $SAN_SUITE ]] && continue
  [ -n "${SAN_SUITE_SKIP:-}" ] && [[ $e =~ $SAN_SUITE_SKIP ]] && continue
  if [ -e "$out/STOP" ]; then echo "# stopped before $e ($out/STOP)" >> "$summary"; break; fi
  rep=$out/reports/$e
  rm -rf "$rep"; mkdir -p "$rep"
  # the entry's own report directory in its environment
  sed -i -e "s#$out/reports/[^/]*/asan#$rep/asan#g" "$ctf"
  log=$out/$e.out
  t0=$(date +%s.%N)
  rc=0
  (cd "$ut" && ctest -R "^${e//./\\.}\$" -V) > "$log" 2>&1 || rc=$?
  wall=$(echo "$(date +%s.%N) - $t0" | bc)
  # counts: pytest's last summary line, or GoogleTest's PASSED/FAILED lines
  line=$(grep -E '^([0-9]+: )?[= ]*[0-9]+ (passed|failed|skipped|error|errors|deselected|xfailed|xpassed)\b.* in [0-9.]+s' "$log" | tail -n1 || true)
  cnt() { echo "$line" | grep -oE "[0-9]+ $1" | head -n1 | cut -d' ' -f1; }
  p=$(cnt passed); f=$(cnt failed); s=$(cnt skipped); er=$(cnt 'errors?')
  if [ -z "$line" ] && grep -q '^[0-9]*: \[==========\]' "$log"; then
    p=$(sed -n 's/^[0-9]*: \[  PASSED  \] \([0-9]*\) tests\?\..*/\1/p' "$log" | tail -n1)
    f=$(sed -n 's/^[0-9]*: \[  FAILED  \] \([0-9]*\) tests\?, listed.*/\1/p' "$log" | tail -n1)
  fi
  ctres=$(grep -oE 'tests passed, [0-9]+ tests failed' "$log" | tail -n1)
  case "$ctres" in *" 0 tests failed") ctres=Passed ;; "") ctres="rc=$rc" ;; *) ctres=Failed ;; esac
  grep -qF '***Timeout' "$log" && ctres=Timeout
  nrep=$(find "$rep" -type f | wc -l)
  inlog=$(grep -cE 'ERROR: AddressSanitizer|runtime error:|LeakSanitizer' "$log" || true)
  what=none
  [ "$nrep" -gt 0 ] || [ "$inlog" -gt 0 ] && what="REPORT(files $nrep, lines in output $inlog)"
  [ "$what" = none ] && [ "$ctres" = Passed ] || nbad=$((nbad + 1))
  printf '%-32s %6s %6s %7s %6s %8.0f  %-8s %s\n' "$e" "${p:-0}" "${f:-0}" "${s:-0}" "${er:-0}" "$wall" "$ctres" "$what" \
    | tee -a "$summary"
  for r in "$rep"/*; do
    [ -f "$r" ] || continue
    { echo "    ${r#$out/}:"; grep -E -A14 'ERROR: AddressSanitizer|runtime error:|LeakSanitizer' "$r" | head -n 30 | sed 's/^/    /'; } \
      | tee -a "$summary"
  done
done
echo "[sph_slip] sanitized suite: $nbad entries not clean or not passed; summary: $summary"
[ "$nbad" -eq 0 ]
exit
fi

# ---------------------------------------------------------------------------
# the runs. A case is clean when it exits as expected and its output holds no
# sanitizer report (ASan "ERROR: AddressSanitizer", UBSan "runtime error:").
source "$SPH_SLIP_BUILD/env-asan.sh"
logs=$SPH_SLIP_BUILD/san-logs
# a full run starts afresh; a SAN_CASES run replaces only the logs of its cases
[ -z "${SAN_CASES:-}" ] && rm -rf "$logs"
mkdir -p "$logs"
summary=$logs/summary.txt
[ -z "${SAN_CASES:-}" ] && : > "$summary"
echo "# $(date -u '+%F %T') $(git -C "$root" rev-parse --short HEAD 2>/dev/null || cat "$root/COMMIT" 2>/dev/null || echo '?')${SAN_CASES:+ SAN_CASES=$SAN_CASES}" >> "$summary"
ex=$root/examples
decks=$root/unittest/python/decks
common_ch=$ex/common/channel.lmp
common_el=$ex/common/ellipse_channel.lmp
nfail=0
report() {  # name rc expected-rc logfile
  local what=clean
  if grep -qE 'ERROR: AddressSanitizer|runtime error:|LeakSanitizer' "$4"; then what=REPORT
  elif [ "$2" != "$3" ]; then what="FAILED(rc=$2)"; fi
  [ "$what" = clean ] || nfail=$((nfail + 1))
  printf '%-34s %-12s %s\n' "$1" "$what" "${4#$logs/}" | tee -a "$summary"
  if [ "$what" = REPORT ]; then
    grep -E -A12 'ERROR: AddressSanitizer|runtime error:' "$4" | head -n 40 | sed 's/^/    /' | tee -a "$summary"
  fi
}
want() { [ -z "${SAN_CASES:-}" ] || [[ $1 =~ $SAN_CASES ]]; }
# lmp_case name dir np deck [-var k v ...]: dir is shared by write/read pairs
lmp_case() {
  local name=$1 dir=$logs/$2 np=$3 deck=$4; shift 4
  want "$name" || return 0
  mkdir -p "$dir"; rm -f "$dir/$name.out"
  local cmd=("$SPH_SLIP_LMP" -in "$deck" -log "log.$name" -echo none "$@")
  [ "$np" -gt 1 ] && cmd=(mpirun -np "$np" --oversubscribe -x ASAN_OPTIONS -x UBSAN_OPTIONS
                          -x LD_LIBRARY_PATH "${cmd[@]}")
  local rc=0
  (cd "$dir" && timeout 3600 "${cmd[@]}") > "$dir/$name.out" 2>&1 || rc=$?
  report "$name" "$rc" 0 "$dir/$name.out"
}

for np in 1 2; do
  lmp_case couette_slip.np$np    couette.np$np    $np "$ex/couette_slip/in.couette_slip" \
    -var tend 0.25 -var common "$common_ch"
  lmp_case poiseuille_slip.np$np poiseuille.np$np $np "$ex/poiseuille_slip/in.poiseuille_slip" \
    -var tend 0.25 -var common "$common_ch"
  lmp_case taylor_green.np$np    tg.np$np         $np "$ex/taylor_green/in.taylor_green" -var tend 0.2
  lmp_case taylor_couette.np$np  tc.np$np         $np "$ex/taylor_couette/in.taylor_couette" -var tend 0.1
  lmp_case ellipse.np$np         ellipse.np$np    $np "$ex/ellipse/in.ellipse" \
    -var tend 0.2 -var res 5 -var common "$common_el"
  lmp_case acoustic.np$np        acoustic.np$np   $np "$decks/in.acoustic" -var tend 0.1
  lmp_case cylinder_couette.np$np cyl_couette.np$np $np "$decks/in.cylinder_couette" \
    -var tend 0.1 -var common "$common_el"
  lmp_case cylinder_spin.np$np   cyl_spin.np$np   $np "$decks/in.cylinder_spin" \
    -var tend 0.1 -var common "$common_el"
  for mode in none walls body; do
    lmp_case refix.$mode.np$np   refix.np$np      $np "$decks/in.refix" -var mode $mode \
      -var common "$common_el"
  done
  for mode in full write read; do
    lmp_case restart.$mode.np$np         restart.np$np    $np "$decks/in.restart" -var mode $mode -var N 50
    lmp_case restart_channel.$mode.np$np restart_ch.np$np $np "$decks/in.restart_channel" \
      -var mode $mode -var N 50
    lmp_case restart_ellipse.$mode.np$np restart_el.np$np $np "$decks/in.restart_ellipse" \
      -var mode $mode -var N 50 -var common "$common_el"
  done
done
# the flagship on 4 ranks (oversubscribed): 4 x 1 sub-domains, the body's band
# spread over ranks and ghosts
lmp_case ellipse.np4 ellipse.np4 4 "$ex/ellipse/in.ellipse" -var tend 0.2 -var res 5 -var common "$common_el"

# C++ tests (GoogleTest), built with the same flags against this liblammps
if want cpp_tests; then
  vnum=$(sed -n 's/^.* \([0-9]*\)$/\1/p' "$SPH_SLIP_BUILD/lammps/.sph_slip_source")
  ut=$SPH_SLIP_BUILD/unittest
  launcher=()
  command -v ccache >/dev/null && launcher=(-D CMAKE_CXX_COMPILER_LAUNCHER=ccache)
  rc=0
  { cmake -S "$root/unittest" -B "$ut" -D CMAKE_BUILD_TYPE=Release \
      -D CMAKE_CXX_FLAGS_RELEASE="-O1 -g $san" -D CMAKE_EXE_LINKER_FLAGS="$san" \
      -D LAMMPS_SOURCE_DIR="$SPH_SLIP_BUILD/lammps/src" -D LAMMPS_BINARY_DIR="$SPH_SLIP_BUILD/lammps-build" \
      -D LAMMPS_VERSION_NUMBER="$vnum" -D SPH_SLIP_PYTHON="$SPH_SLIP_PYTHON" "${launcher[@]}" &&
    cmake --build "$ut" -j "${SPH_SLIP_JOBS:-2}" --target test_kernel test_pair_tvf; } \
    > "$logs/cpp_build.out" 2>&1 || rc=$?
  report cpp_build "$rc" 0 "$logs/cpp_build.out"
  for t in test_kernel test_pair_tvf; do
    rc=0; (cd "$ut" && timeout 1800 "./$t") > "$logs/$t.out" 2>&1 || rc=$?
    report "cpp_$t" "$rc" 0 "$logs/$t.out"
  done
fi

# Python tests that run LAMMPS in-process (the Python module): the unsanitized
# python3 needs libasan preloaded (else "ASan runtime does not come first"),
# and libstdc++ (see above). Their lmp subprocesses (SPH_SLIP_LMP) are the
# sanitized lmp as well. SAN_PYTESTS: other test files (names without .py).
for f in ${SAN_PYTESTS:-test_slip_errors test_hardening}; do
  want "py_$f" || continue
  rc=0
  (cd "$root/unittest/python" && SPH_SLIP_ROOT=$root timeout 3600 \
     env LD_PRELOAD="$SPH_SLIP_SAN_PRELOAD" "$SPH_SLIP_PYTHON" -m pytest -s -q -p no:cacheprovider "$f.py") \
    > "$logs/py_$f.out" 2>&1 || rc=$?
  report "py_$f" "$rc" 0 "$logs/py_$f.out"
done

echo "[sph_slip] sanitizer runs: $nfail not clean; summary: $summary"
[ "$nfail" -eq 0 ]
exit
}
