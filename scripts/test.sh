#!/usr/bin/env bash
# Builds and runs the whole test suite, as CI does (.ci/run calls this):
#   1. the Release build and every CTest test (unit, CGAL comparisons, server,
#      cluster, browser);
#   2. the core, reader and server tests again under AddressSanitizer + UBSan:
#      the C++ unit tests and the Python API tests, which launch the
#      instrumented server binary;
#   3. the tests labelled `concurrency` (threads, pools, queues, caches) under
#      ThreadSanitizer, with tests/sanitizers/tsan.supp for the uninstrumented
#      libraries;
#   4. each reader's libFuzzer target for a bounded time;
# and, first, scripts/check_sizes.py (no file over 800 lines, no function
# over 120).
# Each sanitizer build compiles only what its tests run (no CGAL, no viewer).
# Installs missing Debian packages first. Prints the time of each stage and
# one closing line "N passed, 0 failed"; exits non-zero on any failure.
set -euo pipefail
shopt -s inherit_errexit
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="${JOBS:-$(nproc)}"
"$root/scripts/install-deps.sh"

log="$(mktemp)"
trap 'rm -f "$log"' EXIT
stage_times=()
stage_start=0
begin() {  # begin <title>
  echo "== $1"
  stage_start=$SECONDS
}
end() {  # end <short name>
  stage_times+=("$1 $((SECONDS - stage_start))s")
}
# run_ctest <build dir> [ctest arguments]: runs the tests, with the
# variables in test_env, output to stderr; prints the number that passed.
# --no-tests=error: a label that selects nothing is a failure.
test_env=()
run_ctest() {
  local dir="$1"
  shift
  (cd "$dir" && env "${test_env[@]}" ctest --output-on-failure --no-tests=error -j"$jobs" "$@") 2>&1 |
    tee "$log" >&2 || return 1
  sed -n 's/.*tests passed, 0 tests failed out of \([0-9]*\).*/\1/p' "$log"
}
# Sanitizer builds: no CGAL, bench or viewer. -O1 with small functions
# inlined and line tables only (-g1): half the compile time of -O2 -g on the
# Eigen-heavy files, with stacks that still name every file and line.
sanitizer_configure() {  # sanitizer_configure <build dir> <HEATGEO_SANITIZE value>
  cmake -S "$root" -B "$1" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHEATGEO_SANITIZE="$2" \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -finline-small-functions -DNDEBUG" \
    -DHEATGEO_BUILD_TESTS=ON -DHEATGEO_BUILD_SERVER=ON -DHEATGEO_WITH_CGAL=OFF \
    -DHEATGEO_BUILD_BENCH=OFF -DHEATGEO_BUILD_WEB=OFF >/dev/null
}

begin "File and function sizes"
/usr/bin/python3 "$root/scripts/check_sizes.py"
end "sizes"

begin "Release build"
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release -DHEATGEO_BUILD_TESTS=ON \
  -DHEATGEO_BUILD_SERVER=ON -DHEATGEO_WITH_CGAL=ON -DHEATGEO_BUILD_BENCH=OFF >/dev/null
cmake --build "$root/build" -j"$jobs"
end "release-build"
begin "Release tests"
release_tests=$(run_ctest "$root/build" --timeout 600)
end "release-tests"

begin "AddressSanitizer + UndefinedBehaviorSanitizer build (core, readers, server)"
sanitizer_configure "$root/build-asan" address
cmake --build "$root/build-asan" -j"$jobs"
end "asan-build"
begin "AddressSanitizer + UndefinedBehaviorSanitizer tests"
# Leaks are checked in every process, the server's included (at its exit);
# the first error aborts, so a test cannot pass over a report.
test_env=(ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1)
asan_tests=$(run_ctest "$root/build-asan" -L '^(core|io|server)$' -LE '^slow$' --timeout 900)
end "asan-tests"

begin "ThreadSanitizer build (the concurrency tests)"
sanitizer_configure "$root/build-tsan" thread
# Only the executables that hold a concurrency test, as the Release build
# lists them in the folders built here (core, server); every one of those
# tests must then run (checked below).
concurrency_commands=$(cd "$root/build" && ctest -N -V -L '^concurrency$' |
  grep 'Test command: .*/tests/\(core\|server\)/')
mapfile -t tsan_targets < <(sed 's|.*/tests/[a-z]*/\([A-Za-z0-9_]*\).*|\1|' <<<"$concurrency_commands" | sort -u)
cmake --build "$root/build-tsan" -j"$jobs" --target "${tsan_targets[@]}"
end "tsan-build"
begin "ThreadSanitizer tests"
# A report fails its test through the exit code (66) when the process ends.
test_env=("TSAN_OPTIONS=suppressions=$root/tests/sanitizers/tsan.supp:second_deadlock_stack=1")
tsan_tests=$(run_ctest "$root/build-tsan" -L '^concurrency$' --timeout 900)
want_tsan=$(grep -c . <<<"$concurrency_commands")
if ((tsan_tests != want_tsan)); then
  echo "test.sh: ThreadSanitizer ran $tsan_tests concurrency tests; the Release build has $want_tsan" >&2
  exit 1
fi
end "tsan-tests"

begin "Fuzzing the readers"
"$root/scripts/fuzz.sh" "${FUZZ_SECONDS:-10}" | tee "$log"
fuzz_targets=$(grep -c '^== fuzz_' "$log")
end "fuzz"

# One closing line for the whole suite: the size check, the CTest tests of
# every build and the fuzz targets that ran clean (any failure above has
# already stopped us).
echo "test.sh: stage times: ${stage_times[*]}"
echo "test.sh: ${release_tests:-0} Release tests, ${asan_tests:-0} AddressSanitizer tests," \
  "${tsan_tests:-0} ThreadSanitizer tests, ${fuzz_targets} fuzz targets"
echo "$(( 1 + ${release_tests:-0} + ${asan_tests:-0} + ${tsan_tests:-0} + fuzz_targets )) passed, 0 failed"
