// Fuzz target: the .fldark loader on arbitrary bytes.
#include <cstdint>
#include <string_view>

#include "calibration/DarkFile.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto dark =
      flame::calibration::loadDarkBytes(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.fldark");
  (void)dark;
  return 0;
}
