// VideoEncoder: H.264 MP4 through the ffmpeg program, fed raw RGB frames over a pipe.
#pragma once

#include <sys/types.h>

#include <string>

#include <opencv2/core.hpp>

#include "capture/Result.h"

namespace flame::synthesis {

/// Writes `path` as H.264 (yuv420p, playable everywhere) at `fps`. The file is encoded under a
/// temporary name and renamed into place by close(), so a killed or failed export never leaves a
/// file that looks finished. Frames are CV_8UC3 in RGB order, all of the size given to open(). An
/// odd width or height is padded to even (H.264 in yuv420p needs it) with a black column on the
/// right or a black row at the bottom: the video is paddedWidth() × paddedHeight().
class VideoEncoder {
 public:
  VideoEncoder() = default;
  ~VideoEncoder();
  VideoEncoder(const VideoEncoder&) = delete;
  VideoEncoder& operator=(const VideoEncoder&) = delete;

  /// `preset`: an x264 preset (ultrafast … veryslow). `comment`, when given, is stored as the
  /// container's "comment" tag (ffprobe -show_entries format_tags=comment reads it back).
  Status open(const std::string& path, int width, int height, double fps, const std::string& preset = "veryfast",
              const std::string& comment = "");
  Status write(const cv::Mat& rgb);
  Status close();
  int paddedWidth() const { return width_ + width_ % 2; }
  int paddedHeight() const { return height_ + height_ % 2; }
  /// Stops ffmpeg and removes the temporary file (the destructor does this if close() was not called).
  void abort();

 private:
  /// Closes the pipe, waits for ffmpeg and renames the video into place when ffmpeg succeeded;
  /// otherwise removes it and returns ffmpeg's first line.
  Status finish();
  std::string path_, tmp_, log_;
  int width_ = 0, height_ = 0;
  int fd_ = -1;
  pid_t pid_ = -1;
};

}  // namespace flame::synthesis
