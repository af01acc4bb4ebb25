// loadModule: dlopen of libflame_capture_NAME.so beside libflame_capture.so, once per module.
#include "capture/Module.h"

#include <dlfcn.h>

#include <cstdlib>
#include <map>
#include <mutex>
#include <string>

namespace flame::capture {

std::string moduleDir() {
  if (const char* dir = std::getenv("FLAME_MODULE_DIR"); dir != nullptr && *dir != '\0') return dir;
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&moduleDir), &info) == 0 || info.dli_fname == nullptr) return ".";
  std::string self = info.dli_fname;
  const auto slash = self.rfind('/');
  return slash == std::string::npos ? "." : self.substr(0, slash);
}

Result<const ModuleTable*> loadModule(std::string_view nameIn) {
  static std::mutex mutex;
  static std::map<std::string, Result<const ModuleTable*>> loaded;
  const std::string name(nameIn);
  std::lock_guard<std::mutex> lock(mutex);
  if (auto it = loaded.find(name); it != loaded.end()) return it->second;
  const std::string file = moduleDir() + "/libflame_capture_" + name + ".so";
  auto load = [&]() -> Result<const ModuleTable*> {
    // Never closed: sources and frames made by a module live until the program ends.
    void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) {
      const char* why = dlerror();
      std::string text = why != nullptr ? why : "unknown error";
      if (text.rfind(file + ": ", 0) == 0) text = text.substr(file.size() + 2);  // dlerror repeats the path
      return fail(file + ": cannot load the " + name + " module: " + text);
    }
    const std::string entry = "flame_capture_" + name + "_module";
    using Entry = const ModuleTable* (*)();
    auto fn = reinterpret_cast<Entry>(dlsym(handle, entry.c_str()));
    if (fn == nullptr) return fail(file + ": not a Flame Studio " + name + " module (no " + entry + ")");
    const ModuleTable* table = fn();
    if (table == nullptr || table->abi != kModuleAbi)
      return fail(file + ": built from other sources (module interface " +
                  std::to_string(table == nullptr ? 0 : table->abi) + ", this program needs " +
                  std::to_string(kModuleAbi) + "); rebuild");
    return table;
  };
  return loaded.emplace(name, load()).first->second;
}

namespace {

Result<const ModuleTable*> media() {
  auto m = loadModule("media");
  if (!m) return m;
  if ((*m)->newVideoDecoder == nullptr || (*m)->newVideoWriter == nullptr || (*m)->decodeImage == nullptr)
    return fail(moduleDir() + "/libflame_capture_media.so: has no video or image codecs");
  return m;
}

}  // namespace

Result<std::unique_ptr<VideoDecoder>> newVideoDecoder() {
  auto m = media();
  if (!m) return std::move(m).takeError();
  return (*m)->newVideoDecoder();
}

Result<std::unique_ptr<VideoFileWriter>> newVideoWriter() {
  auto m = media();
  if (!m) return std::move(m).takeError();
  return (*m)->newVideoWriter();
}

Result<cv::Mat> decodeImage(const std::string& bytes) {
  auto m = media();
  if (!m) return std::move(m).takeError();
  return (*m)->decodeImage(bytes);
}

}  // namespace flame::capture
