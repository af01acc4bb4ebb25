// flamectl info: what a recording (or any frame input) holds — frames, size, depth, rate, drops, duration.
#include <algorithm>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "capture/FrameSequence.h"
#include "capture/RecordingReader.h"
#include "cli/Command.h"
#include "cli/Output.h"

namespace flame::cli {
namespace {

struct InfoArgs {
  std::string input;
  bool json = false;
};

int runInfo(const InfoArgs& a) {
  auto seq = capture::FrameSequence::open(a.input);
  if (!seq) return reportError(seq.error());
  const capture::FrameSequence& s = **seq;
  nlohmann::json j;
  j["path"] = s.path();
  j["frames"] = s.size();
  j["width"] = s.width();
  j["height"] = s.height();
  j["bit_depth"] = s.bitDepth();
  j["fps"] = s.fps();
  double duration = s.fps() > 0 ? static_cast<double>(s.size()) / s.fps() : 0.0;
  if (const auto* rec = dynamic_cast<const capture::RecordingReader*>(&s)) {
    const auto& info = rec->info();
    const auto& frames = rec->frames();
    j["kind"] = "recording";
    j["source"] = {
        {"backend", info.backend}, {"device_id", info.deviceId}, {"model", info.model}, {"serial", info.serial}};
    j["start_time"] = info.startTime;
    j["pixel_format"] = info.pixelFormat;
    j["fps_requested"] = info.fps;
    j["fps_measured"] = info.fpsMeasured > 0 ? nlohmann::json(info.fpsMeasured) : nlohmann::json(nullptr);
    j["fps_clock"] = info.fpsClock.empty() ? nlohmann::json(nullptr) : nlohmann::json(info.fpsClock);
    j["incomplete_frames"] = info.incompleteFrames;
    // A recording never closed holds the counters of the writer's last checkpoint (about a second
    // old): what was written is what is readable, and at least that many frames were received.
    const bool interrupted = rec->interrupted();
    j["frames_received"] = interrupted ? std::max<uint64_t>(info.framesReceived, s.size()) : info.framesReceived;
    j["frames_dropped"] = info.framesDropped;
    j["frames_written"] = interrupted ? static_cast<uint64_t>(s.size()) : info.framesWritten;
    j["frame_id_gaps"] = rec->frameIdGaps();
    j["complete"] = info.complete;
    j["interrupted"] = interrupted;
    if (!info.stopReason.empty()) j["stop_reason"] = info.stopReason;
    if (!info.stopDetail.empty()) j["stop_detail"] = info.stopDetail;
    j["ended_early"] = interrupted || info.endedEarly();
    if (!info.calibration.empty()) j["calibration"] = info.calibration;
    j["binning"] = {{"h", info.binning.h}, {"v", info.binning.v}};
    j["decimation"] = {{"h", info.decimation.h}, {"v", info.decimation.v}};
    if (info.trigger) {
      const capture::TriggerRecord& t = *info.trigger;
      j["trigger"] = {{"mode", std::string(capture::toString(t.settings.mode))}, {"describe", t.settings.describe()}};
      if (t.settings.mode == capture::TriggerMode::Software)
        j["trigger"].update({{"rate", t.rate}, {"sent", t.sent}, {"missed", t.missed}});
    }
    uint64_t incomplete = 0, missingLines = 0;
    for (const auto& f : frames) {
      incomplete += f.info.status != capture::FrameStatus::Complete;
      missingLines += f.info.missingLines;
    }
    j["frames_incomplete"] = incomplete;
    j["missing_lines"] = missingLines;
    if (!frames.empty()) {
      j["first_frame_id"] = frames.front().info.frameId;
      j["last_frame_id"] = frames.back().info.frameId;
      const int64_t t0 = frames.front().info.deviceTimestampNs, t1 = frames.back().info.deviceTimestampNs;
      const double rate = info.fpsMeasured > 0 ? info.fpsMeasured : info.fps;
      if (t1 > t0 && rate > 0) duration = static_cast<double>(t1 - t0) * 1e-9 + 1.0 / rate;
    }
  } else {
    j["kind"] = "file";
  }
  j["duration_s"] = duration;
  if (a.json) {
    std::printf("%s\n", j.dump(2).c_str());
    return kOk;
  }
  std::printf("%-10s %s\n", "path", s.path().c_str());
  std::printf("%-10s %zu\n", "frames", s.size());
  std::printf("%-10s %dx%d, %d-bit\n", "size", s.width(), s.height(), s.bitDepth());
  if (j["kind"] == "recording" && !j["fps_measured"].is_null())
    std::printf("%-10s %.2f measured (%s clock), %g requested\n", "fps", j["fps_measured"].get<double>(),
                j["fps_clock"].get<std::string>().c_str(), j["fps_requested"].get<double>());
  else
    std::printf("%-10s %g%s\n", "fps", s.fps(), j["kind"] == "recording" ? " requested (not measured)" : "");
  std::printf("%-10s %.3f s\n", "duration", duration);
  if (j["kind"] == "recording") {
    std::printf("%-10s %s %s\n", "source", j["source"]["backend"].get<std::string>().c_str(),
                j["source"]["device_id"].get<std::string>().c_str());
    std::printf("%-10s %s\n", "started", j["start_time"].get<std::string>().c_str());
    std::printf("%-10s %s\n", "format", j["pixel_format"].get<std::string>().c_str());
    std::printf("%-10s binning %dx%d, decimation %dx%d\n", "sensor", j["binning"]["h"].get<int>(),
                j["binning"]["v"].get<int>(), j["decimation"]["h"].get<int>(), j["decimation"]["v"].get<int>());
    const bool interrupted = j["interrupted"].get<bool>();
    std::printf("%-10s received %s%llu, written %llu, dropped %s%llu, frame-id gaps %llu, incomplete %llu (%s)\n",
                "counters", interrupted ? "at least " : "",
                static_cast<unsigned long long>(j["frames_received"].get<uint64_t>()),
                static_cast<unsigned long long>(j["frames_written"].get<uint64_t>()), interrupted ? "at least " : "",
                static_cast<unsigned long long>(j["frames_dropped"].get<uint64_t>()),
                static_cast<unsigned long long>(j["frame_id_gaps"].get<uint64_t>()),
                static_cast<unsigned long long>(j["frames_incomplete"].get<uint64_t>()),
                j["incomplete_frames"].get<std::string>() == "drop"
                    ? "dropped when they arrived"
                    : ("kept, " + std::to_string(j["missing_lines"].get<uint64_t>()) + " lines missing").c_str());
    if (j.contains("trigger")) {
      const auto& t = j["trigger"];
      if (t["mode"] == "software")
        std::printf("%-10s software at %g Hz: %llu sent, %llu missed (counted as dropped)\n", "trigger",
                    t["rate"].get<double>(), static_cast<unsigned long long>(t["sent"].get<uint64_t>()),
                    static_cast<unsigned long long>(t["missed"].get<uint64_t>()));
      else
        std::printf("%-10s %s\n", "trigger", t["describe"].get<std::string>().c_str());
    }
    const std::string reason = j.value("stop_reason", std::string());
    const std::string detail = j.value("stop_detail", std::string());
    if (interrupted)
      std::printf("%-10s interrupted: the writer never closed it; %zu whole frames are readable\n", "state", s.size());
    else if (j["ended_early"].get<bool>())
      std::printf("%-10s ended early: %s%s\n", "state", reason.c_str(),
                  detail.empty() ? "" : (" (" + detail + ")").c_str());
    else
      std::printf("%-10s complete%s\n", "state", reason.empty() ? "" : (" (" + reason + ")").c_str());
  }
  return kOk;
}

const bool registered =
    registerCommand({"info", "Show what a recording, TIFF stack, image folder or video holds", 10,
                     [](CLI::App& app, const GlobalOptions&) -> std::function<int()> {
                       auto a = std::make_shared<InfoArgs>();
                       app.add_option("input", a->input, "NAME.flrec, TIFF stack, image folder or video")->required();
                       app.add_flag("--json", a->json, "Print JSON instead of a table");
                       return [a] { return runInfo(*a); };
                     }});

}  // namespace
}  // namespace flame::cli
