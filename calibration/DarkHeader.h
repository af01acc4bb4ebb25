// DarkHeader: the FITS-like metadata of a master dark or bias (the JSON header of a .fldark file).
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

#include "capture/Result.h"
#include "capture/Roi.h"

namespace flame::calibration {

inline constexpr int kDarkFormatVersion = 1;

/// The sensor region as a comparable value: an empty ROI means the full width × height frame.
inline capture::Roi effectiveRoi(const capture::Roi& roi, int width, int height) {
  return roi.empty() ? capture::Roi{0, 0, width, height} : roi;
}

/// How a stack of frames is combined into one level per pixel.
enum class CombineMethod { Mean, Median, SigmaClip };
std::string_view toString(CombineMethod method);  ///< "mean", "median", "sigma-clip"
bool parseCombineMethod(std::string_view text, CombineMethod& out);

/// What the master frame is: a dark (the exposure of the science frames) or a bias (the shortest
/// exposure the camera allows: the read-out pedestal with next to no dark current).
enum class ImageType { Dark, Bias };
std::string_view toString(ImageType type);  ///< "dark", "bias" (FITS IMAGETYP)
bool parseImageType(std::string_view text, ImageType& out);

/// Everything a dark says about how it was taken. The JSON keys (docs/calibration.md) follow FITS
/// where FITS has one: IMAGETYP, EXPTIME (seconds), GAIN, BITDEPTH, NAXIS1/NAXIS2, INSTRUME,
/// SERIALNO, CCD-TEMP, NCOMBINE, COMBTYPE, CLIPSIG, DATE-OBS.
struct DarkHeader {
  int formatVersion = kDarkFormatVersion;
  ImageType imageType = ImageType::Dark;
  double exposureUs = 0.0;
  double gainDb = 0.0;
  int bitDepth = 12;
  int width = 0;
  int height = 0;
  capture::Roi roi;  ///< sensor region (empty: full frame)
  std::string cameraModel;
  std::string cameraSerial;
  std::optional<double> sensorTemperatureC;
  int frameCount = 0;  ///< NCOMBINE
  CombineMethod method = CombineMethod::SigmaClip;
  double clipSigma = 5.0;        ///< CLIPSIG; used by sigma-clip only
  double clippedFraction = 0.0;  ///< CLIPFRAC: share of samples sigma clipping rejected
  double hotSigma = 8.0;         ///< HOTSIG: hot = above median + HOTSIG · 1.4826 · MAD
  int hotPixelCount = 0;         ///< NHOTPIX
  std::string dateObs;           ///< ISO 8601 UTC of the first frame combined
  std::string source;            ///< where the frames came from (URI or path)
  std::string biasFile;          ///< the bias subtracted for exposure scaling, or ""
  double biasExposureUs = 0.0;   ///< that bias's exposure
  bool hasBias = false;          ///< the file carries a bias page (NPAGES 4 instead of 3)

  double fullScale() const { return static_cast<double>((1u << bitDepth) - 1u); }
  int pageCount() const { return hasBias ? 4 : 3; }

  nlohmann::json toJson() const;
  /// Validates every key, type and range; errors name `file` and the key.
  static Result<DarkHeader> fromJson(const nlohmann::json& j, const std::string& file);
};

}  // namespace flame::calibration
