// ModelFile: the .flmodel folder — JSON configuration, float32 TIFF images, the parameter CSV — with full validation.
#include "core/model/ModelFile.h"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "capture/FileIo.h"
#include "capture/Limits.h"
#include "capture/OutputPolicy.h"
#include "capture/TiffFile.h"

namespace flame::model {

namespace fs = std::filesystem;

namespace {

/// A text file of the model, bounded: a FIFO, a device or a folder is refused without being read.
Result<std::string> slurp(const std::string& file, std::size_t maxBytes) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(file, ec))) return fail(file + ": missing or unreadable");
  return capture::readBoundedFile(file, maxBytes);
}

Status writeText(const std::string& file, const std::string& text) {
  return capture::writeNewFile(file, text.data(), text.size());
}

nlohmann::json point(const cv::Point2d& p) { return nlohmann::json::array({p.x, p.y}); }

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t pos = line.find(sep, start);
    parts.push_back(line.substr(start, pos == std::string::npos ? std::string::npos : pos - start));
    if (pos == std::string::npos) break;
    start = pos + 1;
  }
  return parts;
}

}  // namespace

std::size_t ModelFile::maxParamsBytes(std::size_t frames, int params) {
  // A row: frame_id and each parameter, 40 bytes a cell (params.csv writes %.9g: at most 16 and a
  // comma), plus the header and slack for a file edited by hand.
  return (frames + 1) * (static_cast<std::size_t>(params) + 1) * 40 + (std::size_t{1} << 20);
}

Status ModelFile::writePages(const std::string& file, const std::vector<cv::Mat>& pages) {
  auto tif = capture::TiffFile::open(file, "w", file);
  if (!tif) return std::move(tif).takeError();
  Status s;
  for (std::size_t i = 0; i < pages.size() && s; ++i) {
    cv::Mat p;
    pages[i].convertTo(p, CV_32F);
    s = tif->writePage(p, {false, nullptr, nullptr, static_cast<int>(i), static_cast<int>(pages.size())});
  }
  const Status closed = tif->close();
  return s ? closed : s;
}

Result<std::vector<cv::Mat>> ModelFile::readPages(const std::string& file, int width, int height, int pages) {
  if (!fs::exists(file)) return fail(file + ": missing");
  auto tif = capture::TiffFile::open(file, "r", file);
  if (!tif) return std::move(tif).takeError();
  std::vector<cv::Mat> out;
  do {
    if (static_cast<int>(out.size()) >= pages)
      return fail(file + ": holds more than the " + std::to_string(pages) + " pages model.json announces");
    const std::string page = "page " + std::to_string(out.size());
    auto m = tif->readPage(width, height, CV_32FC1, page, "model.json's grid is");
    if (!m) return std::move(m).takeError();
    if (!cv::checkRange(*m)) return fail(file + ": " + page + " holds NaN or infinite values");
    out.push_back(std::move(*m));
  } while (tif->nextPage());
  if (static_cast<int>(out.size()) != pages)
    return fail(file + ": holds " + std::to_string(out.size()) + " pages but model.json announces " +
                std::to_string(pages));
  return out;
}

Status ModelFile::save(const FlameModel& m, const std::string& dir, bool overwrite) {
  if (dir.empty()) return fail("model: no folder given to save it in");
  fs::path target = fs::path(dir);
  if (target.filename().empty()) target = target.parent_path();
  std::error_code ec;
  if (fs::exists(target, ec) && !overwrite) return fail(dir + ": already exists (remove it or choose another folder)");
  FLAME_TRY(capture::checkReplaceable(target.string(), capture::OutputKind::Model));  // only a model is replaced
  const fs::path tmp = target.string() + ".tmp-" + std::to_string(::getpid());
  fs::remove_all(tmp, ec);
  if (!fs::create_directories(tmp, ec)) return fail(tmp.string() + ": cannot create (" + ec.message() + ")");
  auto cleanup = [&](Status s) {
    std::error_code e2;
    fs::remove_all(tmp, e2);
    return s;
  };

  const auto& o = m.options_;
  nlohmann::json j;
  j["format"] = "flame-model";
  j["format_version"] = kModelFormatVersion;
  j["config"] = o.toJson();
  j["frame"] = {{"width", m.width_}, {"height", m.height_}, {"bit_depth", m.bitDepth_}};
  j["work_scale"] = m.workScale_;
  j["scaling"] = {{"intensity_scale", m.intensityScale_}, {"unit", "digital numbers above the dark level"}};
  j["pose"] = {{"base", point(m.pose_.base)},
               {"axis", point(m.pose_.axis)},
               {"orientation_deg", std::atan2(m.pose_.axis.x, -m.pose_.axis.y) * 180.0 / M_PI}};
  // The master dark travels with the model (dark.fldark), so that report finds it from any folder:
  // a path inside model.json is only ever resolved inside the model folder (ModelSource::pathOf).
  // A loaded model whose dark lies outside its folder (written before) keeps its entry as it was.
  std::string dark = m.source_.dark;
  if (!dark.empty()) {
    auto from = m.source_.pathOf("dark", "--dark");
    if (from && fs::is_regular_file(*from, ec)) {
      fs::copy_file(*from, tmp / kModelDarkFile, fs::copy_options::overwrite_existing, ec);
      if (ec) return cleanup(fail(*from + ": cannot copy into " + dir + " (" + ec.message() + ")"));
      dark = kModelDarkFile;
    }
  }
  // The mask travels the same way (mask.png; its content keeps the format it had).
  std::string mask = m.source_.mask;
  if (!mask.empty()) {
    auto from = m.source_.pathOf("mask", "--selection");
    if (from && fs::is_regular_file(*from, ec)) {
      fs::copy_file(*from, tmp / kModelMaskFile, fs::copy_options::overwrite_existing, ec);
      if (ec) return cleanup(fail(*from + ": cannot copy into " + dir + " (" + ec.message() + ")"));
      mask = kModelMaskFile;
    }
  }
  j["source"] = {{"recording", m.source_.recording},
                 {"recording_start", m.source_.recordingStart},
                 {"selection", m.source_.selection},
                 {"first_index", m.source_.firstIndex},
                 {"last_index", m.source_.lastIndex},
                 {"dark", dark},
                 {"roi", m.source_.roi.empty() ? std::string() : m.source_.roi.toString()}};
  if (!m.source_.recordingSource.empty()) j["source"]["recording_source"] = m.source_.recordingSource;
  if (!mask.empty()) j["source"]["mask"] = mask;
  if (!m.source_.background.empty()) j["source"]["background"] = m.source_.background;
  if (!m.source_.darkOrigin.empty() || dark != m.source_.dark)
    j["source"]["dark_origin"] = m.source_.darkOrigin.empty() ? m.source_.dark : m.source_.darkOrigin;
  j["frames"] = m.params_.rows();
  j["fps"] = m.source_.fps;
  j["eigen"] = {{"eigenvalues", m.eigenvalues_}, {"explained_variance", m.explained_}};
  j["files"] = {{"mean", "mean.tif"}, {"eigenflames", "eigenflames.tif"}, {"params", "params.csv"}};
  j["dynamics"] = m.dynamics_ ? nlohmann::json::parse(m.dynamics_->toJson()) : nlohmann::json();
  if (m.colour_) j["colour"] = m.colour_->toJson();
  if (Status s = writeText((tmp / "model.json").string(), j.dump(2) + "\n"); !s) return cleanup(s);
  if (Status s = writePages((tmp / "mean.tif").string(), {m.mean_}); !s) return cleanup(s);
  if (Status s = writePages((tmp / "eigenflames.tif").string(), m.eigenflames_); !s) return cleanup(s);

  std::string csv = "frame_id";
  for (const auto& name : m.paramNames()) csv += "," + name;
  csv += "\n";
  char buf[64];
  for (Eigen::Index r = 0; r < m.params_.rows(); ++r) {
    csv += std::to_string(m.frameIds_[static_cast<std::size_t>(r)]);
    for (Eigen::Index c = 0; c < m.params_.cols(); ++c) {
      std::snprintf(buf, sizeof buf, ",%.9g", m.params_(r, c));
      csv += buf;
    }
    csv += "\n";
  }
  if (Status s = writeText((tmp / "params.csv").string(), csv); !s) return cleanup(s);

  // The folder and its files are made durable before the rename: after a kill or a power cut the
  // model is either whole under its name or absent (a left-over NAME.tmp-PID is never read).
  if (fs::exists(target, ec)) {
    const fs::path old = target.string() + ".old-" + std::to_string(::getpid());
    fs::rename(target, old, ec);
    if (ec) return cleanup(fail(dir + ": cannot replace (" + ec.message() + ")"));
    if (Status s = capture::commitDurably(tmp.string(), target.string()); !s) {
      std::error_code e2;
      fs::rename(old, target, e2);
      return cleanup(s);
    }
    fs::remove_all(old, ec);
    return {};
  }
  if (Status s = capture::commitDurably(tmp.string(), target.string()); !s) return cleanup(s);
  return {};
}

Result<FlameModel> ModelFile::parseJson(const std::string& text, const std::string& file) {
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return fail(file + ": not valid JSON");
  if (!j.is_object()) return fail(file + ": not a JSON object");
  if (!j.contains("format") || !j["format"].is_string() || j["format"].get<std::string>() != "flame-model")
    return fail(file + ": \"format\" is not \"flame-model\"");
  if (!j.contains("format_version") || !j["format_version"].is_number_integer())
    return fail(file + ": format_version is missing");
  if (j["format_version"].get<int>() != kModelFormatVersion)
    return fail(file + ": format_version " + std::to_string(j["format_version"].get<int>()) +
                " is not supported (this build reads " + std::to_string(kModelFormatVersion) + ")");
  FlameModel m;
  if (!j.contains("config")) return fail(file + ": \"config\" is missing");
  auto options = ModelOptions::fromJson(j["config"], file);
  if (!options) return std::move(options).takeError();
  m.options_ = *options;

  auto need = [&](const nlohmann::json& obj, const char* key, const char* where) -> Result<nlohmann::json> {
    if (!obj.is_object() || !obj.contains(key)) return fail(file + ": " + where + key + " is missing");
    return obj[key];
  };
  auto integer = [&](const nlohmann::json& obj, const char* key, const char* where, long lo, long hi) -> Result<long> {
    auto v = need(obj, key, where);
    if (!v) return std::move(v).takeError();
    if (!v->is_number_integer()) return fail(file + ": " + where + key + " is not an integer");
    const long x = v->get<long>();
    if (x < lo || x > hi) return fail(file + ": " + where + key + " = " + std::to_string(x) + " is out of range");
    return x;
  };
  auto number = [&](const nlohmann::json& obj, const char* key, const char* where) -> Result<double> {
    auto v = need(obj, key, where);
    if (!v) return std::move(v).takeError();
    if (!v->is_number() || !std::isfinite(v->get<double>()))
      return fail(file + ": " + where + key + " is not a number");
    return v->get<double>();
  };
  auto pt = [&](const nlohmann::json& obj, const char* key, const char* where) -> Result<cv::Point2d> {
    auto v = need(obj, key, where);
    if (!v) return std::move(v).takeError();
    if (!v->is_array() || v->size() != 2 || !(*v)[0].is_number() || !(*v)[1].is_number())
      return fail(file + ": " + where + key + " must be [x, y]");
    cv::Point2d p((*v)[0].get<double>(), (*v)[1].get<double>());
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return fail(file + ": " + where + key + " is not finite");
    return p;
  };
#define FLAME_GET(var, expr)                           \
  auto var##_r = (expr);                               \
  if (!var##_r) return std::move(var##_r).takeError(); \
  const auto var = *var##_r

  FLAME_GET(frame, need(j, "frame", ""));
  FLAME_GET(w, integer(frame, "width", "frame.", 8, 65535));
  FLAME_GET(h, integer(frame, "height", "frame.", 8, 65535));
  FLAME_GET(bits, integer(frame, "bit_depth", "frame.", 8, 16));
  if (!capture::isSupportedBitDepth(static_cast<int>(bits)))
    return fail(file + ": frame.bit_depth is not 8, 10, 12 or 16");
  if (!capture::framePixelsOk(w, h)) return fail(file + ": frame " + capture::framePixelsError(w, h));
  m.width_ = static_cast<int>(w);
  m.height_ = static_cast<int>(h);
  m.bitDepth_ = static_cast<int>(bits);
  FLAME_GET(ws, integer(j, "work_scale", "", 1, 32));
  m.workScale_ = static_cast<int>(ws);
  FLAME_GET(scaling, need(j, "scaling", ""));
  FLAME_GET(scale, number(scaling, "intensity_scale", "scaling."));
  if (!(scale > 0)) return fail(file + ": scaling.intensity_scale must be positive");
  m.intensityScale_ = scale;
  FLAME_GET(pose, need(j, "pose", ""));
  FLAME_GET(base, pt(pose, "base", "pose."));
  FLAME_GET(axis, pt(pose, "axis", "pose."));
  if (std::abs(std::hypot(axis.x, axis.y) - 1.0) > 1e-6) return fail(file + ": pose.axis is not a unit vector");
  m.pose_.base = base;
  m.pose_.axis = axis;
  FLAME_GET(source, need(j, "source", ""));
  if (!source.is_object()) return fail(file + ": source must be an object");
  for (const char* key : {"recording", "recording_start", "selection", "dark", "roi"})
    if (!source.contains(key) || !source[key].is_string())
      return fail(file + ": source." + key + " is missing or not a string");
  m.source_.recording = source["recording"].get<std::string>();
  m.source_.recordingStart = source["recording_start"].get<std::string>();
  m.source_.selection = source["selection"].get<std::string>();
  m.source_.dark = source["dark"].get<std::string>();
  if (source.contains("recording_source") && source["recording_source"].is_string())
    m.source_.recordingSource = source["recording_source"].get<std::string>();
  if (source.contains("mask") && source["mask"].is_string()) m.source_.mask = source["mask"].get<std::string>();
  if (source.contains("background") && source["background"].is_string())
    m.source_.background = source["background"].get<std::string>();
  if (source.contains("dark_origin") && source["dark_origin"].is_string())
    m.source_.darkOrigin = source["dark_origin"].get<std::string>();
  m.source_.file = file;
  const std::string roi = source["roi"].get<std::string>();
  if (!roi.empty()) {
    auto r = capture::parseRoi(roi, file + ": source.roi");
    if (!r) return std::move(r).takeError();
    m.source_.roi = *r;
    if (r->width != m.width_ || r->height != m.height_)
      return fail(file + ": source.roi " + roi + " does not match the frame size");
  }
  FLAME_GET(first, integer(source, "first_index", "source.", 0, 1L << 40));
  FLAME_GET(last, integer(source, "last_index", "source.", 0, 1L << 40));
  m.source_.firstIndex = static_cast<uint64_t>(first);
  m.source_.lastIndex = static_cast<uint64_t>(last);
  if (j.contains("fps")) {
    if (!j["fps"].is_number() || !std::isfinite(j["fps"].get<double>()) || j["fps"].get<double>() < 0)
      return fail(file + ": fps is not a non-negative number");
    // The rate synthesis writes into a recording: no higher than a recording may state.
    if (j["fps"].get<double>() > capture::kMaxFps)
      return fail(file + ": fps " + j["fps"].dump() + " is more than " +
                  std::to_string(static_cast<long>(capture::kMaxFps)) + " frames per second");
    m.source_.fps = j["fps"].get<double>();
  }
  FLAME_GET(frames, integer(j, "frames", "", 0, 10000000));
  if (frames < m.options_.ne + 1)
    return fail(file + ": frames = " + std::to_string(frames) +
                " is fewer than ne + 1 = " + std::to_string(m.options_.ne + 1));
  m.params_ = Eigen::MatrixXd::Zero(frames, m.options_.paramCount());
  FLAME_GET(eigen, need(j, "eigen", ""));
  for (const char* key : {"eigenvalues", "explained_variance"}) {
    if (!eigen.is_object() || !eigen.contains(key) || !eigen[key].is_array() ||
        eigen[key].size() != static_cast<std::size_t>(m.options_.ne))
      return fail(file + ": eigen." + key + " must list " + std::to_string(m.options_.ne) + " numbers (config.ne)");
    std::vector<double> v;
    for (const auto& x : eigen[key]) {
      if (!x.is_number() || !std::isfinite(x.get<double>()) || x.get<double>() < 0)
        return fail(file + ": eigen." + key + " holds a value that is not a non-negative number");
      v.push_back(x.get<double>());
    }
    (std::strcmp(key, "eigenvalues") == 0 ? m.eigenvalues_ : m.explained_) = v;
  }
  if (j.contains("dynamics") && !j["dynamics"].is_null()) {
    auto process = learning::ArProcess::fromJson(j["dynamics"].dump(), file + ": dynamics");
    if (!process) return std::move(process).takeError();
    if (process->dim() != m.options_.paramCount())
      return fail(file + ": dynamics has " + std::to_string(process->dim()) + " dimensions but config gives " +
                  std::to_string(m.options_.paramCount()) + " parameters");
    m.dynamics_ = std::move(*process);
  }
  if (j.contains("colour") && !j["colour"].is_null()) {
    auto colour = ColourTransfer::fromJson(j["colour"], file);
    if (!colour) return std::move(colour).takeError();
    m.colour_ = std::move(*colour);
  }
#undef FLAME_GET
  return m;
}

Status ModelFile::parseParams(const std::string& text, const std::string& file, FlameModel& m) {
  std::vector<std::string> lines = split(text, '\n');
  while (!lines.empty() && lines.back().empty()) lines.pop_back();
  for (auto& l : lines)
    if (!l.empty() && l.back() == '\r') l.pop_back();
  if (lines.empty()) return fail(file + ": empty (no header row)");
  std::string header = "frame_id";
  for (const auto& name : m.paramNames()) header += "," + name;
  if (lines[0] != header)
    return fail(file + ": the header does not match model.json (expected " + std::to_string(m.paramCount() + 1) +
                " columns frame_id,height,path_0..,width_0..,eigen_0..)");
  const std::size_t rows = lines.size() - 1;
  if (rows != static_cast<std::size_t>(m.params_.rows()))
    return fail(file + ": holds " + std::to_string(rows) + " frames but model.json says " +
                std::to_string(m.params_.rows()));
  m.frameIds_.assign(rows, 0);
  for (std::size_t r = 0; r < rows; ++r) {
    const std::vector<std::string> cells = split(lines[r + 1], ',');
    const std::string where = file + ": line " + std::to_string(r + 2);
    if (cells.size() != static_cast<std::size_t>(m.paramCount()) + 1)
      return fail(where + " has " + std::to_string(cells.size()) + " columns, expected " +
                  std::to_string(m.paramCount() + 1));
    char* end = nullptr;
    errno = 0;
    const unsigned long long id = std::strtoull(cells[0].c_str(), &end, 10);
    if (cells[0].empty() || *end != '\0' || errno != 0 || cells[0][0] == '-')
      return fail(where + ": frame_id is not a whole number");
    m.frameIds_[r] = id;
    for (int c = 0; c < m.paramCount(); ++c) {
      const std::string& cell = cells[static_cast<std::size_t>(c) + 1];
      const double v = std::strtod(cell.c_str(), &end);
      if (cell.empty() || *end != '\0' || !std::isfinite(v))
        return fail(where + ": column " + std::to_string(c + 2) + " is not a finite number");
      m.params_(static_cast<Eigen::Index>(r), c) = v;
    }
    if (!(m.params_(static_cast<Eigen::Index>(r), 0) > 0)) return fail(where + ": height must be positive");
    for (int k = 0; k < m.options_.nw; ++k)
      if (!(m.params_(static_cast<Eigen::Index>(r), 1 + m.options_.np + k) > 0))
        return fail(where + ": width_" + std::to_string(k) + " must be positive");
  }
  return {};
}

Result<FlameModel> ModelFile::loadDescription(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return fail(dir + ": not a model folder (missing or not a directory)");
  const std::string jsonFile = (fs::path(dir) / "model.json").string();
  auto text = slurp(jsonFile, kMaxModelJsonBytes);
  if (!text) return std::move(text).takeError();
  return parseJson(*text, jsonFile);
}

Result<FlameModel> ModelFile::load(const std::string& dir) {
  auto m = loadDescription(dir);
  if (!m) return m;
  const fs::path d(dir);
  FlameModel model = std::move(*m);
  const auto& o = model.options_;
  auto mean = readPages((d / "mean.tif").string(), o.gridWidth, o.gridHeight, 1);
  if (!mean) return std::move(mean).takeError();
  model.mean_ = (*mean)[0];
  auto eig = readPages((d / "eigenflames.tif").string(), o.gridWidth, o.gridHeight, o.ne);
  if (!eig) return std::move(eig).takeError();
  model.eigenflames_ = std::move(*eig);
  const std::string csvFile = (d / "params.csv").string();
  auto csv = slurp(csvFile, maxParamsBytes(static_cast<std::size_t>(model.params_.rows()), model.paramCount()));
  if (!csv) return std::move(csv).takeError();
  FLAME_TRY(parseParams(*csv, csvFile, model));
  return model;
}

}  // namespace flame::model
