#!/usr/bin/env bash
# scripts/check-skips: allowed skips pass, any other skip fails naming the test, a missing log is a usage error.
set -euo pipefail
root=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf 'The following tests did not run:\n\t 99 - capture/v4l2/V4l2RealDevice.StreamsTenFrames (Skipped)\n' > "$tmp/ok.log"
"$root/scripts/check-skips" "$tmp/ok.log" > /dev/null
cp "$tmp/ok.log" "$tmp/bad.log"
printf '\t 12 - integration/aravis/AravisLoopback.ACameraThatComesUpInMono8Records12Bit (Skipped)\n' >> "$tmp/bad.log"
set +e
"$root/scripts/check-skips" "$tmp/bad.log" 2> "$tmp/err"
rc=$?
set -e
[ $rc -eq 1 ] || { echo "expected exit 1 for an unlisted skip, got $rc"; exit 1; }
grep -q 'AravisLoopback.ACameraThatComesUpInMono8Records12Bit skipped' "$tmp/err" || { echo "the skipped test is not named:"; cat "$tmp/err"; exit 1; }
grep -q 'V4l2RealDevice' "$tmp/err" && { echo "an allowed skip was reported"; exit 1; }
set +e
"$root/scripts/check-skips" "$tmp/none.log" 2> "$tmp/err"
rc=$?
set -e
[ $rc -eq 2 ] || { echo "expected exit 2 for a missing log, got $rc"; exit 1; }
grep -q 'none.log' "$tmp/err" || { echo "the missing log is not named"; exit 1; }
echo "check-skips: allowed skip passes, unlisted skip named (exit 1), missing log named (exit 2)"
