// Tests of Curator on recordings written to disk: verdicts, drops, empty and dark recordings, overrides.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "SyntheticFlames.h"
#include "capture/RecordingReader.h"
#include "capture/RecordingWriter.h"
#include "core/curation/Curator.h"
#include "support/TestSupport.h"

namespace flame::curation {
namespace {

enum class Page { One, Two, Dark };

// Writes a recording whose pages show one flame, two plumes or nothing; `ids` gives frame ids.
std::string writeRecording(const std::string& dir, const std::vector<Page>& pages, std::vector<uint64_t> ids = {}) {
  if (ids.empty())
    for (std::size_t i = 0; i < pages.size(); ++i) ids.push_back(i);
  capture::RecordingInfo info;
  info.backend = "test";
  info.width = 96;
  info.height = 96;
  info.fps = 40;
  info.startTime = capture::isoTimeNow();
  capture::RecordingWriter writer;
  const std::string path = dir + "/rec.flrec";
  EXPECT_TRUE(writer.open(path, info).ok());
  for (std::size_t i = 0; i < pages.size(); ++i) {
    test::Scene s = pages[i] == Page::Two ? test::twoPlumes(96, 96) : test::oneFlame(96, 96);
    if (pages[i] == Page::Dark) s.blobs.clear();
    if (pages[i] == Page::One) s.blobs[0].amplitude *= 1.0 + 0.02 * static_cast<double>(i % 5);
    capture::Frame f = test::renderScene(s, static_cast<uint32_t>(i + 1), ids[i]);
    Status st = writer.write(f);
    EXPECT_TRUE(st.ok()) << st.error();
  }
  EXPECT_TRUE(writer.close().ok());
  return path;
}

CurateRequest request(const std::string& rec, int length) {
  CurateRequest r;
  r.recording = rec;
  r.options.runLength = length;
  return r;
}

TEST(Curator, FindsRunsBetweenMultiPlumeFrames) {
  std::vector<Page> pages(30, Page::One);
  pages[10] = Page::Two;
  pages[11] = Page::Two;
  const std::string rec = writeRecording(test::scratchDir(), pages);
  auto s = Curator::run(request(rec, 12));
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_EQ(s->acceptedCount(), 28u);
  EXPECT_EQ(s->rejectedBy(Reason::MultiplePlumes), 2u);
  ASSERT_EQ(s->runs.size(), 2u);
  EXPECT_EQ(s->runs[0], (FrameRun{0, 9}));
  EXPECT_EQ(s->runs[1], (FrameRun{12, 29}));
  EXPECT_EQ(s->selected.length(), 12u);
  EXPECT_TRUE(s->runs[1].contains(s->selected.first) && s->runs[1].contains(s->selected.last));
  // The selection matches its recording and no other.
  auto reader = capture::RecordingReader::open(rec);
  ASSERT_TRUE(reader.ok());
  EXPECT_TRUE(s->checkMatches(**reader).ok());
  const std::string other = writeRecording(test::scratchDir("other"), std::vector<Page>(30, Page::One));
  auto otherReader = capture::RecordingReader::open(other);
  ASSERT_TRUE(otherReader.ok());
  EXPECT_FALSE(s->checkMatches(**otherReader).ok());
}

TEST(Curator, DroppedFramesAreNeverBridged) {
  std::vector<Page> pages(40, Page::One);
  std::vector<uint64_t> ids;
  for (uint64_t i = 0; i < 40; ++i) ids.push_back(i < 20 ? i : i + 3);  // 3 frames lost after page 19
  const std::string rec = writeRecording(test::scratchDir(), pages, ids);
  auto s = Curator::analyze(request(rec, 25));
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_EQ(s->acceptedCount(), 40u);
  ASSERT_EQ(s->runs.size(), 2u);
  EXPECT_EQ(s->runs[0], (FrameRun{0, 19}));
  EXPECT_EQ(s->runs[1], (FrameRun{20, 39}));
  Status st = Curator::select(*s, request(rec, 25));
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().find("--length 25: no clean run is that long; the longest has 20"), std::string::npos)
      << st.error();
  ASSERT_TRUE(Curator::select(*s, request(rec, 20)).ok());
  EXPECT_EQ(s->selected.length(), 20u);
  EXPECT_TRUE(s->selected == (FrameRun{0, 19}) || s->selected == (FrameRun{20, 39}));
}

TEST(Curator, EmptyRecordingIsAnError) {
  const std::string rec = writeRecording(test::scratchDir(), {});
  auto s = Curator::run(request(rec, 10));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error(), rec + ": the recording has no frames");
}

TEST(Curator, AllDarkRecordingIsAnError) {
  const std::string rec = writeRecording(test::scratchDir(), std::vector<Page>(8, Page::Dark));
  auto s = Curator::run(request(rec, 4));
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find(rec + ": no flame in any of its 8 frames"), std::string::npos) << s.error();
}

TEST(Curator, UserOverrideIsValidated) {
  std::vector<Page> pages(20, Page::One);
  pages[8] = Page::Two;
  const std::string rec = writeRecording(test::scratchDir(), pages);
  CurateRequest r = request(rec, 5);
  r.first = 10;
  r.last = 19;
  auto s = Curator::run(r);
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_EQ(s->selected, (FrameRun{10, 19}));
  EXPECT_TRUE(s->userSelected);
  r.first = 2;
  r.last = 12;
  auto across = Curator::run(r);
  ASSERT_FALSE(across.ok());
  EXPECT_NE(across.error().find("--first 2 --last 12: not inside one clean run"), std::string::npos) << across.error();
  r.last.reset();  // --first alone takes --length frames
  auto withLength = Curator::run(r);
  ASSERT_TRUE(withLength.ok()) << withLength.error();
  EXPECT_EQ(withLength->selected, (FrameRun{2, 6}));
}

TEST(Curator, BadInputsNameTheirSource) {
  const std::string dir = test::scratchDir();
  const std::string rec = writeRecording(dir, std::vector<Page>(4, Page::One));
  CurateRequest r = request(rec, 2);
  r.roi = "0,0,500,10";
  EXPECT_NE(Curator::run(r).error().find("--roi: 0,0,500,10 does not lie inside the 96x96 frame"), std::string::npos);
  r.roi = "1,2";
  EXPECT_NE(Curator::run(r).error().find("--roi"), std::string::npos);
  r.mask = dir + "/m.png";
  EXPECT_NE(Curator::run(r).error().find("--roi and --mask"), std::string::npos);
  r.roi.clear();
  EXPECT_EQ(Curator::run(r).error(), dir + "/m.png: cannot open: No such file or directory");
  r.mask.clear();
  r.dark = dir + "/missing.fldark";
  EXPECT_NE(Curator::run(r).error().find("missing.fldark"), std::string::npos) << Curator::run(r).error();
  r.dark.clear();
  r.recording = dir + "/nothing.flrec";
  EXPECT_NE(Curator::run(r).error().find("nothing.flrec"), std::string::npos);
  r = request(rec, 2);
  r.last = 3;
  EXPECT_EQ(Curator::run(r).error(), "--last: needs --first");
}

TEST(Curator, MaskRestrictsTheAnalysis) {
  const std::string dir = test::scratchDir();
  const std::string rec = writeRecording(dir, std::vector<Page>(6, Page::Two));
  // Keep only the left part, where the main flame is.
  cv::Mat mask(96, 96, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(0, 0, 55, 96)).setTo(255);
  ASSERT_TRUE(cv::imwrite(dir + "/left.png", mask));
  CurateRequest r = request(rec, 6);
  r.mask = dir + "/left.png";
  auto s = Curator::run(r);
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_EQ(s->acceptedCount(), 6u);
  EXPECT_EQ(s->mask, dir + "/left.png");
  auto region = s->region();
  ASSERT_TRUE(region.ok());
  EXPECT_EQ(region->pixelCount(), 55 * 96);
}

}  // namespace
}  // namespace flame::curation
