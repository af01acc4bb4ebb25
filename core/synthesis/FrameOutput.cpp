// FrameOutput: one writer for MP4, .flrec and PNG folders, each finished by a rename.
#include "core/synthesis/FrameOutput.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include <opencv2/imgproc.hpp>

#include "capture/FileIo.h"
#include "capture/PngFile.h"

namespace flame::synthesis {

namespace fs = std::filesystem;

FrameOutput::Kind FrameOutput::kindOf(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".mp4") return Kind::Mp4;
  if (ext == ".flrec") return Kind::Recording;
  return Kind::PngFolder;
}

capture::OutputKind FrameOutput::outputKindOf(const std::string& path) {
  switch (kindOf(path)) {
    case Kind::Mp4:
      return capture::OutputKind::Video;
    case Kind::Recording:
      return capture::OutputKind::Recording;
    case Kind::PngFolder:
      break;
  }
  return capture::OutputKind::ImageFolder;
}

FrameOutput::~FrameOutput() {
  if (open_) abort();
}

Status FrameOutput::open(const std::string& pathIn, const OutputOptions& options, const Colormap& colormap) {
  std::string path = pathIn;
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  if (options.width <= 0 || options.height <= 0) return fail(path + ": output size must be positive");
  std::error_code ec;
  if (fs::exists(path, ec) && !options.overwrite) return fail(path + ": already exists (use --overwrite)");
  kind_ = kindOf(path);
  // Overwrite replaces only an output of the kind written: never a user's folder or file.
  FLAME_TRY(capture::checkReplaceable(path, outputKindOf(path)));
  path_ = path;
  options_ = options;
  colormap_ = &colormap;
  written_ = 0;
  if (options_.display.mode == DisplayMapping::Mode::Absolute) {
    options_.display.low = 0;
    options_.display.high = (1 << options.bitDepth) - 1;
  }
  nlohmann::json meta = {{"display", options_.display.toJson(options.bitDepth)}};
  if (!options.colour.empty()) meta["colour"] = options.colour;
  const std::string metadata = meta.dump();
  if (kind_ == Kind::Mp4) {
    FLAME_TRY(video_.open(path, options.width, options.height, options.fps, options.preset, metadata,
                          options.rgbFrames ? VideoEncoder::Input::Rgb24 : VideoEncoder::Input::Yuv420));
  } else if (kind_ == Kind::Recording) {
    tmp_ = path + ".partial";
    fs::remove_all(tmp_, ec);
    capture::RecordingInfo info;
    info.backend = options.source;
    info.deviceId = options.source;
    info.model = options.source;
    info.pixelFormat = "Mono16";
    info.bitDepth = options.bitDepth;
    info.width = options.width;
    info.height = options.height;
    info.fps = options.fps;
    recording_ = std::make_unique<capture::RecordingWriter>();
    capture::RecordingOptions ro;
    ro.syncEveryFrames = 0;  // a .partial made again from the model: flushed once, before it is renamed
    ro.syncEverySeconds = 0;
    // enqueue() keeps at most kQueued frames queued, and the writer holds one more: with the one
    // being filled here, a pool of kQueued + 2 always has a free buffer.
    constexpr std::size_t kQueued = 4;
    ro.queueDepth = kQueued;
    FLAME_TRY(recording_->open(tmp_, info, ro));
    pool_ = std::make_unique<capture::FramePool>(kQueued + 2, options.width, options.height);
  } else {
    tmp_ = path + ".partial";
    fs::remove_all(tmp_, ec);
    fs::create_directories(tmp_, ec);
    if (ec) return fail(tmp_ + ": cannot create folder: " + ec.message());
    std::ofstream file(tmp_ + "/display.json");
    file << metadata << "\n";
    file.close();
    if (!file) {
      fs::remove_all(tmp_, ec);
      return fail(tmp_ + "/display.json: cannot write");
    }
  }
  open_ = true;
  return {};
}

Status FrameOutput::write(const cv::Mat& frame16) {
  if (!open_) return fail(path_ + ": output not open");
  if (frame16.type() != CV_16UC1 || frame16.cols != options_.width || frame16.rows != options_.height)
    return fail(path_ + ": frame is not " + std::to_string(options_.width) + "x" + std::to_string(options_.height) +
                " 16-bit");
  if (kind_ == Kind::Recording) {
    capture::FrameRef f = pool_->acquire();
    if (!f) return fail(path_ + ": no free frame buffer for the recording's writer");  // see open()
    frame16.copyTo(f->image);
    f->info.frameId = written_;
    f->info.bitDepth = options_.bitDepth;
    f->info.deviceTimestampNs = static_cast<int64_t>(static_cast<double>(written_) * 1e9 / options_.fps);
    FLAME_TRY(recording_->enqueue(f));
    ++written_;
    return {};
  }
  if (kind_ == Kind::Mp4 && !options_.rgbFrames) {
    colormap_->applyYuv420(frame16, options_.display.low, options_.display.high, yuv_);
    FLAME_TRY(video_.submit(yuv_));  // yuv_ comes back as a buffer ffmpeg has read
    ++written_;
    return {};
  }
  colormap_->apply(frame16, options_.display.low, options_.display.high, rgb_);
  return writeRgb(rgb_);
}

Status FrameOutput::writeRgb(const cv::Mat& rgb) {
  if (!open_) return fail(path_ + ": output not open");
  if (kind_ == Kind::Recording) return fail(path_ + ": a recording holds grayscale frames, not colour");
  if (kind_ == Kind::Mp4) {
    if (!options_.rgbFrames) return fail(path_ + ": this video takes 16-bit frames (open it with rgbFrames for RGB)");
    FLAME_TRY(video_.write(rgb));
  } else {
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%06llu.png", static_cast<unsigned long long>(written_));
    cv::cvtColor(rgb, bgr_, cv::COLOR_RGB2BGR);
    // Encoded in memory and written by a checked write: cv::imwrite leaves the flush of its FILE
    // unchecked, so on a full disk it returned true for 0-byte files.
    auto png = capture::encodePng(bgr_, 3, tmp_ + name);
    if (!png) return fail(png.error());
    FLAME_TRY(capture::writeNewFile(tmp_ + name, png->data(), png->size()));
  }
  ++written_;
  return {};
}

Status FrameOutput::close() {
  if (!open_) return fail(path_ + ": output not open");
  open_ = false;
  if (kind_ == Kind::Mp4) return video_.close();
  Status st;
  if (kind_ == Kind::Recording) st = recording_->close(written_, 0);
  std::error_code ec;
  if (!st) {
    fs::remove_all(tmp_, ec);
    return st;
  }
  // The previous output (with overwrite) is removed only once the new one is durable in its place.
  if (Status s = capture::replaceDurably(tmp_, path_); !s) {
    fs::remove_all(tmp_, ec);
    return s;
  }
  return {};
}

void FrameOutput::abort() {
  open_ = false;
  video_.abort();
  if (recording_) (void)recording_->close(written_, 0);
  std::error_code ec;
  if (!tmp_.empty()) fs::remove_all(tmp_, ec);
}

}  // namespace flame::synthesis
