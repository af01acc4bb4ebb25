// FrameSequence::open and the non-recording inputs: TIFF stacks, image folders and videos.
#include "capture/FrameSequence.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include <opencv2/imgproc.hpp>

#include "capture/FileIo.h"
#include "capture/Module.h"
#include "capture/PngFile.h"
#include "capture/RecordingReader.h"
#include "capture/TiffStack.h"

namespace flame::capture {

namespace fs = std::filesystem;

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

/// Brings a decoded image (8- or 16-bit, 1 to 4 channels) to CV_16UC1 at `bitDepth`:
/// colour becomes luminance, 8-bit data is scaled to the full range of the depth, 16-bit data is
/// kept as is (the caller has checked that it fits).
void toFrameImage(const cv::Mat& in, int bitDepth, cv::Mat& out) {
  cv::Mat gray;
  if (in.channels() == 3)
    cv::cvtColor(in, gray, cv::COLOR_BGR2GRAY);
  else if (in.channels() == 4)
    cv::cvtColor(in, gray, cv::COLOR_BGRA2GRAY);
  else
    gray = in;
  if (gray.depth() == CV_8U)
    gray.convertTo(out, CV_16U, static_cast<double>((1 << bitDepth) - 1) / 255.0);
  else if (gray.data != out.data)
    gray.copyTo(out);
}

/// Depth a 16-bit input is read at: the requested one when its values fit, else 16.
int depthFor(const cv::Mat& firstImage, int requested) {
  if (firstImage.depth() == CV_8U) return requested;
  double maxv = 0;
  cv::minMaxLoc(firstImage.reshape(1), nullptr, &maxv);
  return maxv <= (1 << requested) - 1 ? requested : 16;
}

Status checkFits(const cv::Mat& image, int bitDepth, const std::string& where) {
  if (bitDepth >= 16) return {};
  double maxv = 0;
  cv::minMaxLoc(image, nullptr, &maxv);
  if (maxv > (1 << bitDepth) - 1)
    return fail(where + ": value " + std::to_string(static_cast<int>(maxv)) + " does not fit the sequence's " +
                std::to_string(bitDepth) + " bits (its first frame did)");
  return {};
}

void fillInfo(Frame& out, std::size_t index, int bitDepth, double fps) {
  out.info = FrameInfo{};
  out.info.frameId = index;
  out.info.bitDepth = bitDepth;
  out.info.deviceTimestampNs = fps > 0 ? static_cast<int64_t>(static_cast<double>(index) * 1e9 / fps) : 0;
}

/// A decoded colour image (8-bit, 3 or 4 channels) as 8-bit BGR of the sequence's size.
Status toBgr(const cv::Mat& in, int width, int height, const std::string& where, cv::Mat& bgr) {
  if (in.cols != width || in.rows != height)
    return fail(where + ": is " + std::to_string(in.cols) + "x" + std::to_string(in.rows) + ", the first frame is " +
                std::to_string(width) + "x" + std::to_string(height));
  if (in.depth() != CV_8U || in.channels() < 3) return fail(where + ": not an 8-bit colour image");
  if (in.channels() == 4)
    cv::cvtColor(in, bgr, cv::COLOR_BGRA2BGR);
  else
    in.copyTo(bgr);
  return {};
}

bool isDigit(char c) { return c >= '0' && c <= '9'; }

/// Natural comparison: <0, 0 (the same, up to zeros leading a number) or >0.
int naturalCompare(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (isDigit(a[i]) && isDigit(b[j])) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && isDigit(a[ie])) ++ie;
      while (je < b.size() && isDigit(b[je])) ++je;
      // Compared as numbers of any length: without leading zeros, the longer is larger.
      std::size_t is = i, js = j;
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      if (ie - is != je - js) return ie - is < je - js ? -1 : 1;
      if (int c = a.compare(is, ie - is, b, js, je - js); c != 0) return c < 0 ? -1 : 1;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]) ? -1 : 1;
      ++i;
      ++j;
    }
  }
  if (i < a.size()) return 1;
  if (j < b.size()) return -1;
  return 0;
}

class TiffSequence : public FrameSequence {
 public:
  static Result<std::unique_ptr<FrameSequence>> open(const std::string& path, const SequenceOptions& options) {
    auto stack = TiffStack::open(path);
    if (!stack) return std::move(stack).takeError();
    std::unique_ptr<TiffSequence> s(new TiffSequence());
    s->stack_ = std::move(stack).value();
    cv::Mat first;
    FLAME_TRY(s->stack_->read(0, first));
    s->depth_ = depthFor(first, options.bitDepth);
    return std::unique_ptr<FrameSequence>(std::move(s));
  }
  std::size_t size() const override { return stack_->pages(); }
  int width() const override { return stack_->width(); }
  int height() const override { return stack_->height(); }
  int bitDepth() const override { return depth_; }
  double fps() const override { return 0.0; }
  std::string path() const override { return stack_->path(); }
  Status read(std::size_t index, Frame& out) override {
    if (stack_->bitsPerSample() == 16) {
      // Pages come single-channel (TiffStack makes colour gray): 16-bit ones straight into the frame, not copied.
      FLAME_TRY(stack_->read(index, out.image));
    } else {
      FLAME_TRY(stack_->read(index, raw_));
      toFrameImage(raw_, depth_, out.image);
    }
    FLAME_TRY(checkFits(out.image, depth_, stack_->path() + ": page " + std::to_string(index)));
    fillInfo(out, index, depth_, 0.0);
    return {};
  }

 private:
  std::unique_ptr<TiffStack> stack_;
  int depth_ = 12;
  cv::Mat raw_;
};

class FolderSequence : public FrameSequence {
 public:
  static Result<std::unique_ptr<FrameSequence>> open(const std::string& dir, const SequenceOptions& options) {
    std::unique_ptr<FolderSequence> s(new FolderSequence());
    s->dir_ = dir;
    std::error_code ec;
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      if (!e.is_regular_file()) continue;
      std::string ext = lower(e.path().extension().string());
      if (ext == ".png" || ext == ".tif" || ext == ".tiff") names.push_back(e.path().filename().string());
    }
    if (ec) return fail(dir + ": cannot list folder: " + ec.message());
    if (names.empty()) return fail(dir + ": folder holds no PNG or TIFF images");
    auto ordered = naturalOrder(std::move(names), dir);
    if (!ordered) return std::move(ordered).takeError();
    for (const std::string& n : *ordered) s->files_.push_back((fs::path(dir) / n).string());
    cv::Mat first;
    FLAME_TRY(s->load(0, first));
    s->width_ = first.cols;
    s->height_ = first.rows;
    s->depth_ = depthFor(first, options.bitDepth);
    s->colour_ = first.channels() >= 3 && first.depth() == CV_8U;
    return std::unique_ptr<FrameSequence>(std::move(s));
  }
  std::size_t size() const override { return files_.size(); }
  bool hasColour() const override { return colour_; }
  Status readColour(std::size_t index, cv::Mat& bgr) override {
    if (!colour_) return FrameSequence::readColour(index, bgr);
    if (index >= files_.size()) return fail(dir_ + ": image " + std::to_string(index) + " does not exist");
    cv::Mat raw;
    FLAME_TRY(load(index, raw));
    return toBgr(raw, width_, height_, files_[index], bgr);
  }
  int width() const override { return width_; }
  int height() const override { return height_; }
  int bitDepth() const override { return depth_; }
  double fps() const override { return 0.0; }
  std::string path() const override { return dir_; }
  Status read(std::size_t index, Frame& out) override {
    if (index >= files_.size()) return fail(dir_ + ": image " + std::to_string(index) + " does not exist");
    cv::Mat raw;
    FLAME_TRY(load(index, raw));
    if (raw.cols != width_ || raw.rows != height_)
      return fail(files_[index] + ": is " + std::to_string(raw.cols) + "x" + std::to_string(raw.rows) +
                  ", the first image is " + std::to_string(width_) + "x" + std::to_string(height_));
    toFrameImage(raw, depth_, out.image);
    FLAME_TRY(checkFits(out.image, depth_, files_[index]));
    fillInfo(out, index, depth_, 0.0);
    return {};
  }

 private:
  Status load(std::size_t index, cv::Mat& out) const {
    const std::string& f = files_[index];
    struct stat st {};
    if (stat(f.c_str(), &st) == 0 && st.st_size == 0) return fail(f + ": empty file (0 bytes)");
    if (isPngPath(f)) {
      // libpng's own "libpng warning/error" lines stay off stderr: the error is this one line.
      auto png = readPng(f);
      if (!png) return Error{png.error()};
      out = std::move(*png);
    } else {
      // Read whole and bounded first, as every reader does (a FIFO is refused unread).
      auto bytes = readBoundedFile(f, kMaxPngFileBytes);
      if (!bytes) return Error{bytes.error()};
      auto decoded = decodeImage(*bytes);  // OpenCV's decoders, in the media module
      if (!decoded) return fail(f + ": " + decoded.error());
      out = std::move(*decoded);
    }
    if (out.empty()) return fail(f + ": not a readable image");
    if (out.depth() != CV_8U && out.depth() != CV_16U) return fail(f + ": only 8- and 16-bit images are supported");
    return {};
  }
  std::string dir_;
  std::vector<std::string> files_;
  int width_ = 0, height_ = 0, depth_ = 12;
  bool colour_ = false;
};

class VideoSequence : public FrameSequence {
 public:
  static Result<std::unique_ptr<FrameSequence>> open(const std::string& path, const SequenceOptions& options) {
    // FFmpeg's own lines about a damaged file ("partial file", "Error at MB") are silenced by
    // quietLibraries() (capture/QuietLibraries.h) at program start: what is wrong is said once,
    // in this reader's error.
    auto decoder = newVideoDecoder();  // OpenCV's FFmpeg backend, in the media module
    if (!decoder) return fail(path + ": cannot read videos: " + decoder.error());
    std::unique_ptr<VideoSequence> s(new VideoSequence());
    s->path_ = path;
    s->cap_ = std::move(*decoder);
    if (!s->cap_->open(path)) return fail(path + ": not a readable video or image stack");
    s->fps_ = s->cap_->fps();
    if (!(s->fps_ > 0 && s->fps_ < 10000)) s->fps_ = 0;
    // What the container announces (its stream header's frame count, or duration x rate): an
    // estimate, but a file that decodes far fewer frames than it announces was cut short.
    const double announced = s->cap_->announcedFrames();
    cv::Mat first;
    if (!s->cap_->read(first)) return fail(path + ": video holds no decodable frame");
    s->width_ = first.cols;
    s->height_ = first.rows;
    s->depth_ = depthFor(first, options.bitDepth);
    s->colour_ = first.channels() >= 3 && first.depth() == CV_8U;
    // Count frames by decoding once: container frame counts are estimates.
    std::size_t n = 1;
    cv::Mat tmp;
    while (s->cap_->grab()) ++n;
    s->count_ = n;
    if (std::isfinite(announced) && announced > 0 && announced < 1e9) {
      const auto expected = static_cast<std::size_t>(std::llround(announced));
      const std::size_t slack = std::max<std::size_t>(2, expected / 100);  // estimates are off by a frame or two
      if (n + slack < expected)
        return fail(path + ": truncated or damaged: the container announces " + std::to_string(expected) +
                    " frames but only " + std::to_string(n) + " decode");
    }
    s->cap_->release();
    if (!s->cap_->open(path)) return fail(path + ": cannot reopen video");
    return std::unique_ptr<FrameSequence>(std::move(s));
  }
  std::size_t size() const override { return count_; }
  int width() const override { return width_; }
  int height() const override { return height_; }
  int bitDepth() const override { return depth_; }
  double fps() const override { return fps_; }
  std::string path() const override { return path_; }
  Status read(std::size_t index, Frame& out) override {
    FLAME_TRY(decode(index));
    toFrameImage(raw_, depth_, out.image);
    fillInfo(out, index, depth_, fps_);
    return {};
  }
  bool hasColour() const override { return colour_; }
  Status readColour(std::size_t index, cv::Mat& bgr) override {
    if (!colour_) return FrameSequence::readColour(index, bgr);
    FLAME_TRY(decode(index));
    return toBgr(raw_, width_, height_, path_ + ": frame " + std::to_string(index), bgr);
  }

 private:
  /// Decodes frame `index` into raw_.
  Status decode(std::size_t index) {
    if (index >= count_)
      return fail(path_ + ": frame " + std::to_string(index) + " does not exist (" + std::to_string(count_) +
                  " frames)");
    if (index + 1 == next_ && !raw_.empty()) return {};  // just decoded (read() then readColour())
    if (index != next_) {
      // Seeking in compressed video is inexact: reopen and decode forward to the frame.
      if (index < next_) {
        cap_->release();
        if (!cap_->open(path_)) return fail(path_ + ": cannot reopen video");
        next_ = 0;
      }
      while (next_ < index) {
        if (!cap_->grab()) return fail(path_ + ": video ended before frame " + std::to_string(index));
        ++next_;
      }
    }
    if (!cap_->read(raw_)) return fail(path_ + ": cannot decode frame " + std::to_string(index));
    ++next_;
    return {};
  }

  std::string path_;
  std::unique_ptr<VideoDecoder> cap_;
  cv::Mat raw_;
  std::size_t count_ = 0, next_ = 0;
  int width_ = 0, height_ = 0, depth_ = 12;
  double fps_ = 0;
  bool colour_ = false;
};

}  // namespace

Status FrameSequence::readColour(std::size_t, cv::Mat&) {
  return fail(path() + ": has no colour (its frames are grey)");
}

Result<std::vector<std::string>> naturalOrder(std::vector<std::string> names, const std::string& folder) {
  std::sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
    const int c = naturalCompare(a, b);
    return c != 0 ? c < 0 : a < b;
  });
  for (std::size_t i = 1; i < names.size(); ++i)
    if (naturalCompare(names[i - 1], names[i]) == 0)
      return fail(folder + ": " + names[i - 1] + " and " + names[i] +
                  " differ only in leading zeros, so the frame order is unclear; rename one of them");
  return names;
}

Result<std::unique_ptr<FrameSequence>> FrameSequence::open(const std::string& pathIn, const SequenceOptions& options) {
  if (!isSupportedBitDepth(options.bitDepth) || options.bitDepth == 16)
    return fail("--bit-depth: " + std::to_string(options.bitDepth) + " is not supported (8, 10 or 12)");
  std::string path = pathIn;
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  struct stat st {};
  if (path.empty() || stat(path.c_str(), &st) != 0) return fail(path + ": no such file or folder");
  if (S_ISDIR(st.st_mode)) {
    if (fs::exists(fs::path(path) / "recording.json") || lower(fs::path(path).extension().string()) == ".flrec") {
      auto r = RecordingReader::open(path);
      if (!r) return std::move(r).takeError();
      return std::unique_ptr<FrameSequence>(std::move(r).value());
    }
    return FolderSequence::open(path, options);
  }
  if (!S_ISREG(st.st_mode)) return fail(path + ": not a regular file or folder");
  if (st.st_size == 0) return fail(path + ": empty file (0 bytes)");
  std::string ext = lower(fs::path(path).extension().string());
  if (ext == ".tif" || ext == ".tiff") return TiffSequence::open(path, options);
  if (ext == ".png") {
    // A single image is a one-frame sequence: a folder of one.
    return fail(path + ": a single PNG is not a sequence (give the folder that holds the images)");
  }
  return VideoSequence::open(path, options);
}

}  // namespace flame::capture
