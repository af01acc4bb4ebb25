// The .flrec recording: round trip, deflate, crash-truncated files, and every bad input the reader must name.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "capture/FrameSequence.h"
#include "capture/RecordingReader.h"
#include "capture/RecordingWriter.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

using namespace flame;
using namespace flame::capture;
namespace fs = std::filesystem;

namespace {

void expectSameFrames(RecordingReader& r, int w, int h, std::size_t n) {
  ASSERT_EQ(r.size(), n);
  Frame f;
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_TRUE(r.read(i, f).ok());
    Frame want = test::syntheticFrame(w, h, i);
    ASSERT_EQ(cv::norm(f.image, want.image, cv::NORM_INF), 0.0) << "page " << i;
    EXPECT_EQ(f.info.frameId, want.info.frameId);
    EXPECT_EQ(f.info.deviceTimestampNs, want.info.deviceTimestampNs);
    EXPECT_EQ(f.info.hostTimestampNs, want.info.hostTimestampNs);
    EXPECT_DOUBLE_EQ(f.info.exposureUs, 5000);
    EXPECT_DOUBLE_EQ(f.info.gainDb, 1.5);
    EXPECT_EQ(f.info.bitDepth, 12);
  }
}

std::string errorOf(const std::string& dir) {
  auto r = RecordingReader::open(dir);
  EXPECT_FALSE(r.ok()) << dir << " opened but should not";
  return r.ok() ? "" : r.error();
}

void rewriteInfo(const std::string& dir, const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json j = nlohmann::json::parse(test::readFile(dir + "/recording.json"));
  edit(j);
  test::writeFile(dir + "/recording.json", j.dump());
}

}  // namespace

TEST(Recording, RoundTripIsBitIdentical) {
  std::string dir = test::scratchDir() + "/a.flrec";
  test::writeSyntheticRecording(dir, 64, 48, 20);
  auto r = RecordingReader::open(dir);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_FALSE((*r)->interrupted());
  EXPECT_EQ((*r)->info().framesWritten, 20u);
  EXPECT_EQ((*r)->info().width, 64);
  EXPECT_EQ((*r)->frameIdGaps(), 0u);
  expectSameFrames(**r, 64, 48, 20);
}

TEST(Recording, DeflatePagesReadBackTheSame) {
  std::string dir = test::scratchDir() + "/d.flrec";
  test::writeSyntheticRecording(dir, 50, 30, 5, 40.0, {}, /*deflate=*/true);
  auto r = RecordingReader::open(dir);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ((*r)->info().compression, "deflate");
  expectSameFrames(**r, 50, 30, 5);
}

TEST(Recording, FrameIdGapsAreKeptAsGaps) {
  std::string dir = test::scratchDir() + "/g.flrec";
  test::writeSyntheticRecording(dir, 16, 16, 4, 40.0, {10, 11, 14, 20});
  auto r = RecordingReader::open(dir);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ((*r)->frameIdGaps(), 2u + 5u);
  EXPECT_EQ((*r)->frames()[2].info.frameId, 14u);
}

TEST(Recording, RefusesToOverwriteUnlessAsked) {
  std::string dir = test::scratchDir() + "/o.flrec";
  test::writeSyntheticRecording(dir, 8, 8, 1);
  RecordingWriter w;
  RecordingInfo info;
  info.width = info.height = 8;
  Status st = w.open(dir, info);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().find("already exists"), std::string::npos);
}

// A recording whose source never started is taken back whole: its folder and the folders open()
// made for it go, a folder that was there stays, and one with frames in it is closed, not removed.
TEST(Recording, DiscardRemovesWhatItsOpenCreatedAndNothingElse) {
  const std::string base = test::scratchDir();
  RecordingInfo info;
  info.width = info.height = 8;
  info.bitDepth = 12;
  {
    RecordingWriter w;
    ASSERT_TRUE(w.open(base + "/new/deeper/a.flrec", info).ok());
    ASSERT_TRUE(fs::exists(base + "/new/deeper/a.flrec/recording.json"));
    ASSERT_TRUE(w.discard().ok());
    EXPECT_FALSE(fs::exists(base + "/new"));
    EXPECT_TRUE(fs::exists(base));
    EXPECT_FALSE(w.discard().ok()) << "a second discard has nothing to take back";
  }
  {
    // A folder the user made beforehand, with a file of theirs in it: both stay.
    fs::create_directories(base + "/mine");
    test::writeFile(base + "/mine/notes.txt", "keep");
    RecordingWriter w;
    ASSERT_TRUE(w.open(base + "/mine/b.flrec", info).ok());
    ASSERT_TRUE(w.discard().ok());
    EXPECT_FALSE(fs::exists(base + "/mine/b.flrec"));
    EXPECT_EQ(test::readFile(base + "/mine/notes.txt"), "keep");
  }
  {
    // A file that appeared inside the recording's folder keeps the folder, and says so.
    RecordingWriter w;
    ASSERT_TRUE(w.open(base + "/c.flrec", info).ok());
    test::writeFile(base + "/c.flrec/other.txt", "x");
    Status st = w.discard();
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.error().find(base + "/c.flrec"), std::string::npos) << st.error();
    EXPECT_EQ(test::readFile(base + "/c.flrec/other.txt"), "x");
  }
  {
    // Once a frame is written, discard refuses and close keeps it.
    RecordingWriter w;
    ASSERT_TRUE(w.open(base + "/d.flrec", info).ok());
    ASSERT_TRUE(w.write(test::syntheticFrame(8, 8, 0)).ok());
    Status st = w.discard();
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.error().find("holds frames"), std::string::npos) << st.error();
    ASSERT_TRUE(w.close().ok());
    auto r = RecordingReader::open(base + "/d.flrec");
    ASSERT_TRUE(r.ok()) << r.error();
    EXPECT_EQ((*r)->size(), 1u);
  }
}

TEST(Recording, WrongFrameSizeIsAnError) {
  std::string dir = test::scratchDir() + "/s.flrec";
  RecordingWriter w;
  RecordingInfo info;
  info.width = info.height = 8;
  ASSERT_TRUE(w.open(dir, info).ok());
  Frame f = test::syntheticFrame(9, 8, 0);
  Status st = w.write(f);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().find("9x8"), std::string::npos);
  EXPECT_FALSE(w.close().ok());
}

TEST(RecordingBadInput, NonexistentPath) {
  std::string e = errorOf(test::scratchDir() + "/nothing.flrec");
  EXPECT_NE(e.find("no such recording"), std::string::npos) << e;
  auto s = FrameSequence::open(test::scratchDir() + "/nothing.mp4");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find("nothing.mp4"), std::string::npos);
}

TEST(RecordingBadInput, EmptyFolder) {
  std::string dir = test::scratchDir() + "/empty.flrec";
  fs::create_directories(dir);
  std::string e = errorOf(dir);
  EXPECT_NE(e.find("recording.json: missing"), std::string::npos) << e;
  std::string plain = test::scratchDir("plain");
  auto s = FrameSequence::open(plain);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find("no PNG or TIFF images"), std::string::npos) << s.error();
}

TEST(RecordingBadInput, ZeroByteFiles) {
  std::string dir = test::scratchDir() + "/z.flrec";
  test::writeSyntheticRecording(dir, 8, 8, 2);
  { std::ofstream(dir + "/frames.tif", std::ios::trunc); }
  std::string e = errorOf(dir);
  EXPECT_NE(e.find("frames.tif: empty file"), std::string::npos) << e;
  std::string tif = test::scratchDir() + "/zero.tif";
  { std::ofstream(tif, std::ios::trunc); }
  auto s = FrameSequence::open(tif);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find("zero.tif: empty file"), std::string::npos) << s.error();
  { std::ofstream(dir + "/recording.json", std::ios::trunc); }
  EXPECT_NE(errorOf(dir).find("recording.json: not valid JSON"), std::string::npos);
}

TEST(RecordingBadInput, TruncatedTiff) {
  std::string dir = test::scratchDir() + "/t.flrec";
  test::writeSyntheticRecording(dir, 32, 32, 5);
  const std::string tif = dir + "/frames.tif";
  fs::resize_file(tif, fs::file_size(tif) - 3000);  // cuts into the last page
  std::string e = errorOf(dir);
  EXPECT_NE(e.find("frames.tif"), std::string::npos) << e;
  fs::resize_file(tif, 100);
  e = errorOf(dir);
  EXPECT_NE(e.find("frames.tif"), std::string::npos) << e;
}

TEST(RecordingBadInput, GarbageJsonl) {
  std::string dir = test::scratchDir() + "/j.flrec";
  test::writeSyntheticRecording(dir, 8, 8, 3);
  std::string text = test::readFile(dir + "/frames.jsonl");
  text.replace(text.find('\n') + 1, 5, "#$%^&");
  test::writeFile(dir + "/frames.jsonl", text);
  std::string e = errorOf(dir);
  EXPECT_NE(e.find("frames.jsonl:2: not valid JSON"), std::string::npos) << e;

  test::writeSyntheticRecording(dir, 8, 8, 3);
  text = test::readFile(dir + "/frames.jsonl");
  text.replace(text.find("\"status\":\"complete\""), 19, "\"status\":\"sparkly\"");
  test::writeFile(dir + "/frames.jsonl", text);
  e = errorOf(dir);
  EXPECT_NE(e.find("frames.jsonl:1: unknown status 'sparkly'"), std::string::npos) << e;

  test::writeSyntheticRecording(dir, 8, 8, 3);
  text = test::readFile(dir + "/frames.jsonl");
  text.replace(text.find("\"frame_id\":"), 11, "\"frame_ix\":");
  test::writeFile(dir + "/frames.jsonl", text);
  e = errorOf(dir);
  EXPECT_NE(e.find("frames.jsonl:1: missing key 'frame_id'"), std::string::npos) << e;
}

TEST(RecordingBadInput, MismatchedPageCount) {
  std::string dir = test::scratchDir() + "/m.flrec";
  test::writeSyntheticRecording(dir, 8, 8, 4);
  std::string text = test::readFile(dir + "/frames.jsonl");
  text.erase(text.rfind('\n', text.size() - 2) + 1);  // drop the last line
  test::writeFile(dir + "/frames.jsonl", text);
  std::string e = errorOf(dir);
  EXPECT_NE(e.find("lists 3 frames but recording.json says 4"), std::string::npos) << e;
  rewriteInfo(dir, [](nlohmann::json& j) { j["frames_written"] = 3; });
  e = errorOf(dir);
  EXPECT_NE(e.find("frames.tif: has 4 pages but frames.jsonl lists 3"), std::string::npos) << e;
}

TEST(RecordingBadInput, UnsupportedBitDepthAndVersion) {
  std::string dir = test::scratchDir() + "/b.flrec";
  test::writeSyntheticRecording(dir, 8, 8, 1);
  rewriteInfo(dir, [](nlohmann::json& j) { j["bit_depth"] = 14; });
  EXPECT_NE(errorOf(dir).find("unsupported bit_depth 14"), std::string::npos);
  rewriteInfo(dir, [](nlohmann::json& j) {
    j["bit_depth"] = 12;
    j["format_version"] = 99;
  });
  EXPECT_NE(errorOf(dir).find("unknown format_version 99"), std::string::npos);
  rewriteInfo(dir, [](nlohmann::json& j) {
    j["format_version"] = 1;
    j["width"] = "wide";
  });
  EXPECT_NE(errorOf(dir).find("'width' must be a whole number"), std::string::npos);
}

TEST(RecordingBadInput, PixelBeyondBitDepth) {
  std::string dir = test::scratchDir() + "/p.flrec";
  RecordingWriter w;
  RecordingInfo info;
  info.width = info.height = 4;
  info.bitDepth = 12;
  info.backend = "test";
  ASSERT_TRUE(w.open(dir, info).ok());
  Frame f = test::syntheticFrame(4, 4, 0);
  f.image.at<uint16_t>(1, 1) = 5000;
  ASSERT_TRUE(w.write(f).ok());
  ASSERT_TRUE(w.close().ok());
  auto r = RecordingReader::open(dir);
  ASSERT_TRUE(r.ok());
  Frame out;
  Status st = (*r)->read(0, out);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().find("value 5000, beyond 12 bits"), std::string::npos) << st.error();
}

// Power-loss durability: the writer flushes frames.tif and frames.jsonl every N pages or S seconds,
// whichever comes first, and never when both rules are off (then only close() flushes).
TEST(Recording, FramesAreFlushedToTheDiskEveryNPagesOrSSeconds) {
  RecordingInfo info;
  info.width = info.height = 16;
  info.backend = "test";
  struct Case {
    uint64_t frames;
    double seconds;
    uint64_t expected;  // flushes over 95 pages written
  };
  int n = 0;
  for (const Case& c : {Case{10, 0.0, 9}, Case{0, 1e-9, 95}, Case{0, 0.0, 0}, Case{40, 3600.0, 2}}) {
    const std::string dir = test::scratchDir() + "/sync" + std::to_string(++n) + ".flrec";
    RecordingWriter w;
    RecordingOptions o;
    o.syncEveryFrames = c.frames;
    o.syncEverySeconds = c.seconds;
    ASSERT_TRUE(w.open(dir, info, o).ok());
    for (int i = 0; i < 95; ++i) ASSERT_TRUE(w.write(test::syntheticFrame(16, 16, i)).ok());
    EXPECT_EQ(w.syncs(), c.expected) << "every " << c.frames << " pages or " << c.seconds << " s";
    ASSERT_TRUE(w.close(95, 0).ok());
    auto r = RecordingReader::open(dir);
    ASSERT_TRUE(r.ok()) << r.error();
    EXPECT_EQ((*r)->size(), 95u);
  }
  // The default is 1 s, whatever the rate; a negative or absurd interval is refused at open.
  EXPECT_EQ(RecordingOptions{}.syncEveryFrames, 0u);
  EXPECT_EQ(RecordingOptions{}.syncEverySeconds, 1.0);
  for (double bad : {-1.0, std::nan(""), 1e9}) {
    RecordingWriter w;
    RecordingOptions o;
    o.syncEverySeconds = bad;
    Status st = w.open(test::scratchDir() + "/bad.flrec", info, o);
    ASSERT_FALSE(st.ok()) << bad;
    EXPECT_NE(st.error().find("sync interval"), std::string::npos) << st.error();
    EXPECT_FALSE(fs::exists(test::scratchDir() + "/bad.flrec"));
  }
}

TEST(RecordingInterrupted, ReadsEveryFrameWithACompleteLine) {
  // What a kill -9 leaves: recording.json still "incomplete", a half-written last jsonl line and a
  // half-written page after the last linked one.
  std::string dir = test::scratchDir() + "/k.flrec";
  RecordingInfo info;
  info.width = info.height = 16;
  info.backend = "test";
  {
    RecordingWriter w;
    ASSERT_TRUE(w.open(dir, info).ok());
    for (int i = 0; i < 6; ++i) ASSERT_TRUE(w.write(test::syntheticFrame(16, 16, i)).ok());
    std::string keepJson = test::readFile(dir + "/recording.json");
    ASSERT_TRUE(w.close().ok());
    test::writeFile(dir + "/recording.json", keepJson);  // as if close() never ran
  }
  std::string text = test::readFile(dir + "/frames.jsonl");
  text.erase(text.size() - 20);  // line 6 cut mid-way
  test::writeFile(dir + "/frames.jsonl", text);
  { std::ofstream(dir + "/frames.tif", std::ios::app) << std::string(100, 'x'); }  // a torn page
  auto r = RecordingReader::open(dir);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_TRUE((*r)->interrupted());
  ASSERT_EQ((*r)->size(), 5u);
  Frame f;
  for (std::size_t i = 0; i < 5; ++i) {
    ASSERT_TRUE((*r)->read(i, f).ok());
    EXPECT_EQ(cv::norm(f.image, test::syntheticFrame(16, 16, i).image, cv::NORM_INF), 0.0);
  }
}

TEST(Recording, MeasuredRateComesFromDeviceTimestampsElseHostOnes) {
  capture::FrameRateMeter device;
  for (int i = 0; i < 11; ++i) {
    capture::FrameInfo f;
    f.deviceTimestampNs = 1000 + static_cast<int64_t>(i) * 7'692'308;  // 130 fps
    f.hostTimestampNs = static_cast<int64_t>(i) * 25'000'000;          // a host that saw 40 fps
    device.add(f);
  }
  EXPECT_NEAR(device.fps(), 130.0, 1e-3);
  EXPECT_EQ(device.clock(), "device");
  capture::FrameRateMeter host;
  for (int i = 0; i < 11; ++i) {
    capture::FrameInfo f;
    f.hostTimestampNs = static_cast<int64_t>(i) * 25'000'000;  // no device clock
    host.add(f);
  }
  EXPECT_NEAR(host.fps(), 40.0, 1e-9);
  EXPECT_EQ(host.clock(), "host");
  capture::FrameRateMeter one;
  one.add({});
  EXPECT_EQ(one.fps(), 0.0);
  EXPECT_EQ(one.clock(), "");
}

TEST(Recording, MeasuredRateAndMissingRowsRoundTrip) {
  std::string dir = test::scratchDir() + "/rate.flrec";
  capture::RecordingInfo info;
  info.backend = "test";
  info.width = 16;
  info.height = 8;
  info.fps = 1000.0;  // asked for
  capture::RecordingWriter writer;
  ASSERT_TRUE(writer.open(dir, info).ok());
  for (int i = 0; i < 5; ++i) {
    capture::Frame f = test::syntheticFrame(16, 8, static_cast<uint64_t>(i));
    f.info.deviceTimestampNs = 5'000'000'000 + static_cast<int64_t>(i) * 10'000'000;  // 100 fps delivered
    if (i == 2) {
      f.info.status = capture::FrameStatus::Incomplete;
      f.info.missingRows.add(3);
      f.info.missingRows.add(4);
      f.info.missingRows.add(6);
      f.info.missingLines = 3;
    }
    ASSERT_TRUE(writer.write(f).ok());
  }
  ASSERT_TRUE(writer.close(5, 0).ok());
  auto rec = capture::RecordingReader::open(dir);
  ASSERT_TRUE(rec.ok()) << rec.error();
  EXPECT_EQ((*rec)->info().fps, 1000.0);
  EXPECT_NEAR((*rec)->info().fpsMeasured, 100.0, 1e-9);
  EXPECT_EQ((*rec)->info().fpsClock, "device");
  EXPECT_EQ((*rec)->info().framesIncomplete, 1u);
  const capture::FrameInfo& f2 = (*rec)->frames()[2].info;
  EXPECT_EQ(f2.missingLines, 3u);
  ASSERT_EQ(f2.missingRows.count, 2);
  EXPECT_EQ(f2.missingRows.ranges[0], (std::array<uint16_t, 2>{3, 4}));
  EXPECT_EQ(f2.missingRows.ranges[1], (std::array<uint16_t, 2>{6, 6}));
  EXPECT_EQ((*rec)->frames()[1].info.missingLines, 0u);
  // Complete frames carry no missing-lines keys: whole recordings read as before.
  std::string jsonl = test::readFile(dir + "/frames.jsonl");
  EXPECT_EQ(jsonl.find("\"missing"), jsonl.find("\"missing_lines\":3"));
}

// #17 item 12: a closed recording whose files contradict each other is refused, naming the file and
// the field, and is left as it was: 40 pages beside an empty frames.jsonl (it read as "0 frames,
// complete"), frames_received 3 with frames_written 40, a ROI of another size than the pages, more
// incomplete frames than frames.
TEST(RecordingBadInput, FilesThatContradictEachOtherAreRefused) {
  const std::string base = test::scratchDir() + "/good.flrec";
  test::writeSyntheticRecording(base, 16, 12, 40);
  ASSERT_TRUE(RecordingReader::open(base).ok());
  struct Case {
    std::string name, expected;
    std::function<void(const std::string&)> damage;
  };
  const std::vector<Case> cases = {
      {"empty-jsonl", "frames.tif: has 40 pages but frames.jsonl lists 0 frames",
       [](const std::string& d) {
         test::writeFile(d + "/frames.jsonl", "");
         rewriteInfo(d, [](nlohmann::json& j) {
           j["frames_written"] = 0;
           j["frames_received"] = 0;
         });
       }},
      {"received", "recording.json: frames_received 3 is fewer than frames_written 40",
       [](const std::string& d) { rewriteInfo(d, [](nlohmann::json& j) { j["frames_received"] = 3; }); }},
      {"roi", "recording.json: roi 0,0,16,40 is 16x40 but width and height say 16x12",
       [](const std::string& d) {
         rewriteInfo(d, [](nlohmann::json& j) { j["roi"] = nlohmann::json::array({0, 0, 16, 40}); });
       }},
      // #17 item 15: sizes are bounded before a frame is allocated.
      {"huge", "recording.json: width x height 65535x65535 is 4294836225 pixels, more than the 67108864",
       [](const std::string& d) {
         rewriteInfo(d, [](nlohmann::json& j) {
           j["width"] = 65535;
           j["height"] = 65535;
         });
       }},
      {"incomplete", "recording.json: frames_incomplete 41 is more than frames_written 40",
       [](const std::string& d) { rewriteInfo(d, [](nlohmann::json& j) { j["frames_incomplete"] = 41; }); }},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string dir = test::scratchDir() + "/" + c.name + ".flrec";
    fs::copy(base, dir, fs::copy_options::recursive);
    c.damage(dir);
    const std::string json = test::readFile(dir + "/recording.json"), tif = test::readFile(dir + "/frames.tif");
    const std::string e = errorOf(dir);
    EXPECT_NE(e.find(dir + "/" + c.expected), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    EXPECT_EQ(test::readFile(dir + "/recording.json"), json);
    EXPECT_EQ(test::readFile(dir + "/frames.tif"), tif);
  }
  // An interrupted recording keeps its last checkpoint's counters, which may trail its pages.
  const std::string killed = test::scratchDir() + "/killed.flrec";
  fs::copy(base, killed, fs::copy_options::recursive);
  rewriteInfo(killed, [](nlohmann::json& j) {
    j["complete"] = false;
    j["frames_received"] = 3;
    j["frames_written"] = 3;
  });
  auto r = RecordingReader::open(killed);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ((*r)->size(), 40u);
}

TEST(RecordingInfo, BinningAndDecimationRoundTripOlderFilesReadAsOffAndBadValuesNameTheKey) {
  flame::capture::RecordingInfo info;
  info.backend = "fake";
  info.width = 8;
  info.height = 8;
  info.binning = {2, 1};
  info.decimation = {1, 4};
  const nlohmann::json j = info.toJson();
  EXPECT_EQ(j["binning"], (nlohmann::json{{"h", 2}, {"v", 1}}));
  EXPECT_EQ(j["decimation"], (nlohmann::json{{"h", 1}, {"v", 4}}));
  auto back = flame::capture::RecordingInfo::fromJson(j, "r.json");
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->binning, (flame::capture::PixelFactor{2, 1}));
  EXPECT_EQ(back->decimation, (flame::capture::PixelFactor{1, 4}));
  nlohmann::json old = j;
  old.erase("binning");
  old.erase("decimation");
  back = flame::capture::RecordingInfo::fromJson(old, "r.json");
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_TRUE(back->binning.off() && back->decimation.off()) << "a file written before the fields: off";
  nlohmann::json bad = j;
  bad["binning"]["h"] = 0;
  EXPECT_EQ(flame::capture::RecordingInfo::fromJson(bad, "r.json").error(),
            "r.json binning: 0x1: each factor must lie in 1..64");
  bad = j;
  bad["decimation"] = "2x2";
  EXPECT_NE(flame::capture::RecordingInfo::fromJson(bad, "r.json").error().find("r.json decimation: must be"),
            std::string::npos);
  bad = j;
  bad["binning"].erase("v");
  EXPECT_EQ(flame::capture::RecordingInfo::fromJson(bad, "r.json").error(), "r.json binning: missing key 'v'");
}
