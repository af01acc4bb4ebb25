// CaptureSource: the one interface behind which cameras, the demo camera and replays deliver frames.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "capture/Features.h"
#include "capture/FramePool.h"
#include "capture/Result.h"
#include "capture/Roi.h"

namespace flame::capture {

enum class TriggerMode { FreeRun, Software, External };
std::string_view toString(TriggerMode mode);

/// What starts a frame: the camera's own clock (free-run), a software trigger the host sends, or a
/// signal on one of the camera's trigger lines, on the edge or level `activation` names.
struct TriggerSettings {
  TriggerMode mode = TriggerMode::FreeRun;
  /// External: the camera's TriggerSource entry ("Line0", "Line1", …); "" takes its first line.
  std::string line;
  /// "RisingEdge", "FallingEdge", "AnyEdge", "LevelHigh", …: an entry of the camera's
  /// TriggerActivation, for a line only; "" leaves the camera's default (rising edge where it has one).
  std::string activation;
  /// "free-run", "software", or the line with its activation ("Line0", "Line0 FallingEdge").
  std::string describe() const;
  bool operator==(const TriggerSettings&) const = default;
};

/// `text` as `--trigger` takes it: "free-run", "software" or a line name ("Line0"; the camera's
/// spelling is matched without regard to case when the trigger is set). Errors name `option`.
Result<TriggerSettings> parseTrigger(std::string_view text, std::string_view option = "--trigger");

/// A horizontal x vertical pixel factor: binning (h x v sensor pixels combined into one) or
/// decimation (every h-th column and v-th row kept). {1, 1}: off.
struct PixelFactor {
  int h = 1;
  int v = 1;
  bool off() const { return h == 1 && v == 1; }
  std::string toString() const;  ///< "2x2"
  bool operator==(const PixelFactor&) const = default;
};

/// `text` as `--binning` and `--decimation` take it: "HxV" ("2x2", "2x1") or "N" for NxN; each
/// factor a whole number in 1..64. Errors name `option`.
Result<PixelFactor> parsePixelFactor(std::string_view text, std::string_view option);

/// A closed interval of a control's allowed values.
struct Range {
  double min = 0.0;
  double max = 0.0;
  bool contains(double v) const { return v >= min && v <= max; }
};

/// What a device can do, as it reports it.
struct SourceCapabilities {
  std::vector<std::string> pixelFormats;  ///< names as in docs/pixel-formats.md ("Mono12p", "Y12P", …)
  std::vector<int> bitDepths;
  int maxWidth = 0;
  int maxHeight = 0;
  int roiStepX = 1;
  int roiStepY = 1;
  bool roiSupported = false;  ///< setRoi() can choose a sensor window
  Range exposureUs;           ///< min == max == 0 when the control is absent
  Range gainDb;
  Range frameRate;
  std::vector<TriggerMode> triggerModes;
  std::vector<std::string> triggerLines;        ///< TriggerSource entries other than Software ("Line0", …)
  std::vector<std::string> triggerActivations;  ///< TriggerActivation entries; empty when the camera has none
  /// BinningHorizontal/Vertical and DecimationHorizontal/Vertical ranges; min == max == 0 when the
  /// camera lacks the feature.
  Range binningH, binningV, decimationH, decimationV;
  bool binningSupported() const { return binningH.max > 0 && binningV.max > 0; }
  bool decimationSupported() const { return decimationH.max > 0 && decimationV.max > 0; }
};

/// What a source is and how it is set now.
struct SourceInfo {
  std::string uri;      ///< as opened, e.g. "aravis:Fake_1"
  std::string backend;  ///< "aravis", "v4l2", "libcamera", "replay", "fake"
  std::string deviceId;
  std::string model;
  std::string serial;
  std::string pixelFormat;
  int width = 0;
  int height = 0;
  int bitDepth = 12;
  double fps = 0.0;  ///< nominal frame rate; 0 when unknown
  Roi roi;           ///< the sensor region delivered (empty: full frame)
  double exposureUs = 0.0;
  double gainDb = 0.0;
  std::string calibration;  ///< dark calibration the frames are to be read with, if any
  TriggerSettings trigger;  ///< as the camera read it back after the last setTrigger() (free-run after open)
  PixelFactor binning;      ///< as the camera reads it back ({1, 1} where it has none)
  PixelFactor decimation;
};

/// Counters, monotonically increasing from start(). Readable from any thread.
struct SourceStats {
  uint64_t received = 0;          ///< frames handed to the consumer (complete or not)
  uint64_t incomplete = 0;        ///< of those, frames with status Incomplete or Corrupt
  uint64_t droppedTransport = 0;  ///< frames the device sent that never arrived (frame-id gaps, failures)
  uint64_t droppedPipeline = 0;   ///< frames that arrived but found no free pool buffer
  uint64_t underruns = 0;         ///< the transport had no buffer queued to fill
  uint64_t resentPackets = 0;     ///< packets recovered by resend, where the transport reports it
  uint64_t dropped() const { return droppedTransport + droppedPipeline; }
};

/// Options every backend understands; backends ignore what does not apply to them.
struct SourceOptions {
  std::size_t poolSize = 32;  ///< frame buffers in the source's FramePool
  /// Cameras: deliver frames that arrived only in part (status Incomplete, with what did arrive and
  /// FrameInfo::missingLines) rather than dropping them as transport losses.
  bool keepIncomplete = true;
  // Replay:
  bool realtime = true;  ///< pace frames at the recorded rate; false: as fast as consumers take them
  bool loop = false;     ///< restart at the end instead of ending the stream
  int bitDepth = 12;     ///< depth into which 8-bit video data is scaled
  double fps = 0.0;      ///< override the nominal rate (0: the file's own)
};

/// Called on the source's thread for every frame it delivers. Must return quickly (push into a
/// queue, copy a reference): holding the thread stalls acquisition. The FrameRef may be kept; the
/// buffer returns to the pool when the last reference goes.
using FrameHandler = std::function<void(FrameRef frame)>;
/// Called once on the source's thread when the stream ends by itself: Status ok at the end of a
/// replay, an Error naming the device when the camera is lost. Not called after stop().
using EndHandler = std::function<void(Status why)>;

/// A source of frames. Threading contract:
/// - open (the factory), the setters, start() and stop() are called from one control thread;
/// - frames and the end notification arrive on the source's own thread (see FrameHandler/EndHandler);
/// - stats() and info() may be called from any thread at any time;
/// - stop() blocks until the source's thread has delivered its last frame; after it returns, no
///   handler runs again. Destroying a started source stops it.
/// Setters return an Error with the allowed range when a value is refused, and apply only while the
/// source is stopped unless the backend documents otherwise; info() reports what the device applied.
class CaptureSource {
 public:
  virtual ~CaptureSource() = default;

  virtual SourceInfo info() const = 0;
  virtual SourceCapabilities capabilities() const { return {}; }

  virtual Status setExposureUs(double us);
  virtual Status setGainDb(double db);
  virtual Status setFrameRate(double fps);
  virtual Status setRoi(const Roi& roi);
  virtual Status setPixelFormat(std::string_view name);
  /// Sets what starts a frame (only while stopped). A mode, line or activation the device does not
  /// offer is refused, naming `--trigger` or `--trigger-activation` and listing what it offers; the
  /// setting is read back into info().trigger. Sources without triggers accept free-run only.
  virtual Status setTrigger(const TriggerSettings& trigger);
  /// setTrigger() with `mode` alone (External: the first line).
  Status setTriggerMode(TriggerMode mode);
  /// Asks for one frame when the trigger is Software; may be called while streaming, from the
  /// control thread. The camera may ignore a trigger that comes while it is still busy with the
  /// previous one: count the frames against the triggers (capture/TriggerLedger.h).
  virtual Status softwareTrigger();
  /// Bins (sums or averages, as the camera does) h x v sensor pixels into one, or keeps every
  /// h-th column and v-th row (only while stopped). Checked against the camera's range before
  /// anything is written; refused, naming `--binning` or `--decimation`, by a source without the
  /// feature. Read back into info(); the region keeps its place on the sensor, so width and height
  /// shrink by the factor (info() has the frame size that results).
  virtual Status setBinning(const PixelFactor& binning);
  virtual Status setDecimation(const PixelFactor& decimation);

  /// The source's feature tree (capture/Features.h), depth first, each category before what it
  /// holds, with current values and ranges. Sources without one (replays) return an Error saying so.
  virtual Result<std::vector<Feature>> features() const;
  /// Checks `value` (checkFeatureValue), writes it, and returns the feature read back after the
  /// write: what the camera applied (it may round). A command executes.
  virtual Result<Feature> setFeature(std::string_view name, std::string_view value);

  virtual Status start(FrameHandler onFrame, EndHandler onEnd) = 0;
  virtual void stop() = 0;
  virtual bool running() const = 0;
  virtual SourceStats stats() const = 0;
};

/// A device a backend can open.
struct DeviceDescription {
  std::string uri;  ///< pass to openSource()
  std::string backend;
  std::string model;
  std::string serial;
  std::string description;
};

/// Opens "replay:PATH", "fake:NAME[?recording=PATH]", "aravis:ID", "v4l2:/dev/videoN" or "libcamera:ID". A bare
/// path is taken as replay:PATH. Errors name the URI and say why.
Result<std::unique_ptr<CaptureSource>> openSource(std::string_view uri, const SourceOptions& options = {});
/// The file or folder a source URI reads (the PATH of replay:PATH, of fake:NAME?recording=PATH or
/// of a bare path), or "" for a camera: an output must never be written over it.
std::string sourceFile(std::string_view uri);

/// Every device of every backend built in, demo camera first. `notes` receives one line per backend
/// that found nothing or failed to look ("libcamera: no cameras found").
std::vector<DeviceDescription> listDevices(std::vector<std::string>* notes = nullptr);

}  // namespace flame::capture
