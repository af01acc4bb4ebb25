// QuietLibraries: FFmpeg's log level through OpenCV's variable, OpenCV's and libcamera's log levels, LTTng's state dump
// off, SIGXFSZ ignored.
#include "capture/QuietLibraries.h"

#include <csignal>
#include <cstdlib>
#include <string>

#include <opencv2/core/utils/logger.hpp>

#include "capture/Limits.h"

namespace flame::capture {

void quietLibraries() {
  setenv("OPENCV_FFMPEG_LOGLEVEL", "-8", /*overwrite=*/0);
  // libcamera reads it when its logger first starts; its INFO and WARN lines ("No IPA found")
  // would interleave with flamectl's output.
  setenv("LIBCAMERA_LOG_LEVELS", "*:ERROR", /*overwrite=*/0);
  // libcamera pulls in LTTng, whose constructor reads the ELF sections of every loaded object
  // (18,000 reads) when the libcamera module loads, for a tracing session that is not there. Set
  // here, before any thread starts; a tracing session that wants the state dump sets it to 0.
  setenv("LTTNG_UST_WITHOUT_BADDR_STATEDUMP", "1", /*overwrite=*/0);
  // OpenCV's image decoders (JPEG, BMP, TIFF frames of an image folder) allocate up to 2^30 pixels
  // for whatever size a header states; ours stop at the frame cap before allocating.
  setenv("OPENCV_IO_MAX_IMAGE_PIXELS", std::to_string(kMaxFramePixels).c_str(), /*overwrite=*/0);
  if (!std::getenv("OPENCV_LOG_LEVEL")) cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  std::signal(SIGXFSZ, SIG_IGN);
}

}  // namespace flame::capture
