// openSource and listDevices: the table of backends, chosen by URI scheme.
#include <string>
#include <vector>

#include "capture/CaptureSource.h"
#include "capture/replay/ReplaySource.h"
#include "capture/v4l2/V4l2Source.h"
#ifdef FLAME_HAVE_LIBCAMERA
#include "capture/libcamera/LibcameraSource.h"
#endif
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
  AravisOptions aravis;
  aravis.keepIncomplete = options.keepIncomplete;
  auto source = AravisSource::open(rest, options, aravis);
  if (!source) return std::move(source).takeError();
  return std::unique_ptr<CaptureSource>(std::move(source).value());
}
#endif

Result<std::unique_ptr<CaptureSource>> openV4l2(std::string_view rest, const SourceOptions& options) {
  auto source = V4l2Source::open(std::string(rest), options);
  if (!source) return std::move(source).takeError();
  return std::unique_ptr<CaptureSource>(std::move(source).value());
}

std::vector<DeviceDescription> listV4l2(std::vector<std::string>* notes) { return V4l2Source::list(notes); }

#ifdef FLAME_HAVE_LIBCAMERA
Result<std::unique_ptr<CaptureSource>> openLibcamera(std::string_view rest, const SourceOptions& options) {
  auto source = LibcameraSource::open(std::string(rest), options);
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
      {"v4l2", openV4l2, listV4l2},
#ifdef FLAME_HAVE_LIBCAMERA
      {"libcamera", openLibcamera, LibcameraSource::list},
#endif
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

std::string sourceFile(std::string_view uri) {
  const auto colon = uri.find(':');
  const std::string_view scheme = colon == std::string_view::npos ? std::string_view() : uri.substr(0, colon);
  if (scheme == "replay") return std::string(uri.substr(colon + 1));
  if (scheme == "fake") {  // the demo camera streaming a recording of the user's: fake:NAME?recording=PATH
    constexpr std::string_view key = "?recording=";
    const std::size_t at = uri.find(key);
    return at == std::string_view::npos ? std::string() : std::string(uri.substr(at + key.size()));
  }
  for (const Backend& b : backends())
    if (scheme == b.scheme) return {};
  if (colon == std::string_view::npos || scheme.find('/') != std::string_view::npos) return std::string(uri);
  return {};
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
