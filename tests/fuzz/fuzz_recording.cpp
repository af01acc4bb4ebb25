// Fuzz target: RecordingReader on arbitrary recording.json, frames.jsonl and frames.tif contents.
#include <cstdint>

#include "FuzzSupport.h"
#include "capture/RecordingReader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string dir = flame::fuzz::scratch("recording") + "/r.flrec";
  std::filesystem::create_directories(dir);
  auto parts = flame::fuzz::splitParts(data, size, 3);
  const char* names[] = {"/recording.json", "/frames.jsonl", "/frames.tif"};
  for (size_t i = 0; i < 3; ++i)
    flame::fuzz::writeBytes(dir + names[i], i < parts.size() ? parts[i] : std::string_view());
  auto r = flame::capture::RecordingReader::open(dir);
  if (r.ok()) {
    flame::capture::Frame f;
    for (size_t i = 0; i < (*r)->size() && i < 8; ++i) (void)(*r)->read(i, f);
  }
  return 0;
}
