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

std::string PixelFactor::toString() const { return std::to_string(h) + "x" + std::to_string(v); }

Result<PixelFactor> parsePixelFactor(std::string_view text, std::string_view option) {
  const std::string opt(option);
  auto whole = [](std::string_view t, int& out) {
    if (t.empty() || t.size() > 2 || !std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; }))
      return false;
    out = std::stoi(std::string(t));
    return true;
  };
  const std::size_t x = text.find_first_of("xX");
  PixelFactor f;
  const bool ok = x == std::string_view::npos ? whole(text, f.h) && (f.v = f.h, true)
                                              : whole(text.substr(0, x), f.h) && whole(text.substr(x + 1), f.v);
  if (!ok) return fail(opt + ": '" + std::string(text) + "' is not HxV (2x2, 2x1) or N");
  if (f.h < 1 || f.v < 1 || f.h > 64 || f.v > 64)
    return fail(opt + ": " + f.toString() + ": each factor must be a whole number in 1..64");
  return f;
}

namespace {
// Why a backend without the feature cannot bin or decimate, in its own terms.
Status noFactor(const CaptureSource& s, const char* option, const PixelFactor& f) {
  const SourceInfo i = s.info();
  std::string why = "this source cannot " + std::string(option[2] == 'b' ? "bin" : "decimate");
  if (i.backend == "v4l2")
    why = "V4L2 has no standard binning or decimation control (a driver that bins offers it as a smaller frame size)";
  else if (i.backend == "libcamera")
    why = "libcamera has no binning or decimation control (its sensor modes bin by themselves)";
  else if (i.backend == "replay")
    why = "a replay plays the frames as they were recorded";
  return fail(i.uri + ": " + option + " " + f.toString() + ": " + why);
}
}  // namespace

// Off is what a source without the feature does already.
Status CaptureSource::setBinning(const PixelFactor& b) {
  if (b.off()) return {};
  return noFactor(*this, "--binning", b);
}
Status CaptureSource::setDecimation(const PixelFactor& d) {
  if (d.off()) return {};
  return noFactor(*this, "--decimation", d);
}

Result<std::vector<Feature>> CaptureSource::features() const {
  return fail(info().uri + ": this source has no camera features (only cameras have them)");
}
Result<Feature> CaptureSource::setFeature(std::string_view name, std::string_view) {
  return fail(info().uri + ": " + std::string(name) + " cannot be set: this source has no camera features");
}

}  // namespace flame::capture
