// TakeSession: the loop of repeated takes over one open source, with its start-to-start schedule.
#include "capture/TakeSession.h"

#include <chrono>
#include <cmath>
#include <thread>

#include "capture/BackendSupport.h"
#include "capture/OutputPolicy.h"

namespace flame::capture {

Status TakeSettings::check() const {
  if (takes < 1) return fail("--takes: must be at least 1, got " + std::to_string(takes));
  if (takes > 100000) return fail("--takes: at most 100000, got " + std::to_string(takes));
  if (!std::isfinite(intervalS) || intervalS < 0)
    return fail("--interval: must be 0 or more seconds, got " + formatNumber(intervalS));
  if (intervalS > 7 * 24 * 3600.0) return fail("--interval: at most a week (604800 s), got " + formatNumber(intervalS));
  return {};
}

std::string takeName(const std::string& out, uint64_t k, uint64_t n) {
  std::string stem = out;
  while (stem.size() > 1 && stem.back() == '/') stem.pop_back();
  const bool flrec = stem.size() > 6 && stem.ends_with(".flrec");
  if (flrec) stem.resize(stem.size() - 6);
  std::string number = std::to_string(k);
  const std::size_t digits = std::max<std::size_t>(3, std::to_string(n).size());
  if (number.size() < digits) number.insert(0, digits - number.size(), '0');
  return stem + "-" + number + ".flrec";
}

Status checkTakeOutputs(const RecordSettings& s, const TakeSettings& t) {
  FLAME_TRY(t.check());
  std::vector<std::string> inputs;
  for (const std::string& in : {sourceFile(s.source), s.calibration})
    if (!in.empty()) inputs.push_back(in);
  for (uint64_t k = 1; k <= t.takes; ++k) {
    const std::string out = takeName(s.out, k, t.takes);
    if (!s.overwrite && !outputIsFresh(out))
      return fail(out + ": already exists (take " + std::to_string(k) + " of " + std::to_string(t.takes) +
                  "; choose another name, remove it, or give --overwrite)");
    FLAME_TRY(checkReplaceable(out, OutputKind::Recording, inputs));
  }
  return {};
}

Result<TakesSummary> recordTakes(CaptureSource& source, Acquisition* running, const RecordSettings& settings,
                                 const TakeSettings& takes, const RecordHooks& hooks, const TakeEvents& events) {
  RecordSettings base = settings;
  if (base.source.empty()) base.source = source.info().uri;
  FLAME_TRY(base.check());
  FLAME_TRY(checkTakeOutputs(base, takes));
  using Clock = std::chrono::steady_clock;
  TakesSummary summary;
  summary.asked = takes.takes;
  const auto interval = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(takes.intervalS));
  const auto cancelled = [&] { return hooks.cancel != nullptr && hooks.cancel->load(); };
  const std::string of = " of " + std::to_string(takes.takes);
  auto start = Clock::now();
  for (uint64_t k = 1; k <= takes.takes; ++k) {
    if (k > 1) {
      const auto next = start + interval;
      const auto now = Clock::now();
      if (now > next && takes.intervalS > 0 && events.late)
        events.late(k - 1, std::chrono::duration<double>(now - next).count());
      // Until the next take's start, watching for a cancel (Ctrl-C, the studio's Cancel).
      while (!cancelled() && Clock::now() < next)
        std::this_thread::sleep_for(std::min<Clock::duration>(std::chrono::milliseconds(50), next - Clock::now()));
      if (cancelled()) {
        summary.cancelled = true;
        return summary;
      }
      start = std::max(next, now);
    }
    RecordSettings s = base;
    s.out = takeName(base.out, k, takes.takes);
    if (events.starting) events.starting(k, takes.takes, s.out);
    auto r = record(source, running, s, hooks);
    if (!r) {
      summary.ended = fail("take " + std::to_string(k) + of + ": " + r.error());
      return summary;
    }
    summary.takes.push_back(*r);
    summary.outs.push_back(s.out);
    if (events.finished) events.finished(k, takes.takes, *r);
    if (!r->ended) {
      summary.ended = fail("take " + std::to_string(k) + of + ": " + r->ended.error() + " (the take holds the " +
                           std::to_string(r->written) + " frames written before)");
      return summary;
    }
    if (cancelled()) {
      summary.cancelled = true;
      return summary;
    }
  }
  return summary;
}

Result<TakesSummary> recordTakes(const RecordSettings& settings, const TakeSettings& takes, const RecordHooks& hooks,
                                 const TakeEvents& events) {
  FLAME_TRY(settings.check());
  FLAME_TRY(checkTakeOutputs(settings, takes));  // before the camera is opened
  auto opened = openSource(settings.source, settings.sourceOptions());
  if (!opened) return std::move(opened).takeError();
  return recordTakes(**opened, nullptr, settings, takes, hooks, events);
}

}  // namespace flame::capture
