// PngFile: reads a PNG through libpng with handlers of our own, so its warnings and errors never reach stderr.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "capture/Result.h"

namespace flame::capture {

/// Decodes `path` as cv::imread(IMREAD_ANYDEPTH | IMREAD_ANYCOLOR) would: 8- or 16-bit, one channel
/// for a grey image, three in BGR order for a colour one (alpha dropped, palettes expanded). OpenCV's
/// own PNG decoder lets libpng print "libpng warning: …" and "libpng error: …" lines of its own;
/// here a warning (a damaged ancillary chunk) is ignored and an error becomes this one line:
/// "P: not a readable PNG (libpng: Read Error)". A size beyond kMaxFramePixels is refused before the
/// pixels are allocated.
Result<cv::Mat> readPng(const std::string& path);

/// True when `path` ends in .png (any case).
bool isPngPath(const std::string& path);

}  // namespace flame::capture
