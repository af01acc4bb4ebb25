// Frame status names, as they appear in recordings, and the missing-rows mask.
#include "capture/Frame.h"

#include <algorithm>

namespace flame::capture {

std::string_view toString(FrameStatus status) {
  switch (status) {
    case FrameStatus::Complete:
      return "complete";
    case FrameStatus::Incomplete:
      return "incomplete";
    case FrameStatus::Corrupt:
      return "corrupt";
  }
  return "corrupt";
}

bool parseFrameStatus(std::string_view text, FrameStatus& out) {
  for (FrameStatus s : {FrameStatus::Complete, FrameStatus::Incomplete, FrameStatus::Corrupt}) {
    if (text == toString(s)) {
      out = s;
      return true;
    }
  }
  return false;
}

void MissingRows::add(int y) {
  const auto row = static_cast<uint16_t>(y);
  if (count > 0 && ranges[count - 1][1] + 1 >= row) {
    ranges[count - 1][1] = std::max(ranges[count - 1][1], row);
  } else if (count < kMaxRanges) {
    ranges[count++] = {row, row};
  } else {
    ranges[kMaxRanges - 1][1] = row;  // out of runs: the last one grows to cover it
  }
}

}  // namespace flame::capture
