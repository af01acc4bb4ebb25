// PngFile: libpng's full read API with an error handler that longjmps back and a warning handler that keeps quiet.
#include "capture/PngFile.h"

#include <png.h>

#include <cctype>
#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "capture/FileIo.h"
#include "capture/Limits.h"

namespace flame::capture {

namespace {

struct Handlers {
  std::string error;
};

[[noreturn]] void onError(png_structp png, png_const_charp message) {
  auto* h = static_cast<Handlers*>(png_get_error_ptr(png));
  if (h && h->error.empty()) h->error = message ? message : "unknown error";
  png_longjmp(png, 1);
}

void onWarning(png_structp, png_const_charp) {}  // a damaged ancillary chunk: the pixels are still whole

/// The part of a read a libpng error may jump out of: everything it fills is owned by the caller
/// (a longjmp skips destructors), and nothing live across the setjmp changes. False after an error.
bool decode(png_structp png, png_infop info, cv::Mat& image, std::vector<png_bytep>& rows, std::string& sizeError) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_info(png, info);
  const png_uint_32 width = png_get_image_width(png, info), height = png_get_image_height(png, info);
  if (!framePixelsOk(width, height)) {
    sizeError = framePixelsError(width, height);
    return true;
  }
  const int colour = png_get_color_type(png, info);
  const int bits = png_get_bit_depth(png, info);
  if (colour == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (colour == PNG_COLOR_TYPE_GRAY && bits < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (colour & PNG_COLOR_MASK_ALPHA) png_set_strip_alpha(png);
  if (bits == 16) png_set_swap(png);  // PNG is big-endian; cv::Mat holds host order
  png_set_bgr(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  const int channels = png_get_channels(png, info);
  const int depth = png_get_bit_depth(png, info) == 16 ? CV_16U : CV_8U;
  image.create(static_cast<int>(height), static_cast<int>(width), CV_MAKETYPE(depth, channels));
  rows.resize(height);
  for (png_uint_32 y = 0; y < height; ++y) rows[y] = image.ptr<png_byte>(static_cast<int>(y));
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  return true;
}

struct MemoryReader {
  std::string_view bytes;
  std::size_t at;
};

void readFromMemory(png_structp png, png_bytep data, png_size_t length) {
  auto* r = static_cast<MemoryReader*>(png_get_io_ptr(png));
  if (length > r->bytes.size() - r->at) png_error(png, "Read Error (the file ends inside the image)");
  std::memcpy(data, r->bytes.data() + r->at, length);
  r->at += length;
}

void writeToMemory(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::vector<unsigned char>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + length);
}

void flushMemory(png_structp) {}

/// The part of an encode a libpng error may jump out of (see decode()). False after an error.
bool encode(png_structp png, png_infop info, const cv::Mat& image, int compression, std::vector<unsigned char>& out) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_write_fn(png, &out, writeToMemory, flushMemory);
  const int channels = image.channels();
  const int colour = channels == 1 ? PNG_COLOR_TYPE_GRAY : channels == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_RGBA;
  const int bits = image.depth() == CV_16U ? 16 : 8;
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.cols), static_cast<png_uint_32>(image.rows), bits, colour,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, compression);
  png_write_info(png, info);
  if (channels > 1) png_set_bgr(png);  // cv::Mat colour is BGR(A)
  if (bits == 16) png_set_swap(png);   // host order to PNG's big-endian
  for (int y = 0; y < image.rows; ++y) png_write_row(png, const_cast<png_bytep>(image.ptr<png_byte>(y)));
  png_write_end(png, nullptr);
  return true;
}

}  // namespace

bool isPngPath(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".png";
}

Result<cv::Mat> readPng(const std::string& path) {
  // Read whole and bounded first: a FIFO or a device is refused unread, never waited on.
  auto bytes = readBoundedFile(path, kMaxPngFileBytes);
  if (!bytes) return fail(bytes.error());
  return decodePng(*bytes, path);
}

Result<cv::Mat> decodePng(std::string_view bytes, const std::string& name) {
  Handlers handlers;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &handlers, onError, onWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_read_struct(png ? &png : nullptr, nullptr, nullptr);
    return fail(name + ": cannot read PNG (out of memory)");
  }
  MemoryReader reader{bytes, 0};
  png_set_read_fn(png, &reader, readFromMemory);
  cv::Mat image;
  std::vector<png_bytep> rows;
  std::string sizeError;
  const bool read = decode(png, info, image, rows, sizeError);
  png_destroy_read_struct(&png, &info, nullptr);
  if (!read) return fail(name + ": not a readable PNG (libpng: " + handlers.error + ")");
  if (!sizeError.empty()) return fail(name + ": image size " + sizeError);
  return image;
}

Result<std::vector<unsigned char>> encodePng(const cv::Mat& image, int compression, const std::string& name) {
  const int depth = image.depth();
  const int channels = image.channels();
  if ((depth != CV_8U && depth != CV_16U) || (channels != 1 && channels != 3 && channels != 4))
    return fail(name + ": cannot encode PNG: only 8- or 16-bit images of 1, 3 or 4 channels are written");
  if (image.empty()) return fail(name + ": cannot encode PNG: the image is empty");
  Handlers handlers;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &handlers, onError, onWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(png ? &png : nullptr, nullptr);
    return fail(name + ": cannot encode PNG (out of memory)");
  }
  std::vector<unsigned char> out;
  const bool written = encode(png, info, image, compression, out);
  png_destroy_write_struct(&png, &info);
  if (!written) return fail(name + ": cannot encode PNG (libpng: " + handlers.error + ")");
  return out;
}

Status writePng(const std::string& path, const cv::Mat& image, int compression) {
  auto bytes = encodePng(image, compression, path);
  if (!bytes) return fail(bytes.error());
  const std::string tmp = path + ".partial";
  std::error_code ec;
  std::filesystem::remove(tmp, ec);
  FLAME_TRY(writeNewFile(tmp, bytes->data(), bytes->size()));
  Status st = std::filesystem::exists(path, ec) ? replaceDurably(tmp, path) : commitDurably(tmp, path);
  if (!st) std::filesystem::remove(tmp, ec);
  return st;
}

}  // namespace flame::capture
