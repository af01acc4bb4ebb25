// Fuzz target: the option-string parsers (--roi, --size, --wind, --blend).
#include <cstdint>
#include <string>
#include <string_view>

#include "capture/Roi.h"
#include "core/synthesis/FlameBlend.h"
#include "core/synthesis/Manipulation.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  (void)flame::capture::parseRoi(text);
  (void)flame::capture::parseSize(text);
  flame::synthesis::Manipulation m;
  (void)flame::synthesis::parseWind(text, m);
  std::string path;
  double weight = 0;
  (void)flame::synthesis::parseBlend(std::string(text), path, weight);
  return 0;
}
