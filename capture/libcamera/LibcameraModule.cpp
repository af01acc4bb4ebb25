// The libcamera module (libflame_capture_libcamera.so): libcamera cameras (libcamera:), with
// libcamera and LTTng, loaded when a URI names one (capture/Module.h).
#include "capture/Module.h"
#include "capture/libcamera/LibcameraSource.h"

namespace flame::capture {

namespace {

Result<std::unique_ptr<CaptureSource>> openLibcamera(std::string_view rest, const SourceOptions& options) {
  auto source = LibcameraSource::open(std::string(rest), options);
  if (!source) return std::move(source).takeError();
  return std::unique_ptr<CaptureSource>(std::move(source).value());
}

const ModuleTable kTable = [] {
  ModuleTable t;
  t.backends = {{"libcamera", openLibcamera, LibcameraSource::list}};
  return t;
}();

}  // namespace

}  // namespace flame::capture

FLAME_CAPTURE_MODULE(libcamera, flame::capture::kTable)
