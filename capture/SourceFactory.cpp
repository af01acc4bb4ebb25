// openSource and listDevices: the table of backends, chosen by URI scheme.
#include <string>
#include <vector>

#include "capture/CaptureSource.h"
#include "capture/replay/ReplaySource.h"
#ifdef FLAME_HAVE_ARAVIS
#include "capture/aravis/AravisSource.h"
#include "capture/aravis/DemoCamera.h"
#endif

namespace flame::capture {

namespace {

struct Backend {
  const char* scheme;
  Result<std::unique_ptr<CaptureSource>> (*open)(std::string_view rest, const SourceOptions& options);
  std::vector<DeviceDescription> (*list)(std::vector<std::string>* notes);
};

Result<std::unique_ptr<CaptureSource>> openReplay(std::string_view rest, const SourceOptions& options) {
  auto source = ReplaySource::open(std::string(rest), options);
  if (!source) return std::move(source).takeError();
  return std::unique_ptr<CaptureSource>(std::move(source).value());
}

#ifdef FLAME_HAVE_ARAVIS
Result<std::unique_ptr<CaptureSource>> openAravis(std::string_view rest, const SourceOptions& options) {
  auto source = AravisSource::open(rest, options);
  if (!source) return std::move(source).takeError();
  return std::unique_ptr<CaptureSource>(std::move(source).value());
}
#endif

const std::vector<Backend>& backends() {
  static const std::vector<Backend> table = {
#ifdef FLAME_HAVE_ARAVIS
      {"fake", DemoCamera::open, DemoCamera::list},  // the demo camera lists first
#endif
      {"replay", openReplay, nullptr},
#ifdef FLAME_HAVE_ARAVIS
      {"aravis", openAravis, AravisSource::list},
#endif
  };
  return table;
}

}  // namespace

Result<std::unique_ptr<CaptureSource>> openSource(std::string_view uri, const SourceOptions& options) {
  auto colon = uri.find(':');
  std::string_view scheme = colon == std::string_view::npos ? std::string_view() : uri.substr(0, colon);
  for (const Backend& b : backends()) {
    if (scheme == b.scheme) return b.open(uri.substr(colon + 1), options);
  }
  if (colon == std::string_view::npos || scheme.find('/') != std::string_view::npos)
    return openReplay(uri, options);  // a bare path
  std::string known;
  for (const Backend& b : backends()) known += std::string(known.empty() ? "" : ", ") + b.scheme + ":";
  return fail("--source: unknown source '" + std::string(uri) + "' (known: " + known + ")");
}

std::vector<DeviceDescription> listDevices(std::vector<std::string>* notes) {
  std::vector<DeviceDescription> all;
  for (const Backend& b : backends()) {
    if (!b.list) continue;
    auto found = b.list(notes);
    all.insert(all.end(), found.begin(), found.end());
  }
  return all;
}

}  // namespace flame::capture
