#!/usr/bin/env bash
# Builds the libFuzzer targets with clang++-14 and runs each for a bounded time.
#
#   tests/fuzz/run_fuzzers.sh SECONDS [BUILD_DIR]      (BUILD_DIR default: build-fuzz)
#
# Configures tests/fuzz as a project of its own (no core, no OpenCV: tests/fuzz/CMakeLists.txt)
# in BUILD_DIR, builds only the fuzz_<target> executables, and runs each for SECONDS with
# -timeout=5 -rss_limit_mb=2048 and its dictionary. New inputs go to BUILD_DIR/corpus/<target>
# (kept between runs); the committed seeds in tests/fuzz/corpus are read only. Prints per target
# the executions and the coverage. Exit status: 0 when no target failed; 1 when one crashed, leaked,
# timed out or ran out of memory (the input that did it is printed, BUILD_DIR/artifacts/<target>/);
# 2 on bad usage or a failed build.
# Environment: CXX (default clang++-14), JOBS (default 2), FUZZ_FLAGS (more libFuzzer flags),
# FUZZ_SEED (libFuzzer's -seed; unset: a new random seed each run). CI sets FUZZ_SEED so that its
# bounded run explores the same inputs each time (a slower machine a prefix of them): a new
# finding then comes from a change to the code, not from the draw. `make fuzz` leaves it unset.
set -euo pipefail

usage() {
  echo "usage: $0 SECONDS [BUILD_DIR]   (SECONDS: a whole number >= 1)" >&2
  exit 2
}
[[ $# -ge 1 && $# -le 2 ]] || usage
seconds=$1
[[ "$seconds" =~ ^[1-9][0-9]*$ ]] || usage

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cxx=${CXX:-clang++-14}
jobs=${JOBS:-2}
if ! command -v "$cxx" >/dev/null; then
  echo "run_fuzzers: $cxx not found: install clang-14 and libclang-rt-14-dev (scripts/install-deps.sh)" >&2
  exit 2
fi
build=${2:-"$root/build-fuzz"}
mkdir -p "$build"
build=$(cd "$build" && pwd)
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
generator=()
if command -v ninja >/dev/null; then generator=(-G Ninja); fi

start=$(date +%s)
if ! cmake -S "$root/tests/fuzz" -B "$build" "${generator[@]}" "${launcher[@]}" \
      -DCMAKE_CXX_COMPILER="$cxx" -DQS_FUZZ=ON -DCMAKE_BUILD_TYPE= >"$build/configure.log" 2>&1; then
  cat "$build/configure.log" >&2
  echo "run_fuzzers: configure failed (log: $build/configure.log)" >&2
  exit 2
fi
if ! cmake --build "$build" --parallel "$jobs" >"$build/build.log" 2>&1; then
  cat "$build/build.log" >&2
  echo "run_fuzzers: build failed (log: $build/build.log)" >&2
  exit 2
fi
built=$(date +%s)
echo "run_fuzzers: configured and built in $((built - start)) s ($build)"

manifest="$build/fuzz_targets.txt"
failed=0
ran=0
while IFS='|' read -r name binary seeds dict; do
  [[ -n "$name" ]] || continue
  ran=$((ran + 1))
  work="$build/corpus/$name"
  artifacts="$build/artifacts/$name"
  log="$build/$name.log"
  mkdir -p "$work" "$artifacts"
  rm -f "$artifacts"/*
  args=(-max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 -print_final_stats=1
        -artifact_prefix="$artifacts/")
  if [[ -n "$dict" ]]; then args+=(-dict="$dict"); fi
  if [[ -n "${FUZZ_SEED:-}" ]]; then args+=(-seed="$FUZZ_SEED"); fi
  # shellcheck disable=SC2206
  if [[ -n "${FUZZ_FLAGS:-}" ]]; then args+=($FUZZ_FLAGS); fi
  # The writable corpus first, the committed seeds after it (libFuzzer only reads those).
  rc=0
  "$binary" "${args[@]}" "$work" "$seeds" >"$log" 2>&1 || rc=$?
  runs=$(grep -oE '^stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$' || true)
  status=$(grep -E '^#[0-9]+' "$log" | tail -n 1 || true)
  cov=$(grep -oE 'cov: [0-9]+' <<<"$status" | grep -oE '[0-9]+' || true)
  ft=$(grep -oE 'ft: [0-9]+' <<<"$status" | grep -oE '[0-9]+' || true)
  corp=$(grep -oE 'corp: [0-9]+/[0-9]+[a-zA-Z]*' <<<"$status" | cut -d' ' -f2 || true)
  crash=$(find "$artifacts" -maxdepth 1 -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' \
          -o -name 'oom-*' \) | head -n 1)
  if [[ $rc -ne 0 || -n "$crash" ]]; then
    failed=1
    echo "fuzz_$name: FAILED (exit $rc) after ${runs:-?} runs, cov ${cov:-?}; input: ${crash:-none written}; log: $log" >&2
    grep -m 5 -E 'ERROR|SUMMARY|fuzz check failed|runtime error' "$log" >&2 || tail -n 20 "$log" >&2
    if [[ -n "$crash" ]]; then echo "  reproduce: $binary $crash" >&2; fi
  else
    echo "fuzz_$name: ${runs:-?} runs in ${seconds} s, cov ${cov:-?} ft ${ft:-?}, corpus ${corp:-?} (${work})"
  fi
done <"$manifest"

if [[ $ran -eq 0 ]]; then
  echo "run_fuzzers: no fuzz targets in $manifest" >&2
  exit 2
fi
echo "run_fuzzers: $ran targets, $(( $(date +%s) - start )) s in all"
exit $failed
