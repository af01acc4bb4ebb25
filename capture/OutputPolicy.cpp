// The output policy: kind markers, the input check and the words for what was found.
#include "capture/OutputPolicy.h"

#include <sys/stat.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace flame::capture {

namespace fs = std::filesystem;

namespace {

/// Reads at most `limit` bytes of a regular file (markers are small; a large file is not parsed).
bool readHead(const fs::path& p, std::size_t limit, std::string& out) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return false;
  out.assign(limit, '\0');
  in.read(out.data(), static_cast<std::streamsize>(limit));
  out.resize(static_cast<std::size_t>(in.gcount()));
  return true;
}

bool isRegular(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(fs::symlink_status(p, ec));
}

/// The JSON in a small regular file, or a discarded value.
constexpr std::size_t kSmallJsonBytes = std::size_t{16} << 20;

nlohmann::json smallJson(const fs::path& p, std::size_t limit = kSmallJsonBytes) {
  std::error_code ec;
  const auto size = isRegular(p) ? fs::file_size(p, ec) : 0;
  if (!isRegular(p) || ec || size > limit) return nlohmann::json::value_t::discarded;
  std::string text;
  if (!readHead(p, static_cast<std::size_t>(size), text)) return nlohmann::json::value_t::discarded;
  return nlohmann::json::parse(text, nullptr, false);
}

/// Every entry of folder `p` is a regular file for which `accept(name)` holds.
template <typename Accept>
bool entriesAre(const fs::path& p, Accept accept) {
  std::error_code ec;
  for (fs::directory_iterator it(p, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!isRegular(it->path()) || !accept(name)) return false;
  }
  return !ec;
}

bool endsWith(const std::string& s, const char* suffix) {
  const std::size_t n = std::strlen(suffix);
  return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}

bool isEmpty(const fs::path& p) {
  std::error_code ec;
  const auto st = fs::symlink_status(p, ec);
  if (ec) return false;
  if (fs::is_directory(st)) return fs::is_empty(p, ec) && !ec;
  if (fs::is_regular_file(st)) return fs::file_size(p, ec) == 0 && !ec;
  return false;
}

/// `inner` equals `outer` or lies below it (both absolute and normalised).
bool within(const fs::path& inner, const fs::path& outer) {
  auto o = outer.begin(), i = inner.begin();
  for (; o != outer.end(); ++o, ++i) {
    if (o->empty() && std::next(o) == outer.end()) return true;  // a trailing separator
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

bool sameFile(const std::string& a, const std::string& b) {
  struct stat sa {
  }, sb{};
  return ::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

fs::path normalised(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  if (ec) p = fs::absolute(path, ec).lexically_normal();
  return p;
}

}  // namespace

const char* outputKindName(OutputKind kind) {
  switch (kind) {
    case OutputKind::Recording:
      return "a recording";
    case OutputKind::Model:
      return "a model folder";
    case OutputKind::Dark:
      return "a dark file";
    case OutputKind::Video:
      return "a video";
    case OutputKind::ImageFolder:
      return "a folder of exported frames";
    case OutputKind::PlotFolder:
      return "a folder of plots";
    case OutputKind::JsonFile:
      return "a JSON file";
    case OutputKind::CsvFile:
      return "a CSV file";
  }
  return "an output";
}

bool outputIsFresh(const std::string& path) {
  std::error_code ec;
  return !fs::exists(fs::symlink_status(path, ec));
}

bool isOutputOfKind(const std::string& path, OutputKind kind) {
  const fs::path p(path);
  std::error_code ec;
  const auto st = fs::symlink_status(p, ec);
  if (ec || !fs::exists(st)) return false;
  if (isEmpty(p)) return true;
  switch (kind) {
    case OutputKind::Recording: {
      if (!fs::is_directory(st)) return false;
      const auto j = smallJson(p / "recording.json");
      if (!j.is_object() || !j.contains("format_version")) return false;
      // The fixture generator adds its ground truth (fixture.json, truth.jsonl) to the recording.
      return entriesAre(p, [](const std::string& n) {
        return n == "recording.json" || n.rfind("frames", 0) == 0 || n == "fixture.json" || n == "truth.jsonl";
      });
    }
    case OutputKind::Model: {
      if (!fs::is_directory(st)) return false;
      const auto j = smallJson(p / "model.json");
      if (!j.is_object() || j.value("format", std::string()) != "flame-model") return false;
      return entriesAre(p, [](const std::string& n) {
        return endsWith(n, ".json") || endsWith(n, ".tif") || endsWith(n, ".csv") || n == "dark.fldark";
      });
    }
    case OutputKind::PlotFolder:
      return fs::is_directory(st) && entriesAre(p, [](const std::string& n) { return endsWith(n, ".png"); });
    case OutputKind::ImageFolder:
      return fs::is_directory(st) && entriesAre(p, [](const std::string& n) {
               return (n.rfind("frame_", 0) == 0 && endsWith(n, ".png")) || n == "display.json";
             });
    case OutputKind::Dark: {
      std::string head;
      if (!fs::is_regular_file(st) || !readHead(p, 4, head) || head.size() < 4) return false;
      return head == std::string("II*\0", 4) || head == std::string("MM\0*", 4) || head == std::string("II+\0", 4) ||
             head == std::string("MM\0+", 4);
    }
    case OutputKind::Video: {
      std::string head;
      if (!fs::is_regular_file(st) || !readHead(p, 12, head) || head.size() < 8) return false;
      return head.compare(4, 4, "ftyp") == 0;
    }
    case OutputKind::JsonFile: {
      if (!fs::is_regular_file(st)) return false;
      const auto size = fs::file_size(p, ec);
      if (ec) return false;
      if (size <= kSmallJsonBytes) return !smallJson(p).is_discarded();
      // Too large to parse for a marker (a selection of a long recording): it opens with '{' or '['
      // and holds no NUL in its first 64 KiB.
      std::string head;
      if (!readHead(p, 64 * 1024, head) || head.find('\0') != std::string::npos) return false;
      const auto first = head.find_first_not_of(" \t\r\n");
      return first != std::string::npos && (head[first] == '{' || head[first] == '[');
    }
    case OutputKind::CsvFile: {
      std::string head;
      if (!fs::is_regular_file(st) || !readHead(p, 64 * 1024, head)) return false;
      if (head.find('\0') != std::string::npos) return false;
      const std::string first = head.substr(0, head.find('\n'));
      return first.find(',') != std::string::npos || (!first.empty() && head.find('\n') != std::string::npos);
    }
  }
  return false;
}

std::string describePath(const std::string& path) {
  const fs::path p(path);
  std::error_code ec;
  const auto st = fs::symlink_status(p, ec);
  if (ec || !fs::exists(st)) return "nothing";
  if (fs::is_symlink(st)) return "a symbolic link";
  for (OutputKind k :
       {OutputKind::Recording, OutputKind::Model, OutputKind::ImageFolder, OutputKind::Video, OutputKind::Dark})
    if (!isEmpty(p) && isOutputOfKind(path, k)) return outputKindName(k);
  if (fs::is_directory(st)) {
    std::vector<std::string> names;
    for (fs::directory_iterator it(p, ec), end; !ec && it != end; it.increment(ec))
      names.push_back(it->path().filename().string() + (it->is_directory(ec) ? "/" : ""));
    if (names.empty()) return "an empty folder";
    std::sort(names.begin(), names.end());
    std::string s = "a folder holding " + names.front();
    if (names.size() > 1) s += " and " + std::to_string(names.size() - 1) + " more";
    return s;
  }
  if (fs::is_regular_file(st)) {
    const auto size = fs::file_size(p, ec);
    return "a file of " + std::to_string(ec ? 0 : size) + " bytes";
  }
  return "a special file (not a regular file or folder)";
}

Status checkReplaceable(const std::string& out, OutputKind kind, const std::vector<std::string>& inputs) {
  const fs::path target = normalised(out);
  for (const std::string& in : inputs) {
    if (in.empty()) continue;
    std::error_code ec;
    if (!fs::exists(in, ec)) continue;
    const fs::path source = normalised(in);
    if (target == source || sameFile(out, in))
      return fail(out + ": is the input " + in + "; write the output elsewhere");
    if (within(target, source)) return fail(out + ": lies inside the input " + in + "; write the output elsewhere");
    if (within(source, target)) return fail(out + ": holds the input " + in + "; write the output elsewhere");
  }
  if (outputIsFresh(out)) return {};
  if (!isOutputOfKind(out, kind))
    return fail(out + ": is " + describePath(out) + ", not " + outputKindName(kind) + "; it was not replaced");
  return {};
}

}  // namespace flame::capture
