// Console output helpers for flamectl.
#include "cli/Output.h"

#include <unistd.h>

#include <cstdio>

namespace flame::cli {

int reportError(const std::string& message, int code) {
  std::fprintf(stderr, "flamectl: %s\n", message.c_str());
  return code;
}

int checkOutput(const std::string& flag, const std::string& path, capture::OutputKind kind, bool overwrite,
                const std::vector<std::string>& inputs) {
  if (!overwrite && !capture::outputIsFresh(path))
    return reportError(flag + ": " + path + " already exists (pass --overwrite to replace it)");
  if (Status s = capture::checkReplaceable(path, kind, inputs); !s) return reportError(flag + ": " + s.error());
  return 0;
}

std::string asFlag(const std::string& message, std::initializer_list<std::pair<const char*, const char*>> fields) {
  for (const auto& [field, flag] : fields) {
    const std::string prefix = std::string(field) + ":";
    if (message.compare(0, prefix.size(), prefix) == 0)
      return std::string("--") + flag + message.substr(prefix.size() - 1);
  }
  return message;
}

Progress::Progress(std::string label, uint64_t total, bool quiet)
    : label_(std::move(label)),
      total_(total),
      enabled_(!quiet && isatty(STDERR_FILENO)),
      start_(std::chrono::steady_clock::now()),
      lastDraw_(start_) {}

Progress::~Progress() { finish(); }

void Progress::update(uint64_t done) {
  if (!enabled_) return;
  auto now = std::chrono::steady_clock::now();
  if (now - start_ < std::chrono::seconds(1) || now - lastDraw_ < std::chrono::milliseconds(100)) return;
  lastDraw_ = now;
  drawn_ = true;
  const int width = 30;
  double f = total_ ? static_cast<double>(done) / static_cast<double>(total_) : 0.0;
  if (f > 1.0) f = 1.0;
  int filled = static_cast<int>(f * width);
  std::string bar(static_cast<size_t>(filled), '#');
  bar.append(static_cast<size_t>(width - filled), '.');
  std::fprintf(stderr, "\r%s [%s] %llu/%llu", label_.c_str(), bar.c_str(), static_cast<unsigned long long>(done),
               static_cast<unsigned long long>(total_));
  std::fflush(stderr);
}

void Progress::finish() {
  if (drawn_) std::fprintf(stderr, "\n");
  drawn_ = false;
  enabled_ = false;
}

}  // namespace flame::cli
