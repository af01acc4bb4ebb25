// Where flamectl finds its bundled data (fixture recordings): $FLAME_DATA_DIR, else the source tree's fixtures/data.
#pragma once

#include <cstdlib>
#include <string>

namespace flame::cli {

inline std::string dataDir() {
  if (const char* env = std::getenv("FLAME_DATA_DIR"); env && *env) return env;
  return FLAME_DATA_DIR;
}

inline std::string bundledFixture(const std::string& name) { return dataDir() + "/" + name; }

}  // namespace flame::cli
