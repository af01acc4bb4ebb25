// Synthetic frames and recordings for tests that must not depend on the fixture simulator, and the
// frame ids a recording holds.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "capture/Frame.h"
#include "capture/RecordingWriter.h"

namespace flame::test {

/// A deterministic 16-bit frame with values in [0, 2^bits − 1]: a moving blob over seeded noise.
capture::Frame syntheticFrame(int width, int height, uint64_t index, int bits = 12, uint64_t seed = 1);

/// Writes a recording of `count` synthetic frames; `ids` overrides the frame ids (gaps) when given.
void writeSyntheticRecording(const std::string& dir, int width, int height, std::size_t count, double fps = 40.0,
                             const std::vector<uint64_t>& ids = {}, bool deflate = false);

/// The frame id of every page of the recording at `path`, in page order (a failed expectation and
/// none when it does not open).
std::vector<uint64_t> recordedIds(const std::string& path);

/// True when `ids` is a non-empty run of consecutive ids (no frame lost between them).
bool consecutive(const std::vector<uint64_t>& ids);

}  // namespace flame::test
