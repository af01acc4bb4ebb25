// Frame: one 16-bit single-channel camera image with its metadata, the unit every stage moves.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include <opencv2/core.hpp>

namespace flame::capture {

/// Whether the frame arrived whole.
enum class FrameStatus : uint8_t {
  Complete,    ///< every byte arrived
  Incomplete,  ///< the transport lost part of it (missing packets, short buffer)
  Corrupt,     ///< the bytes arrived but cannot be trusted (device error flag, bad size)
};

std::string_view toString(FrameStatus status);
/// Parses "complete" / "incomplete" / "corrupt"; false when the text is none of them.
bool parseFrameStatus(std::string_view text, FrameStatus& out);

/// Which rows of an incomplete frame lost pixels in transport: up to kMaxRanges runs of rows
/// [first, last], in order. More runs than fit are merged into the last one (it then also covers
/// rows that arrived), so the mask never claims a missing row arrived. Fixed size: it travels in
/// FrameInfo on the capture path, which never allocates.
struct MissingRows {
  static constexpr int kMaxRanges = 16;
  std::array<std::array<uint16_t, 2>, kMaxRanges> ranges{};
  int count = 0;
  /// Adds row `y`; rows must come in increasing order.
  void add(int y);
  bool empty() const { return count == 0; }
};

/// Metadata that travels with each image.
struct FrameInfo {
  uint64_t frameId = 0;           ///< device frame counter, unwrapped to 64 bits upstream
  int64_t deviceTimestampNs = 0;  ///< the camera's clock; 0 when it has none
  int64_t hostTimestampNs = 0;    ///< CLOCK_REALTIME when the host received the frame
  double exposureUs = 0.0;        ///< exposure time the camera applied
  double gainDb = 0.0;            ///< analogue gain the camera applied
  int bitDepth = 12;              ///< 8, 10, 12 or 16: pixel values lie in [0, 2^bitDepth − 1]
  FrameStatus status = FrameStatus::Complete;
  /// Rows in which some pixels never arrived (they hold 0); the other rows of an incomplete frame
  /// are as the camera sent them. 0 for complete frames.
  uint32_t missingLines = 0;
  MissingRows missingRows;  ///< which rows, where the backend can tell (Aravis)
};

/// A frame: `image` is CV_16UC1 with values in [0, 2^info.bitDepth − 1]. Frames on the capture path
/// live in a FramePool and are passed as FrameRef; a standalone Frame (tests, tools) owns its Mat.
struct Frame {
  cv::Mat image;
  FrameInfo info;

  int width() const { return image.cols; }
  int height() const { return image.rows; }
  uint16_t maxValue() const { return static_cast<uint16_t>((1u << info.bitDepth) - 1u); }
};

/// True for the bit depths a Frame may carry.
inline bool isSupportedBitDepth(int bits) { return bits == 8 || bits == 10 || bits == 12 || bits == 16; }

}  // namespace flame::capture
