// Frame status names, as they appear in recordings.
#include "capture/Frame.h"

namespace flame::capture {

std::string_view toString(FrameStatus status) {
  switch (status) {
    case FrameStatus::Complete: return "complete";
    case FrameStatus::Incomplete: return "incomplete";
    case FrameStatus::Corrupt: return "corrupt";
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

}  // namespace flame::capture
