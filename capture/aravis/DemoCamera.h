// DemoCamera: the in-process GigE Vision fake camera on loopback that streams a fixture flame (fake:NAME).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "capture/CaptureSource.h"
#include "capture/Frame.h"
#include "capture/FrameSequence.h"

namespace flame::capture {

/// How to start the demo camera.
struct DemoOptions {
  std::string name = "demo";  ///< the camera's serial number (1–15 letters, digits, '-' or '_')
  std::string recording;      ///< frames to stream; "" finds the bundled one (see DemoCamera::findRecording)
  bool generate = false;      ///< send the generated flame even when a recording could be found
  double fps = 40.0;
  int bitDepth = 12;  ///< significant bits of the source frames (12: the camera's own numbers in every 12-bit format)
  /// The pixel format the camera is in when a client connects (a real camera keeps what it was last
  /// set to): Mono8, Mono12, Mono12Packed, Mono12p (the default) or Mono16.
  std::string pixelFormat = "Mono12p";
  int width = 1000;  ///< size of the generated flame, used only when no recording is found
  int height = 1000;
  double lostPacketRatio = 0.0;  ///< fraction of GVSP packets the camera drops (it never resends them)
  Status check() const;
};

/// A 12-bit GigE Vision camera: an ArvGvFakeCamera listening on 127.0.0.1 (GVCP port 3956, so one
/// per host at a time; start() refuses, saying so, when another camera holds that port) with a
/// GenICam description of its own (genicamXml()) whose PixelFormat offers Mono8, Mono12,
/// Mono12Packed, Mono12p and Mono16. Its fill pattern sends the frames of a recording, in order and
/// looping, packed in whichever of those formats a client selected, at `fps`, honouring the ROI a
/// client sets, brightened or darkened by the exposure and gain a client sets
/// (exposureSignalScale(): the recording's own values at 10 ms and 0 dB). With no recording to be
/// found it sends a generated flickering plume so that the studio still works out of the box.
/// Clients reach it through the real Aravis backend at address(), which checks that the camera
/// answering there is this one: its serial is the name, and its GigE Vision user-defined name a
/// token of this instance (token()), so that two demo cameras started at the same instant (two
/// studios) cannot answer for each other either. In trigger mode it takes a software trigger
/// (TriggerSource Software) within a quarter of a frame period (the fake checks its trigger latch
/// four times a period), or waits for Line0, which nothing drives; two triggers within one such
/// check give one frame, as a real camera ignores a trigger while busy. The fill pattern runs on
/// the fake camera's thread; the counters may be read from any thread.
class DemoCamera {
 public:
  static Result<std::unique_ptr<DemoCamera>> start(const DemoOptions& options);
  ~DemoCamera();
  DemoCamera(const DemoCamera&) = delete;
  DemoCamera& operator=(const DemoCamera&) = delete;

  /// Opens "fake:NAME" (NAME optional, then optionally "?recording=PATH": the frames to stream,
  /// else the bundled flame): starts a demo camera and connects an AravisSource to it. `rest` is
  /// what follows "fake:".
  static Result<std::unique_ptr<CaptureSource>> open(std::string_view rest, const SourceOptions& options = {});
  /// The name and recording of what follows "fake:" ("NAME[?recording=PATH]"); errors name the URI.
  static Result<DemoOptions> parseUri(std::string_view rest);
  /// The demo camera as a device entry (it is started only when opened).
  static std::vector<DeviceDescription> list(std::vector<std::string>* notes);
  /// The bundled flame: fixtures/data/steady.flrec (or share/flamestudio/steady.flrec) searched
  /// upwards from the working directory and from the executable's folder; "" when there is none.
  static std::string findRecording();
  /// The demo camera's GenICam XML: Aravis's fake-camera description (its registers are what the
  /// fake implements) with the PixelFormat enumeration replaced by the five formats above. Also
  /// handed to arv-fake-gv-camera-0.8 -g by the tests, for a camera that comes up in Mono8.
  static std::string genicamXml();
  /// Writes genicamXml() to `path`; errors name the file.
  static Status writeGenicamXml(const std::string& path);

  std::string address() const { return "127.0.0.1"; }
  const std::string& name() const { return options_.name; }
  /// What this instance wrote to its GigE Vision user-defined name register: unique per process
  /// and instance ("fl" + pid + "-" + count, at most 15 characters).
  const std::string& token() const { return token_; }
  /// The recording streamed, or "" when the frames are generated.
  const std::string& recording() const { return recordingPath_; }
  int width() const { return width_; }
  int height() const { return height_; }
  std::size_t sourceFrames() const;
  uint64_t framesSent() const { return sent_.load(); }
  /// Which source frame (index into the recording) went out under GigE block id `rawId`, for the
  /// last time it was used; empty when that id was not sent (or too long ago).
  std::optional<std::size_t> sourceIndexOfId(uint16_t rawId) const;
  /// The source frame at `index`, as sent at full size (read from the recording, or generated)
  /// at the default exposure and no gain.
  Status sourceFrame(std::size_t index, Frame& out) const;
  /// The exposure the frames are sent as recorded at (the fake camera's default, 10 ms).
  static constexpr double kDefaultExposureUs = 10000.0;
  /// What the frames sent are multiplied by (then clipped at full scale) at an exposure and gain:
  /// exposure / kDefaultExposureUs × 10^(gain/20), as a sensor's signal (GainRaw is in whole dB).
  static double exposureSignalScale(double exposureUs, double gainDb);
  /// What the demo camera's sensor does with BinningHorizontal/Vertical and
  /// DecimationHorizontal/Vertical: each pixel out is the sum of a binning.h x binning.v block of
  /// sensor pixels (charge binning: brighter by the block's size), clipped at `fullScale`, and of
  /// the binned pixels every decimation.h-th column and decimation.v-th row is kept. `out` is
  /// src.cols / (b.h·d.h) x src.rows / (b.v·d.v), CV_16UC1.
  static void binAndDecimate(const cv::Mat& src, PixelFactor binning, PixelFactor decimation, int fullScale,
                             cv::Mat& out);
  /// The registers behind the demo camera's DecimationHorizontal/Vertical (not in Aravis's fake):
  /// they hold the factor minus one, so that a fake that never wrote them decimates by 1.
  static constexpr uint32_t kDecimationHorizontalRegister = 0x140;
  static constexpr uint32_t kDecimationVerticalRegister = 0x144;

 private:
  DemoCamera() = default;
  friend struct DemoFill;  // the fill-pattern callback Aravis calls
  void fillBuffer(void* buffer, uint32_t pixelFormat);
  void packRows(const cv::Mat& src, uint32_t pixelFormat, uint8_t* data, std::size_t capacity, int w, int h, int x0,
                int y0);
  void generate(std::size_t index, cv::Mat& out) const;

  DemoOptions options_;
  std::string recordingPath_;
  std::string token_;
  void* gv_ = nullptr;  // ArvGvFakeCamera*, kept out of this header with the rest of GLib
  int width_ = 0;
  int height_ = 0;
  mutable std::mutex sourceMutex_;  // the sequence reader is not thread-safe
  std::unique_ptr<FrameSequence> sequence_;
  cv::Mat plume_;  // generated mode: the base plume, shifted and scaled per frame
  Frame scratch_;
  cv::Mat scaled_;  // scratch_ brightened or darkened (fill thread only)
  cv::Mat binned_;  // scratch_ binned and decimated (fill thread only)
  std::atomic<uint64_t> sent_{0};
  mutable std::mutex logMutex_;
  // Held by the fill callback while it runs. Aravis guards the callback with a GLib mutex, which
  // is a futex that ThreadSanitizer cannot see; this one publishes everything start() set up to
  // the camera's thread, and lets the destructor know no fill is under way, in terms it can check.
  std::mutex fillMutex_;
  bool attached_ = false;
  std::vector<int64_t> idToIndex_;    // 65536 entries, −1 = not sent
  std::vector<uint16_t> rowScratch_;  // one row of values before packing (fill thread only)
};

}  // namespace flame::capture
