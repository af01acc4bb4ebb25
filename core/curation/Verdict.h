// Verdict: whether a frame is usable for fitting and learning, and if not, every reason why.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "capture/Frame.h"
#include "core/curation/CurationOptions.h"
#include "core/curation/FrameAnalyzer.h"

namespace flame::curation {

/// Why a frame is rejected. The names (toString) are what the selection file and flamectl print.
enum class Reason : uint8_t {
  MultiplePlumes,  ///< "multiple_plumes": two or more plumes; the flame model has one
  NoFlame,         ///< "no_flame": nothing but specks above the threshold
  Saturated,       ///< "saturated": more than maxSaturatedFraction of the flame is clipped
  Incomplete,      ///< "incomplete": the frame arrived Incomplete or Corrupt
  CutOff,          ///< "cut_off": a plume touches the edge of the analysed region
  Smoke,           ///< "smoke": a smoke streak beside the flame (CurationOptions::smokePeakFraction)
};
inline constexpr Reason kAllReasons[] = {Reason::MultiplePlumes, Reason::NoFlame, Reason::Saturated,
                                         Reason::Incomplete,     Reason::CutOff,  Reason::Smoke};

std::string_view toString(Reason reason);
std::optional<Reason> parseReason(std::string_view text);

struct Verdict {
  std::vector<Reason> reasons;  ///< empty when accepted, in the order of kAllReasons
  bool accepted() const { return reasons.empty(); }
  bool has(Reason r) const;
};

/// One frame's curation outcome, as the live consumer and the offline curator produce it.
struct FrameResult {
  std::size_t index = 0;  ///< page in the recording, or order of arrival live
  capture::FrameInfo info;
  FrameAnalysis analysis;
  Verdict verdict;
};

/// Judges one analysed frame. Every reason that applies is listed (a cut-off frame may also be
/// saturated); a frame without a flame is only "no_flame" (plus "incomplete").
Verdict judge(const FrameAnalysis& analysis, const capture::FrameInfo& info, const CurationOptions& options);

}  // namespace flame::curation
