// QuietLibraries: keeps FFmpeg's and OpenCV's own log lines off stderr; called first thing in main().
#pragma once

namespace flame::capture {

/// Called first thing in main() of flamectl and flamestudio, before any thread starts (setenv is
/// not safe beside a getenv on another thread, so no library does it on first use). Every failure
/// is reported once, in our own one-line error naming the file or option; the libraries beneath
/// would add lines of their own:
///  - FFmpeg (OpenCV's video backend, "partial file", "Error at MB …"): OPENCV_FFMPEG_LOGLEVEL=-8
///    (quiet), read when that backend starts;
///  - libcamera (version banner, "No IPA found"): LIBCAMERA_LOG_LEVELS=*:ERROR;
///  - OpenCV's own log ("[ WARN:0@0.1] global … imread_ …"): cv::utils::logging level SILENT;
///  - libpng: PNGs are decoded by capture/PngFile with handlers of our own (no setting needed).
/// It also bounds OpenCV's other image decoders to kMaxFramePixels (OPENCV_IO_MAX_IMAGE_PIXELS),
/// read when the first image is decoded.
/// A value the user set (OPENCV_FFMPEG_LOGLEVEL, LIBCAMERA_LOG_LEVELS, OPENCV_LOG_LEVEL,
/// OPENCV_IO_MAX_IMAGE_PIXELS) is kept.
/// Also ignores SIGXFSZ, so that a write past the file-size limit is an error (EFBIG) each writer
/// reports, not the end of the process.
void quietLibraries();

}  // namespace flame::capture
