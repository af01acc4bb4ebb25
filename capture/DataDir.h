// DataDir: where the bundled data (the fixture recordings the demo camera, flamectl demo and the studio use) is found.
#pragma once

#include <string>

namespace flame::capture {

/// The one resolver of the bundled data folder, for flamectl, the studio and the demo camera:
/// $FLAME_DATA_DIR when set (the user's choice, used as given); else the source tree's
/// fixtures/data this build was configured from, when it still holds steady.flrec; else
/// fixtures/data or share/flamestudio searched upwards from the executable's folder (an installed
/// or copied build). "" when there is none.
std::string dataDir();

/// The last step of dataDir(): fixtures/data or share/flamestudio holding steady.flrec, searched in
/// the folder of `executable` and up to seven folders above it; "" when none does.
std::string dataDirNear(const std::string& executable);

/// dataDir()/name, or "" when there is no data folder.
std::string bundledFile(const std::string& name);

}  // namespace flame::capture
