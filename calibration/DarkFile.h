// DarkFile: reads and writes NAME.fldark, a multi-page TIFF with the header as JSON (docs/calibration.md).
#pragma once

#include <string>
#include <string_view>

#include "calibration/MasterDark.h"
#include "capture/Result.h"

namespace flame::calibration {

/// Writes `dark` to `path` (conventionally NAME.fldark): page 0 level (float32, with the JSON header
/// in its ImageDescription), page 1 noise (float32), page 2 hot-pixel mask (uint8), page 3 bias
/// (float32) when the dark has one. Written to PATH.tmp then renamed, so a crash never leaves a
/// half-written calibration under the real name. Refuses to replace an existing file unless `overwrite`,
/// and even then anything but a TIFF file (capture::checkReplaceable).
Status saveDark(const std::string& path, const MasterDark& dark, bool overwrite = false);

/// Reads and validates a .fldark file; every error names `path`.
Result<MasterDark> loadDark(const std::string& path);

/// Parses a .fldark held in memory (the fuzz target's entry point); errors name `name`. Never
/// crashes, whatever the bytes: sizes are checked before anything is allocated.
Result<MasterDark> loadDarkBytes(std::string_view bytes, const std::string& name);

}  // namespace flame::calibration
