// CaptureSource defaults: controls a backend does not have are refused with a message saying so.
#include "capture/CaptureSource.h"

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
Status CaptureSource::setTriggerMode(TriggerMode) { return unsupported(*this, "the trigger mode"); }
Status CaptureSource::softwareTrigger() { return unsupported(*this, "a software trigger"); }

Result<std::vector<Feature>> CaptureSource::features() const {
  return fail(info().uri + ": this source has no camera features (only cameras have them)");
}
Result<Feature> CaptureSource::setFeature(std::string_view name, std::string_view) {
  return fail(info().uri + ": " + std::string(name) + " cannot be set: this source has no camera features");
}

}  // namespace flame::capture
