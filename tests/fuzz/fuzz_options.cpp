// Fuzz target: the option-string parsers (--roi, --size, --wind).
#include <cstdint>
#include <string_view>

#include "capture/Roi.h"
#include "core/synthesis/Manipulation.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  (void)flame::capture::parseRoi(text);
  (void)flame::capture::parseSize(text);
  flame::synthesis::Manipulation m;
  (void)flame::synthesis::parseWind(text, m);
  return 0;
}
