// VideoEncoder: H.264 MP4 through the ffmpeg program, fed raw frames over a pipe by a writer thread.
#pragma once

#include <sys/types.h>

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "capture/Result.h"

namespace flame::synthesis {

/// Writes `path` as H.264 (yuv420p, playable everywhere) at `fps`. The file is encoded under a
/// temporary name and renamed into place by close(), so a killed or failed export never leaves a
/// file that looks finished. Frames are given in the input format chosen at open(), all of the size
/// given there:
/// - Input::Rgb24: CV_8UC3 in RGB order, width × height; ffmpeg converts them to YUV and pads an
///   odd width or height to even (H.264 in yuv420p needs it) with a black column on the right or a
///   black row at the bottom;
/// - Input::Yuv420: CV_8UC1 of paddedHeight() × 3 / 2 rows by paddedWidth(), planar I420, as
///   Colormap::applyYuv420() makes them (already padded); ffmpeg converts nothing.
/// Either way the video is paddedWidth() × paddedHeight().
///
/// Threading: one thread calls open(), write(), close() and abort(). write() queues the frame and
/// returns; the encoder's own thread writes queued frames to ffmpeg's pipe, in order, so that the
/// caller renders the next frames while ffmpeg reads the previous ones. write() waits while
/// kQueueDepth frames are queued (it never drops one). When ffmpeg stops reading (it failed, or was
/// killed), the next write() or close() returns the error, naming the file, with ffmpeg's own first
/// line when it gave one, and the temporary file is gone.
class VideoEncoder {
 public:
  enum class Input { Rgb24, Yuv420 };
  /// Frames queued for ffmpeg beyond the one being written.
  static constexpr std::size_t kQueueDepth = 4;

  VideoEncoder() = default;
  ~VideoEncoder();
  VideoEncoder(const VideoEncoder&) = delete;
  VideoEncoder& operator=(const VideoEncoder&) = delete;

  /// `preset`: an x264 preset (ultrafast … veryslow). `comment`, when given, is stored as the
  /// container's "comment" tag (ffprobe -show_entries format_tags=comment reads it back).
  Status open(const std::string& path, int width, int height, double fps, const std::string& preset = "ultrafast",
              const std::string& comment = "", Input input = Input::Rgb24);
  /// Queues a copy of `frame` (the format of open()'s Input).
  Status write(const cv::Mat& frame);
  /// Queues `frame` without copying it: its buffer goes to the encoder, and `frame` comes back
  /// holding a buffer of the same size and type that ffmpeg has been given already (contents
  /// undefined), or empty; fill that one with the next frame.
  Status submit(cv::Mat& frame);
  /// Writes what is queued, closes the pipe, waits for ffmpeg and renames the video into place.
  Status close();
  int paddedWidth() const { return width_ + width_ % 2; }
  int paddedHeight() const { return height_ + height_ % 2; }
  /// The ffmpeg process while the encoder is open, else -1 (tests stop it to see the error path).
  pid_t ffmpegPid() const { return pid_; }
  /// Stops ffmpeg and removes the temporary file (the destructor does this if close() was not called).
  void abort();

 private:
  /// Checks a frame against open()'s format and size.
  Status checkFrame(const cv::Mat& frame) const;
  /// The writer thread: queued frames into the pipe until stopped or the pipe breaks.
  void run();
  /// Stops the writer thread (after it has written what is queued), closes the pipe.
  void stopWriter();
  /// Closes the pipe, waits for ffmpeg and renames the video into place when ffmpeg succeeded and
  /// read every frame; otherwise removes it and returns ffmpeg's first line.
  Status finish();
  std::string path_, tmp_, log_;
  int width_ = 0, height_ = 0;
  Input input_ = Input::Rgb24;
  int fd_ = -1;
  pid_t pid_ = -1;

  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<cv::Mat> queue_;   // frames for the pipe, oldest first
  std::vector<cv::Mat> spare_;  // buffers written already, handed back by submit()
  bool stopping_ = false;       // close(): write what is queued, then end
  bool broken_ = false;         // the pipe stopped taking bytes (ffmpeg ended)
  bool writing_ = false;        // the writer holds a frame off the queue
  uint64_t queued_ = 0, written_ = 0;
  std::thread thread_;
};

}  // namespace flame::synthesis
