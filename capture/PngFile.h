// PngFile: reads and writes PNGs through libpng with handlers of our own, so its warnings and errors never reach
// stderr, and every byte written is checked.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "capture/Result.h"

namespace flame::capture {

/// Decodes `path` as cv::imread(IMREAD_ANYDEPTH | IMREAD_ANYCOLOR) would: 8- or 16-bit, one channel
/// for a grey image, three in BGR order for a colour one (alpha dropped, palettes expanded). OpenCV's
/// own PNG decoder lets libpng print "libpng warning: …" and "libpng error: …" lines of its own;
/// here a warning (a damaged ancillary chunk) is ignored and an error becomes this one line:
/// "P: not a readable PNG (libpng: Read Error)". A size beyond kMaxFramePixels is refused before the
/// pixels are allocated.
/// The file is read whole first through readBoundedFile(), so a FIFO, a device or a folder is
/// refused unread and a file above kMaxPngFileBytes is refused before it is read.
Result<cv::Mat> readPng(const std::string& path);

/// The largest PNG file read: a 64 Mi-pixel 16-bit RGB image stored uncompressed, and some.
inline constexpr std::size_t kMaxPngFileBytes = std::size_t{800} << 20;

/// readPng() of bytes already in memory; `name` names them in messages.
Result<cv::Mat> decodePng(std::string_view bytes, const std::string& name);

/// Encodes an 8- or 16-bit image of 1 (grey), 3 (BGR) or 4 (BGRA) channels, as cv::imencode(".png")
/// would; `compression` is zlib's level, 0-9. Errors name `name`.
Result<std::vector<unsigned char>> encodePng(const cv::Mat& image, int compression, const std::string& name);

/// Encodes `image` and writes it to `path` by checked writes under a temporary name, made durable
/// and renamed into place (replacing a previous file only once the new one is whole): a full disk
/// is an error naming the file, never a short PNG. (cv::imwrite leaves its fclose unchecked.)
Status writePng(const std::string& path, const cv::Mat& image, int compression = 3);

/// True when `path` ends in .png (any case).
bool isPngPath(const std::string& path);

}  // namespace flame::capture
