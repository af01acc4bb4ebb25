// PngFile: libpng's full read API with an error handler that longjmps back and a warning handler that keeps quiet.
#include "capture/PngFile.h"

#include <png.h>

#include <cctype>
#include <cerrno>
#include <csetjmp>
#include <cstdio>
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

}  // namespace

bool isPngPath(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".png";
}

Result<cv::Mat> readPng(const std::string& path) {
  FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) return fail(path + ": cannot open: " + errnoText(errno));
  Handlers handlers;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &handlers, onError, onWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_read_struct(png ? &png : nullptr, nullptr, nullptr);
    std::fclose(file);
    return fail(path + ": cannot read PNG (out of memory)");
  }
  png_init_io(png, file);
  cv::Mat image;
  std::vector<png_bytep> rows;
  std::string sizeError;
  const bool read = decode(png, info, image, rows, sizeError);
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(file);
  if (!read) return fail(path + ": not a readable PNG (libpng: " + handlers.error + ")");
  if (!sizeError.empty()) return fail(path + ": image size " + sizeError);
  return image;
}

}  // namespace flame::capture
