// V4l2Source: a Video4Linux2 camera ("v4l2:/dev/videoN") streamed through mmap buffers into a FramePool.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "capture/CaptureSource.h"
#include "capture/SequenceCounter.h"
#include "capture/formats/PixelFormat.h"
#include "capture/v4l2/V4l2Device.h"

namespace flame::capture {

/// A V4L2 capture device. open() negotiates one of the formats of capture/formats/PixelFormat.h
/// (keeping the driver's current one when it is supported, else the deepest the device offers) and
/// reads the exposure, gain and frame-rate controls. start() allocates driver buffers (REQBUFS,
/// QUERYBUF, mmap, QBUF, STREAMON) and a thread that polls, dequeues, unpacks into the FramePool and
/// requeues at once; stop() undoes all of it.
///
/// Controls: exposure is V4L2_CID_EXPOSURE_ABSOLUTE (units of 100 µs; auto exposure is switched to
/// manual first); gain is V4L2_CID_GAIN, else V4L2_CID_ANALOGUE_GAIN. V4L2 defines no unit for gain,
/// so gainDb carries the driver's raw value and gain ranges are in those units. Exposure and gain
/// may be set while streaming; format and frame rate (VIDIOC_S_PARM, read back) only when stopped.
/// Frame ids are the driver's sequence numbers, unwrapped to 64 bits; a gap counts as frames
/// dropped in transport. A buffer flagged V4L2_BUF_FLAG_ERROR, or shorter than the image, is
/// delivered as Incomplete.
class V4l2Source : public CaptureSource {
 public:
  /// `path` is a device node ("/dev/video0"; a bare number N means /dev/videoN).
  static Result<std::unique_ptr<V4l2Source>> open(const std::string& path, const SourceOptions& options = {},
                                                  std::shared_ptr<V4l2Device> device = systemV4l2Device());
  /// Every capture device with a supported format; notes get one line for anything skipped.
  static std::vector<DeviceDescription> list(std::vector<std::string>* notes,
                                             const std::shared_ptr<V4l2Device>& device = systemV4l2Device());
  ~V4l2Source() override;

  SourceInfo info() const override;
  SourceCapabilities capabilities() const override;
  Status setExposureUs(double us) override;
  Status setGainDb(double gain) override;
  Status setFrameRate(double fps) override;
  Status setPixelFormat(std::string_view name) override;
  /// Through the V4L2 crop selection (VIDIOC_S_SELECTION, V4L2_SEL_TGT_CROP) with the format set to
  /// the crop's size, so the sensor window is read out unscaled. What the driver applied (it may
  /// align the rectangle) is read back into info().roi. An empty ROI restores the full frame.
  Status setRoi(const Roi& roi) override;
  /// The device's controls (capture/v4l2/V4l2Controls.h); a write refreshes exposure and gain in info().
  Result<std::vector<Feature>> features() const override;
  Result<Feature> setFeature(std::string_view name, std::string_view value) override;
  Status start(FrameHandler onFrame, EndHandler onEnd) override;
  void stop() override;
  bool running() const override { return running_.load(); }
  SourceStats stats() const override;

  /// Driver buffers requested at start().
  static constexpr unsigned kDriverBuffers = 8;

 private:
  struct Control {
    uint32_t id = 0;  // 0: the device has no such control
    int32_t min = 0, max = 0, step = 1;
  };
  struct Mapping {
    void* addr = nullptr;
    std::size_t length = 0;
  };

  V4l2Source() = default;
  Status negotiateFormat();
  Status readFormat();
  void readControls();
  void readFrameRate();
  Status setControl(const Control& c, int32_t value, const char* what);
  Status ioctlStatus(unsigned long request, void* arg, const char* name) const;
  void releaseBuffers();
  void run();
  void finish(Status why);

  std::shared_ptr<V4l2Device> device_;
  int fd_ = -1;
  SourceOptions options_;
  std::string path_;
  std::vector<uint32_t> offered_;  // fourccs the device lists that the table knows
  const PixelFormat* format_ = nullptr;
  std::size_t bytesPerLine_ = 0;
  std::size_t sizeImage_ = 0;
  bool canSetFrameRate_ = false;
  bool canCrop_ = false;  // the driver answers VIDIOC_G_SELECTION for CROP_BOUNDS
  Roi cropBounds_;
  Control exposure_, exposureAuto_, gain_;
  SourceCapabilities caps_;

  mutable std::mutex infoMutex_;
  SourceInfo info_;

  std::vector<Mapping> buffers_;
  std::unique_ptr<FramePool> pool_;
  FrameHandler onFrame_;
  EndHandler onEnd_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  std::atomic<bool> stopRequested_{false};
  std::atomic<bool> streaming_{false};

  mutable std::mutex statsMutex_;
  SourceStats stats_;
  SequenceCounter sequence_;
};

}  // namespace flame::capture
