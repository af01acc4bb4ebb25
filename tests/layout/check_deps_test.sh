#!/usr/bin/env bash
# Checks scripts/check-deps on this build folder: it passes with scripts/deps.txt as committed, and
# fails, naming the package, when a package that the build needs only through a Recommends
# (libqt6opengl6-dev, for Qt6Charts' CMake config) is taken out of the list.
set -u
root=${1:?usage: check_deps_test.sh SOURCE_DIR BUILD_DIR}
build=${2:?usage: check_deps_test.sh SOURCE_DIR BUILD_DIR}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
status=0

if ! "$root/scripts/check-deps" "$build" "$root/scripts/deps.txt" 2>"$work/full.err"; then
  echo "FAIL: check-deps refuses the committed deps.txt:"; cat "$work/full.err"; status=1
fi

removed=libqt6opengl6-dev
grep -vx "$removed" "$root/scripts/deps.txt" >"$work/deps.txt"
if grep -q "Qt6OpenGL_DIR:PATH=/" "$build/CMakeCache.txt"; then
  "$root/scripts/check-deps" "$build" "$work/deps.txt" 2>"$work/cut.err"
  rc=$?
  if [ $rc -ne 1 ]; then
    echo "FAIL: without $removed check-deps exited $rc, not 1"; cat "$work/cut.err"; status=1
  elif ! grep -q "^check-deps: $removed (owner of .*Qt6OpenGL" "$work/cut.err"; then
    echo "FAIL: without $removed the message does not name it:"; cat "$work/cut.err"; status=1
  else
    echo "without $removed: $(head -1 "$work/cut.err")"
  fi
else
  echo "this build does not use Qt6OpenGL (no studio): the removal case does not apply"
fi

echo nonsense >"$work/deps.txt"
"$root/scripts/check-deps" "$work" "$work/deps.txt" 2>"$work/bad.err"
rc=$?
if [ $rc -ne 2 ] || ! grep -q "$work: not a configured build folder" "$work/bad.err"; then
  echo "FAIL: a folder that is not a build: exit $rc"; cat "$work/bad.err"; status=1
fi
[ $status -eq 0 ] && echo "check-deps ok"
exit $status
