// openSource and listDevices: the table of backends, chosen by URI scheme.
#include <string>
#include <vector>

#include "capture/CaptureSource.h"
#include "capture/Module.h"
#include "capture/replay/ReplaySource.h"
#include "capture/v4l2/V4l2Source.h"

namespace flame::capture {

namespace {

/// A URI scheme and where it is served: here (replay, V4L2: no library beyond libc and capture's
/// own), or by a module loaded the first time the scheme is used (capture/Module.h).
struct Backend {
  const char* scheme;
  const char* module;  ///< nullptr: built in
  Result<std::unique_ptr<CaptureSource>> (*open)(std::string_view rest, const SourceOptions& options);
  std::vector<DeviceDescription> (*list)(std::vector<std::string>* notes);
};

Result<std::unique_ptr<CaptureSource>> openReplay(std::string_view rest, const SourceOptions& options) {
  auto source = ReplaySource::open(std::string(rest), options);
  if (!source) return std::move(source).takeError();
  return std::unique_ptr<CaptureSource>(std::move(source).value());
}

Result<std::unique_ptr<CaptureSource>> openV4l2(std::string_view rest, const SourceOptions& options) {
  auto source = V4l2Source::open(std::string(rest), options);
  if (!source) return std::move(source).takeError();
  return std::unique_ptr<CaptureSource>(std::move(source).value());
}

std::vector<DeviceDescription> listV4l2(std::vector<std::string>* notes) { return V4l2Source::list(notes); }

const std::vector<Backend>& backends() {
  static const std::vector<Backend> table = {
#ifdef FLAME_HAVE_ARAVIS
      {"fake", "aravis", nullptr, nullptr},  // the demo camera lists first
#endif
      {"replay", nullptr, openReplay, nullptr},     {"v4l2", nullptr, openV4l2, listV4l2},
#ifdef FLAME_HAVE_LIBCAMERA
      {"libcamera", "libcamera", nullptr, nullptr},
#endif
#ifdef FLAME_HAVE_ARAVIS
      {"aravis", "aravis", nullptr, nullptr},
#endif
  };
  return table;
}

/// The scheme's entry in its module, or the module's error (one line naming its file).
Result<const SourceBackend*> moduleBackend(const Backend& b) {
  auto module = loadModule(b.module);
  if (!module) return std::move(module).takeError();
  for (const SourceBackend& s : (*module)->backends)
    if (std::string_view(s.scheme) == b.scheme) return &s;
  return fail(moduleDir() + "/libflame_capture_" + b.module + ".so: does not serve " + b.scheme + ":");
}

Result<std::unique_ptr<CaptureSource>> open(const Backend& b, std::string_view rest, const SourceOptions& options) {
  if (b.module == nullptr) return b.open(rest, options);
  auto s = moduleBackend(b);
  if (!s) return fail(std::string(b.scheme) + ": " + s.error());
  return (*s)->open(rest, options);
}

std::vector<DeviceDescription> list(const Backend& b, std::vector<std::string>* notes) {
  if (b.module == nullptr) return b.list != nullptr ? b.list(notes) : std::vector<DeviceDescription>{};
  auto s = moduleBackend(b);
  if (!s) {
    if (notes != nullptr) notes->push_back(std::string(b.scheme) + ": " + s.error());
    return {};
  }
  return (*s)->list != nullptr ? (*s)->list(notes) : std::vector<DeviceDescription>{};
}

}  // namespace

Result<std::unique_ptr<CaptureSource>> openSource(std::string_view uri, const SourceOptions& options) {
  auto colon = uri.find(':');
  std::string_view scheme = colon == std::string_view::npos ? std::string_view() : uri.substr(0, colon);
  for (const Backend& b : backends()) {
    if (scheme == b.scheme) return open(b, uri.substr(colon + 1), options);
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
    auto found = list(b, notes);
    all.insert(all.end(), found.begin(), found.end());
  }
  return all;
}

}  // namespace flame::capture
