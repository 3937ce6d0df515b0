#!/usr/bin/env bash
# Builds the libFuzzer targets of the mesh readers with clang (a configure of
# their own in build-fuzz, apart from the g++ build) and runs each for SECONDS
# (default 20) on a copy of its seed corpus, one target per core at a time.
# Fails on any crash, sanitizer report, leak, timeout or broken invariant; the
# input that did it is left in build-fuzz/artifacts/<format>/.
#
#   scripts/fuzz.sh            # 20 s per target
#   scripts/fuzz.sh 600        # a longer run: 10 min per target
#   FUZZ_TARGETS="ply stl" scripts/fuzz.sh 3600   # some targets only
# A crash reproduces with: build-fuzz/fuzz_<format> <artifact file>
set -euo pipefail
seconds="${1:-20}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build-fuzz"
targets=(${FUZZ_TARGETS:-off obj ply stl json raw xyz auto})
jobs="${FUZZ_BUILD_JOBS:-2}"

if ! command -v clang++ >/dev/null; then
  echo "fuzz.sh: clang++ not found; the fuzz targets need Debian's clang and libclang-rt-14-dev" >&2
  exit 1
fi
cmake -S "$root/fuzz" -B "$build" -DCMAKE_CXX_COMPILER=clang++ >/dev/null
cmake --build "$build" -j"$jobs" --target "${targets[@]/#/fuzz_}"

# fuzz_one <format>: one target's run; its summary (or failure) goes to
# build-fuzz/fuzz_<format>.summary, printed in target order below.
fuzz_one() {
  local t="$1" corpus="$build/corpus/$1" artifacts="$build/artifacts/$1" dict=()
  mkdir -p "$corpus" "$artifacts"
  cp -n "$root/fuzz/corpus/$t/"* "$corpus/" 2>/dev/null || true
  [[ -f "$root/fuzz/dict/$t.dict" ]] && dict=(-dict="$root/fuzz/dict/$t.dict")
  {
    echo "== fuzz_$t: ${seconds}s"
    if ! "$build/fuzz_$t" "${dict[@]}" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
         -max_len=65536 -print_final_stats=1 -artifact_prefix="$artifacts/" "$corpus" \
         >"$build/fuzz_$t.log" 2>&1; then
      echo "fuzz_$t FAILED: see $build/fuzz_$t.log and $artifacts/"
      tail -n 40 "$build/fuzz_$t.log"
      return 1
    fi
    grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$build/fuzz_$t.log" | sed "s/^/  /"
  } >"$build/fuzz_$t.summary" 2>&1
}

# Each fuzzer is one process on one core: up to FUZZ_LANES (default: the
# cores) run side by side, so the stage takes its seconds per lane, not per
# target.
lanes="${FUZZ_LANES:-$(nproc)}"
pids=()
for t in "${targets[@]}"; do
  while (($(jobs -rp | wc -l) >= lanes)); do wait -n || true; done
  fuzz_one "$t" &
  pids+=($!)
done
status=0
for i in "${!targets[@]}"; do
  wait "${pids[$i]}" || status=1
  t="${targets[$i]}"
  if grep -q "FAILED" "$build/fuzz_$t.summary"; then
    cat "$build/fuzz_$t.summary" >&2
  else
    cat "$build/fuzz_$t.summary"
  fi
done
exit $status
