// Where flamectl finds its bundled data (fixture recordings): capture::dataDir(), the one resolver.
#pragma once

#include <string>

#include "capture/DataDir.h"

namespace flame::cli {

/// The bundled recording `name` (steady.flrec, dark.flrec), or a path under "fixtures/data" that
/// names the missing folder in the error that follows when no data folder can be found.
inline std::string bundledFixture(const std::string& name) {
  const std::string path = capture::bundledFile(name);
  return path.empty() ? "fixtures/data/" + name : path;
}

}  // namespace flame::cli
