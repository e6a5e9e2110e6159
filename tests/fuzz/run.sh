#!/usr/bin/env bash
# Runs libFuzzer targets on a scratch copy of their seed corpus (the repository stays clean).
#   tests/fuzz/run.sh SECONDS TARGET [TARGET ...]    (TARGET: obj, gltf, glb, scene, stack, script, cli)
# Fails on the first finding (crash, sanitizer report, exception other than cw::Error, timeout, memory limit)
# and prints the reproducer's path and the command that replays it. A fixed seed (-seed=1) makes a CI run
# repeat the mutations a local run made. Expects the sanitizer tree, build/asan (make fuzz-build).
set -uo pipefail
cd "$(dirname "$0")/../.."
seconds=$1; shift
build=build/asan
for target in "$@"; do
  binary=$build/fuzz_$target
  [ -x "$binary" ] || { echo "fuzz: $binary is missing (make fuzz-build)" >&2; exit 2; }
  run=$build/fuzz-run/$target
  rm -rf "$run" && mkdir -p "$run/corpus" "$run/findings" "$run/tmp"
  cp -r tests/fuzz/corpus/$target/. "$run/corpus/"
  echo "fuzz: $target for $seconds s (log: $run/log)"
  # One input may take at most 10 s and 2 GiB: more is a resource-limit finding.
  TMPDIR=$PWD/$run/tmp "$binary" -seed=1 -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -dict=tests/fuzz/$target.dict -artifact_prefix="$run/findings/" -print_final_stats=1 "$run/corpus" >"$run/log" 2>&1
  status=$?
  grep -E "DONE|stat::number_of_executed_units|stat::average_exec_per_sec" "$run/log" | sed "s/^/fuzz: $target: /"
  finding=$(ls "$run/findings" 2>/dev/null | head -1)
  if [ $status -ne 0 ] || [ -n "$finding" ]; then
    tail -n 40 "$run/log" >&2
    echo "fuzz: $target: FINDING, reproducer $run/findings/$finding" >&2
    echo "fuzz: replay with: $binary $run/findings/$finding" >&2
    exit 1
  fi
  rm -rf "$run/tmp"
done
