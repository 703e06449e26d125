#!/usr/bin/env bash
# Runs every fuzz target built in BUILD/tests/fuzz for SECONDS each, from its seed corpus.
set -euo pipefail
build=${1:-build-fuzz}
secs=${2:-10}
src=$(cd "$(dirname "$0")/.." && pwd)
shopt -s nullglob
targets=("$build"/tests/fuzz/fuzz_*)
if [ ${#targets[@]} -eq 0 ]; then echo "run-fuzzers: no fuzz targets in $build/tests/fuzz" >&2; exit 1; fi
for t in "${targets[@]}"; do
  [ -x "$t" ] || continue
  name=$(basename "$t")
  seeds="$src/tests/fuzz/seeds/${name#fuzz_}"
  work=$(mktemp -d)
  [ -d "$seeds" ] && cp -r "$seeds"/. "$work"/ 2>/dev/null || true
  echo "fuzz: $name for ${secs}s"
  ASAN_OPTIONS=detect_leaks=1 "$t" -max_total_time="$secs" -max_len=65536 -rss_limit_mb=2048 "$work" >"$work.log" 2>&1 || {
    echo "fuzz: $name FAILED" >&2; tail -50 "$work.log" >&2; exit 1; }
  grep -E "^(Done|#[0-9]+.*DONE)" "$work.log" | tail -1 || true
  rm -rf "$work" "$work.log"
done
echo "fuzz: all targets ran clean"
