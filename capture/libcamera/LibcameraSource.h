// LibcameraSource: a camera driven through libcamera ("libcamera:ID"), raw stream unpacked into a FramePool.
#pragma once

#include <memory>
#include <string>

#include "capture/CaptureSource.h"

namespace flame::capture {

/// A libcamera camera (libcamera 0.0.3 API). open() acquires the camera and configures one stream,
/// StreamRole::Raw (falling back to VideoRecording), in the format preferredLibcameraFormat() picks.
/// start() allocates buffers with a FrameBufferAllocator, maps them, and queues one Request per
/// buffer; each completed Request is handed from libcamera's thread to the source's own thread
/// (the completion handler only queues it), unpacked, reused (Request::reuse) and queued again.
/// Exposure is controls::ExposureTime (µs), gain controls::AnalogueGain (linear; converted to dB);
/// both may change while streaming and apply from the next request. The sequence numbers of the
/// frame buffers give the frame ids; gaps count as transport drops, FrameError as Incomplete.
class LibcameraSource : public CaptureSource {
 public:
  static Result<std::unique_ptr<LibcameraSource>> open(const std::string& id, const SourceOptions& options = {});
  /// Every camera libcamera finds; with none, one note "libcamera: no cameras found".
  static std::vector<DeviceDescription> list(std::vector<std::string>* notes);
  ~LibcameraSource() override;

  SourceInfo info() const override;
  SourceCapabilities capabilities() const override;
  Status setExposureUs(double us) override;
  Status setGainDb(double db) override;
  Status setFrameRate(double fps) override;
  Status setPixelFormat(std::string_view name) override;
  /// The camera's controls (Camera::controls()) as a feature tree (capture/libcamera/LibcameraControls.h),
  /// with the values the newest completed request's metadata reports, else those queued, else the
  /// defaults. A write is range-checked and queued with the next request (with the first ones, when
  /// stopped); while streaming it returns the value the metadata of the request that carried it
  /// reports (waiting up to 1 s for it; after that, the value queued).
  Result<std::vector<Feature>> features() const override;
  Result<Feature> setFeature(std::string_view name, std::string_view value) override;
  Status start(FrameHandler onFrame, EndHandler onEnd) override;
  void stop() override;
  bool running() const override;
  SourceStats stats() const override;

  struct Impl;

 private:
  LibcameraSource();
  std::unique_ptr<Impl> impl_;
};

}  // namespace flame::capture
