// flamectl record --takes N --interval S on replays: the names, the start-to-start schedule, a late take, every bad
// option, an existing take never replaced, and SIGTERM closing the take it lands in with no take after it.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "capture/RecordingReader.h"
#include "capture/TakeSession.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

namespace fs = std::filesystem;
using namespace flame;
using test::runFlamectl;

namespace {

std::size_t lines(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

// recording.json's start_time ("2026-12-21T09:30:00.123Z") in seconds since the epoch.
double startSeconds(const std::string& rec) {
  const auto j = nlohmann::json::parse(test::readFile(rec + "/recording.json"));
  const std::string t = j["start_time"];
  std::tm tm{};
  strptime(t.substr(0, 19).c_str(), "%Y-%m-%dT%H:%M:%S", &tm);
  return static_cast<double>(timegm(&tm)) + std::stod(t.substr(19, 4));
}

}  // namespace

TEST(Takes, NamesCountFromOneWithAtLeastThreeDigitsAndTheSettingsAreChecked) {
  EXPECT_EQ(capture::takeName("dir/run.flrec", 1, 5), "dir/run-001.flrec");
  EXPECT_EQ(capture::takeName("dir/run.flrec/", 12, 12), "dir/run-012.flrec");
  EXPECT_EQ(capture::takeName("run", 7, 1000), "run-0007.flrec");
  capture::TakeSettings t;
  EXPECT_TRUE(t.check().ok());
  t.takes = 0;
  EXPECT_EQ(t.check().error(), "--takes: must be at least 1, got 0");
  t.takes = 2;
  t.intervalS = -1;
  EXPECT_EQ(t.check().error(), "--interval: must be 0 or more seconds, got -1");
}

TEST(Takes, ThreeTakesAreThreeWholeRecordingsStartedTheIntervalApartAndJsonListsThem) {
  const std::string dir = test::scratchDir();
  const std::string src = dir + "/src.flrec";
  test::writeSyntheticRecording(src, 32, 32, 40);
  auto r = runFlamectl({"record", "--source", "replay:" + src, "--frames", "4", "--takes", "3", "--interval", "1",
                        "--out", dir + "/run.flrec", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.is_array()) << r.out;
  ASSERT_EQ(j.size(), 3u);
  std::vector<double> starts;
  for (int k = 1; k <= 3; ++k) {
    const std::string out = dir + "/run-00" + std::to_string(k) + ".flrec";
    EXPECT_EQ(j[k - 1]["take"], k);
    EXPECT_EQ(j[k - 1]["out"], out);
    EXPECT_EQ(j[k - 1]["written"], 4);
    auto rec = capture::RecordingReader::open(out);
    ASSERT_TRUE(rec.ok()) << rec.error();
    EXPECT_TRUE((*rec)->info().complete);
    EXPECT_EQ((*rec)->size(), 4u);
    starts.push_back(startSeconds(out));
  }
  EXPECT_FALSE(fs::exists(dir + "/run.flrec")) << "NAME.flrec itself is not written";
  EXPECT_FALSE(fs::exists(dir + "/run-004.flrec"));
  // Start to start: 4 frames at 40 fps take 0.1 s, the takes begin 1 s apart (a loaded host may
  // start one late, never early).
  for (int k = 1; k < 3; ++k) {
    EXPECT_GE(starts[k] - starts[k - 1], 0.95) << "take " << k + 1 << " started early";
    EXPECT_LT(starts[k] - starts[k - 1], 2.0) << "take " << k + 1 << " waited for the take's length on top";
  }

  // The text form: a line as each take starts, its summary, and one at the end.
  auto text = runFlamectl(
      {"record", "--source", "replay:" + src, "--frames", "2", "--takes", "2", "--out", dir + "/text.flrec"});
  ASSERT_EQ(text.exitCode, 0) << text.err;
  EXPECT_NE(text.out.find("take 1 of 2: " + dir + "/text-001.flrec"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("take 2 of 2: " + dir + "/text-002.flrec"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("recorded " + dir + "/text-002.flrec"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("takes: 2 of 2 written (4 frames, 0 dropped)"), std::string::npos) << text.out;
}

TEST(Takes, ATakeLongerThanTheIntervalStartsTheNextAtOnceAndSaysSo) {
  const std::string dir = test::scratchDir();
  const std::string src = dir + "/src.flrec";
  test::writeSyntheticRecording(src, 32, 32, 40);
  // 12 frames at 40 fps: 0.3 s a take, against an interval of 0.1 s.
  auto r = runFlamectl({"--quiet", "record", "--source", "replay:" + src, "--frames", "12", "--takes", "2",
                        "--interval", "0.1", "--out", dir + "/late.flrec"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.err.find("flamectl: take 1 ran "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(" s past the 0.1 s interval; take 2 starts at once"), std::string::npos) << r.err;
  // One such line (a loaded host may add a line that a take's rate fell short, nothing else).
  EXPECT_EQ(r.err.find("starts at once"), r.err.rfind("starts at once")) << r.err;
  const double gap = startSeconds(dir + "/late-002.flrec") - startSeconds(dir + "/late-001.flrec");
  EXPECT_GE(gap, 0.25) << "take 2 began before take 1 ended";
  EXPECT_LT(gap, 3.0);
}

TEST(Takes, EveryBadTakesOptionGetsOneLineNamingItAndNothingIsRecorded) {
  const std::string dir = test::scratchDir();
  const std::string src = dir + "/src.flrec";
  test::writeSyntheticRecording(src, 32, 32, 8);
  const std::string out = dir + "/bad.flrec";
  const struct {
    std::vector<std::string> args;
    std::string says;
  } cases[] = {
      {{"--takes", "0", "--out", out}, "--takes: must be at least 1, got 0"},
      {{"--takes", "2", "--interval", "-1", "--out", out}, "--interval: must be 0 or more seconds, got -1"},
      {{"--interval", "2", "--out", out}, "--interval: needs --takes N"},
      {{"--takes", "2"}, "--out"},
      {{"--takes", "two", "--out", out}, "--takes"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> args{"record", "--source", "replay:" + src, "--frames", "2"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    auto r = runFlamectl(args);
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_EQ(lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
  }
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().rfind("bad", 0), std::string::npos) << e.path();
}

TEST(Takes, AnExistingTakeIsNeverReplacedWithoutOverwriteAndNoTakeIsRecordedBeforeTheCheck) {
  const std::string dir = test::scratchDir();
  const std::string src = dir + "/src.flrec";
  test::writeSyntheticRecording(src, 32, 32, 8);
  const std::string third = dir + "/run-003.flrec";
  test::writeSyntheticRecording(third, 16, 16, 3);
  const std::string before = test::readFile(third + "/recording.json");
  auto r = runFlamectl(
      {"record", "--source", "replay:" + src, "--frames", "2", "--takes", "5", "--out", dir + "/run.flrec"});
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find(third + ": already exists (take 3 of 5"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/run-001.flrec")) << "a take was recorded before every name was checked";
  EXPECT_EQ(test::readFile(third + "/recording.json"), before);
  // A file that is not a recording is refused even with --overwrite; a recording is replaced.
  test::writeFile(dir + "/run-002.flrec", "not a recording");
  auto notRec = runFlamectl({"record", "--source", "replay:" + src, "--frames", "2", "--takes", "3", "--overwrite",
                             "--out", dir + "/run.flrec"});
  EXPECT_EQ(notRec.exitCode, 1) << notRec.err;
  EXPECT_NE(notRec.err.find("run-002.flrec"), std::string::npos) << notRec.err;
  EXPECT_FALSE(fs::exists(dir + "/run-001.flrec"));
  fs::remove(dir + "/run-002.flrec");
  auto ok = runFlamectl({"--quiet", "record", "--source", "replay:" + src, "--frames", "2", "--takes", "3",
                         "--overwrite", "--out", dir + "/run.flrec"});
  ASSERT_EQ(ok.exitCode, 0) << ok.err;
  auto replaced = capture::RecordingReader::open(third);
  ASSERT_TRUE(replaced.ok()) << replaced.error();
  EXPECT_EQ((*replaced)->width(), 32) << "--overwrite replaced run-003";
}

TEST(Takes, SigtermDuringATakeClosesItWholeAndNoFurtherTakeStarts) {
  const std::string dir = test::scratchDir();
  const std::string src = dir + "/src.flrec";
  test::writeSyntheticRecording(src, 32, 32, 400);  // 10 s at 40 fps: the signal lands mid-take
  const std::string errFile = dir + "/err.txt";
  const std::string out = dir + "/sig.flrec";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    int fd = open(errFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 2);
    const std::string source = "replay:" + src;
    execl(test::flamectl().c_str(), "flamectl", "--quiet", "record", "--source", source.c_str(), "--frames", "400",
          "--takes", "3", "--out", out.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  const std::string first = dir + "/sig-001.flrec";
  auto frames = [&] {
    const std::string text = test::readFile(first + "/frames.jsonl");
    return std::count(text.begin(), text.end(), '\n');
  };
  int status = 0;
  bool exited = false;
  ASSERT_TRUE(test::waitUntil(
      [&] {
        if (waitpid(pid, &status, WNOHANG) == pid) exited = true;
        return exited || frames() >= 5;
      },
      120));
  ASSERT_FALSE(exited) << "flamectl ended before the signal: " << test::readFile(errFile);
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  ASSERT_TRUE(test::waitUntil([&] { return waitpid(pid, &status, WNOHANG) == pid; }, 60));
  ASSERT_TRUE(WIFEXITED(status)) << "flamectl died of the signal";
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string err = test::readFile(errFile);
  EXPECT_NE(err.find("interrupted by SIGTERM after 1 of 3 takes"), std::string::npos) << err;
  auto rec = capture::RecordingReader::open(first);
  ASSERT_TRUE(rec.ok()) << rec.error();
  EXPECT_TRUE((*rec)->info().complete);
  EXPECT_EQ((*rec)->info().stopReason, "signal");
  EXPECT_EQ((*rec)->info().framesWritten, (*rec)->size());
  EXPECT_FALSE(fs::exists(dir + "/sig-002.flrec")) << "a take started after the signal";
}
