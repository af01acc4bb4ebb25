// kill -9 of a real `flamectl record` process: the recording it leaves opens, and every frame with a complete metadata
// line is there, whole.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <thread>

#include <nlohmann/json.hpp>

#include "capture/RecordingReader.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

using namespace flame;

TEST(KillRecording, WhatIsOnDiskIsWholeAndReadable) {
  std::string dir = test::scratchDir();
  const int n = 400;
  test::writeSyntheticRecording(dir + "/src.flrec", 256, 256, n);
  const std::string out = dir + "/killed.flrec";
  pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::string src = "replay:" + dir + "/src.flrec";
    execl(test::flamectl().c_str(), "flamectl", "--quiet", "record", "--source", src.c_str(), "--frames", "400",
          "--out", out.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill once some frames are on disk, however long the start takes: with both cores busy an ASan
  // flamectl took longer than the fixed 1.5 s this test once slept, and was killed before it had
  // written 10 frames. The replay paces 400 frames over 10 s, so the kill still lands mid-recording.
  auto linesOnDisk = [&] {
    std::string text = test::readFile(out + "/frames.jsonl");
    return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  bool exitedEarly = false;
  // … and once the writer has checkpointed its counters into recording.json (about every second).
  auto checkpointed = [&] {
    auto j = nlohmann::json::parse(test::readFile(out + "/recording.json"), nullptr, false);
    return j.is_object() && j.value("frames_written", 0) > 0;
  };
  while ((linesOnDisk() < 20 || !checkpointed()) && std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, nullptr, WNOHANG) == pid) {
      exitedEarly = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_FALSE(exitedEarly) << "flamectl record ended before it could be killed";
  ASSERT_GE(linesOnDisk(), 20u) << "flamectl wrote fewer than 20 frames in 120 s";
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));

  auto info = test::runFlamectl({"info", out, "--json"});
  ASSERT_EQ(info.exitCode, 0) << info.err;
  auto j = nlohmann::json::parse(info.out);
  EXPECT_EQ(j["interrupted"], true);
  const int frames = j["frames"].get<int>();
  EXPECT_GT(frames, 10);
  EXPECT_LT(frames, n);
  std::cout << "killed after " << frames << " frames; all readable\n";
  // #17 item 11: the file says how it ended, and the counters are not zeros: written is what is
  // readable, received at least that (the last checkpoint's count, or more).
  auto header = nlohmann::json::parse(test::readFile(out + "/recording.json"));
  EXPECT_EQ(header["stop_reason"], "interrupted");
  EXPECT_EQ(header["complete"], false);
  EXPECT_GT(header["frames_written"].get<int>(), 0);
  EXPECT_GE(header["frames_received"].get<int>(), header["frames_written"].get<int>());
  EXPECT_EQ(j["frames_written"], frames);
  EXPECT_GE(j["frames_received"].get<int>(), frames);
  EXPECT_EQ(j["ended_early"], true);
  auto text = test::runFlamectl({"info", out});
  EXPECT_EQ(text.out.find("received 0"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("written " + std::to_string(frames) + ","), std::string::npos) << text.out;
  EXPECT_NE(text.out.find(std::to_string(frames) + " whole frames are readable"), std::string::npos) << text.out;

  // Every metadata line that is complete has its page, bit-identical to the source frame.
  std::string jsonl = test::readFile(out + "/frames.jsonl");
  size_t completeLines = 0;
  for (char c : jsonl) completeLines += c == '\n';
  EXPECT_EQ(static_cast<size_t>(frames), completeLines);
  auto rec = capture::RecordingReader::open(out);
  ASSERT_TRUE(rec.ok()) << rec.error();
  capture::Frame f;
  for (int i = 0; i < frames; ++i) {
    ASSERT_TRUE((*rec)->read(static_cast<size_t>(i), f).ok()) << i;
    ASSERT_EQ(f.info.frameId, static_cast<uint64_t>(i));
    ASSERT_EQ(cv::norm(f.image, test::syntheticFrame(256, 256, static_cast<uint64_t>(i)).image, cv::NORM_INF), 0.0)
        << i;
  }
}

// #17 item 11: SIGINT, SIGTERM and SIGHUP each stop `flamectl record` cleanly: it exits 1 naming
// the signal, and the recording is closed with stop_reason "signal", the signal in stop_detail and
// counters that agree with its pages.
TEST(KillRecording, SigintSigtermAndSighupCloseTheRecordingSayingSo) {
  std::string dir = test::scratchDir();
  const int n = 400;  // 10 s at the replay's 40 fps: the signal lands mid-recording
  test::writeSyntheticRecording(dir + "/src.flrec", 64, 64, n);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    const std::string name = sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "SIGHUP";
    const std::string out = dir + "/" + name + ".flrec";
    const std::string errFile = dir + "/" + name + ".err";
    pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      int fd = open(errFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 2);
      std::string src = "replay:" + dir + "/src.flrec";
      execl(test::flamectl().c_str(), "flamectl", "--quiet", "record", "--source", src.c_str(), "--frames", "400",
            "--out", out.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    auto lines = [&] {
      std::string text = test::readFile(out + "/frames.jsonl");
      return std::count(text.begin(), text.end(), '\n');
    };
    int status = 0;
    bool exitedEarly = false;
    const bool written = test::waitUntil(
        [&] {
          if (waitpid(pid, &status, WNOHANG) == pid) exitedEarly = true;
          return exitedEarly || lines() >= 10;
        },
        120);
    ASSERT_FALSE(exitedEarly) << name << ": flamectl record ended before the signal";
    ASSERT_TRUE(written) << name << ": fewer than 10 frames in 120 s";
    ASSERT_EQ(kill(pid, sig), 0);
    ASSERT_TRUE(test::waitUntil([&] { return waitpid(pid, &status, WNOHANG) == pid; }, 60)) << name;
    ASSERT_TRUE(WIFEXITED(status)) << name << ": flamectl died of the signal instead of closing the recording";
    EXPECT_EQ(WEXITSTATUS(status), 1) << name;
    const std::string err = test::readFile(errFile);
    EXPECT_NE(err.find("interrupted by " + name), std::string::npos) << err;
    // One error line. A paced replay on a loaded machine may also fall under 95 % of its 40 fps,
    // which flamectl says in a warning line of its own ("... delivered 37.8 fps ..."); nothing else.
    std::size_t errors = 0, others = 0;
    for (std::size_t at = 0; at < err.size();) {
      const std::size_t end = std::min(err.find('\n', at), err.size());
      const std::string line = err.substr(at, end - at);
      const bool rateWarning =
          line.find("flamectl: warning: ") == 0 && line.find(" fps requested") != std::string::npos;
      if (!rateWarning) ++(line.find("flamectl: ") == 0 ? errors : others);
      at = end + 1;
    }
    EXPECT_EQ(errors, 1u) << err;
    EXPECT_EQ(others, 0u) << err;

    auto rec = capture::RecordingReader::open(out);
    ASSERT_TRUE(rec.ok()) << rec.error();
    const auto& info = (*rec)->info();
    EXPECT_TRUE(info.complete) << name;
    EXPECT_FALSE((*rec)->interrupted()) << name;
    EXPECT_EQ(info.stopReason, "signal") << name;
    EXPECT_EQ(info.stopDetail, name);
    EXPECT_EQ(info.framesWritten, (*rec)->size()) << name;
    EXPECT_GE(info.framesWritten, 10u) << name;
    EXPECT_LT(info.framesWritten, static_cast<uint64_t>(n)) << name;
    EXPECT_GE(info.framesReceived, info.framesWritten) << name;
    auto text = test::runFlamectl({"info", out});
    EXPECT_NE(text.out.find("written " + std::to_string(info.framesWritten) + ","), std::string::npos) << text.out;
    EXPECT_NE(text.out.find("ended early: signal (" + name + ")"), std::string::npos) << text.out;
    std::cout << name << " after " << info.framesWritten << " frames: closed, stop_reason signal\n";
  }
}
