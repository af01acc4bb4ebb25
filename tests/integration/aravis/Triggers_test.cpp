// Triggers over GigE Vision on loopback: software triggers counted against the frames, missed ones as drops, a
// line trigger that never comes, bad --trigger values; against the demo camera and arv-fake-gv-camera-0.8.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "capture/RecordingReader.h"
#include "support/GigeFakes.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

namespace fs = std::filesystem;
using namespace flame::capture;
using flame::test::ExternalFake;
using flame::test::kFakeTool;
using flame::test::LoopbackLock;
using flame::test::runFlamectl;

namespace {

// A small recording for the demo camera to stream (fake:NAME?recording=PATH), once per test.
std::string demoUri(const std::string& dir, const std::string& name) {
  const std::string source = dir + "/demo-source.flrec";
  if (!fs::exists(source)) flame::test::writeSyntheticRecording(source, 64, 48, 20, 40.0);
  return "fake:" + name + "?recording=" + source;
}

nlohmann::json recordingJson(const std::string& out) {
  return nlohmann::json::parse(flame::test::readFile(out + "/recording.json"));
}

std::size_t lines(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

// One `flamectl record --json` from a demo camera of its own (named `name`) into DIR/NAME.flrec.
struct DemoRecord {
  std::string dir, out;
  flame::test::RunResult run;
  nlohmann::json json;  // the --json summary (null when flamectl failed)
};

DemoRecord recordFromDemo(const std::string& name, const std::vector<std::string>& args) {
  DemoRecord rec;
  rec.dir = flame::test::scratchDir();
  rec.out = rec.dir + "/" + name + ".flrec";
  std::vector<std::string> all = {"record", "--source", demoUri(rec.dir, name), "--out", rec.out, "--json"};
  all.insert(all.end(), args.begin(), args.end());
  rec.run = runFlamectl(all, 120.0);
  if (rec.run.exitCode == 0) rec.json = nlohmann::json::parse(rec.run.out);
  return rec;
}

}  // namespace

TEST(Triggers, TheDemoCameraListsItsTriggerSourcesAndReadsBackWhatWasSet) {
  LoopbackLock lock;
  const std::string dir = flame::test::scratchDir();
  auto opened = openSource(demoUri(dir, "trigcaps"));
  ASSERT_TRUE(opened.ok()) << opened.error();
  CaptureSource& s = **opened;
  const SourceCapabilities caps = s.capabilities();
  EXPECT_EQ(caps.triggerModes,
            (std::vector<TriggerMode>{TriggerMode::FreeRun, TriggerMode::Software, TriggerMode::External}));
  EXPECT_EQ(caps.triggerLines, std::vector<std::string>{"Line0"});
  EXPECT_EQ(caps.triggerActivations, std::vector<std::string>{"RisingEdge"});
  EXPECT_EQ(s.info().trigger.mode, TriggerMode::FreeRun) << "a camera is opened free-running";

  TriggerSettings line;
  line.mode = TriggerMode::External;
  line.line = "line0";  // the camera's spelling is found without regard to case
  line.activation = "risingedge";
  ASSERT_TRUE(s.setTrigger(line).ok());
  EXPECT_EQ(s.info().trigger.mode, TriggerMode::External);
  EXPECT_EQ(s.info().trigger.line, "Line0");
  EXPECT_EQ(s.info().trigger.activation, "RisingEdge");
  auto mode = s.setFeature("TriggerMode", "Off");  // the feature browser's way: info() follows
  ASSERT_TRUE(mode.ok()) << mode.error();
  EXPECT_EQ(s.info().trigger.mode, TriggerMode::FreeRun);
  ASSERT_TRUE(s.setTriggerMode(TriggerMode::Software).ok());
  EXPECT_EQ(s.info().trigger.mode, TriggerMode::Software);
  EXPECT_TRUE(s.info().trigger.line.empty());

  line.line = "Line3";
  flame::Status bad = s.setTrigger(line);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("--trigger Line3"), std::string::npos) << bad.error();
  EXPECT_NE(bad.error().find("allowed: free-run, software, Line0"), std::string::npos) << bad.error();
  EXPECT_EQ(s.info().trigger.mode, TriggerMode::Software) << "a refused trigger changed the camera";
  line.line = "Line0";
  line.activation = "FallingEdge";
  bad = s.setTrigger(line);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("--trigger-activation FallingEdge"), std::string::npos) << bad.error();
  EXPECT_NE(bad.error().find("allowed: RisingEdge"), std::string::npos) << bad.error();
  EXPECT_EQ(s.info().trigger.mode, TriggerMode::Software);
  ASSERT_TRUE(s.setTriggerMode(TriggerMode::FreeRun).ok());
  EXPECT_EQ(s.info().trigger.mode, TriggerMode::FreeRun);
}

TEST(Triggers, ASoftwareTriggeredRecordOfNFramesHasOneFramePerTriggerAtTheTriggerRate) {
  LoopbackLock lock;
  const DemoRecord rec =
      recordFromDemo("trigsoft", {"--trigger", "software", "--trigger-rate", "10", "--frames", "12"});
  ASSERT_EQ(rec.run.exitCode, 0) << rec.run.err;
  const std::string& out = rec.out;
  const nlohmann::json& j = rec.json;
  std::cout << "software trigger at 10 Hz: " << j["triggers"].dump() << ", " << j["fps_measured"] << " fps measured\n";
  EXPECT_EQ(j["trigger"], "software");
  EXPECT_EQ(j["written"], 12);
  EXPECT_EQ(j["triggers"]["sent"], 12);
  EXPECT_EQ(j["triggers"]["answered"], 12);
  EXPECT_EQ(j["triggers"]["missed"], 0);
  EXPECT_EQ(j["dropped"], 0);
  EXPECT_EQ(j["stop_reason"], "frame_count");
  // The frames came at the triggers' pace, not at the camera's free-running 40 fps.
  ASSERT_TRUE(j["fps_measured"].is_number());
  EXPECT_NEAR(j["fps_measured"].get<double>(), 10.0, 2.5);
  EXPECT_EQ(j["fps_requested"], 10.0);

  const auto info = recordingJson(out);
  EXPECT_EQ(info["trigger"]["mode"], "software");
  EXPECT_EQ(info["trigger"]["rate"], 10.0);
  EXPECT_EQ(info["trigger"]["sent"], 12);
  EXPECT_EQ(info["trigger"]["missed"], 0);
  EXPECT_EQ(info["frames_written"], 12);
  EXPECT_EQ(info["frames_dropped"], 0);
  auto reader = RecordingReader::open(out);
  ASSERT_TRUE(reader.ok()) << reader.error();
  ASSERT_TRUE(reader.value()->info().trigger.has_value());
  EXPECT_EQ(reader.value()->info().trigger->sent, 12u);
  EXPECT_TRUE(flame::test::consecutive(flame::test::recordedIds(out))) << "a triggered frame went missing";
}

// The demo camera looks at its trigger latch four times a frame period (160 Hz at 40 fps): 1000
// triggers a second share those looks, and each look gives one frame. The triggers no frame came
// for are counted as dropped, and every trigger is either a page or a drop.
TEST(Triggers, TriggersSentFasterThanTheCameraTakesThemAreCountedAsDrops) {
  LoopbackLock lock;
  const DemoRecord rec = recordFromDemo(
      "trigfast", {"--trigger", "software", "--trigger-rate", "1000", "--frames", "40", "--trigger-timeout", "0.5"});
  ASSERT_EQ(rec.run.exitCode, 0) << rec.run.err;
  const std::string& out = rec.out;
  const nlohmann::json& j = rec.json;
  std::cout << "software trigger at 1000 Hz: " << j["triggers"].dump() << ", written " << j["written"] << ", dropped "
            << j["dropped"] << "\n";
  EXPECT_EQ(j["triggers"]["sent"], 40);
  const uint64_t missed = j["triggers"]["missed"];
  EXPECT_GT(missed, 0u) << "no trigger was missed: the test shows nothing";
  EXPECT_EQ(j["triggers"]["answered"].get<uint64_t>() + missed, 40u);
  EXPECT_EQ(j["written"].get<uint64_t>() + j["dropped"].get<uint64_t>(), 40u) << "a trigger is neither page nor drop";
  EXPECT_GE(j["dropped"].get<uint64_t>(), missed);
  EXPECT_EQ(j["stop_reason"], "triggers_sent");
  EXPECT_NE(j["stop_detail"].get<std::string>().find("40 software triggers sent"), std::string::npos) << j.dump();
  EXPECT_NE(j["stop_detail"].get<std::string>().find("missed (no frame within 0.5 s)"), std::string::npos)
      << "--trigger-timeout 0.5 is not the timeout the ledger used: " << j.dump();

  const auto info = recordingJson(out);
  EXPECT_EQ(info["trigger"]["sent"], 40);
  EXPECT_EQ(info["trigger"]["missed"], missed);
  EXPECT_EQ(info["frames_dropped"], j["dropped"]);
  EXPECT_EQ(info["stop_reason"], "triggers_sent");
  EXPECT_EQ(info["complete"], true);

  auto text = runFlamectl({"info", out});
  EXPECT_EQ(text.exitCode, 0) << text.err;
  EXPECT_NE(text.out.find("software at 1000 Hz: 40 sent, " + std::to_string(missed) + " missed"), std::string::npos)
      << text.out;
  EXPECT_NE(text.out.find("complete (triggers_sent)"), std::string::npos) << text.out;
  auto ij = runFlamectl({"info", out, "--json"});
  ASSERT_EQ(ij.exitCode, 0) << ij.err;
  EXPECT_EQ(nlohmann::json::parse(ij.out)["trigger"]["missed"], missed);
}

// No edge on Line0 ever comes: the recording holds nothing and ends at its time, and the quiet
// camera is not taken for a lost one (its watchdog declares a free-running camera lost after
// 1.5 s of silence, 2.5 s before the first frame).
TEST(Triggers, ALineTriggerThatNeverComesRecordsNothingAndIsNotTakenForALostCamera) {
  LoopbackLock lock;
  const DemoRecord rec =
      recordFromDemo("trigline", {"--trigger", "Line0", "--trigger-activation", "RisingEdge", "--seconds", "3.5"});
  ASSERT_EQ(rec.run.exitCode, 0) << rec.run.out << rec.run.err;
  EXPECT_EQ(rec.run.err.find("camera lost"), std::string::npos) << rec.run.err;
  const std::string& out = rec.out;
  const nlohmann::json& j = rec.json;
  EXPECT_EQ(j["trigger"], "Line0 RisingEdge");
  EXPECT_EQ(j["written"], 0);
  EXPECT_EQ(j["dropped"], 0);
  EXPECT_EQ(j["stop_reason"], "duration");
  EXPECT_EQ(j["fps_measured"], nullptr);
  const auto info = recordingJson(out);
  EXPECT_EQ(info["trigger"]["mode"], "external");
  EXPECT_EQ(info["trigger"]["line"], "Line0");
  EXPECT_EQ(info["trigger"]["activation"], "RisingEdge");
  EXPECT_FALSE(info["trigger"].contains("sent")) << "nobody counts a line's triggers";
  EXPECT_EQ(info["stop_reason"], "duration");
  auto text = runFlamectl({"info", out});
  EXPECT_EQ(text.exitCode, 0) << text.err;
  EXPECT_NE(text.out.find("trigger    Line0 RisingEdge"), std::string::npos) << text.out;
}

// --trigger-timeout on a line that nothing drives: --frames 5 would wait for ever; after 1.5 s with no
// frame the recording stops, closed and whole, says why in one line and exits 1.
TEST(Triggers, ALineTriggerQuietForItsTriggerTimeoutStopsTheRecordingWholeWithItsReason) {
  LoopbackLock lock;
  const auto t0 = std::chrono::steady_clock::now();
  const DemoRecord rec = recordFromDemo("trigquiet", {"--trigger", "Line0", "--trigger-activation", "RisingEdge",
                                                      "--trigger-timeout", "1.5", "--frames", "5"});
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "line trigger timeout 1.5 s: flamectl took " << took << " s\n";
  EXPECT_EQ(rec.run.exitCode, 1) << rec.run.out << rec.run.err;
  EXPECT_EQ(lines(rec.run.err), 1u) << rec.run.err;
  EXPECT_NE(rec.run.err.find("trigger timeout: no frame on trigger Line0 RisingEdge for 1.5 s (0 before)"),
            std::string::npos)
      << rec.run.err;
  EXPECT_NE(rec.run.err.find("the recording holds the 0 frames written before"), std::string::npos) << rec.run.err;
  EXPECT_EQ(rec.run.err.find("camera lost"), std::string::npos) << rec.run.err;
  const auto info = recordingJson(rec.out);
  EXPECT_EQ(info["stop_reason"], "trigger_timeout");
  EXPECT_EQ(info["stop_detail"], "no frame on trigger Line0 RisingEdge for 1.5 s (0 before)");
  EXPECT_EQ(info["complete"], true) << "the recording was not closed";
  EXPECT_EQ(info["frames_written"], 0);
  auto reader = RecordingReader::open(rec.out);
  EXPECT_TRUE(reader.ok()) << reader.error();
  auto text = runFlamectl({"info", rec.out});
  EXPECT_EQ(text.exitCode, 0) << text.err;
  EXPECT_NE(text.out.find("trigger_timeout"), std::string::npos) << text.out;
}

TEST(Triggers, BadTriggerValuesAreRefusedInOneLineNamingTheOptionAndLeaveNothingBehind) {
  LoopbackLock lock;
  const std::string dir = flame::test::scratchDir();
  const std::string demo = demoUri(dir, "trigbad");
  const std::string replay = dir + "/demo-source.flrec";
  struct Case {
    std::vector<std::string> args;
    int exitCode;
    std::vector<std::string> says;
  };
  const std::vector<Case> cases = {
      {{"--source", demo, "--trigger", "Line7"}, 1, {"--trigger Line7", "allowed: free-run, software, Line0"}},
      {{"--source", demo, "--trigger", "Line0", "--trigger-activation", "FallingEdge"},
       1,
       {"--trigger-activation FallingEdge", "allowed: RisingEdge"}},
      {{"--source", demo, "--trigger", "up/down"}, 2, {"--trigger: 'up/down' is not free-run, software"}},
      {{"--source", demo, "--trigger", ""}, 2, {"--trigger"}},
      {{"--source", demo, "--trigger", "software", "--trigger-activation", "RisingEdge"},
       2,
       {"--trigger-activation: applies to a trigger line"}},
      {{"--source", demo, "--trigger-activation", "RisingEdge"}, 2, {"--trigger-activation: needs --trigger LINE"}},
      {{"--source", demo, "--trigger-rate", "5"}, 2, {"--trigger-rate: only with --trigger software"}},
      {{"--source", demo, "--trigger", "free-run", "--trigger-rate", "5"},
       2,
       {"--trigger-rate: only with --trigger software"}},
      {{"--source", demo, "--trigger", "software", "--trigger-rate", "0"}, 2, {"--trigger-rate: must lie in (0,"}},
      {{"--source", demo, "--trigger", "software", "--trigger-rate", "-4"}, 2, {"--trigger-rate"}},
      {{"--source", demo, "--trigger", "software", "--trigger-rate", "nan"}, 2, {"--trigger-rate"}},
      {{"--source", "replay:" + replay, "--trigger", "software"}, 1, {"--trigger software", "allowed: free-run"}},
      {{"--source", demo, "--trigger", "software", "--trigger-timeout", "0"},
       2,
       {"--trigger-timeout: must lie in (0, 3600] s, got 0"}},
      {{"--source", demo, "--trigger", "Line0", "--trigger-timeout", "-2"}, 2, {"--trigger-timeout: must lie in (0,"}},
      {{"--source", demo, "--trigger", "Line0", "--trigger-timeout", "4000"}, 2, {"got 4000"}},
      {{"--source", demo, "--trigger", "software", "--trigger-timeout", "nan"}, 2, {"--trigger-timeout"}},
      {{"--source", demo, "--trigger", "software", "--trigger-timeout", "soon"}, 2, {"--trigger-timeout"}},
      {{"--source", demo, "--trigger-timeout", "2"}, 2, {"--trigger-timeout: only with --trigger software or LINE"}},
      {{"--source", demo, "--trigger", "free-run", "--trigger-timeout", "2"},
       2,
       {"--trigger-timeout: only with --trigger software or a trigger line"}},
  };
  int n = 0;
  for (const Case& c : cases) {
    const std::string out = dir + "/bad" + std::to_string(n++) + ".flrec";
    std::vector<std::string> args = {"record", "--frames", "5", "--out", out};
    args.insert(args.end(), c.args.begin(), c.args.end());
    auto r = runFlamectl(args, 60.0);
    std::string line = r.err;
    for (const std::string& a : c.args) line += " " + a;
    EXPECT_EQ(r.exitCode, c.exitCode) << line;
    EXPECT_EQ(lines(r.err), 1u) << r.err;
    for (const std::string& s : c.says)
      EXPECT_NE(r.err.find(s), std::string::npos) << "wanted '" << s << "' in " << line;
    EXPECT_FALSE(fs::exists(out)) << out << " was left behind: " << line;
  }
}

// arv-fake-gv-camera-0.8 (Aravis's own GigE fake, in its own process) takes TriggerMode,
// TriggerSource and TriggerSoftware over GVCP; it looks at its trigger latch 25 times a second.
TEST(Triggers, TheExternalFakeCameraTakesSoftwareTriggersOverGvcpAndRefusesWhatItLacks) {
  if (!flame::test::haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  LoopbackLock lock;
  ExternalFake fake(0);
  ASSERT_EQ(fake.waitUntilUp(), "");
  const std::string dir = flame::test::scratchDir();
  const std::string out = dir + "/external.flrec";
  auto r = runFlamectl({"record", "--source", "aravis:127.0.0.1", "--roi", "0,0,256,64", "--trigger", "software",
                        "--trigger-rate", "5", "--frames", "6", "--out", out, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  std::cout << "external fake, software trigger at 5 Hz: " << j["triggers"].dump() << ", " << j["fps_measured"]
            << " fps measured\n";
  EXPECT_EQ(j["written"], 6);
  EXPECT_EQ(j["triggers"]["sent"], 6);
  EXPECT_EQ(j["triggers"]["missed"], 0);
  EXPECT_EQ(j["dropped"], 0);
  ASSERT_TRUE(j["fps_measured"].is_number());
  EXPECT_NEAR(j["fps_measured"].get<double>(), 5.0, 1.5);
  EXPECT_EQ(recordingJson(out)["trigger"]["sent"], 6);

  const std::string refused = dir + "/refused.flrec";
  auto bad = runFlamectl({"record", "--source", "aravis:127.0.0.1", "--trigger", "line0", "--trigger-activation",
                          "AnyEdge", "--frames", "3", "--out", refused});
  EXPECT_EQ(bad.exitCode, 1) << bad.err;
  EXPECT_EQ(lines(bad.err), 1u) << bad.err;
  EXPECT_NE(bad.err.find("aravis:127.0.0.1"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("--trigger-activation AnyEdge: not offered (allowed: RisingEdge)"), std::string::npos)
      << bad.err;
  EXPECT_FALSE(fs::exists(refused));
}
