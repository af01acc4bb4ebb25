// FakeV4l2Device: an in-process V4L2 driver (mmap buffer queue, formats, controls, S_PARM) behind the V4l2Device
// interface.
#pragma once

#include <linux/videodev2.h>

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "capture/v4l2/V4l2Device.h"

namespace flame::capture::test {

/// What one fake camera node offers.
struct FakeCameraConfig {
  std::vector<uint32_t> formats;  ///< fourccs ENUM_FMT lists, in order
  uint32_t current = 0;           ///< the format G_FMT reports before any S_FMT (0: formats[0])
  uint32_t width = 64, height = 48;
  uint32_t rowPadding = 0;  ///< bytes the driver adds to each row's bytesperline
  bool capture = true;      ///< false: a metadata node (no V4L2_CAP_VIDEO_CAPTURE)
  bool hasExposure = true;  ///< V4L2_CID_EXPOSURE_ABSOLUTE 1..10000 (×100 µs) and EXPOSURE_AUTO
  bool hasGain = true;      ///< V4L2_CID_GAIN 0..100
  std::vector<uint32_t> rates = {10, 25, 30, 60};  ///< discrete frame rates (fps)
  bool canCrop = true;                             ///< VIDIOC_G/S_SELECTION crop (left/top/size aligned to 2 pixels)
  std::string card = "Fake Sensor";
};

/// Frames are produced by the test, one call at a time, so that every case is deterministic.
struct FakeFrame {
  std::vector<uint8_t> bytes;  ///< copied to the buffer; bytesused = its size (clipped to the buffer)
  uint32_t flags = 0;          ///< e.g. V4L2_BUF_FLAG_ERROR
  uint32_t skip = 0;           ///< sequence numbers lost before this frame
};

class FakeV4l2Device final : public V4l2Device {
 public:
  void addCamera(const std::string& path, FakeCameraConfig config);

  int open(const std::string& path, int flags) override;
  int close(int fd) override;
  int ioctl(int fd, unsigned long request, void* arg) override;
  void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset) override;
  int munmap(void* addr, std::size_t length) override;
  int poll(struct pollfd* fds, nfds_t count, int timeoutMs) override;
  std::vector<std::string> deviceNodes() override;

  // Test side. All are thread-safe.
  /// Fills the oldest queued buffer of `path`; false (and the frame counted as lost by the
  /// sequence) when the application has none queued.
  bool produce(const std::string& path, const FakeFrame& frame);
  /// Waits until `path` has at least `n` buffers queued by the application.
  bool waitQueued(const std::string& path, std::size_t n, int timeoutMs = 2000);
  /// The camera is unplugged: poll reports POLLERR, DQBUF fails with ENODEV.
  void disconnect(const std::string& path);
  /// The next `n` polls report POLLIN with no buffer ready (DQBUF then answers EAGAIN).
  void spuriousWakeups(const std::string& path, int n);
  /// Current values for checks.
  int32_t control(const std::string& path, uint32_t id);
  v4l2_pix_format format(const std::string& path);
  v4l2_rect crop(const std::string& path);
  bool streaming(const std::string& path);
  std::size_t mappedBuffers(const std::string& path);
  std::size_t allocatedBuffers(const std::string& path);
  int openCount() const;
  int eagainCount() const;  ///< DQBUF calls answered EAGAIN

 private:
  struct Buffer {
    std::vector<uint8_t> memory;
    enum State { Dequeued, Queued, Done } state = Dequeued;
    v4l2_buffer meta{};
    int mapped = 0;
  };
  struct Camera {
    FakeCameraConfig config;
    v4l2_pix_format fmt{};
    v4l2_fract interval{1, 30};
    v4l2_rect crop{};
    std::map<uint32_t, int32_t> controls;
    std::vector<Buffer> buffers;
    std::deque<uint32_t> queued, done;
    bool streaming = false;
    bool gone = false;
    int spurious = 0;
    uint32_t sequence = 0;
  };

  void computeFormat(Camera& c, v4l2_pix_format& f) const;
  int fail(int e);
  int handle(Camera& c, unsigned long request, void* arg);
  Camera* cameraOf(int fd);

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::string, Camera> cameras_;
  std::map<int, std::string> fds_;
  int nextFd_ = 100;
  int eagain_ = 0;
};

/// Encodes 12-bit values into a raw V4L2 image of `fourcc` (Y12 or Y12P) with the given stride.
std::vector<uint8_t> encodeFrame(uint32_t fourcc, const std::vector<uint16_t>& pixels, uint32_t width, uint32_t height,
                                 uint32_t bytesPerLine);

}  // namespace flame::capture::test
