// CaptureSource defaults: controls a backend does not have are refused with a message saying so.
#include "capture/CaptureSource.h"

#include <algorithm>
#include <cctype>

namespace flame::capture {

namespace {
Status unsupported(const CaptureSource& s, const char* what) {
  return fail(s.info().uri + ": " + what + " cannot be set on this source");
}
}  // namespace

std::string_view toString(TriggerMode mode) {
  switch (mode) {
    case TriggerMode::FreeRun:
      return "free-run";
    case TriggerMode::Software:
      return "software";
    case TriggerMode::External:
      return "external";
  }
  return "free-run";
}

Status CaptureSource::setExposureUs(double) { return unsupported(*this, "exposure"); }
Status CaptureSource::setGainDb(double) { return unsupported(*this, "gain"); }
Status CaptureSource::setFrameRate(double) { return unsupported(*this, "frame rate"); }
Status CaptureSource::setRoi(const Roi&) { return unsupported(*this, "the ROI"); }
// A source with one fixed format (a replay, a video) accepts that format, so that a recording asked
// for the format shown is not refused; any other is refused.
Status CaptureSource::setPixelFormat(std::string_view name) {
  if (name == info().pixelFormat) return {};
  return unsupported(*this, "the pixel format");
}
std::string TriggerSettings::describe() const {
  if (mode != TriggerMode::External) return std::string(toString(mode));
  std::string text = line.empty() ? "the first line" : line;
  return activation.empty() ? text : text + " " + activation;
}

Result<TriggerSettings> parseTrigger(std::string_view text, std::string_view option) {
  std::string lower(text);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  TriggerSettings t;
  if (lower == "free-run") return t;
  if (lower == "software") {
    t.mode = TriggerMode::Software;
    return t;
  }
  const bool name = !text.empty() && text.size() <= 64 && std::all_of(text.begin(), text.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
  if (!name)
    return fail(std::string(option) + ": '" + std::string(text) +
                "' is not free-run, software or a trigger line name (Line0, Line1, …)");
  t.mode = TriggerMode::External;
  t.line = std::string(text);
  return t;
}

// A source without triggers free-runs: asking for that is no error.
Status CaptureSource::setTrigger(const TriggerSettings& trigger) {
  if (trigger.mode == TriggerMode::FreeRun && trigger.activation.empty()) return {};
  return fail(info().uri + ": --trigger " + trigger.describe() + ": this source has no triggers (allowed: free-run)");
}
Status CaptureSource::setTriggerMode(TriggerMode mode) {
  TriggerSettings t;
  t.mode = mode;
  return setTrigger(t);
}
Status CaptureSource::softwareTrigger() { return unsupported(*this, "a software trigger"); }

Result<std::vector<Feature>> CaptureSource::features() const {
  return fail(info().uri + ": this source has no camera features (only cameras have them)");
}
Result<Feature> CaptureSource::setFeature(std::string_view name, std::string_view) {
  return fail(info().uri + ": " + std::string(name) + " cannot be set: this source has no camera features");
}

}  // namespace flame::capture
