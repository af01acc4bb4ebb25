// The Aravis module (libflame_capture_aravis.so): the demo camera (fake:) and GigE Vision and USB3
// Vision cameras (aravis:), with Aravis and GLib, loaded when a URI names one (capture/Module.h).
#include "capture/Module.h"
#include "capture/aravis/AravisSource.h"
#include "capture/aravis/DemoCamera.h"

namespace flame::capture {

namespace {

Result<std::unique_ptr<CaptureSource>> openAravis(std::string_view rest, const SourceOptions& options) {
  AravisOptions aravis;
  aravis.keepIncomplete = options.keepIncomplete;
  auto source = AravisSource::open(rest, options, aravis);
  if (!source) return std::move(source).takeError();
  return std::unique_ptr<CaptureSource>(std::move(source).value());
}

const ModuleTable kTable = [] {
  ModuleTable t;
  t.backends = {{"fake", DemoCamera::open, DemoCamera::list}, {"aravis", openAravis, AravisSource::list}};
  return t;
}();

}  // namespace

}  // namespace flame::capture

FLAME_CAPTURE_MODULE(aravis, flame::capture::kTable)
