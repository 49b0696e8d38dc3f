#!/usr/bin/env bash
# run_fuzzers.sh BUILD_DIR CORPUS_DIR SECONDS [JOBS]: runs each fuzzer for
# SECONDS on a scratch copy of its seed corpus (the repository's corpus stays
# as committed), JOBS fuzzers at a time (default: the number of cores).
# Fails on any finding: a crash, a sanitizer report, a hang (-timeout) or a
# property violation; the input is left in BUILD_DIR/findings/ and should
# become a regression input in the corpus (tests/fuzz/corpus/*/regression-*),
# which CTest replays in the sanitizer build.
set -euo pipefail
build=$1
corpus=$2
seconds=${3:-30}
jobs=${4:-$(nproc 2>/dev/null || echo 2)}
out="$build/findings"
mkdir -p "$out"
fuzzers=(fuzz_legoland fuzz_estimators fuzz_rotation fuzz_segments_file)  # slowest first

run_one() {
  local fuzzer=$1 work="$build/corpus-work/$1"
  rm -rf "$work"
  mkdir -p "$work"
  cp "$corpus/${fuzzer#fuzz_}"/* "$work"/ 2>/dev/null || true
  "$build/$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=4096 \
    -print_final_stats=1 -artifact_prefix="$out/$fuzzer-" "$work" >"$build/$fuzzer.log" 2>&1
}

declare -A pid_of
status=0
report() {
  local fuzzer=$1 code=$2
  if [ "$code" -ne 0 ]; then
    echo "$fuzzer: FINDING (exit $code; see $build/$fuzzer.log and $out/)" >&2
    tail -40 "$build/$fuzzer.log" >&2
    status=1
  else
    echo "$fuzzer: $(grep -E "stat::number_of_executed_units" "$build/$fuzzer.log" | awk '{print $2}') executions in ${seconds} s, no finding"
  fi
}
echo "== ${#fuzzers[@]} fuzzers, ${seconds} s each, ${jobs} at a time"
running=()
for fuzzer in "${fuzzers[@]}"; do
  run_one "$fuzzer" &
  pid_of[$fuzzer]=$!
  running+=("$fuzzer")
  if [ ${#running[@]} -ge "$jobs" ]; then
    first=${running[0]}
    code=0
    wait "${pid_of[$first]}" || code=$?
    report "$first" "$code"
    running=("${running[@]:1}")
  fi
done
for fuzzer in "${running[@]}"; do
  code=0
  wait "${pid_of[$fuzzer]}" || code=$?
  report "$fuzzer" "$code"
done
exit $status
