// AravisSource: GigE Vision and USB3 Vision cameras through Aravis 0.8, behind the CaptureSource interface.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "capture/CaptureSource.h"

namespace flame::capture {

class DemoCamera;

/// Settings of the Aravis backend beyond SourceOptions.
struct AravisOptions {
  std::size_t streamBuffers = 16;  ///< ArvBuffers recycled between Aravis's stream thread and ours (≥ 16)
  /// Frames that arrived with missing packets or a bad size are delivered with status Incomplete /
  /// Corrupt. When false they are dropped instead and counted in droppedTransport, so that every
  /// frame not received whole leaves a frame-id gap.
  bool keepIncomplete = true;
  int dataBitDepth = 0;  ///< significant bits of 16-bit formats (the demo camera: 12); 0: the format's own
  /// No frame for this long while free-running (or for ten frame periods, if longer) means the
  /// camera is lost: 60 frames at 40 fps, far beyond any hiccup of a working camera.
  double lostAfterS = 1.5;
  /// A GigE camera another controller holds (a killed flamectl's connection lives on until the
  /// camera's heartbeat timeout) is asked again for control every second for this long, then
  /// refused naming the holder's IP.
  double controlWaitS = 10.0;
  std::string uri;  ///< what the user asked for ("aravis:ID", "fake:NAME"), for messages; default aravis:ID
  /// The serial number the camera must report (the demo camera: its name); "" checks the device
  /// that answered against the ID it was opened by instead. A mismatch is refused, naming both.
  std::string expectedSerial;
  /// The GigE Vision user-defined name (bootstrap register 0xE8) the camera must hold: the demo
  /// camera's per-instance token, which tells two demo cameras of the same name apart. "" skips it.
  std::string expectedUserName;
  std::string backend = "aravis";
  Status check() const;
};

/// Aravis's own counters for the current (or last) stream, to be checked against ours.
struct AravisTransportStats {
  uint64_t completed = 0;      ///< arv_stream_get_statistics: n_completed_buffers
  uint64_t failures = 0;       ///< n_failures (missing packets, timeouts, size mismatches)
  uint64_t underruns = 0;      ///< no ArvBuffer queued when a frame arrived
  uint64_t resentPackets = 0;  ///< arv_gv_stream_get_statistics (GigE only)
  uint64_t missingPackets = 0;
  // Ours, splitting SourceStats::droppedTransport: frame ids that never arrived, and buffers
  // Aravis delivered as failed that were dropped (keepIncomplete false, or a first buffer whose
  // leader was lost: it has no id to place it by).
  uint64_t idGapFrames = 0;
  uint64_t failedBuffersDropped = 0;
  uint64_t failedBuffersSeen = 0;  ///< every failed buffer popped (delivered or not): equals `failures` after stop()
};

/// A camera opened by Aravis device id ("Aravis-Fake-GV01", a serial, or an IP address). After
/// connecting, open() checks that the camera which answered is the one named (serial, device id,
/// user id, MAC or IP address) and refuses another, naming both. With no pixel format asked for it
/// sets the deepest format the camera offers that the pipeline unpacks, the packed one among equals
/// (Mono12p over Mono12: three bytes a pixel pair instead of four).
/// Threading (beyond CaptureSource's contract): Aravis's stream thread only assembles packets into
/// ArvBuffers; our own delivery thread pops each buffer, unpacks it into a FramePool frame, pushes
/// the ArvBuffer back and calls the FrameHandler. Exposure and gain may be set while streaming;
/// ROI, pixel format and trigger mode only while stopped. GigE: automatic packet size, socket
/// buffer AUTO, packet resend on; for loopback cameras (a camera process on this host) the largest
/// packet the camera allows, and the packet-socket receiver disabled (as root it would receive
/// nothing there). Camera lost (control channel gone, or no frame for
/// lostAfterS while free-running) ends the stream with an Error naming the camera.
class AravisSource : public CaptureSource {
 public:
  /// `id` empty: the first camera Aravis finds.
  static Result<std::unique_ptr<AravisSource>> open(std::string_view id, const SourceOptions& options = {},
                                                    const AravisOptions& aravis = {});
  /// Every GigE Vision / USB3 Vision camera on the system (not the in-process demo camera).
  static std::vector<DeviceDescription> list(std::vector<std::string>* notes);
  ~AravisSource() override;

  SourceInfo info() const override;
  SourceCapabilities capabilities() const override;

  Status setExposureUs(double us) override;
  Status setGainDb(double db) override;
  Status setFrameRate(double fps) override;
  Status setRoi(const Roi& roi) override;
  Status setPixelFormat(std::string_view name) override;
  Status setTrigger(const TriggerSettings& trigger) override;
  Status softwareTrigger() override;
  /// BinningHorizontal/Vertical and DecimationHorizontal/Vertical, range-checked, written and read
  /// back; the region is then set to the same place on the sensor in the new pixels where the
  /// camera did not do so itself.
  Status setBinning(const PixelFactor& binning) override;
  Status setDecimation(const PixelFactor& decimation) override;
  /// The camera's GenICam node map (capture/aravis/AravisFeatures.h). Writes go through the
  /// feature's typed setter and are read back; exposure, gain, rate and ROI shown by info() follow.
  Result<std::vector<Feature>> features() const override;
  Result<Feature> setFeature(std::string_view name, std::string_view value) override;

  Status start(FrameHandler onFrame, EndHandler onEnd) override;
  /// Stops the camera, then delivers what Aravis still holds (frames finish or fail within its
  /// frame-retention time), so that after it returns our counters and Aravis's agree.
  void stop() override;
  bool running() const override;
  SourceStats stats() const override;

  AravisTransportStats transportStats() const;
  /// GigE: the stream packet size in bytes (GevSCPSPacketSize, read from the camera); 0 otherwise.
  /// A camera on a loopback address gets the largest it allows (see open()).
  unsigned packetSize() const;
  /// How the stream thread's priority was raised, or why it could not be ("" before the first start).
  std::string priorityNote() const;
  TriggerMode triggerMode() const;
  /// The in-process demo camera behind a fake:NAME source; nullptr for real cameras.
  const DemoCamera* demoCamera() const { return demo_.get(); }
  /// Makes this source own the demo camera it was opened on (kept alive until the source is gone).
  void attachDemo(std::shared_ptr<DemoCamera> demo) { demo_ = std::move(demo); }

 private:
  struct Impl;
  AravisSource();
  std::shared_ptr<DemoCamera> demo_;  // declared first: destroyed after the camera connection
  // Shared with a start that a camera left unanswered: its thread keeps the state alive until
  // Aravis returns (see start()).
  std::shared_ptr<Impl> impl_;
};

}  // namespace flame::capture
