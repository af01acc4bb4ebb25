#!/usr/bin/env bash
# Fails when a Qt header is included outside gui/, or a source file lacks its one-line description.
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
[ $status -eq 0 ] && echo "layout ok"
exit $status
