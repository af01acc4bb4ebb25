#!/usr/bin/env bash
# Fails when a Qt header is included outside gui/, a source file lacks its one-line description, or a
# library source is not listed by name in its CMakeLists.txt.
set -u
root=${1:?usage: check_layout.sh SOURCE_DIR}
cd "$root" || exit 2
status=0
leaks=$(grep -rlE '^\s*#\s*include\s*[<"]Q[A-Za-z]' capture core calibration cli fixtures 2>/dev/null)
if [ -n "$leaks" ]; then
  echo "Qt headers included outside gui/: $leaks"
  status=1
fi
if grep -rqiE 'Qt6|Qt::' capture/CMakeLists.txt core/CMakeLists.txt calibration/CMakeLists.txt cli/CMakeLists.txt; then
  echo "a Qt-free module links Qt"
  status=1
fi
for f in $(git ls-files '*.h' '*.cpp' 2>/dev/null || find capture core calibration cli gui fixtures bench tests -name '*.h' -o -name '*.cpp'); do
  first=$(head -n 1 "$f")
  case "$first" in
    //\ *) ;;
    *) echo "$f: first line is not a one-line '// ' description"; status=1 ;;
  esac
done
# CMake lists every library and front-end source by name (no globs): a file on disk that no
# CMakeLists.txt of its module names would silently not be built.
for f in $(git ls-files 'capture/*.cpp' 'core/*.cpp' 'calibration/*.cpp' 'cli/*.cpp' 'gui/*.cpp' 'fixtures/*.cpp' 2>/dev/null); do
  module=${f%%/*}
  rel=${f#"$module"/}
  [ "$module" = core ] && rel=${rel#*/}  # core/CMakeLists.txt names each module's files within its folder
  grep -qE "(^|[[:space:]])$rel([[:space:]]|\)|$)" "$module/CMakeLists.txt" || {
    echo "$f: not listed in $module/CMakeLists.txt"
    status=1
  }
done
for f in $(git ls-files 'tests/*.cpp' 2>/dev/null); do
  base=${f##*/}
  grep -qE "(^|[[:space:]/])$base([[:space:]]|\)|$)" tests/CMakeLists.txt tests/fuzz/CMakeLists.txt || {
    echo "$f: not listed in tests/CMakeLists.txt (or tests/fuzz/CMakeLists.txt)"
    status=1
  }
done
for f in $(git ls-files 'bench/*_bench.cpp' 2>/dev/null); do
  grep -qE "(^|[[:space:]])${f#bench/}([[:space:]]|$)" bench/CMakeLists.txt || {
    echo "$f: not listed in bench/CMakeLists.txt"
    status=1
  }
done
if grep -nE 'file\(GLOB' bench/CMakeLists.txt tests/CMakeLists.txt tests/fuzz/CMakeLists.txt capture/CMakeLists.txt core/CMakeLists.txt calibration/CMakeLists.txt cli/CMakeLists.txt \
  gui/CMakeLists.txt fixtures/CMakeLists.txt; then
  echo "a library globs its sources: list them by name"
  status=1
fi
[ $status -eq 0 ] && echo "layout ok"
exit $status
