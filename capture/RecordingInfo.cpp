// RecordingInfo and FrameRecord to and from JSON, validating every key a reader depends on.
#include "capture/RecordingInfo.h"

#include <chrono>
#include <cmath>
#include <ctime>

#include <nlohmann/json.hpp>

#include "capture/Limits.h"

namespace flame::capture {

using nlohmann::json;

namespace {

// Typed lookups that turn a missing or mistyped key into an error naming the file and key.
template <typename T>
bool get(const json& j, const char* key, T& out, std::string& err, const std::string& where, bool required = true) {
  auto it = j.find(key);
  if (it == j.end() || it->is_null()) {
    if (required) err = where + ": missing key '" + key + "'";
    return !required;
  }
  if constexpr (std::is_same_v<T, std::string>) {
    if (!it->is_string()) {
      err = where + ": key '" + key + "' must be a string";
      return false;
    }
  } else if constexpr (std::is_same_v<T, bool>) {
    if (!it->is_boolean()) {
      err = where + ": key '" + key + "' must be true or false";
      return false;
    }
  } else if constexpr (std::is_integral_v<T>) {
    if (!it->is_number_integer()) {
      err = where + ": key '" + key + "' must be a whole number";
      return false;
    }
    if constexpr (std::is_unsigned_v<T>) {
      if (it->is_number_unsigned() == false && it->template get<int64_t>() < 0) {
        err = where + ": key '" + key + "' must not be negative";
        return false;
      }
    }
  } else {
    if (!it->is_number()) {
      err = where + ": key '" + key + "' must be a number";
      return false;
    }
  }
  out = it->template get<T>();
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(out)) {
      err = where + ": key '" + key + "' must be finite";
      return false;
    }
  }
  return true;
}

}  // namespace

json RecordingInfo::toJson() const {
  json j;
  j["format_version"] = formatVersion;
  j["source"] = {{"backend", backend}, {"device_id", deviceId}, {"model", model}, {"serial", serial}};
  j["pixel_format"] = pixelFormat;
  j["bit_depth"] = bitDepth;
  j["width"] = width;
  j["height"] = height;
  j["roi"] = {roi.x, roi.y, roi.width, roi.height};
  j["binning"] = {{"h", binning.h}, {"v", binning.v}};
  j["decimation"] = {{"h", decimation.h}, {"v", decimation.v}};
  j["fps"] = fps;
  j["fps_measured"] = fpsMeasured > 0 ? json(fpsMeasured) : json(nullptr);
  j["fps_clock"] = fpsClock.empty() ? json(nullptr) : json(fpsClock);
  j["start_time"] = startTime;
  j["calibration"] = calibration.empty() ? json(nullptr) : json(calibration);
  j["compression"] = compression;
  j["frames_received"] = framesReceived;
  j["frames_dropped"] = framesDropped;
  j["frames_written"] = framesWritten;
  j["frames_incomplete"] = framesIncomplete;
  j["incomplete_frames"] = incompleteFrames;
  if (trigger) {
    const TriggerSettings& t = trigger->settings;
    json tj = {{"mode", std::string(toString(t.mode))},
               {"line", t.line.empty() ? json(nullptr) : json(t.line)},
               {"activation", t.activation.empty() ? json(nullptr) : json(t.activation)}};
    if (t.mode == TriggerMode::Software) {
      tj["rate"] = trigger->rate;
      tj["sent"] = trigger->sent;
      tj["missed"] = trigger->missed;
    }
    j["trigger"] = tj;
  }
  j["complete"] = complete;
  if (!stopReason.empty()) j["stop_reason"] = stopReason;
  if (!stopDetail.empty()) j["stop_detail"] = stopDetail;
  if (autoExposure.used)
    j["auto_exposure"] = {{"target", autoExposure.target},
                          {"state", autoExposure.state},
                          {"frames_needed", autoExposure.framesNeeded},
                          {"frames_seen", autoExposure.framesSeen},
                          {"peak", autoExposure.peak},
                          {"exposure_us", autoExposure.exposureUs},
                          {"gain_db", autoExposure.gainDb}};
  return j;
}

bool RecordingInfo::endedEarly() const {
  return !stopReason.empty() && stopReason != kStopFrameCount && stopReason != kStopDuration &&
         stopReason != kStopEndOfInput && stopReason != kStopTriggersSent;
}

Result<RecordingInfo> RecordingInfo::fromJson(const json& j, const std::string& file) {
  RecordingInfo r;
  std::string err;
  if (!j.is_object()) return fail(file + ": not a JSON object");
  if (!get(j, "format_version", r.formatVersion, err, file)) return fail(err);
  if (r.formatVersion != kRecordingFormatVersion)
    return fail(file + ": unknown format_version " + std::to_string(r.formatVersion) + " (this build reads " +
                std::to_string(kRecordingFormatVersion) + ")");
  auto src = j.find("source");
  if (src == j.end() || !src->is_object()) return fail(file + ": missing object 'source'");
  if (!get(*src, "backend", r.backend, err, file + " source") ||
      !get(*src, "device_id", r.deviceId, err, file + " source", false) ||
      !get(*src, "model", r.model, err, file + " source", false) ||
      !get(*src, "serial", r.serial, err, file + " source", false))
    return fail(err);
  if (!get(j, "pixel_format", r.pixelFormat, err, file, false) || !get(j, "bit_depth", r.bitDepth, err, file) ||
      !get(j, "width", r.width, err, file) || !get(j, "height", r.height, err, file) ||
      !get(j, "fps", r.fps, err, file) || !get(j, "start_time", r.startTime, err, file, false) ||
      !get(j, "calibration", r.calibration, err, file, false) ||
      !get(j, "compression", r.compression, err, file, false) ||
      !get(j, "frames_received", r.framesReceived, err, file) ||
      !get(j, "frames_dropped", r.framesDropped, err, file) || !get(j, "frames_written", r.framesWritten, err, file) ||
      !get(j, "complete", r.complete, err, file) || !get(j, "stop_reason", r.stopReason, err, file, false) ||
      !get(j, "stop_detail", r.stopDetail, err, file, false) ||
      !get(j, "fps_measured", r.fpsMeasured, err, file, false) || !get(j, "fps_clock", r.fpsClock, err, file, false) ||
      !get(j, "frames_incomplete", r.framesIncomplete, err, file, false) ||
      !get(j, "incomplete_frames", r.incompleteFrames, err, file, false))
    return fail(err);
  if (auto ae = j.find("auto_exposure"); ae != j.end() && !ae->is_null()) {
    if (!ae->is_object()) return fail(file + ": auto_exposure must be an object");
    AutoExposureNote& n = r.autoExposure;
    n.used = true;
    const std::string where = file + " auto_exposure";
    if (!get(*ae, "target", n.target, err, where) || !get(*ae, "state", n.state, err, where) ||
        !get(*ae, "frames_needed", n.framesNeeded, err, where) ||
        !get(*ae, "frames_seen", n.framesSeen, err, where, false) || !get(*ae, "peak", n.peak, err, where, false) ||
        !get(*ae, "exposure_us", n.exposureUs, err, where) || !get(*ae, "gain_db", n.gainDb, err, where))
      return fail(err);
  }
  if (r.fpsMeasured < 0 || r.fpsMeasured > kMaxFps) return fail(file + ": fps_measured out of range");
  if (!r.fpsClock.empty() && r.fpsClock != "device" && r.fpsClock != "host")
    return fail(file + ": unknown fps_clock '" + r.fpsClock + "' (device or host)");
  if (r.incompleteFrames != "keep" && r.incompleteFrames != "drop")
    return fail(file + ": unknown incomplete_frames '" + r.incompleteFrames + "' (keep or drop)");
  for (const auto& [key, factor] :
       {std::pair<const char*, PixelFactor*>{"binning", &r.binning}, {"decimation", &r.decimation}}) {
    auto f = j.find(key);
    if (f == j.end() || f->is_null()) continue;  // written before the field existed: off
    const std::string where = file + " " + key;
    if (!f->is_object() || !get(*f, "h", factor->h, err, where) || !get(*f, "v", factor->v, err, where))
      return fail(err.empty() ? where + ": must be {\"h\": H, \"v\": V}" : err);
    if (factor->h < 1 || factor->v < 1 || factor->h > 64 || factor->v > 64)
      return fail(where + ": " + factor->toString() + ": each factor must lie in 1..64");
  }
  if (auto t = j.find("trigger"); t != j.end() && !t->is_null()) {
    if (!t->is_object()) return fail(file + ": 'trigger' must be an object");
    TriggerRecord tr;
    std::string mode;
    const std::string where = file + " trigger";
    if (!get(*t, "mode", mode, err, where) || !get(*t, "line", tr.settings.line, err, where, false) ||
        !get(*t, "activation", tr.settings.activation, err, where, false) ||
        !get(*t, "rate", tr.rate, err, where, false) || !get(*t, "sent", tr.sent, err, where, false) ||
        !get(*t, "missed", tr.missed, err, where, false))
      return fail(err);
    if (mode == "free-run") {
      tr.settings.mode = TriggerMode::FreeRun;
    } else if (mode == "software") {
      tr.settings.mode = TriggerMode::Software;
    } else if (mode == "external") {
      tr.settings.mode = TriggerMode::External;
    } else {
      return fail(where + ": unknown mode '" + mode + "' (free-run, software or external)");
    }
    if (!(tr.rate >= 0 && tr.rate <= kMaxFps)) return fail(where + ": rate out of range");
    if (tr.missed > tr.sent)
      return fail(where + ": missed " + std::to_string(tr.missed) + " is more than sent " + std::to_string(tr.sent));
    r.trigger = tr;
  }
  if (!isSupportedBitDepth(r.bitDepth))
    return fail(file + ": unsupported bit_depth " + std::to_string(r.bitDepth) + " (8, 10, 12 or 16)");
  if (r.width <= 0 || r.height <= 0 || r.width > 65535 || r.height > 65535)
    return fail(file + ": width and height must lie in 1..65535");
  if (!framePixelsOk(r.width, r.height)) return fail(file + ": width x height " + framePixelsError(r.width, r.height));
  if (r.fps < 0 || r.fps > kMaxFps) return fail(file + ": fps out of range");
  // A closed recording's counters agree with each other (an interrupted one keeps those of its last
  // checkpoint, which may trail the pages).
  if (r.complete && r.framesReceived < r.framesWritten)
    return fail(file + ": frames_received " + std::to_string(r.framesReceived) + " is fewer than frames_written " +
                std::to_string(r.framesWritten));
  if (r.framesIncomplete > r.framesWritten)
    return fail(file + ": frames_incomplete " + std::to_string(r.framesIncomplete) + " is more than frames_written " +
                std::to_string(r.framesWritten));
  if (r.compression != "none" && r.compression != "deflate")
    return fail(file + ": unknown compression '" + r.compression + "' (none or deflate)");
  auto roi = j.find("roi");
  if (roi != j.end() && !roi->is_null()) {
    if (!roi->is_array() || roi->size() != 4) return fail(file + ": 'roi' must be [x, y, width, height]");
    for (const auto& v : *roi)
      if (!v.is_number_integer() || v.get<int64_t>() < 0 || v.get<int64_t>() > 65535)
        return fail(file + ": 'roi' values must be whole numbers in 0..65535");
    r.roi = Roi{(*roi)[0].get<int>(), (*roi)[1].get<int>(), (*roi)[2].get<int>(), (*roi)[3].get<int>()};
    // The pages are the ROI's pixels: a region of another size contradicts width and height.
    if (!r.roi.empty() && (r.roi.width != r.width || r.roi.height != r.height))
      return fail(file + ": roi " + r.roi.toString() + " is " + std::to_string(r.roi.width) + "x" +
                  std::to_string(r.roi.height) + " but width and height say " + std::to_string(r.width) + "x" +
                  std::to_string(r.height));
  }
  return r;
}

void FrameRateMeter::add(const FrameInfo& info) {
  if (n_ == 0) {
    firstDevice_ = lastDevice_ = info.deviceTimestampNs;
    firstHost_ = lastHost_ = info.hostTimestampNs;
    deviceOk_ = info.deviceTimestampNs >= 0;  // a camera clock may start at 0
  } else {
    if (info.deviceTimestampNs <= lastDevice_) deviceOk_ = false;
    lastDevice_ = info.deviceTimestampNs;
    lastHost_ = info.hostTimestampNs;
  }
  ++n_;
}

double FrameRateMeter::fps() const {
  if (n_ < 2) return 0.0;
  const int64_t span = deviceOk_ ? lastDevice_ - firstDevice_ : lastHost_ - firstHost_;
  if (span <= 0) return 0.0;
  return static_cast<double>(n_ - 1) * 1e9 / static_cast<double>(span);
}

std::string FrameRateMeter::clock() const {
  if (fps() <= 0.0) return std::string();
  return deviceOk_ ? "device" : "host";
}

json FrameRecord::toJson() const {
  json j{{"index", index},
         {"frame_id", info.frameId},
         {"device_ts_ns", info.deviceTimestampNs},
         {"host_ts_ns", info.hostTimestampNs},
         {"exposure_us", info.exposureUs},
         {"gain_db", info.gainDb},
         {"bit_depth", info.bitDepth},
         {"status", std::string(toString(info.status))}};
  // Only frames that arrived in part carry these, so that whole recordings stay as they were.
  if (info.status != FrameStatus::Complete || info.missingLines > 0) j["missing_lines"] = info.missingLines;
  if (!info.missingRows.empty()) {
    json rows = json::array();
    for (int i = 0; i < info.missingRows.count; ++i)
      rows.push_back({info.missingRows.ranges[i][0], info.missingRows.ranges[i][1]});
    j["missing_rows"] = std::move(rows);
  }
  return j;
}

Result<FrameRecord> FrameRecord::fromJson(const json& j, const std::string& where) {
  FrameRecord r;
  std::string err, status;
  if (!j.is_object()) return fail(where + ": not a JSON object");
  if (!get(j, "index", r.index, err, where) || !get(j, "frame_id", r.info.frameId, err, where) ||
      !get(j, "device_ts_ns", r.info.deviceTimestampNs, err, where) ||
      !get(j, "host_ts_ns", r.info.hostTimestampNs, err, where) ||
      !get(j, "exposure_us", r.info.exposureUs, err, where) || !get(j, "gain_db", r.info.gainDb, err, where) ||
      !get(j, "bit_depth", r.info.bitDepth, err, where) || !get(j, "status", status, err, where))
    return fail(err);
  if (!isSupportedBitDepth(r.info.bitDepth))
    return fail(where + ": unsupported bit_depth " + std::to_string(r.info.bitDepth));
  if (!parseFrameStatus(status, r.info.status))
    return fail(where + ": unknown status '" + status + "' (complete, incomplete or corrupt)");
  if (!get(j, "missing_lines", r.info.missingLines, err, where, false)) return fail(err);
  if (auto rows = j.find("missing_rows"); rows != j.end() && !rows->is_null()) {
    if (!rows->is_array() || rows->size() > static_cast<std::size_t>(MissingRows::kMaxRanges))
      return fail(where + ": 'missing_rows' must be a list of at most " + std::to_string(MissingRows::kMaxRanges) +
                  " [first, last] row ranges");
    for (const auto& range : *rows) {
      if (!range.is_array() || range.size() != 2 || !range[0].is_number_unsigned() || !range[1].is_number_unsigned() ||
          range[0].get<uint64_t>() > range[1].get<uint64_t>() || range[1].get<uint64_t>() > 65535)
        return fail(where + ": 'missing_rows' entries must be [first, last] with first <= last <= 65535");
      const int count = r.info.missingRows.count;
      r.info.missingRows.ranges[count] = {range[0].get<uint16_t>(), range[1].get<uint16_t>()};
      r.info.missingRows.count = count + 1;
    }
  }
  return r;
}

std::string isoTimeNow() {
  auto now = std::chrono::system_clock::now();
  auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count();
  std::time_t secs = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms % 1000));
  return buf;
}

}  // namespace flame::capture
