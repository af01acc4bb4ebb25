// DarkBuilder: combines N dark (or bias) frames into a MasterDark with noise and hot-pixel maps.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "calibration/MasterDark.h"
#include "capture/CaptureSource.h"
#include "capture/Frame.h"
#include "capture/FrameSequence.h"
#include "capture/Result.h"

namespace flame::calibration {

struct DarkBuilderOptions {
  ImageType imageType = ImageType::Dark;
  CombineMethod method = CombineMethod::SigmaClip;
  double clipSigma = 5.0;  ///< sigma-clip: keep samples within ±clipSigma·1.4826·MAD of the median
  double hotSigma = 8.0;   ///< hot: level or noise above the sensor median + hotSigma·1.4826·MAD
  /// median and sigma-clip need every sample of a pixel at once, so they keep the frames (16 bit):
  /// memory is frames × width × height × 2 bytes, capped by both limits (256 frames of 1 MP is
  /// 512 MiB). mean keeps a running mean and variance per pixel (16 bytes a pixel) for any N.
  std::size_t maxStackFrames = 256;
  std::size_t maxStackBytes = std::size_t{1} << 30;
  std::size_t minFrames = 2;

  /// Subtracted from the dark for exposure scaling; must be a bias of the same camera, gain, size
  /// and bit depth with a shorter exposure. `biasPath` is recorded in the header.
  std::shared_ptr<const MasterDark> bias;
  std::string biasPath;

  /// Light-leak checks (a lens left uncovered, a flame burning): refuse a "dark" whose median is above
  /// maxMedianFraction of full scale, whose dark current over the bias is above
  /// maxDarkCurrentFraction of full scale, in which some 16×16 region's median stands more than
  /// maxRegionFraction of full scale away from another's, or which holds lit pixels in a cluster:
  /// minLightCluster or more 8-connected pixels whose level stands lightSigma (1.4826 MAD) above
  /// the sensor's, or whose noise stands lightSigma above its and is at least twice it. A flame however
  /// narrow is such a cluster (bright, and flickering where a dark does not); hot pixels stand alone.
  bool checkLight = true;
  double maxMedianFraction = 0.25;
  double maxDarkCurrentFraction = 0.10;
  double maxRegionFraction = 0.05;
  double lightSigma = 6.0;
  int minLightCluster = 6;

  std::optional<double> sensorTemperatureC;

  Status check() const;
};

/// Who took the frames: goes into the header and is matched when the dark is applied.
struct CameraIdentity {
  std::string model;
  std::string serial;
  capture::Roi roi;
  std::string source;  ///< URI or path, for the header and messages
};

/// Accumulates frames one by one. The first frame fixes size, bit depth, exposure and gain; a later
/// frame that differs is refused, naming what differs. Incomplete or corrupt frames are skipped and
/// counted. Not thread-safe: feed it from one thread.
class DarkBuilder {
 public:
  explicit DarkBuilder(DarkBuilderOptions options, CameraIdentity camera = {});

  Status add(const capture::Frame& frame);
  std::size_t count() const { return count_; }
  std::size_t skipped() const { return skipped_; }
  /// Fraction of samples sigma clipping rejected in the last finish() (0 for other methods).
  double rejectedFraction() const { return rejectedFraction_; }

  /// Combines what was added, finds hot pixels, runs the light-leak checks. The builder can be
  /// finished once.
  Result<MasterDark> finish();

  /// Bytes the builder holds for `frames` frames of width × height with these options.
  static std::size_t memoryBytes(const DarkBuilderOptions& options, std::size_t frames, int width, int height);

  using ProgressFn = std::function<void(std::size_t done, std::size_t total)>;
  /// Builds from the first `frames` frames of a sequence (0: all). A RecordingReader supplies the
  /// camera identity when `camera` leaves it empty.
  static Result<MasterDark> fromSequence(capture::FrameSequence& sequence, std::size_t frames,
                                         const DarkBuilderOptions& options, CameraIdentity camera = {},
                                         const ProgressFn& progress = {});
  /// Builds from a live source through a capture::Acquisition: starts it, takes `frames` complete
  /// frames, stops it. `timeoutS` bounds the wait (≤ 0: none). The source's info() supplies the
  /// camera identity.
  static Result<MasterDark> fromSource(capture::CaptureSource& source, std::size_t frames,
                                       const DarkBuilderOptions& options, double timeoutS = 0.0);

 private:
  std::string name() const;
  Status checkBias(const MasterDark& bias) const;
  Status checkLight(const MasterDark& dark) const;
  void combineStack(MasterDark& dark);

  DarkBuilderOptions options_;
  CameraIdentity camera_;
  std::size_t count_ = 0;
  std::size_t skipped_ = 0;
  double rejectedFraction_ = 0.0;
  bool finished_ = false;
  capture::FrameInfo first_;
  int width_ = 0;
  int height_ = 0;
  std::vector<double> mean_;  // mean: running mean and sum of squared deviations (Welford)
  std::vector<double> m2_;
  std::vector<cv::Mat> stack_;  // median, sigma-clip: the frames
};

}  // namespace flame::calibration
