// Console output helpers for flamectl: one-line errors, a progress bar on a terminal, --quiet.
#pragma once

#include <chrono>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "capture/OutputPolicy.h"

namespace flame::cli {

/// Prints "flamectl: MESSAGE" on stderr and returns `code`.
int reportError(const std::string& message, int code = 1);

/// The output policy as flamectl states it, checked before any work: `path` (given by `flag`) must
/// not exist unless `overwrite`, must not be or hold or lie inside one of `inputs`, and when it
/// exists it must be a thing of `kind` (capture::checkReplaceable). Returns 0 when the output may be
/// written, else prints one line naming the option and the path and returns kRuntimeError (1).
int checkOutput(const std::string& flag, const std::string& path, capture::OutputKind kind, bool overwrite,
                const std::vector<std::string>& inputs = {});
/// The library names the field at fault ("np: must lie in ...", "roi: ... does not fit"); the
/// command line names its flag. Rewrites a leading "FIELD:" into "--FLAG:" for each (field, flag)
/// pair given; other messages are returned as they are.
std::string asFlag(const std::string& message, std::initializer_list<std::pair<const char*, const char*>> fields);

/// A progress bar on stderr, drawn only when stderr is a terminal, not quiet, and the work has
/// taken longer than a second. update() is cheap when nothing is drawn.
class Progress {
 public:
  Progress(std::string label, uint64_t total, bool quiet);
  ~Progress();
  void update(uint64_t done);
  void finish();

 private:
  std::string label_;
  uint64_t total_;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point lastDraw_;
};

}  // namespace flame::cli
