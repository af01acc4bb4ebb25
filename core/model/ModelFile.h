// ModelFile: reads and writes NAME.flmodel/ (model.json, mean.tif, eigenflames.tif, params.csv; docs/flame-model.md).
#pragma once

#include <cstddef>
#include <string>

#include <opencv2/core.hpp>

#include "capture/Result.h"
#include "core/model/FlameModel.h"

namespace flame::model {

inline constexpr int kModelFormatVersion = 1;
/// model.json is refused above this size (it holds the configuration and the learned process).
inline constexpr std::size_t kMaxModelJsonBytes = std::size_t{64} << 20;
/// The copy of the master dark a model was fitted with, inside its folder (model.json source.dark).
inline constexpr const char* kModelDarkFile = "dark.fldark";
/// The selection's mask, copied into the model folder so that report and side-by-side apply it.
inline constexpr const char* kModelMaskFile = "mask.png";

/// The model folder. save() writes a sibling temporary folder and renames it into place, so a
/// reader never sees a half-written model. load() validates every file against model.json; each
/// error names the file at fault. The parse functions take file contents so they can be fuzzed.
class ModelFile {
 public:
  /// Writes `dir` (which must not exist unless `overwrite`, and then must be a model folder: nothing
  /// else is replaced).
  static Status save(const FlameModel& model, const std::string& dir, bool overwrite = false);
  /// Reads model.json and params.csv through capture::readBoundedFile: a device, a FIFO or a
  /// folder in their place is refused, and so is a file larger than its limit (kMaxModelJsonBytes,
  /// maxParamsBytes of the frames model.json announces).
  static Result<FlameModel> load(const std::string& dir);
  /// model.json of the model folder `dir` alone (parseJson: the description, colour and dynamics,
  /// without the images and parameters), read as load() reads it: for a front end that only needs
  /// to know what the model holds.
  static Result<FlameModel> loadDescription(const std::string& dir);
  /// The largest params.csv accepted for `frames` rows of `params` parameters.
  static std::size_t maxParamsBytes(std::size_t frames, int params);

  /// model.json → everything but the images and the parameter matrix.
  static Result<FlameModel> parseJson(const std::string& text, const std::string& file);
  /// params.csv for `model` (header and column count from its options); fills params and frame ids.
  static Status parseParams(const std::string& text, const std::string& file, FlameModel& model);
  /// Float32 pages of a TIFF, each `width` × `height`; exactly `pages` of them.
  static Result<std::vector<cv::Mat>> readPages(const std::string& file, int width, int height, int pages);
  static Status writePages(const std::string& file, const std::vector<cv::Mat>& pages);
};

}  // namespace flame::model
