// DataDir: $FLAME_DATA_DIR, the configured source tree's fixtures/data, or a search up from the executable.
#include "capture/DataDir.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace fs = std::filesystem;

namespace flame::capture {

namespace {

bool holdsData(const fs::path& dir) {
  std::error_code ec;
  return fs::exists(dir / "steady.flrec" / "recording.json", ec);
}

}  // namespace

std::string dataDir() {
  if (const char* env = std::getenv("FLAME_DATA_DIR"); env != nullptr && *env != '\0') return env;
#ifdef FLAME_DATA_DIR
  if (holdsData(FLAME_DATA_DIR)) return FLAME_DATA_DIR;
#endif
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  return dataDirNear(exe.string());
}

std::string dataDirNear(const std::string& executable) {
  fs::path dir = fs::path(executable).parent_path();
  for (int up = 0; up < 8 && !dir.empty(); ++up) {
    for (const char* rel : {"fixtures/data", "share/flamestudio"})
      if (holdsData(dir / rel)) return (dir / rel).string();
    if (dir == dir.parent_path()) break;
    dir = dir.parent_path();
  }
  return {};
}

std::string bundledFile(const std::string& name) {
  const std::string dir = dataDir();
  return dir.empty() ? std::string() : dir + "/" + name;
}

}  // namespace flame::capture
