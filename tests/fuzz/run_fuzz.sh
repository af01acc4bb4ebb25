#!/usr/bin/env bash
# Runs one libFuzzer target on a copy of its seed corpus for a while and prints executions and findings.
# usage: run_fuzz.sh TARGET SEED_DIR WORK_DIR SECONDS
set -u
target=$1 seeds=$2 work=$3 seconds=$4
rm -rf "$work" && mkdir -p "$work/corpus" "$work/crashes"
[ -d "$seeds" ] && cp -r "$seeds"/. "$work/corpus/" 2>/dev/null
"$target" -max_total_time="$seconds" -print_final_stats=1 -timeout=10 -rss_limit_mb=2048 \
  -artifact_prefix="$work/crashes/" "$work/corpus" > "$work/log.txt" 2>&1
rc=$?
execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$work/log.txt" | grep -o '[0-9]*$')
crashes=$(ls "$work/crashes" | wc -l)
echo "$(basename "$target"): ${execs:-0} executions in ${seconds}s, $crashes findings (exit $rc)" | tee "$work/summary.txt"
if [ $rc -ne 0 ] || [ "$crashes" -ne 0 ]; then
  tail -40 "$work/log.txt"
  exit 1
fi
