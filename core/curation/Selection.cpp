// Selection: writing and validating the selection file, and matching it against a recording.
#include "core/curation/Selection.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "capture/FileIo.h"
#include "capture/OutputPolicy.h"
#include "capture/RecordingReader.h"

namespace flame::curation {

using nlohmann::json;

namespace {

constexpr const char* kFormatName = "flame-selection";

// Checked accessors: every failure names the file and the JSON path.
class Reader {
 public:
  explicit Reader(std::string name) : name_(std::move(name)) {}

  Status object(const json& j, const std::string& where) const {
    if (!j.is_object()) return fail(name_ + ": " + where + " must be an object");
    return {};
  }
  Result<const json*> member(const json& j, const char* key, const std::string& where) const {
    if (!j.is_object() || !j.contains(key)) return fail(name_ + ": " + where + " lacks \"" + key + "\"");
    return &j.at(key);
  }
  Result<uint64_t> unsignedInt(const json& j, const char* key, const std::string& where) const {
    auto v = member(j, key, where);
    if (!v) return std::move(v).takeError();
    if (!(*v)->is_number_unsigned() && !((*v)->is_number_integer() && (*v)->get<int64_t>() >= 0))
      return fail(name_ + ": " + where + "." + key + " must be a whole number ≥ 0");
    return (*v)->get<uint64_t>();
  }
  Result<int> smallInt(const json& j, const char* key, const std::string& where, int64_t lo, int64_t hi) const {
    auto v = member(j, key, where);
    if (!v) return std::move(v).takeError();
    if (!(*v)->is_number_integer() || (*v)->get<int64_t>() < lo || (*v)->get<int64_t>() > hi)
      return fail(name_ + ": " + where + "." + key + " must be a whole number in [" + std::to_string(lo) + ", " +
                  std::to_string(hi) + "]");
    return static_cast<int>((*v)->get<int64_t>());
  }
  Result<double> number(const json& j, const char* key, const std::string& where) const {
    auto v = member(j, key, where);
    if (!v) return std::move(v).takeError();
    if (!(*v)->is_number()) return fail(name_ + ": " + where + "." + key + " must be a number");
    return (*v)->get<double>();
  }
  Result<bool> boolean(const json& j, const char* key, const std::string& where) const {
    auto v = member(j, key, where);
    if (!v) return std::move(v).takeError();
    if (!(*v)->is_boolean()) return fail(name_ + ": " + where + "." + key + " must be true or false");
    return (*v)->get<bool>();
  }
  Result<std::string> string(const json& j, const char* key, const std::string& where) const {
    auto v = member(j, key, where);
    if (!v) return std::move(v).takeError();
    if (!(*v)->is_string()) return fail(name_ + ": " + where + "." + key + " must be a string");
    return (*v)->get<std::string>();
  }
  // An optional string: absent or null reads as "".
  Result<std::string> optionalString(const json& j, const char* key, const std::string& where) const {
    if (!j.contains(key) || j.at(key).is_null()) return std::string();
    return string(j, key, where);
  }
  const std::string& name() const { return name_; }

 private:
  std::string name_;
};

template <typename T>
Status statusOf(const Result<T>& r) {
  return r ? Status() : Status(fail(r.error()));
}

json runJson(const FrameRun& r) { return {{"first_index", r.first}, {"last_index", r.last}}; }

}  // namespace

RecordingIdentity RecordingIdentity::of(const capture::RecordingReader& reader) {
  RecordingIdentity id;
  id.path = reader.path();
  id.frames = reader.size();
  id.width = reader.width();
  id.height = reader.height();
  id.startTime = reader.info().startTime;
  if (!reader.frames().empty()) {
    id.firstFrameId = reader.frames().front().info.frameId;
    id.lastFrameId = reader.frames().back().info.frameId;
  }
  return id;
}

std::size_t Selection::acceptedCount() const {
  std::size_t n = 0;
  for (const auto& f : frames) n += f.accepted();
  return n;
}

std::size_t Selection::rejectedBy(Reason r) const {
  std::size_t n = 0;
  for (const auto& f : frames)
    for (Reason x : f.reasons) n += x == r;
  return n;
}

std::string Selection::toString() const {
  json j;
  j["format"] = kFormatName;
  j["version"] = kFormatVersion;
  j["recording"] = {{"path", recording.path},
                    {"frames", recording.frames},
                    {"width", recording.width},
                    {"height", recording.height},
                    {"start_time", recording.startTime},
                    {"first_frame_id", recording.firstFrameId},
                    {"last_frame_id", recording.lastFrameId}};
  json settingsJson = settings.toJson();
  settingsJson["roi"] = roi.empty() ? json(nullptr) : json(roi);
  settingsJson["mask"] = mask.empty() ? json(nullptr) : json(mask);
  settingsJson["dark"] = dark.empty() ? json(nullptr) : json(dark);
  settingsJson["background"] = background.empty() ? json(nullptr) : json(background);
  j["settings"] = settingsJson;
  j["saturation"] = {{"flame_frames", saturation.flameFrames},       {"clipped_frames", saturation.clippedFrames},
                     {"frame_fraction", saturation.frameFraction()}, {"pixel_fraction", saturation.pixelFraction},
                     {"median_fraction", saturation.medianFraction}, {"limit", saturation.limit},
                     {"throughout", saturation.throughout}};
  json framesJson = json::array();
  for (const auto& f : frames) {
    json reasons = json::array();
    for (Reason r : f.reasons) reasons.push_back(std::string(curation::toString(r)));
    framesJson.push_back({{"index", f.index},
                          {"frame_id", f.frameId},
                          {"accepted", f.accepted()},
                          {"reasons", reasons},
                          {"plumes", f.plumes},
                          {"smoke_streaks", f.smokeStreaks},
                          {"flame_present", f.flamePresent},
                          {"area", f.area},
                          {"light", f.light},
                          {"saturated_pixels", f.saturatedPixels},
                          {"saturated_fraction", f.saturatedFraction},
                          {"bbox", {f.boundingBox.x, f.boundingBox.y, f.boundingBox.width, f.boundingBox.height}},
                          {"touches_edge", f.touchesEdge}});
  }
  j["frames"] = framesJson;
  json runsJson = json::array();
  for (const auto& r : runs) runsJson.push_back(runJson(r));
  j["runs"] = runsJson;
  if (hasSelected) {
    j["selected"] = runJson(selected);
    j["selected"]["by"] = userSelected ? "user" : "score";
  } else {
    j["selected"] = nullptr;
  }
  return j.dump(1) + "\n";
}

std::string SaturationReport::summary() const {
  char text[320];
  if (clippedFrames == 0) {
    std::snprintf(text, sizeof text, "clipping: none in the %zu flame frames", flameFrames);
    return text;
  }
  std::snprintf(text, sizeof text,
                "clipping: %.1f%% of the %zu flame frames, %.1f%% of the flame pixels (median frame %.1f%%); %s "
                "%.1f%%",
                100.0 * frameFraction(), flameFrames, 100.0 * pixelFraction, 100.0 * medianFraction,
                throughout ? "clipped throughout, so frames are rejected as saturated only above"
                           : "frames are rejected as saturated above",
                100.0 * limit);
  return text;
}

SaturationReport SaturationReport::apply(std::vector<FrameEntry>& frames, const CurationOptions& options) {
  SaturationReport r;
  r.limit = options.maxSaturatedFraction;
  std::vector<double> shares;
  long long clipped = 0, area = 0;
  std::size_t over = 0;
  for (const auto& f : frames) {
    if (!f.flamePresent) continue;
    ++r.flameFrames;
    r.clippedFrames += f.saturatedPixels > 0;
    clipped += f.saturatedPixels;
    area += f.area;
    shares.push_back(f.saturatedFraction);
    over += f.saturatedFraction > options.maxSaturatedFraction;
  }
  r.pixelFraction = area > 0 ? static_cast<double>(clipped) / static_cast<double>(area) : 0.0;
  if (!shares.empty()) {
    std::nth_element(shares.begin(), shares.begin() + static_cast<std::ptrdiff_t>(shares.size() / 2), shares.end());
    r.medianFraction = shares[shares.size() / 2];
  }
  r.throughout = 2 * over > r.flameFrames;
  if (!r.throughout) return r;
  r.limit = std::max(options.maxSaturatedFraction, kThroughoutFactor * r.medianFraction);
  for (auto& f : frames)
    if (f.saturatedFraction <= r.limit)
      f.reasons.erase(std::remove(f.reasons.begin(), f.reasons.end(), Reason::Saturated), f.reasons.end());
  return r;
}

Status Selection::save(const std::string& path) const {
  // The output policy: replaces only a JSON file, never the recording, its dark or its mask.
  FLAME_TRY(capture::checkReplaceable(path, capture::OutputKind::JsonFile, {recording.path, dark, mask}));
  return capture::writeFileAtomic(path, toString());
}

Result<Selection> Selection::load(const std::string& path) {
  auto text = capture::readBoundedFile(path, kMaxFileBytes);
  if (!text) return std::move(text).takeError();
  return fromString(*text, path);
}

Result<Selection> Selection::fromString(const std::string& text, const std::string& name) {
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return fail(name + ": not a JSON file");
  Reader rd(name);
  FLAME_TRY(rd.object(j, "the file"));
  auto format = rd.string(j, "format", "the file");
  if (!format) return std::move(format).takeError();
  if (*format != kFormatName) return fail(name + ": not a selection file (format is \"" + *format + "\")");
  auto version = rd.smallInt(j, "version", "the file", 0, 1000000);
  if (!version) return std::move(version).takeError();
  if (*version != kFormatVersion)
    return fail(name + ": selection format version " + std::to_string(*version) + " is not supported (expected " +
                std::to_string(kFormatVersion) + ")");

  Selection s;
  s.source = name;
  // recording
  auto rec = rd.member(j, "recording", "the file");
  if (!rec) return std::move(rec).takeError();
  FLAME_TRY(rd.object(**rec, "recording"));
  {
    const json& r = **rec;
    auto path = rd.string(r, "path", "recording");
    auto frames = rd.unsignedInt(r, "frames", "recording");
    auto width = rd.smallInt(r, "width", "recording", 1, 1 << 20);
    auto height = rd.smallInt(r, "height", "recording", 1, 1 << 20);
    auto start = rd.string(r, "start_time", "recording");
    auto firstId = rd.unsignedInt(r, "first_frame_id", "recording");
    auto lastId = rd.unsignedInt(r, "last_frame_id", "recording");
    for (const Status& st : {statusOf(path), statusOf(frames), statusOf(width), statusOf(height), statusOf(start),
                             statusOf(firstId), statusOf(lastId)})
      if (!st) return fail(st.error());
    s.recording = {*path, *frames, *width, *height, *start, *firstId, *lastId};
  }
  // settings
  auto settings = rd.member(j, "settings", "the file");
  if (!settings) return std::move(settings).takeError();
  auto options = CurationOptions::fromJson(**settings, name);
  if (!options) return std::move(options).takeError();
  s.settings = *options;
  {
    auto roi = rd.optionalString(**settings, "roi", "settings");
    auto mask = rd.optionalString(**settings, "mask", "settings");
    auto dark = rd.optionalString(**settings, "dark", "settings");
    auto background = rd.optionalString(**settings, "background", "settings");
    if (!background) return std::move(background).takeError();
    s.background = *background;
    if (!roi) return std::move(roi).takeError();
    if (!mask) return std::move(mask).takeError();
    if (!dark) return std::move(dark).takeError();
    s.roi = *roi;
    s.mask = *mask;
    s.dark = *dark;
    if (!s.roi.empty() && !s.mask.empty()) return fail(name + ": settings give both a roi and a mask");
    if (!s.roi.empty()) {
      auto parsed = capture::parseRoi(s.roi, "settings.roi");
      if (!parsed) return fail(name + ": " + parsed.error());
    }
  }
  // frames
  auto frames = rd.member(j, "frames", "the file");
  if (!frames) return std::move(frames).takeError();
  if (!(*frames)->is_array()) return fail(name + ": frames must be an array");
  if ((*frames)->size() != s.recording.frames)
    return fail(name + ": frames lists " + std::to_string((*frames)->size()) + " frames but recording.frames is " +
                std::to_string(s.recording.frames));
  s.frames.reserve((*frames)->size());
  for (std::size_t i = 0; i < (*frames)->size(); ++i) {
    const json& f = (**frames)[i];
    const std::string where = "frames[" + std::to_string(i) + "]";
    FLAME_TRY(rd.object(f, where));
    FrameEntry e;
    auto index = rd.unsignedInt(f, "index", where);
    if (!index) return std::move(index).takeError();
    if (*index != i)
      return fail(name + ": " + where + ".index is " + std::to_string(*index) + ", expected " + std::to_string(i));
    e.index = i;
    auto id = rd.unsignedInt(f, "frame_id", where);
    if (!id) return std::move(id).takeError();
    e.frameId = *id;
    auto accepted = rd.boolean(f, "accepted", where);
    if (!accepted) return std::move(accepted).takeError();
    auto reasons = rd.member(f, "reasons", where);
    if (!reasons) return std::move(reasons).takeError();
    if (!(*reasons)->is_array()) return fail(name + ": " + where + ".reasons must be an array");
    for (const auto& r : **reasons) {
      auto reason = r.is_string() ? parseReason(r.get<std::string>()) : std::nullopt;
      if (!reason) return fail(name + ": " + where + ".reasons holds an unknown reason " + r.dump());
      e.reasons.push_back(*reason);
    }
    if (*accepted != e.reasons.empty())
      return fail(name + ": " + where +
                  (*accepted ? " is accepted but lists reasons" : " is rejected without a reason"));
    auto plumes = rd.smallInt(f, "plumes", where, 0, 1 << 30);
    if (!plumes) return std::move(plumes).takeError();
    e.plumes = *plumes;
    // The measurements are informative; read them when present.
    if (f.contains("smoke_streaks")) {
      auto v = rd.smallInt(f, "smoke_streaks", where, 0, 1 << 30);
      if (!v) return std::move(v).takeError();
      e.smokeStreaks = *v;
    }
    if (f.contains("flame_present")) {
      auto v = rd.boolean(f, "flame_present", where);
      if (!v) return std::move(v).takeError();
      e.flamePresent = *v;
    }
    if (f.contains("area")) {
      auto v = rd.smallInt(f, "area", where, 0, std::numeric_limits<int>::max());
      if (!v) return std::move(v).takeError();
      e.area = *v;
    }
    if (f.contains("light")) {
      auto v = rd.number(f, "light", where);
      if (!v) return std::move(v).takeError();
      e.light = *v;
    }
    if (f.contains("saturated_pixels")) {
      auto v = rd.smallInt(f, "saturated_pixels", where, 0, std::numeric_limits<int>::max());
      if (!v) return std::move(v).takeError();
      e.saturatedPixels = *v;
    }
    if (f.contains("saturated_fraction")) {
      auto v = rd.number(f, "saturated_fraction", where);
      if (!v) return std::move(v).takeError();
      e.saturatedFraction = *v;
    }
    if (f.contains("bbox")) {
      const json& b = f.at("bbox");
      if (!b.is_array() || b.size() != 4) return fail(name + ": " + where + ".bbox must be [x, y, w, h]");
      int v[4];
      for (int k = 0; k < 4; ++k) {
        if (!b[k].is_number_integer() || b[k].get<int64_t>() < 0 || b[k].get<int64_t>() > (1 << 20))
          return fail(name + ": " + where + ".bbox must hold whole numbers ≥ 0");
        v[k] = static_cast<int>(b[k].get<int64_t>());
      }
      e.boundingBox = {v[0], v[1], v[2], v[3]};
    }
    if (f.contains("touches_edge")) {
      auto v = rd.boolean(f, "touches_edge", where);
      if (!v) return std::move(v).takeError();
      e.touchesEdge = *v;
    }
    s.frames.push_back(std::move(e));
  }
  if (!s.frames.empty() &&
      (s.frames.front().frameId != s.recording.firstFrameId || s.frames.back().frameId != s.recording.lastFrameId))
    return fail(name + ": the frame ids of frames do not match recording.first_frame_id/last_frame_id");

  // runs: sorted, disjoint, and clean (accepted frames with consecutive ids).
  auto readRun = [&](const json& r, const std::string& where) -> Result<FrameRun> {
    FLAME_TRY(rd.object(r, where));
    auto first = rd.unsignedInt(r, "first_index", where);
    if (!first) return std::move(first).takeError();
    auto last = rd.unsignedInt(r, "last_index", where);
    if (!last) return std::move(last).takeError();
    if (*first > *last || *last >= s.frames.size())
      return fail(name + ": " + where + " (" + std::to_string(*first) + "-" + std::to_string(*last) +
                  ") is not a range of the recording's " + std::to_string(s.frames.size()) + " frames");
    return FrameRun{static_cast<std::size_t>(*first), static_cast<std::size_t>(*last)};
  };
  auto runs = rd.member(j, "runs", "the file");
  if (!runs) return std::move(runs).takeError();
  if (!(*runs)->is_array()) return fail(name + ": runs must be an array");
  for (std::size_t k = 0; k < (*runs)->size(); ++k) {
    const std::string where = "runs[" + std::to_string(k) + "]";
    auto run = readRun((**runs)[k], where);
    if (!run) return std::move(run).takeError();
    if (!s.runs.empty() && run->first <= s.runs.back().last)
      return fail(name + ": " + where + " overlaps or precedes the run before it");
    for (std::size_t i = run->first; i <= run->last; ++i) {
      if (!s.frames[i].accepted()) return fail(name + ": " + where + " contains rejected frame " + std::to_string(i));
      if (i > run->first && s.frames[i].frameId != s.frames[i - 1].frameId + 1)
        return fail(name + ": " + where + " bridges a frame-id gap before frame " + std::to_string(i));
    }
    s.runs.push_back(*run);
  }
  // The clipping report is informative: measured again from the frames when absent.
  if (j.contains("saturation")) {
    const json& sat = j.at("saturation");
    FLAME_TRY(rd.object(sat, "saturation"));
    for (const char* key : {"flame_frames", "clipped_frames"})
      if (auto v = rd.unsignedInt(sat, key, "saturation"); !v) return std::move(v).takeError();
    for (const char* key : {"pixel_fraction", "median_fraction", "limit"})
      if (auto v = rd.number(sat, key, "saturation"); !v) return std::move(v).takeError();
    auto throughout = rd.boolean(sat, "throughout", "saturation");
    if (!throughout) return std::move(throughout).takeError();
    s.saturation.flameFrames = sat.at("flame_frames").get<uint64_t>();
    s.saturation.clippedFrames = sat.at("clipped_frames").get<uint64_t>();
    s.saturation.pixelFraction = sat.at("pixel_fraction").get<double>();
    s.saturation.medianFraction = sat.at("median_fraction").get<double>();
    s.saturation.limit = sat.at("limit").get<double>();
    s.saturation.throughout = *throughout;
    if (s.saturation.clippedFrames > s.saturation.flameFrames || s.saturation.flameFrames > s.frames.size())
      return fail(name + ": saturation.clipped_frames and flame_frames do not fit the recording's frames");
  }
  auto selected = rd.member(j, "selected", "the file");
  if (!selected) return std::move(selected).takeError();
  if ((*selected)->is_null()) {
    s.hasSelected = false;
    return s;
  }
  auto chosen = readRun(**selected, "selected");
  if (!chosen) return std::move(chosen).takeError();
  s.selected = *chosen;
  bool inside = false;
  for (const auto& r : s.runs) inside = inside || (r.contains(s.selected.first) && r.contains(s.selected.last));
  if (!inside)
    return fail(name + ": selected (" + std::to_string(s.selected.first) + "-" + std::to_string(s.selected.last) +
                ") does not lie inside one of the runs");
  if ((*selected)->contains("by")) {
    auto by = rd.string(**selected, "by", "selected");
    if (!by) return std::move(by).takeError();
    if (*by != "user" && *by != "score") return fail(name + ": selected.by must be \"user\" or \"score\"");
    s.userSelected = *by == "user";
  }
  return s;
}

Status Selection::checkMatches(const RecordingIdentity& other, const std::vector<uint64_t>& frameIds) const {
  const std::string who = source.empty() ? std::string("selection") : source;
  auto describe = [](const RecordingIdentity& r) {
    return r.path + " (" + std::to_string(r.frames) + " frames of " + std::to_string(r.width) + "x" +
           std::to_string(r.height) + ", started " + (r.startTime.empty() ? "?" : r.startTime) + ")";
  };
  const std::string mismatch =
      who + ": the selection was made for " + describe(recording) + ", not for " + describe(other);
  if (other.frames != recording.frames || other.width != recording.width || other.height != recording.height ||
      other.startTime != recording.startTime || other.firstFrameId != recording.firstFrameId ||
      other.lastFrameId != recording.lastFrameId || frameIds.size() != frames.size())
    return fail(mismatch);
  for (std::size_t i = 0; i < frames.size(); ++i)
    if (frames[i].frameId != frameIds[i])
      return fail(mismatch + ": frame " + std::to_string(i) + " has id " + std::to_string(frameIds[i]) + " there but " +
                  std::to_string(frames[i].frameId) + " here");
  return {};
}

Status Selection::checkMatches(const capture::RecordingReader& reader) const {
  std::vector<uint64_t> ids;
  ids.reserve(reader.frames().size());
  for (const auto& f : reader.frames()) ids.push_back(f.info.frameId);
  return checkMatches(RecordingIdentity::of(reader), ids);
}

Result<AnalysisRegion> Selection::region() const {
  const std::string who = source.empty() ? std::string("selection") : source;
  if (!mask.empty()) return AnalysisRegion::loadMask(mask, recording.width, recording.height);
  if (!roi.empty()) {
    auto parsed = capture::parseRoi(roi, who + ": settings.roi");
    if (!parsed) return std::move(parsed).takeError();
    return AnalysisRegion::fromRoi(*parsed, recording.width, recording.height, who + ": settings.roi");
  }
  return AnalysisRegion::whole(recording.width, recording.height);
}

}  // namespace flame::curation
