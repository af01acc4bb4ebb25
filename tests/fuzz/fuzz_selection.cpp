// Fuzz target: the curation selection file (SEL.json) parser.
#include <cstdint>
#include <string>

#include "core/curation/Selection.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto s = flame::curation::Selection::fromString(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
  if (s.ok()) (void)s->region();
  return 0;
}
