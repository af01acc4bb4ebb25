# Shared by scripts/studio, scripts/test and scripts/bench: package install and build helpers.
# shellcheck shell=bash
set -euo pipefail

FLAME_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export FLAME_ROOT

flame_log() { printf '[flame] %s\n' "$*" >&2; }

# Installs the packages of scripts/deps.txt that are missing (as root, or through sudo).
flame_install_deps() {
  local missing=()
  while read -r pkg; do
    [[ -z "$pkg" || "$pkg" == \#* ]] && continue
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed' || missing+=("$pkg")
  done < "$FLAME_ROOT/scripts/deps.txt"
  if [ ${#missing[@]} -eq 0 ]; then
    return 0
  fi
  flame_log "installing ${#missing[@]} missing packages: ${missing[*]}"
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null; then sudo=(sudo); else
      flame_log "not root and no sudo: install these packages first: ${missing[*]}"; return 1; fi
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" apt-get update -qq
  "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

# flame_configure DIR BUILD_TYPE [cmake args...] — configure once (later builds re-run CMake as needed).
flame_configure() {
  local dir=$1 type=$2
  shift 2
  if [ ! -f "$dir/build.ninja" ]; then
    cmake -S "$FLAME_ROOT" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE="$type" "$@"
  fi
}

# flame_build DIR BUILD_TYPE [cmake args...] — configure once, then build incrementally.
flame_build() {
  flame_configure "$@"
  cmake --build "$1" -j "$(nproc)"
}
