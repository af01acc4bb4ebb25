// flamectl record: record frames from any source into a .flrec, printing what was received and lost.
#include <csignal>
#include <cstdio>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include "calibration/DarkFile.h"
#include "capture/RecordingSession.h"
#include "capture/TakeSession.h"
#include "cli/Command.h"
#include "cli/Output.h"

namespace flame::cli {
namespace {

std::atomic<bool> interrupted{false};
std::atomic<int> signalSeen{0};
void onSignal(int sig) {
  signalSeen = sig;
  interrupted = true;
}

const char* signalName(int sig) {
  switch (sig) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
  }
  return "a signal";
}

struct RecordArgs {
  capture::RecordSettings s;
  std::string roi;
  double fps = 0, exposure = 0, gain = 0;
  bool haveFps = false, haveExposure = false, haveGain = false;
  std::string trigger, activation;
  double triggerRate = 0, triggerTimeout = 0;
  bool haveTrigger = false, haveTriggerRate = false, haveTriggerTimeout = false;
  bool fast = false;
  bool json = false;
  bool autoExposure = false, haveAeTarget = false, haveAeMaxFrames = false;
  double aeTarget = 0.85;
  uint64_t aeMaxFrames = 200;
  std::string incomplete = "keep";
  std::string binning, decimation;
  uint64_t takes = 1;
  double interval = 0;
  bool haveTakes = false, haveInterval = false;
};

nlohmann::json summaryJson(const RecordArgs& a, const std::string& out, const capture::RecordSummary& r);
void printSummary(const std::string& out, const capture::RecordSummary& r);

// --takes N: N whole recordings from the camera opened once, S seconds apart start to start.
int runTakes(RecordArgs& a, const GlobalOptions& g, capture::RecordHooks& hooks) {
  capture::TakeSettings t;
  t.takes = a.takes;
  t.intervalS = a.interval;
  capture::TakeEvents events;
  events.starting = [&](uint64_t k, uint64_t n, const std::string& out) {
    if (!g.quiet && !a.json)
      std::printf("take %llu of %llu: %s\n", static_cast<unsigned long long>(k), static_cast<unsigned long long>(n),
                  out.c_str());
    std::fflush(stdout);
  };
  std::vector<nlohmann::json> list;
  events.finished = [&](uint64_t k, uint64_t, const capture::RecordSummary& r) {
    const std::string out = capture::takeName(a.s.out, k, a.takes);
    if (a.json) {
      nlohmann::json j = summaryJson(a, out, r);
      j["take"] = k;
      list.push_back(std::move(j));
    } else if (!g.quiet) {
      printSummary(out, r);
      std::fflush(stdout);
    }
    if (r.rateShort())
      std::fprintf(
          stderr,
          "flamectl: warning: take %llu: %s delivered %.1f fps (%s clock), below 95%% of the %g fps requested\n",
          static_cast<unsigned long long>(k), r.source.uri.c_str(), r.measuredFps, r.fpsClock.c_str(), r.requestedFps);
  };
  events.late = [&](uint64_t k, double overS) {
    std::fprintf(stderr, "flamectl: take %llu ran %.2f s past the %g s interval; take %llu starts at once\n",
                 static_cast<unsigned long long>(k), overS, a.interval, static_cast<unsigned long long>(k + 1));
  };
  auto result = capture::recordTakes(a.s, t, hooks, events);
  if (!result) return reportError(result.error());
  const capture::TakesSummary& r = *result;
  uint64_t frames = 0, dropped = 0;
  for (const auto& take : r.takes) {
    frames += take.written;
    dropped += take.dropped();
  }
  if (a.json) {
    std::printf("%s\n", nlohmann::json(list).dump(2).c_str());
  } else if (!g.quiet) {
    std::printf("takes: %zu of %llu written (%llu frames, %llu dropped)%s\n", r.takes.size(),
                static_cast<unsigned long long>(r.asked), static_cast<unsigned long long>(frames),
                static_cast<unsigned long long>(dropped), r.cancelled ? ", stopped by a signal" : "");
    for (std::size_t i = 0; i < r.takes.size(); ++i)
      std::printf("  %s: %llu frames, %.2f s%s\n", r.outs[i].c_str(),
                  static_cast<unsigned long long>(r.takes[i].written), r.takes[i].seconds,
                  r.takes[i].ended ? "" : " (ended early)");
  }
  if (!r.ended) return reportError(r.ended.error());
  if (r.cancelled)
    return reportError(std::string("interrupted by ") + signalName(signalSeen.load()) + " after " +
                       std::to_string(r.takes.size()) + " of " + std::to_string(r.asked) +
                       " takes (each written take is whole; no further takes)");
  return kOk;
}

int runRecord(RecordArgs& a, const GlobalOptions& g) {
  if (!a.roi.empty()) {
    auto roi = capture::parseRoi(a.roi, "--roi");
    if (!roi) return reportError(roi.error(), kUsageError);
    a.s.roi = *roi;
  }
  if (a.haveFps) a.s.fps = a.fps;
  if (a.haveExposure) a.s.exposureUs = a.exposure;
  if (a.haveGain) a.s.gainDb = a.gain;
  a.s.realtime = !a.fast;
  if (a.haveTrigger) {
    auto t = capture::parseTrigger(a.trigger, "--trigger");
    if (!t) return reportError(t.error(), kUsageError);
    t->activation = a.activation;
    a.s.trigger = *t;
  } else if (!a.activation.empty()) {
    return reportError("--trigger-activation: needs --trigger LINE (the line it applies to)", kUsageError);
  }
  if (a.haveTriggerRate) {
    if (!a.s.trigger) return reportError("--trigger-rate: only with --trigger software", kUsageError);
    a.s.triggerRate = a.triggerRate;
  }
  if (a.haveTriggerTimeout) {
    if (!a.s.trigger) return reportError("--trigger-timeout: only with --trigger software or LINE", kUsageError);
    a.s.triggerTimeoutS = a.triggerTimeout;
  }
  if (!a.autoExposure && (a.haveAeTarget || a.haveAeMaxFrames))
    return reportError(std::string(a.haveAeTarget ? "--ae-target" : "--ae-max-frames") + ": needs --auto-exposure",
                       kUsageError);
  if (a.autoExposure) {
    capture::AutoExposureOptions ae;
    ae.target = a.aeTarget;
    a.s.autoExposure = ae;
    a.s.autoExposureMaxFrames = a.aeMaxFrames;
  }
  if (a.incomplete != "keep" && a.incomplete != "drop")
    return reportError("--incomplete: '" + a.incomplete + "' is neither keep nor drop", kUsageError);
  a.s.keepIncomplete = a.incomplete == "keep";
  if (!a.binning.empty()) {
    auto b = capture::parsePixelFactor(a.binning, "--binning");
    if (!b) return reportError(b.error(), kUsageError);
    a.s.binning = *b;
  }
  if (!a.decimation.empty()) {
    auto d = capture::parsePixelFactor(a.decimation, "--decimation");
    if (!d) return reportError(d.error(), kUsageError);
    a.s.decimation = *d;
  }
  if (a.haveInterval && !a.haveTakes) return reportError("--interval: needs --takes N", kUsageError);
  if (Status st = a.s.check(); !st) return reportError(st.error(), kUsageError);
  if (a.haveTakes) {
    capture::TakeSettings t{a.takes, a.interval};
    if (Status st = t.check(); !st) return reportError(st.error(), kUsageError);
    // Every take's name before the camera is opened: none is replaced without --overwrite.
    if (Status st = capture::checkTakeOutputs(a.s, t); !st) return reportError(st.error());
  }
  if (!a.haveTakes)
    if (int rc = checkOutput("--out", a.s.out, capture::OutputKind::Recording, a.s.overwrite,
                             {capture::sourceFile(a.s.source), a.s.calibration}))
      return rc;

  if (a.autoExposure && !a.s.calibration.empty()) {  // its hot pixels are no flame
    auto dark = calibration::loadDark(a.s.calibration);
    if (!dark) return reportError("--dark: " + dark.error());
    a.s.autoExposureMask = dark->hotMask;
  }

  // Ctrl-C, kill and a closed terminal each stop the recording cleanly: it is closed, and
  // recording.json says "signal" and which.
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) std::signal(sig, onSignal);
  capture::RecordHooks hooks;
  hooks.cancel = &interrupted;
  hooks.cancelReason = capture::kStopSignal;
  hooks.cancelDetail = [] { return std::string(signalName(signalSeen.load())); };
  if (a.haveTakes) return runTakes(a, g, hooks);
  Progress progress("recording", a.s.frames, g.quiet);
  hooks.progress = [&](const capture::RecordSummary& s) { progress.update(s.written); };
  auto result = capture::record(a.s, hooks);
  progress.finish();
  if (!result) return reportError(result.error());
  const capture::RecordSummary& r = *result;
  if (a.json)
    std::printf("%s\n", summaryJson(a, a.s.out, r).dump(2).c_str());
  else if (!g.quiet)
    printSummary(a.s.out, r);
  if (r.rateShort())
    std::fprintf(stderr, "flamectl: warning: %s delivered %.1f fps (%s clock), below 95%% of the %g fps requested\n",
                 r.source.uri.c_str(), r.measuredFps, r.fpsClock.c_str(), r.requestedFps);
  if (!r.ended)
    return reportError(r.ended.error() + " (the recording holds the " + std::to_string(r.written) +
                       " frames written before)");
  if (interrupted && r.stopReason == capture::kStopSignal)
    return reportError(std::string("interrupted by ") + signalName(signalSeen.load()) + " (the recording holds " +
                       std::to_string(r.written) + " frames)");
  return kOk;
}

nlohmann::json summaryJson(const RecordArgs& a, const std::string& out, const capture::RecordSummary& r) {
  const auto& st = r.sourceStats;
  nlohmann::json j = {{"out", out},
                      {"source", r.source.uri},
                      {"pixel_format", r.source.pixelFormat},
                      {"bit_depth", r.source.bitDepth},
                      {"width", r.source.width},
                      {"height", r.source.height},
                      {"binning", {{"h", r.source.binning.h}, {"v", r.source.binning.v}}},
                      {"decimation", {{"h", r.source.decimation.h}, {"v", r.source.decimation.v}}},
                      {"received", r.received},
                      {"written", r.written},
                      {"dropped", r.dropped()},
                      {"dropped_transport", st.droppedTransport},
                      {"dropped_pipeline", st.droppedPipeline},
                      {"dropped_recorder", r.recorderDrops},
                      {"dropped_incomplete", r.incompleteDropped},
                      {"incomplete", r.incomplete},
                      {"incomplete_frames", a.incomplete},
                      {"underruns", st.underruns},
                      {"resent_packets", st.resentPackets},
                      {"fps_requested", r.requestedFps},
                      {"fps_measured", r.measuredFps > 0 ? nlohmann::json(r.measuredFps) : nlohmann::json(nullptr)},
                      {"fps_clock", r.fpsClock.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.fpsClock)},
                      {"trigger", r.trigger.describe()},
                      {"seconds", r.seconds},
                      {"bytes", r.bytes},
                      {"stop_reason", r.stopReason},
                      {"ok", r.ended.ok()}};
  if (!r.stopDetail.empty()) j["stop_detail"] = r.stopDetail;
  if (r.autoExposure.used)
    j["auto_exposure"] = {{"state", r.autoExposure.state},
                          {"frames_needed", r.autoExposure.framesNeeded},
                          {"exposure_us", r.autoExposure.exposureUs},
                          {"gain_db", r.autoExposure.gainDb},
                          {"peak", r.autoExposure.peak},
                          {"target", r.autoExposure.target}};
  if (!r.ended) j["error"] = r.ended.error();
  if (r.trigger.mode == capture::TriggerMode::Software)
    j["triggers"] = {{"rate", r.triggerRate},
                     {"sent", r.triggers.sent},
                     {"answered", r.triggers.answered},
                     {"missed", r.triggers.missed}};
  return j;
}

void printSummary(const std::string& out, const capture::RecordSummary& r) {
  const auto& st = r.sourceStats;
  const std::string formatNote = r.pixelFormatOnly     ? "the only one the source offers"
                                 : r.pixelFormatChosen ? "the deepest the camera offers"
                                                       : "as asked";
  std::printf("recorded %s from %s\n", out.c_str(), r.source.uri.c_str());
  std::printf("pixel format %s, %d-bit (%s)\n", r.source.pixelFormat.c_str(), r.source.bitDepth, formatNote.c_str());
  if (!r.source.binning.off() || !r.source.decimation.off())
    std::printf("frame %dx%d: binning %s, decimation %s (as the camera read them back)\n", r.source.width,
                r.source.height, r.source.binning.toString().c_str(), r.source.decimation.toString().c_str());
  if (r.autoExposure.used)
    std::printf(
        "auto exposure: %s after %llu frames: exposure %.0f us, gain %g dB (peak %.3f of full scale, target "
        "%g), held for the recording\n",
        r.autoExposure.state.c_str(), static_cast<unsigned long long>(r.autoExposure.framesNeeded),
        r.autoExposure.exposureUs, r.autoExposure.gainDb, r.autoExposure.peak, r.autoExposure.target);
  std::printf(
      "received %llu, written %llu, dropped %llu (transport %llu, pipeline %llu, recorder %llu, incomplete %llu%s), "
      "incomplete %llu kept\n",
      static_cast<unsigned long long>(r.received), static_cast<unsigned long long>(r.written),
      static_cast<unsigned long long>(r.dropped()), static_cast<unsigned long long>(st.droppedTransport),
      static_cast<unsigned long long>(st.droppedPipeline), static_cast<unsigned long long>(r.recorderDrops),
      static_cast<unsigned long long>(r.incompleteDropped),
      r.trigger.mode == capture::TriggerMode::Software
          ? (", missed triggers " + std::to_string(r.triggers.missed)).c_str()
          : "",
      static_cast<unsigned long long>(r.incomplete));
  if (r.trigger.mode == capture::TriggerMode::Software)
    std::printf("trigger software: %llu sent at %g Hz, %llu answered by a frame, %llu missed\n",
                static_cast<unsigned long long>(r.triggers.sent), r.triggerRate,
                static_cast<unsigned long long>(r.triggers.answered),
                static_cast<unsigned long long>(r.triggers.missed));
  else if (r.trigger.mode == capture::TriggerMode::External)
    std::printf("trigger %s: frames started by the line\n", r.trigger.describe().c_str());
  if (r.measuredFps > 0)
    std::printf("%.1f fps measured (%s clock), %g fps requested\n", r.measuredFps, r.fpsClock.c_str(), r.requestedFps);
  std::printf("%.2f s, %.1f MB/s\n", r.seconds, r.seconds > 0 ? static_cast<double>(r.bytes) / 1e6 / r.seconds : 0.0);
}

const bool registered = registerCommand(
    {"record", "Record frames from a camera, the demo camera or a replay into NAME.flrec", 20,
     [](CLI::App& app, const GlobalOptions& g) -> std::function<int()> {
       auto a = std::make_shared<RecordArgs>();
       app.add_option("--source", a->s.source,
                      "aravis:ID | v4l2:/dev/videoN | libcamera:ID | fake:NAME[?recording=PATH] | replay:PATH")
           ->required();
       app.add_option("--frames", a->s.frames, "Stop after N frames");
       app.add_option("--seconds", a->s.seconds, "Stop after S seconds");
       app.add_option("--out", a->s.out, "Output recording NAME.flrec")->required();
       app.add_option("--fps", a->fps, "Frame rate to set (a warning when the camera delivers under 95 % of it)")
           ->each([a](const std::string&) { a->haveFps = true; });
       app.add_option("--exposure-us", a->exposure, "Exposure time to set (µs)")->each([a](const std::string&) {
         a->haveExposure = true;
       });
       app.add_option("--gain-db", a->gain, "Gain to set (dB)")->each([a](const std::string&) { a->haveGain = true; });
       app.add_flag("--auto-exposure", a->autoExposure,
                    "Before recording, set exposure (then gain) so that the flame's peak sits at --ae-target of full "
                    "scale with no flame pixel saturated; held for the whole recording (hot pixels of --dark ignored)");
       app.add_option("--ae-target", a->aeTarget, "Auto exposure: the flame's peak, fraction of full scale in (0, 1)")
           ->capture_default_str()
           ->each([a](const std::string&) { a->haveAeTarget = true; });
       app.add_option("--ae-max-frames", a->aeMaxFrames,
                      "Auto exposure: frames it may take to settle (converged or at a limit); else nothing is recorded")
           ->capture_default_str()
           ->each([a](const std::string&) { a->haveAeMaxFrames = true; });
       app.add_option("--roi", a->roi, "Sensor region x,y,w,h (in the pixels after --binning and --decimation)");
       app.add_option("--binning", a->binning,
                      "HxV (2x2, 2x1) or N: the camera combines HxV sensor pixels into one (its BinningHorizontal/"
                      "Vertical, checked against their range and read back); the region keeps its place on the "
                      "sensor, the frames get smaller");
       app.add_option("--decimation", a->decimation,
                      "HxV or N: the camera keeps every H-th column and V-th row (DecimationHorizontal/Vertical)");
       app.add_option("--takes", a->takes,
                      "Record N takes into NAME-001.flrec … NAME-N.flrec (each a whole recording) from the camera "
                      "opened once; every name is checked before the first take")
           ->each([a](const std::string&) { a->haveTakes = true; });
       app.add_option("--interval", a->interval,
                      "With --takes: seconds from the start of one take to the start of the next (default 0: at once; "
                      "a take that lasts longer starts the next at once, with a warning)")
           ->each([a](const std::string&) { a->haveInterval = true; });
       app.add_option("--pixel-format", a->s.pixelFormat,
                      "Pixel format (Mono12p, Mono16, Y12P, …); default: the deepest the camera offers, packed where "
                      "that saves bandwidth");
       app.add_option("--trigger", a->trigger,
                      "What starts a frame: free-run, software (flamectl sends the triggers) or a trigger line the "
                      "camera lists in TriggerSource (Line0, Line1, …); default: free-run")
           ->each([a](const std::string&) { a->haveTrigger = true; });
       app.add_option("--trigger-activation", a->activation,
                      "With --trigger LINE: RisingEdge, FallingEdge, … as the camera's TriggerActivation offers");
       app.add_option("--trigger-rate", a->triggerRate,
                      "With --trigger software: triggers a second (default: --fps, else the camera's rate); with "
                      "--frames N, N triggers are sent, and one with no frame within --trigger-timeout counts as "
                      "dropped")
           ->each([a](const std::string&) { a->haveTriggerRate = true; });
       app.add_option("--trigger-timeout", a->triggerTimeout,
                      "Seconds in (0, 3600]. --trigger software: how long a trigger may go unanswered before it "
                      "counts as missed (default 1). --trigger LINE: no frame for this long stops the recording, "
                      "kept whole, with stop_reason trigger_timeout and exit 1 (default: wait for the frames)")
           ->each([a](const std::string&) { a->haveTriggerTimeout = true; });
       app.add_option("--incomplete", a->incomplete,
                      "Frames that arrived in part: keep (recorded with their missing lines; the default) or drop");
       app.add_option("--dark", a->s.calibration, "Dark calibration to note in recording.json");
       app.add_flag("--deflate", a->s.deflate, "Compress pages with deflate");
       app.add_option("--sync-seconds", a->s.syncSeconds,
                      "Flush the frames to the disk every S seconds, so a power cut loses at most that much (0: not "
                      "by time)")
           ->capture_default_str();
       app.add_option("--sync-frames", a->s.syncFrames,
                      "Also flush every N pages, whichever of the two comes first (0: not by count)")
           ->capture_default_str();
       app.add_flag("--overwrite", a->s.overwrite, "Replace OUT if it is a recording (anything else is refused)");
       app.add_flag("--fast", a->fast, "Replays: as fast as the disk takes frames instead of at the recorded rate");
       app.add_flag("--json", a->json, "Print the counters as JSON");
       return [a, &g] { return runRecord(*a, g); };
     }});

}  // namespace
}  // namespace flame::cli
