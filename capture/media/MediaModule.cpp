// The media module (libflame_capture_media.so): OpenCV's FFmpeg video reader and writer and its image
// decoders, behind capture/Module.h. Only what OpenCV's videoio and imgcodecs bring (some 240 shared
// libraries) lives here, so that programs load them only to read a video or a non-PNG image.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "capture/Module.h"

namespace flame::capture {

namespace {

class FfmpegDecoder final : public VideoDecoder {
 public:
  bool open(const std::string& path) override {
    if (!cap_.open(path, cv::CAP_FFMPEG)) return false;
    cap_.set(cv::CAP_PROP_CONVERT_RGB, 1);
    return true;
  }
  void release() override { cap_.release(); }
  double fps() const override { return cap_.get(cv::CAP_PROP_FPS); }
  double announcedFrames() const override { return cap_.get(cv::CAP_PROP_FRAME_COUNT); }
  bool grab() override { return cap_.grab(); }
  bool read(cv::Mat& out) override { return cap_.read(out) && !out.empty(); }

 private:
  cv::VideoCapture cap_;
};

class FfmpegWriter final : public VideoFileWriter {
 public:
  bool open(const std::string& path, const char fourcc[4], double fps, int width, int height) override {
    return writer_.open(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]), fps,
                        cv::Size(width, height), true);
  }
  void write(const cv::Mat& bgr) override { writer_.write(bgr); }
  void release() override { writer_.release(); }

 private:
  cv::VideoWriter writer_;
};

cv::Mat decode(const std::string& bytes) {
  if (bytes.empty()) return {};
  try {
    const cv::Mat encoded(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
    return cv::imdecode(encoded, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  } catch (const cv::Exception&) {
    return {};
  }
}

const ModuleTable kTable = [] {
  ModuleTable t;
  t.newVideoDecoder = [] { return std::unique_ptr<VideoDecoder>(new FfmpegDecoder()); };
  t.newVideoWriter = [] { return std::unique_ptr<VideoFileWriter>(new FfmpegWriter()); };
  t.decodeImage = decode;
  return t;
}();

}  // namespace

}  // namespace flame::capture

FLAME_CAPTURE_MODULE(media, flame::capture::kTable)
