// kill -9 of a real `flamectl record` process: the recording it leaves opens, and every frame with a complete metadata line is there, whole.
#include <gtest/gtest.h>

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
    execl(test::flamectl().c_str(), "flamectl", "--quiet", "record", "--source", src.c_str(), "--frames", "400", "--out",
          out.c_str(), static_cast<char*>(nullptr));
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
  while (linesOnDisk() < 20 && std::chrono::steady_clock::now() < deadline) {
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
    ASSERT_EQ(cv::norm(f.image, test::syntheticFrame(256, 256, static_cast<uint64_t>(i)).image, cv::NORM_INF), 0.0) << i;
  }
}
