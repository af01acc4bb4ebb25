#!/usr/bin/env bash
# Checks scripts/check-format in a scratch git repository holding this tree's .clang-format: a
# formatted file passes, a misformatted one fails naming it (exit 1), and --fix formats it.
set -u
root=${1:?usage: check_format_test.sh SOURCE_DIR}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/scripts" "$work/src"
cp "$root/scripts/check-format" "$work/scripts/" && cp "$root/.clang-format" "$work/"
printf '// Formatted.\nint add(int a, int b) { return a + b; }\n' >"$work/src/good.cpp"
printf '// Not formatted.\nint   sub( int a,int b ){return a-b;}\n' >"$work/src/bad.cpp"
git -C "$work" init -q && git -C "$work" add -A
status=0
"$work/scripts/check-format" >"$work/out" 2>"$work/err"
rc=$?
if [ $rc -ne 1 ] || ! grep -q "^check-format: src/bad.cpp: not as clang-format would write it" "$work/err" ||
  grep -q "good.cpp" "$work/err"; then
  echo "FAIL: a misformatted file: exit $rc"; cat "$work/err"; status=1
fi
"$work/scripts/check-format" --fix && "$work/scripts/check-format" >"$work/out" 2>"$work/err" || {
  echo "FAIL: after --fix:"; cat "$work/err"; status=1
}
grep -q "int sub(int a, int b) { return a - b; }" "$work/src/bad.cpp" || { echo "FAIL: --fix did not format"; status=1; }
[ $status -eq 0 ] && echo "check-format: refuses src/bad.cpp by name, passes after --fix"
exit $status
