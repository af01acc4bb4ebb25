// TakeSession: repeated takes — N recordings NAME-001.flrec … from one open source, started S seconds apart.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "capture/RecordingSession.h"

namespace flame::capture {

/// flamectl record --takes N --interval S; the studio's Takes and Interval boxes.
struct TakeSettings {
  uint64_t takes = 1;      ///< N >= 1 recordings, each as record() writes one
  double intervalS = 0.0;  ///< from the start of one take to the start of the next; 0: the next at once
  /// One-line error naming --takes or --interval.
  Status check() const;
};

/// The name of take `k` (1-based) of `n` for `out` = NAME.flrec: NAME-001.flrec, at least three
/// digits, more when n needs them (NAME-0001.flrec for n = 1000).
std::string takeName(const std::string& out, uint64_t k, uint64_t n);

/// Every take's name checked before the first take: free, or (with settings.overwrite) a recording
/// that may be replaced and is not an input; the first refusal names the take's file.
Status checkTakeOutputs(const RecordSettings& settings, const TakeSettings& takes);

/// Called on the thread that runs the takes.
struct TakeEvents {
  std::function<void(uint64_t take, uint64_t of, const std::string& out)> starting;
  std::function<void(uint64_t take, uint64_t of, const RecordSummary& summary)> finished;
  /// Take `take` lasted longer than the interval: the next one starts at once, `overS` late.
  std::function<void(uint64_t take, double overS)> late;
};

struct TakesSummary {
  std::vector<RecordSummary> takes;  ///< the takes written, in order; each is a whole recording
  std::vector<std::string> outs;     ///< their files
  uint64_t asked = 0;                ///< N
  /// Ok when all N were written; otherwise why the run stopped, naming the take ("take 3 of 5: …").
  /// A take that failed before writing anything is not in `takes`.
  Status ended;
  /// Stopped by hooks.cancel (during a take, which was closed whole, or between two): no further takes.
  bool cancelled = false;
};

/// Records takes.takes recordings from `source` (kept open between them), take k into
/// takeName(settings.out, k, N), each under record(source, running, …) with `settings` and `hooks`
/// (progress reports the take running). Every output name is checked first (an Error then, and
/// nothing is recorded); after that, a failure in a take stops the run (TakesSummary::ended) and
/// the takes written before stay as they are. Call from the source's control thread.
Result<TakesSummary> recordTakes(CaptureSource& source, Acquisition* running, const RecordSettings& settings,
                                 const TakeSettings& takes, const RecordHooks& hooks = {},
                                 const TakeEvents& events = {});
/// The same, opening settings.source once for all the takes.
Result<TakesSummary> recordTakes(const RecordSettings& settings, const TakeSettings& takes,
                                 const RecordHooks& hooks = {}, const TakeEvents& events = {});

}  // namespace flame::capture
