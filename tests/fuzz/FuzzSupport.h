// Helpers for fuzz targets: split one input into several files and write them to a scratch folder.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace flame::fuzz {

/// Splits data at each occurrence of the separator "\n--8<--\n" into at most `parts` pieces.
inline std::vector<std::string_view> splitParts(const uint8_t* data, size_t size, size_t parts) {
  std::string_view all(reinterpret_cast<const char*>(data), size);
  std::vector<std::string_view> out;
  constexpr std::string_view sep = "\n--8<--\n";
  while (out.size() + 1 < parts) {
    size_t p = all.find(sep);
    if (p == std::string_view::npos) break;
    out.push_back(all.substr(0, p));
    all.remove_prefix(p + sep.size());
  }
  out.push_back(all);
  return out;
}

/// A per-process scratch folder in /dev/shm (or /tmp), emptied on each call.
inline std::string scratch(const char* name) {
  namespace fs = std::filesystem;
  fs::path base = fs::exists("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
  fs::path dir = base / ("flame-fuzz-" + std::string(name) + "-" + std::to_string(getpid()));
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir, ec);
  return dir.string();
}

inline void writeBytes(const std::string& path, std::string_view bytes) {
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(bytes.data(), 1, bytes.size(), f);
    std::fclose(f);
  }
}

}  // namespace flame::fuzz
