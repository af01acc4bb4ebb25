// Fuzz target: the colour LUT parser.
#include <cstdint>
#include <string>

#include "core/synthesis/Colormap.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  (void)flame::synthesis::Colormap::parse(std::string(reinterpret_cast<const char*>(data), size), "fuzz.lut");
  return 0;
}
