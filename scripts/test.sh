#!/usr/bin/env bash
# Builds and runs the whole test suite, as CI does (.ci/run calls this):
#   1. the Release build and every CTest test (unit, CGAL comparisons, server);
#   2. the core and reader tests again under AddressSanitizer + UBSan;
#   3. each reader's libFuzzer target for a bounded time.
# Installs missing Debian packages first. Exits non-zero on any failure.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="${JOBS:-$(nproc)}"
"$root/scripts/install-deps.sh"

echo "== Release build"
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release -DHEATGEO_BUILD_TESTS=ON \
  -DHEATGEO_BUILD_SERVER=ON -DHEATGEO_WITH_CGAL=ON -DHEATGEO_BUILD_BENCH=OFF >/dev/null
cmake --build "$root/build" -j"$jobs"
echo "== Release tests"
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
(cd "$root/build" && ctest --output-on-failure -j"$jobs" --timeout 600) | tee "$log"
release_tests=$(sed -n 's/.*tests passed, 0 tests failed out of \([0-9]*\).*/\1/p' "$log")

echo "== AddressSanitizer + UndefinedBehaviorSanitizer build (core and readers)"
cmake -S "$root" -B "$root/build-asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHEATGEO_SANITIZE=ON \
  -DHEATGEO_BUILD_SERVER=OFF -DHEATGEO_WITH_CGAL=OFF -DHEATGEO_BUILD_BENCH=OFF >/dev/null
cmake --build "$root/build-asan" -j"$jobs"
echo "== Sanitizer tests"
(cd "$root/build-asan" &&
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --output-on-failure -j"$jobs" --timeout 900) | tee "$log"
asan_tests=$(sed -n 's/.*tests passed, 0 tests failed out of \([0-9]*\).*/\1/p' "$log")

echo "== Fuzzing the readers"
"$root/scripts/fuzz.sh" "${FUZZ_SECONDS:-30}" | tee "$log"
fuzz_targets=$(grep -c '^== fuzz_' "$log")

# One closing line for the whole suite: CTest tests of both builds plus the
# fuzz targets that ran clean (any failure above has already stopped us).
echo "test.sh: ${release_tests:-0} Release tests, ${asan_tests:-0} sanitizer tests, ${fuzz_targets} fuzz targets"
echo "$(( ${release_tests:-0} + ${asan_tests:-0} + fuzz_targets )) passed, 0 failed"
