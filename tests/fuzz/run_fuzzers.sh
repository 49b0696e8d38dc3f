#!/usr/bin/env bash
# run_fuzzers.sh BUILD_DIR CORPUS_DIR SECONDS: runs each fuzzer for SECONDS
# on a scratch copy of its seed corpus (the repository's corpus stays as
# committed). Fails on the first finding: a crash, a sanitizer report, a
# hang (-timeout) or a property violation; the input is left in
# BUILD_DIR/findings/ and should become a regression test.
set -euo pipefail
build=$1
corpus=$2
seconds=${3:-30}
out="$build/findings"
mkdir -p "$out"
status=0
for fuzzer in fuzz_segments_file fuzz_rotation fuzz_estimators fuzz_legoland; do
  work="$build/corpus-work/$fuzzer"
  rm -rf "$work"
  mkdir -p "$work"
  cp "$corpus/${fuzzer#fuzz_}"/* "$work"/ 2>/dev/null || true
  echo "== $fuzzer, ${seconds} s"
  if ! "$build/$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=4096 \
      -print_final_stats=1 -artifact_prefix="$out/$fuzzer-" "$work" 2>"$build/$fuzzer.log"; then
    echo "$fuzzer: FINDING (see $build/$fuzzer.log and $out/)" >&2
    tail -40 "$build/$fuzzer.log" >&2
    status=1
    continue
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$build/$fuzzer.log" || true
done
exit $status
