// AutoExposure: a flame-aware auto-exposure — puts the flame's robust peak at a fraction of full scale, never
// saturating.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

#include "capture/CaptureSource.h"
#include "capture/Frame.h"
#include "capture/Result.h"

namespace flame::capture {

/// How the controller works. Defaults suit a flame filmed at 25-100 fps (docs/capture.md).
struct AutoExposureOptions {
  double target = 0.85;     ///< where the robust peak is put, as a fraction of full scale (2^bitDepth − 1)
  double tolerance = 0.05;  ///< converged once the peak is within target·(1 ± tolerance)
  /// Once converged the setting holds until the peak leaves target·(1 ± holdBand) or a flame pixel
  /// saturates: a band wider than `tolerance`, so that flicker does not make it hunt.
  double holdBand = 0.12;
  /// The peak is the largest of the robust peaks of the last `window` frames, each scaled from the
  /// setting it was exposed with to the current one (the signal is linear in exposure × gain): the
  /// flame's bright phases, not its average, are what must not saturate, and a change of setting
  /// does not throw the history away.
  int window = 16;
  /// Frames measured after a change before the next step is decided (while converging).
  int stepFrames = 4;
  /// Frames after a setting was applied that may still have been exposed with the previous one
  /// (in flight in the camera, the transport and the queue). 2 on the demo camera (measured by
  /// AutoExposureDemo.ANewExposureShowsWithinTheLatencyTheControllerAssumes).
  int latencyFrames = 2;
  /// A frame's robust peak is its peakRank-th brightest pixel that is neither masked (the dark's
  /// hot pixels) nor an isolated outlier (a pixel brighter than twice each of its 4 neighbours: a
  /// hot pixel no mask lists; a flame's core is smooth). 1, the brightest, so that the pixel held
  /// below full scale is the one that would saturate first.
  int peakRank = 1;
  double maxStepUp = 8.0;  ///< largest brightening in one step (a dark scene is approached in steps)
  /// The ranges the controller sets exposure and gain within: the source's (SourceCapabilities),
  /// narrowed by the caller (e.g. exposure at most the frame period). A range with max ≤ min is not
  /// changed: gain stays where it is when the source has no gain control.
  Range exposureUs;
  Range gainDb;
  /// A one-line error naming the field ("target: ...").
  Status check() const;
};

enum class AutoExposureState {
  Converging,  ///< stepping towards the target
  Converged,   ///< the peak is at the target: holding
  AtLimit,     ///< too dark at the longest exposure and highest gain, or too bright at the shortest and lowest
  Failed,      ///< the frames cannot be measured (a mask of another size); error() says why
};
std::string_view toString(AutoExposureState state);

/// Exposure and gain, as asked or as applied.
struct ExposureSetting {
  double exposureUs = 0.0;
  double gainDb = 0.0;
  /// exposure × 10^(gain/20): what the signal is proportional to.
  double brightness() const;
};

/// One frame as the controller sees it.
struct PeakMeasure {
  double peak = 0.0;       ///< the robust peak as a fraction of full scale
  uint64_t saturated = 0;  ///< flame pixels at full scale (masked and isolated ones not counted)
};

/// What the controller has done so far.
struct AutoExposureReport {
  AutoExposureState state = AutoExposureState::Converging;
  ExposureSetting setting;  ///< applied now
  double peak = 0.0;        ///< the window's peak at the current setting, fraction of full scale (0: none yet)
  double target = 0.85;
  uint64_t framesSeen = 0;  ///< frames fed since start()
  /// Frames from the last disturbance (the start, a saturated pixel, a peak out of the hold band)
  /// until it settled (converged or at a limit), counting the frames ignored as in flight.
  uint64_t framesNeeded = 0;
  uint64_t changes = 0;          ///< settings applied since start() that differ from the one before
  uint64_t saturatedFrames = 0;  ///< frames measured that showed a saturated flame pixel
  std::string error;             ///< Failed: why
  bool settled() const { return state == AutoExposureState::Converged || state == AutoExposureState::AtLimit; }
};

/// The controller. Single-threaded: feed it frames in order on one thread (AutoExposureConsumer
/// does so on a worker of its own); it never touches a source, it proposes. The caller applies a
/// proposal, reads back what the source applied (it may round) and reports it with applied(), then
/// feeds on. Frames are numbered by the caller (`seq`, increasing by one per frame the source
/// delivered, counting frames the caller skipped): after applied(…, seqAtApply) the frames up to
/// seqAtApply + latencyFrames are ignored, as they may have been exposed with the old setting.
class AutoExposure {
 public:
  explicit AutoExposure(AutoExposureOptions options = {});

  /// Pixels to ignore: CV_8UC1 of the frames' size, non-zero where hot (a dark's hotMask). An
  /// empty Mat clears it. A mask of another size than the frames puts the controller in Failed.
  void setHotPixelMask(cv::Mat mask);
  /// Starts (or restarts) control from the setting the source streams with now.
  void start(const ExposureSetting& current, uint64_t seq = 0);
  /// Feeds frame number `seq`; returns the setting to apply when a change is due. While a proposal
  /// waits for applied(), frames are ignored and nothing more is proposed.
  std::optional<ExposureSetting> feed(const Frame& frame, uint64_t seq);
  /// The proposal was applied and the source reads back `setting`; frames after seqAtApply +
  /// latencyFrames show it.
  void applied(const ExposureSetting& setting, uint64_t seqAtApply);
  bool waitingForApply() const { return waiting_; }

  AutoExposureReport report() const { return report_; }
  const AutoExposureOptions& options() const { return options_; }

  /// The setting of `brightness` (exposure × 10^(gain/20)) within the ranges, exposure first:
  /// gain rises above its minimum only once exposure is at its maximum, and comes back to its
  /// minimum before exposure shortens. `keepGain` is the gain used when the gain range is empty.
  static ExposureSetting allocate(double brightness, const Range& exposureUs, const Range& gainDb, double keepGain);
  /// A frame's robust peak and saturated flame pixels (see AutoExposureOptions::peakRank).
  static PeakMeasure measure(const Frame& frame, const cv::Mat& hotMask, int peakRank);

 private:
  std::optional<ExposureSetting> propose(double factor, uint64_t seq);
  void settle(AutoExposureState state, uint64_t seq);

  AutoExposureOptions options_;
  cv::Mat mask_;
  AutoExposureReport report_;
  std::deque<double> window_;  // robust peaks per unit brightness (peak / ExposureSetting::brightness())
  int sinceChange_ = 0;        // frames measured since the last change
  uint64_t ignoreUpTo_ = 0;    // frames with seq ≤ this are ignored
  bool anyIgnore_ = false;
  bool waiting_ = false;
  ExposureSetting proposed_;
  bool rounded_ = false;      // the source applied the last proposal rounded (by more than 1 %)
  uint64_t disturbedAt_ = 0;  // seq of the last frame before the current disturbance
  bool started_ = false;
  int lastDirection_ = 0;  // +1 / −1: the last step brightened / darkened; 0: none since settling
};

}  // namespace flame::capture
