// Module: the parts of capture that pull in large libraries, built as shared modules of their own and
// loaded the first time a URI or file needs them (as OpenCV loads its videoio plugins and libcamera
// its IPA modules).
//
//   libflame_capture_aravis.so     the demo camera (fake:) and Aravis cameras (aravis:), with GLib
//   libflame_capture_libcamera.so  libcamera cameras (libcamera:), with libcamera and LTTng
//   libflame_capture_media.so      videos and non-PNG images, with OpenCV's videoio and imgcodecs
//
// A program that never opens a camera or a video (`flamectl --help`, `info`, `curate` on a
// recording) loads none of them. They sit beside libflame_capture.so; $FLAME_MODULE_DIR names another
// folder. Each exports one C function, flame_capture_NAME_module(), returning its ModuleTable
// (FLAME_CAPTURE_MODULE below).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "capture/CaptureSource.h"
#include "capture/Result.h"

namespace flame::capture {

/// Raised whenever ModuleTable or what it points to changes: a module built from other sources is
/// refused by name instead of crashing.
inline constexpr int kModuleAbi = 1;

/// One URI scheme a camera module serves.
struct SourceBackend {
  const char* scheme;  ///< "fake", "aravis", "libcamera"
  Result<std::unique_ptr<CaptureSource>> (*open)(std::string_view rest, const SourceOptions& options);
  std::vector<DeviceDescription> (*list)(std::vector<std::string>* notes);
};

/// A video decoder (the media module: OpenCV's FFmpeg backend). Not thread-safe.
class VideoDecoder {
 public:
  virtual ~VideoDecoder() = default;
  virtual bool open(const std::string& path) = 0;
  virtual void release() = 0;
  virtual double fps() const = 0;
  /// The container's own frame count (an estimate), or <= 0 when it says nothing.
  virtual double announcedFrames() const = 0;
  virtual bool grab() = 0;
  /// Decodes the next frame (BGR or grey, 8 or 16 bits) into `out`.
  virtual bool read(cv::Mat& out) = 0;
};

/// A video encoder through OpenCV's FFmpeg backend (the media module), for fixture videos.
class VideoFileWriter {
 public:
  virtual ~VideoFileWriter() = default;
  /// `fourcc`: four characters ("FFV1", "mp4v"). False when FFmpeg cannot open `path`.
  virtual bool open(const std::string& path, const char fourcc[4], double fps, int width, int height) = 0;
  virtual void write(const cv::Mat& bgr) = 0;
  virtual void release() = 0;
};

/// What a module exports. Only the members of its kind are set.
struct ModuleTable {
  int abi = kModuleAbi;
  std::vector<SourceBackend> backends;  ///< camera modules
  std::unique_ptr<VideoDecoder> (*newVideoDecoder)() = nullptr;
  std::unique_ptr<VideoFileWriter> (*newVideoWriter)() = nullptr;
  /// Decodes an image file's bytes as cv::imdecode(ANYDEPTH | ANYCOLOR); empty when undecodable.
  cv::Mat (*decodeImage)(const std::string& bytes) = nullptr;
};

/// Loads libflame_capture_NAME.so once (later calls return the same table). The error is one line
/// naming the file and what the loader said.
Result<const ModuleTable*> loadModule(std::string_view name);

/// The folder modules are loaded from: $FLAME_MODULE_DIR, else the one holding libflame_capture.so.
std::string moduleDir();

/// The media module's pieces; each error names the module file.
Result<std::unique_ptr<VideoDecoder>> newVideoDecoder();
Result<std::unique_ptr<VideoFileWriter>> newVideoWriter();
Result<cv::Mat> decodeImage(const std::string& bytes);

}  // namespace flame::capture

/// Defines module NAME's entry point, returning `table` (a ModuleTable built once).
#define FLAME_CAPTURE_MODULE(NAME, table)                              \
  extern "C" __attribute__((visibility("default")))                    \
  const flame::capture::ModuleTable* flame_capture_##NAME##_module() { \
    return &(table);                                                   \
  }
