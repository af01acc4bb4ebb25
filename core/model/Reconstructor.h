// Reconstructor: the "condition → project → render → measure" step every report of a model shares, one frame at a time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "capture/Frame.h"
#include "capture/Result.h"
#include "core/model/FlameModel.h"
#include "core/model/FrameConditioner.h"
#include "core/model/FrameStream.h"
#include "core/model/Quality.h"

namespace flame::model {

/// One frame of a stream seen through a model.
struct Reconstruction {
  std::size_t index = 0;  ///< in the stream
  capture::Frame raw;
  cv::Mat conditioned;   ///< CV_32FC1, the model's geometry (dark subtracted, cropped)
  Eigen::VectorXd x;     ///< the frame's parameters
  bool fitted = false;   ///< x is the row the model was fitted with (else projected)
  cv::Mat rendered;      ///< CV_32FC1 rendering of x, preallocated once
  FrameQuality quality;  ///< rendered against conditioned (when measured)
};

/// Reads frames of `stream`, conditions them as the model was fitted, takes their x (the fitted
/// row for a frame the model was fitted on, when asked; else FlameModel::project) and renders it.
/// The fit's quality, flamectl report, the held-out comparison, the side-by-side export and the
/// studio's preview all go through it. Borrows model, stream and conditioner. One thread.
class Reconstructor {
 public:
  /// `useFitted`: frames whose id the model was fitted on keep their fitted x (only true for the
  /// recording the model was fitted on). `measure`: fill Reconstruction::quality.
  Reconstructor(const FlameModel& model, FrameStream& stream, const FrameConditioner& conditioner, bool useFitted,
                bool measure = true);

  std::size_t size() const { return stream_.size(); }
  /// Frame `index` of the stream into `out` (its buffers are reused from call to call). Errors name
  /// the stream and the frame; a frame whose geometry is not the model's is refused.
  Status read(std::size_t index, Reconstruction& out);

 private:
  const FlameModel& model_;
  FrameStream& stream_;
  const FrameConditioner& conditioner_;
  bool measure_;
  std::map<uint64_t, Eigen::Index> fitted_;  // frame id → row of params()
};

}  // namespace flame::model
