// ReplaySource and FrameSequence inputs: recordings, TIFF stacks, image folders and videos played as a camera.
#include <gtest/gtest.h>
#include <tiffio.h>

#include <limits>

#include <filesystem>
#include <mutex>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "capture/Acquisition.h"
#include "capture/FrameSequence.h"
#include "capture/PngFile.h"
#include "capture/replay/ReplaySource.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

using namespace flame;
using namespace flame::capture;
namespace fs = std::filesystem;

namespace {

/// Collects copies of every frame it is offered, on its own worker thread.
class Collector : public QueuedConsumer {
 public:
  explicit Collector(std::size_t depth = 64) : QueuedConsumer(depth) { startWorker(); }
  ~Collector() override { finish(); }
  std::string name() const override { return "collector"; }
  std::vector<Frame> frames;

 protected:
  void process(const Frame& f) override { frames.push_back({f.image.clone(), f.info}); }
};

}  // namespace

TEST(Replay, PlaysARecordingWithItsMetadataAndGaps) {
  std::string dir = test::scratchDir() + "/r.flrec";
  test::writeSyntheticRecording(dir, 32, 24, 6, 40.0, {0, 1, 2, 5, 6, 7});
  SourceOptions o;
  o.realtime = false;
  auto src = ReplaySource::open(dir, o);
  ASSERT_TRUE(src.ok()) << src.error();
  EXPECT_EQ((*src)->info().width, 32);
  EXPECT_EQ((*src)->info().fps, 40.0);
  Collector c;
  Acquisition acq(**src);
  acq.addConsumer(c);
  ASSERT_TRUE(acq.start().ok());
  EXPECT_TRUE(acq.wait(0, 30).ok());
  acq.stop();
  c.finish();
  ASSERT_EQ(c.frames.size(), 6u);
  EXPECT_EQ(c.frames[3].info.frameId, 5u);
  EXPECT_EQ((*src)->stats().received, 6u);
  EXPECT_EQ((*src)->stats().droppedTransport, 2u);
  for (std::size_t i = 0; i < 6; ++i)
    EXPECT_EQ(cv::norm(c.frames[i].image, test::syntheticFrame(32, 24, i).image, cv::NORM_INF), 0.0);
}

// A replay has one pixel format: asking for it (as a recording of what the studio shows does) is
// accepted, asking for another is refused naming the source.
TEST(Replay, AcceptsItsOwnPixelFormatAndRefusesAnother) {
  std::string dir = test::scratchDir() + "/fmt.flrec";
  test::writeSyntheticRecording(dir, 16, 8, 2, 40.0);
  auto src = ReplaySource::open(dir, SourceOptions{});
  ASSERT_TRUE(src.ok()) << src.error();
  const std::string own = (*src)->info().pixelFormat;
  ASSERT_FALSE(own.empty());
  EXPECT_EQ((*src)->capabilities().pixelFormats, std::vector<std::string>{own});
  EXPECT_TRUE((*src)->setPixelFormat(own).ok());
  const Status other = (*src)->setPixelFormat(own == "Mono8" ? "Mono16" : "Mono8");
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.error().find(dir), std::string::npos) << other.error();
  EXPECT_NE(other.error().find("pixel format"), std::string::npos) << other.error();
}

TEST(Replay, PacesAtTheRecordedRate) {
  std::string dir = test::scratchDir() + "/p.flrec";
  test::writeSyntheticRecording(dir, 8, 8, 9);  // 40 fps: 8 intervals = 200 ms
  auto src = ReplaySource::open(dir);
  ASSERT_TRUE(src.ok());
  Collector c;
  Acquisition acq(**src);
  acq.addConsumer(c);
  auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(acq.start().ok());
  ASSERT_TRUE(acq.wait(0, 30).ok());
  double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(s, 0.19);
  EXPECT_LT(s, 2.0);
}

TEST(Replay, LoopsWithIncreasingFrameIds) {
  std::string dir = test::scratchDir() + "/l.flrec";
  test::writeSyntheticRecording(dir, 8, 8, 3);
  SourceOptions o;
  o.realtime = false;
  o.loop = true;
  auto src = ReplaySource::open(dir, o);
  ASSERT_TRUE(src.ok());
  Collector c;
  Acquisition acq(**src);
  acq.addConsumer(c);
  acq.setFrameLimit(7);
  ASSERT_TRUE(acq.start().ok());
  ASSERT_TRUE(acq.wait(0, 30).ok());
  acq.stop();
  c.finish();
  ASSERT_EQ(c.frames.size(), 7u);
  for (std::size_t i = 1; i < 7; ++i) EXPECT_GT(c.frames[i].info.frameId, c.frames[i - 1].info.frameId);
  EXPECT_EQ(cv::norm(c.frames[3].image, c.frames[0].image, cv::NORM_INF), 0.0);
}

TEST(Replay, ImageFolderOf16BitPngsKeepsValues) {
  std::string dir = test::scratchDir();
  for (int i = 0; i < 3; ++i)
    ASSERT_TRUE(cv::imwrite(dir + "/img" + std::to_string(i) + ".png", test::syntheticFrame(20, 10, i).image));
  auto seq = FrameSequence::open(dir);
  ASSERT_TRUE(seq.ok()) << seq.error();
  EXPECT_EQ((*seq)->size(), 3u);
  EXPECT_EQ((*seq)->bitDepth(), 12);
  Frame f;
  ASSERT_TRUE((*seq)->read(2, f).ok());
  EXPECT_EQ(cv::norm(f.image, test::syntheticFrame(20, 10, 2).image, cv::NORM_INF), 0.0);
}

// #17 item 10: an image folder is read in natural order (f1, f2, …, f10), not as text (f1, f10, f2).
TEST(Replay, ImageFolderIsReadInNaturalOrder) {
  auto ordered = naturalOrder({"f10.png", "f2.png", "f1.png", "f11.png", "g1.png", "f9.tif", "f100.png"}, "DIR");
  ASSERT_TRUE(ordered) << ordered.error();
  EXPECT_EQ(*ordered,
            (std::vector<std::string>{"f1.png", "f2.png", "f9.tif", "f10.png", "f11.png", "f100.png", "g1.png"}));
  auto multi = naturalOrder({"run2_f10.png", "run10_f1.png", "run2_f9.png", "run2_f010x.png"}, "DIR");
  ASSERT_TRUE(multi) << multi.error();
  EXPECT_EQ(*multi, (std::vector<std::string>{"run2_f9.png", "run2_f10.png", "run2_f010x.png", "run10_f1.png"}));
  // Numbers longer than any integer still compare as numbers.
  auto longer = naturalOrder({"f100000000000000000000001.png", "f99999999999999999999999.png"}, "DIR");
  ASSERT_TRUE(longer) << longer.error();
  EXPECT_EQ(longer->front(), "f99999999999999999999999.png");
  // f01 and f1 name the same number: no order is guessed.
  auto ambiguous = naturalOrder({"f2.png", "f01.png", "f1.png"}, "DIR");
  ASSERT_FALSE(ambiguous);
  EXPECT_EQ(ambiguous.error(),
            "DIR: f01.png and f1.png differ only in leading zeros, so the frame order is unclear; rename one of them");

  // On disk: frame k holds the value k, whatever the text order of the names.
  const std::string dir = test::scratchDir();
  for (int i = 1; i <= 12; ++i)
    ASSERT_TRUE(cv::imwrite(dir + "/f" + std::to_string(i) + ".png", cv::Mat(6, 8, CV_16UC1, cv::Scalar(i * 100))));
  auto seq = FrameSequence::open(dir);
  ASSERT_TRUE(seq) << seq.error();
  ASSERT_EQ((*seq)->size(), 12u);
  Frame f;
  for (std::size_t i = 0; i < 12; ++i) {
    ASSERT_TRUE((*seq)->read(i, f));
    EXPECT_EQ(f.image.at<uint16_t>(0, 0), (i + 1) * 100) << "frame " << i;
  }
  ASSERT_TRUE(cv::imwrite(dir + "/f01.png", cv::Mat(6, 8, CV_16UC1, cv::Scalar(1))));
  auto refused = FrameSequence::open(dir);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error(), dir +
                                 ": f01.png and f1.png differ only in leading zeros, so the frame order is unclear; "
                                 "rename one of them");
}

TEST(Replay, SixteenBitDataBeyondTheDepthIsReadAs16Bit) {
  std::string dir = test::scratchDir();
  cv::Mat img(4, 4, CV_16UC1, cv::Scalar(60000));
  ASSERT_TRUE(cv::imwrite(dir + "/a.png", img));
  auto seq = FrameSequence::open(dir);
  ASSERT_TRUE(seq.ok());
  EXPECT_EQ((*seq)->bitDepth(), 16);
}

TEST(Replay, MultiPageTiffStack) {
  std::string file = test::scratchDir() + "/stack.tif";
  std::vector<cv::Mat> pages;
  for (int i = 0; i < 4; ++i) pages.push_back(test::syntheticFrame(24, 16, i).image);
  ASSERT_TRUE(cv::imwritemulti(file, pages));
  auto seq = FrameSequence::open(file);
  ASSERT_TRUE(seq.ok()) << seq.error();
  ASSERT_EQ((*seq)->size(), 4u);
  Frame f;
  ASSERT_TRUE((*seq)->read(3, f).ok());
  EXPECT_EQ(cv::norm(f.image, pages[3], cv::NORM_INF), 0.0);
  EXPECT_EQ(f.info.frameId, 3u);
}

TEST(Replay, EightBitColourVideoBecomesScaledLuminance) {
  std::string file = test::scratchDir() + "/v.avi";
  cv::VideoWriter vw(file, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, cv::Size(32, 32), true);
  ASSERT_TRUE(vw.isOpened());
  for (int i = 0; i < 10; ++i) vw.write(cv::Mat(32, 32, CV_8UC3, cv::Scalar(255, 255, 255)));
  vw.release();
  SequenceOptions o;
  o.bitDepth = 12;
  auto seq = FrameSequence::open(file, o);
  ASSERT_TRUE(seq.ok()) << seq.error();
  EXPECT_EQ((*seq)->size(), 10u);
  EXPECT_NEAR((*seq)->fps(), 25.0, 0.01);
  Frame f;
  ASSERT_TRUE((*seq)->read(4, f).ok());
  EXPECT_EQ(f.image.type(), CV_16UC1);
  double mn = 0, mx = 0;
  cv::minMaxLoc(f.image, &mn, &mx);
  EXPECT_GE(mn, 4000);  // white, scaled from 255 into 12 bits (JPEG may shave a level)
  EXPECT_LE(mx, 4095);
  ASSERT_TRUE((*seq)->read(1, f).ok());  // backwards: reopens and decodes forward
}

// A real MP4 (FFmpeg, its index at the front) cut at 60 % of its bytes still opens, announces its
// 100 frames and decodes fewer: it is refused as truncated, naming the file and both counts; the
// whole file reads all 100.
TEST(Replay, ATruncatedVideoIsRefusedWithTheFramesItAnnouncesAndDecodes) {
  if (!test::haveProgram("ffmpeg")) GTEST_SKIP() << "ffmpeg is not installed";
  const std::string dir = test::scratchDir(), whole = dir + "/whole.mp4", cut = dir + "/cut.mp4";
  auto made = test::run({"ffmpeg", "-loglevel", "error", "-f", "lavfi", "-i", "testsrc=size=64x48:rate=25", "-frames:v",
                         "100", "-c:v", "mpeg4", "-q:v", "2", "-movflags", "+faststart", whole});
  ASSERT_EQ(made.exitCode, 0) << made.err;
  auto seq = FrameSequence::open(whole);
  ASSERT_TRUE(seq.ok()) << seq.error();
  EXPECT_EQ((*seq)->size(), 100u);
  const std::string bytes = test::readFile(whole);
  test::writeFile(cut, bytes.substr(0, bytes.size() * 6 / 10));
  auto truncated = FrameSequence::open(cut);
  ASSERT_FALSE(truncated.ok()) << "a cut video opened with " << (*truncated)->size() << " frames";
  EXPECT_NE(truncated.error().find(cut + ": truncated or damaged: the container announces 100 frames but only "),
            std::string::npos)
      << truncated.error();
}

TEST(Replay, GarbageFileIsNamed) {
  std::string file = test::scratchDir() + "/junk.mp4";
  test::writeFile(file, std::string(1000, '\x42'));
  auto seq = FrameSequence::open(file);
  ASSERT_FALSE(seq.ok());
  EXPECT_NE(seq.error().find("junk.mp4"), std::string::npos) << seq.error();
}

TEST(Replay, UnknownSchemeIsNamed) {
  auto s = openSource("warp:drive");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find("unknown source 'warp:drive'"), std::string::npos) << s.error();
}

TEST(Replay, FloatTiffWithNaNIsRefusedByName) {
  // Frames are integers from the camera; a float stack (which may hold NaN or infinities) is
  // refused at the door rather than converted with a silent guess.
  std::string file = test::scratchDir() + "/float.tif";
  cv::Mat img(8, 8, CV_32FC1, cv::Scalar(1.5f));
  img.at<float>(2, 3) = std::numeric_limits<float>::quiet_NaN();
  img.at<float>(4, 4) = std::numeric_limits<float>::infinity();
  ASSERT_TRUE(cv::imwrite(file, img));
  auto seq = FrameSequence::open(file);
  ASSERT_FALSE(seq.ok());
  EXPECT_NE(seq.error().find(file), std::string::npos) << seq.error();
  EXPECT_NE(seq.error().find("not unsigned integers"), std::string::npos) << seq.error();
}

// #17 item 14: PNGs are decoded by capture/PngFile (libpng with handlers of our own, so it prints
// nothing) exactly as cv::imread(ANYDEPTH | ANYCOLOR) decoded them: grey and colour, 8 and 16 bits,
// with alpha (dropped).
TEST(Replay, PngFramesDecodeAsOpenCvDecodedThem) {
  const std::string dir = test::scratchDir();
  cv::Mat grey16(9, 13, CV_16UC1), colour8(9, 13, CV_8UC3), alpha8(9, 13, CV_8UC4), colour16(9, 13, CV_16UC3);
  cv::randu(grey16, 0, 65535);
  cv::randu(colour8, 0, 255);
  cv::randu(alpha8, 0, 255);
  cv::randu(colour16, 0, 65535);
  cv::Mat grey8;
  cv::extractChannel(colour8, grey8, 1);
  const std::vector<std::pair<std::string, cv::Mat>> images = {
      {"grey8", grey8}, {"grey16", grey16}, {"colour8", colour8}, {"alpha8", alpha8}, {"colour16", colour16}};
  for (const auto& [name, image] : images) {
    const std::string path = dir + "/" + name + ".png";
    ASSERT_TRUE(cv::imwrite(path, image));
    const cv::Mat want = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
    auto got = capture::readPng(path);
    ASSERT_TRUE(got.ok()) << name << ": " << got.error();
    ASSERT_EQ(got->type(), want.type()) << name;
    EXPECT_EQ(cv::norm(*got, want, cv::NORM_INF), 0.0) << name;
  }
  auto missing = capture::readPng(dir + "/none.png");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("none.png: cannot open"), std::string::npos) << missing.error();
  test::writeFile(dir + "/text.png", "not a png at all");
  auto text = capture::readPng(dir + "/text.png");
  ASSERT_FALSE(text.ok());
  EXPECT_NE(text.error().find("text.png: not a readable PNG (libpng: "), std::string::npos) << text.error();
}

namespace {

/// Writes `pages` with libtiff itself: byte order "l" or "b", strips of `rowsPerStrip` rows, compressed or not.
bool writeTiff(const std::string& path, const std::vector<cv::Mat>& pages, char order, uint32_t rowsPerStrip,
               uint16_t compression) {
  const char mode[] = {'w', order, '\0'};
  TIFF* tif = TIFFOpen(path.c_str(), mode);
  if (tif == nullptr) return false;
  for (const cv::Mat& page : pages) {
    const cv::Mat m = page.clone();  // libtiff byte-swaps what it writes to a big-endian file in place
    TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, static_cast<uint32_t>(m.cols));
    TIFFSetField(tif, TIFFTAG_IMAGELENGTH, static_cast<uint32_t>(m.rows));
    TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, 16);
    TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, 1);
    TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    TIFFSetField(tif, TIFFTAG_COMPRESSION, compression);
    TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, rowsPerStrip);
    for (int y = 0; y < m.rows; ++y)
      if (TIFFWriteScanline(tif, const_cast<uint16_t*>(m.ptr<uint16_t>(y)), static_cast<uint32_t>(y), 0) < 0) {
        TIFFClose(tif);
        return false;
      }
    TIFFWriteDirectory(tif);
  }
  TIFFClose(tif);
  return true;
}

}  // namespace

// Uncompressed pages whose strips follow each other are read in one piece (capture/TiffStack.cpp);
// the values must be those libtiff decodes strip by strip, in either byte order, and compressed
// pages keep the strip-by-strip path.
TEST(Replay, TiffPagesReadInOnePieceHoldTheValuesOfEveryByteOrderAndCompression) {
  std::vector<cv::Mat> pages;
  for (int i = 0; i < 3; ++i) pages.push_back(test::syntheticFrame(37, 29, i).image);
  pages[1].at<uint16_t>(28, 36) = 0x0fed;  // the last pixel of a page, in its last (short) strip
  struct Case {
    char order;
    uint32_t rows;
    uint16_t compression;
  };
  for (const Case c : {Case{'l', 4, COMPRESSION_NONE}, Case{'b', 4, COMPRESSION_NONE}, Case{'l', 29, COMPRESSION_NONE},
                       Case{'b', 5, COMPRESSION_LZW}, Case{'l', 1, COMPRESSION_ADOBE_DEFLATE}}) {
    const std::string file = test::scratchDir() + "/stack_" + c.order + std::to_string(c.rows) + "_" +
                             std::to_string(c.compression) + ".tif";
    ASSERT_TRUE(writeTiff(file, pages, c.order, c.rows, c.compression)) << file;
    auto seq = FrameSequence::open(file);
    ASSERT_TRUE(seq.ok()) << seq.error();
    ASSERT_EQ((*seq)->size(), 3u);
    Frame f;
    for (std::size_t i : {2u, 0u, 1u}) {
      ASSERT_TRUE((*seq)->read(i, f).ok()) << file;
      EXPECT_EQ(cv::norm(f.image, pages[i], cv::NORM_INF), 0.0) << file << " page " << i;
    }
  }
}
