// DarkHeader to and from its FITS-like JSON, validating every key a reader relies on.
#include "calibration/DarkHeader.h"

#include <cmath>
#include <cstdint>

#include <nlohmann/json.hpp>

#include "capture/Frame.h"

namespace flame::calibration {

using nlohmann::json;

std::string_view toString(CombineMethod method) {
  switch (method) {
    case CombineMethod::Mean:
      return "mean";
    case CombineMethod::Median:
      return "median";
    case CombineMethod::SigmaClip:
      return "sigma-clip";
  }
  return "?";
}

bool parseCombineMethod(std::string_view text, CombineMethod& out) {
  if (text == "mean")
    out = CombineMethod::Mean;
  else if (text == "median")
    out = CombineMethod::Median;
  else if (text == "sigma-clip")
    out = CombineMethod::SigmaClip;
  else
    return false;
  return true;
}

std::string_view toString(ImageType type) { return type == ImageType::Dark ? "dark" : "bias"; }

bool parseImageType(std::string_view text, ImageType& out) {
  if (text == "dark")
    out = ImageType::Dark;
  else if (text == "bias")
    out = ImageType::Bias;
  else
    return false;
  return true;
}

json DarkHeader::toJson() const {
  json j;
  j["FLDARK"] = formatVersion;
  j["ORIGIN"] = "Flame Studio";
  j["IMAGETYP"] = std::string(toString(imageType));
  j["EXPTIME"] = exposureUs / 1e6;
  j["GAIN"] = gainDb;
  j["BITDEPTH"] = bitDepth;
  j["NAXIS1"] = width;
  j["NAXIS2"] = height;
  j["ROI"] = roi.empty() ? std::string() : roi.toString();
  j["INSTRUME"] = cameraModel;
  j["SERIALNO"] = cameraSerial;
  j["CCD-TEMP"] = sensorTemperatureC ? json(*sensorTemperatureC) : json(nullptr);
  j["NCOMBINE"] = frameCount;
  j["COMBTYPE"] = std::string(toString(method));
  j["CLIPSIG"] = clipSigma;
  j["CLIPFRAC"] = clippedFraction;
  j["HOTSIG"] = hotSigma;
  j["NHOTPIX"] = hotPixelCount;
  j["DATE-OBS"] = dateObs;
  j["SOURCE"] = source;
  j["BIASFILE"] = biasFile;
  j["BIASEXP"] = biasExposureUs / 1e6;
  j["NPAGES"] = pageCount();
  return j;
}

namespace {

// Typed, range-checked lookups: each failure is one line naming the file and the key.
class Reader {
 public:
  Reader(const json& j, const std::string& file) : j_(j), file_(file) {}
  const std::string& error() const { return error_; }
  bool ok() const { return error_.empty(); }

  const json* find(const char* key, bool required) {
    if (!ok()) return nullptr;
    auto it = j_.find(key);
    if (it == j_.end() || (required && it->is_null())) {
      if (required) error_ = file_ + ": header key '" + key + "' is missing";
      return nullptr;
    }
    return &*it;
  }
  std::string string(const char* key, bool required = true) {
    const json* v = find(key, required);
    if (!v || v->is_null()) return {};
    if (!v->is_string()) {
      fail(key, "must be a string");
      return {};
    }
    return v->get<std::string>();
  }
  double number(const char* key, double lo, double hi) {
    const json* v = find(key, true);
    if (!v) return 0.0;
    if (!v->is_number()) {
      fail(key, "must be a number");
      return 0.0;
    }
    double d = v->get<double>();
    if (!std::isfinite(d) || d < lo || d > hi) {
      fail(key, "is " + v->dump() + ", outside [" + fmt(lo) + ", " + fmt(hi) + "]");
      return 0.0;
    }
    return d;
  }
  std::optional<double> optionalNumber(const char* key, double lo, double hi) {
    const json* v = find(key, false);
    if (!v || v->is_null()) return std::nullopt;
    return number(key, lo, hi);
  }
  int integer(const char* key, int64_t lo, int64_t hi) {
    const json* v = find(key, true);
    if (!v) return 0;
    if (!v->is_number_integer()) {
      fail(key, "must be a whole number");
      return 0;
    }
    int64_t i = v->is_number_unsigned() && v->get<uint64_t>() > static_cast<uint64_t>(INT64_MAX) ? INT64_MAX
                                                                                                 : v->get<int64_t>();
    if (i < lo || i > hi) {
      fail(key, "is " + v->dump() + ", outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
      return 0;
    }
    return static_cast<int>(i);
  }
  void fail(const char* key, const std::string& what) {
    if (ok()) error_ = file_ + ": header key '" + key + "' " + what;
  }

 private:
  static std::string fmt(double d) {
    json v = d;
    return v.dump();
  }
  const json& j_;
  const std::string& file_;
  std::string error_;
};

}  // namespace

Result<DarkHeader> DarkHeader::fromJson(const json& j, const std::string& file) {
  if (!j.is_object()) return fail(file + ": the header is not a JSON object");
  DarkHeader h;
  Reader r(j, file);
  h.formatVersion = r.integer("FLDARK", 1, 1000);
  if (r.ok() && h.formatVersion > kDarkFormatVersion)
    return fail(file + ": format version " + std::to_string(h.formatVersion) + " is newer than this program reads (" +
                std::to_string(kDarkFormatVersion) + ")");
  std::string type = r.string("IMAGETYP");
  if (r.ok() && !parseImageType(type, h.imageType)) r.fail("IMAGETYP", "is '" + type + "', expected 'dark' or 'bias'");
  // Whole nanoseconds, so that microseconds survive the trip through seconds exactly.
  h.exposureUs = std::round(r.number("EXPTIME", 0.0, 1e6) * 1e9) / 1e3;
  h.gainDb = r.number("GAIN", -100.0, 100.0);
  h.bitDepth = r.integer("BITDEPTH", 8, 16);
  if (r.ok() && !capture::isSupportedBitDepth(h.bitDepth)) r.fail("BITDEPTH", "must be 8, 10, 12 or 16");
  h.width = r.integer("NAXIS1", 1, 65535);
  h.height = r.integer("NAXIS2", 1, 65535);
  std::string roi = r.string("ROI");
  if (r.ok() && !roi.empty()) {
    auto parsed = capture::parseRoi(roi, "ROI");
    if (!parsed)
      r.fail("ROI", "is '" + roi + "', expected x,y,w,h");
    else if (parsed->width != h.width || parsed->height != h.height)
      // The master dark holds the ROI's pixels: a region of another size contradicts NAXIS1 × NAXIS2.
      r.fail("ROI", "is " + roi + ", " + std::to_string(parsed->width) + "x" + std::to_string(parsed->height) +
                        ", but NAXIS1 x NAXIS2 is " + std::to_string(h.width) + "x" + std::to_string(h.height));
    else
      h.roi = *parsed;
  }
  h.cameraModel = r.string("INSTRUME");
  h.cameraSerial = r.string("SERIALNO");
  h.sensorTemperatureC = r.optionalNumber("CCD-TEMP", -273.15, 200.0);
  h.frameCount = r.integer("NCOMBINE", 1, 1 << 30);
  std::string method = r.string("COMBTYPE");
  if (r.ok() && !parseCombineMethod(method, h.method))
    r.fail("COMBTYPE", "is '" + method + "', expected mean, median or sigma-clip");
  h.clipSigma = r.number("CLIPSIG", 0.5, 100.0);
  h.clippedFraction = r.number("CLIPFRAC", 0.0, 1.0);
  h.hotSigma = r.number("HOTSIG", 0.5, 1000.0);
  h.hotPixelCount = r.integer("NHOTPIX", 0, INT32_MAX);
  if (r.ok() && static_cast<int64_t>(h.hotPixelCount) > static_cast<int64_t>(h.width) * h.height)
    r.fail("NHOTPIX", "exceeds the number of pixels");
  h.dateObs = r.string("DATE-OBS");
  h.source = r.string("SOURCE", false);
  h.biasFile = r.string("BIASFILE", false);
  h.biasExposureUs = std::round(r.number("BIASEXP", 0.0, 1e6) * 1e9) / 1e3;
  int pages = r.integer("NPAGES", 3, 4);
  if (!r.ok()) return fail(r.error());
  h.hasBias = pages == 4;
  if (h.hasBias && h.imageType == ImageType::Bias)
    return fail(file + ": header key 'NPAGES' is 4 but a bias carries no bias page of its own");
  if (h.hasBias && h.biasExposureUs > h.exposureUs)
    return fail(file + ": header key 'BIASEXP' is longer than EXPTIME: the bias must be the shorter exposure");
  return h;
}

}  // namespace flame::calibration
