// Verdict: the rules that turn a frame's analysis and status into accepted or rejected with reasons.
#include "core/curation/Verdict.h"

#include <algorithm>

namespace flame::curation {

std::string_view toString(Reason reason) {
  switch (reason) {
    case Reason::MultiplePlumes:
      return "multiple_plumes";
    case Reason::NoFlame:
      return "no_flame";
    case Reason::Saturated:
      return "saturated";
    case Reason::Incomplete:
      return "incomplete";
    case Reason::CutOff:
      return "cut_off";
    case Reason::Smoke:
      return "smoke";
  }
  return "unknown";
}

std::optional<Reason> parseReason(std::string_view text) {
  for (Reason r : kAllReasons)
    if (toString(r) == text) return r;
  return std::nullopt;
}

bool Verdict::has(Reason r) const { return std::find(reasons.begin(), reasons.end(), r) != reasons.end(); }

Verdict judge(const FrameAnalysis& analysis, const capture::FrameInfo& info, const CurationOptions& options) {
  Verdict v;
  if (analysis.flamePresent) {
    if (analysis.plumes >= 2) v.reasons.push_back(Reason::MultiplePlumes);
  } else {
    v.reasons.push_back(Reason::NoFlame);
  }
  if (analysis.flamePresent && analysis.saturatedFraction > options.maxSaturatedFraction)
    v.reasons.push_back(Reason::Saturated);
  if (info.status != capture::FrameStatus::Complete) v.reasons.push_back(Reason::Incomplete);
  if (analysis.flamePresent && options.rejectCutOff && analysis.touchesEdge) v.reasons.push_back(Reason::CutOff);
  if (analysis.flamePresent && options.rejectSmoke && analysis.smokeStreaks > 0) v.reasons.push_back(Reason::Smoke);
  return v;
}

}  // namespace flame::curation
