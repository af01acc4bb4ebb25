// A write error while recording (the file-size limit, as a full disk would): flamectl says so in one line, exits 1, and
// the recording holds every frame written before.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <algorithm>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "capture/RecordingReader.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

using namespace flame;
namespace fs = std::filesystem;

TEST(DiskFull, RecordingStopsWithAClearErrorAndStaysReadable) {
  std::string dir = test::scratchDir();
  test::writeSyntheticRecording(dir + "/src.flrec", 256, 256, 100);  // 128 KiB per page
  const std::string out = dir + "/limited.flrec";
  const std::string errFile = dir + "/stderr.txt";
  pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    rlimit lim{3u << 20, 3u << 20};  // 3 MiB per file: about 23 pages
    setrlimit(RLIMIT_FSIZE, &lim);
    int fd = open(errFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 2);
    std::string src = "replay:" + dir + "/src.flrec";
    execl(test::flamectl().c_str(), "flamectl", "--quiet", "record", "--source", src.c_str(), "--frames", "100",
          "--fast", "--out", out.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string err = test::readFile(errFile);
  EXPECT_NE(err.find("frames.tif: write failed: file too large"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;

  auto rec = capture::RecordingReader::open(out);
  ASSERT_TRUE(rec.ok()) << rec.error();
  const size_t n = (*rec)->size();
  EXPECT_GT(n, 10u);
  EXPECT_LT(n, 100u);
  // #17 item 11: closed, with how it ended and the true counters.
  EXPECT_TRUE((*rec)->info().complete);
  EXPECT_EQ((*rec)->info().stopReason, "file_too_large");
  EXPECT_NE((*rec)->info().stopDetail.find("frames.tif: write failed: file too large"), std::string::npos)
      << (*rec)->info().stopDetail;
  EXPECT_EQ((*rec)->info().framesWritten, n);
  EXPECT_GE((*rec)->info().framesReceived, n);
  auto info = test::runFlamectl({"info", out});
  EXPECT_NE(
      info.out.find("received " + std::to_string((*rec)->info().framesReceived) + ", written " + std::to_string(n)),
      std::string::npos)
      << info.out;
  EXPECT_NE(info.out.find("ended early: file_too_large"), std::string::npos) << info.out;
  capture::Frame f;
  for (size_t i = 0; i < n; ++i) {
    ASSERT_TRUE((*rec)->read(i, f).ok()) << i;
    ASSERT_EQ(cv::norm(f.image, test::syntheticFrame(256, 256, i).image, cv::NORM_INF), 0.0) << i;
  }
  std::cout << "file-size limit hit after " << n << " whole frames; all readable\n";
}

// #17 item 11: a really full file system (a private 3 MiB tmpfs, ENOSPC rather than a size limit):
// the recording stops in one line and is still closed, saying disk_full with its true counters
// (recording.json was left "complete": false with zeros, as it could not be rewritten). Needs root
// for the mount namespace (scripts/test runs as root).
TEST(DiskFull, AFullFileSystemStillClosesTheRecording) {
  if (geteuid() != 0 || !test::haveProgram("unshare")) GTEST_SKIP() << "needs root and unshare for a private tmpfs";
  std::string dir = test::scratchDir();
  test::writeSyntheticRecording(dir + "/src.flrec", 256, 256, 100);  // 128 KiB per page
  fs::create_directories(dir + "/mnt");
  fs::create_directories(dir + "/copy");
  // Inside its own mount namespace: record onto the small tmpfs, then copy what is there out
  // (the tmpfs goes with the namespace).
  const std::string script =
      "mount -t tmpfs -o size=3m tmpfs \"$1\" || exit 99; "
      "\"$2\" --quiet record --source \"replay:$3\" --frames 100 --fast --out \"$1/full.flrec\"; rc=$?; "
      "cp -r \"$1/full.flrec\" \"$4/\"; exit $rc";
  auto r = test::run(
      {"unshare", "-m", "sh", "-c", script, "sh", dir + "/mnt", test::flamectl(), dir + "/src.flrec", dir + "/copy"});
  if (r.exitCode == 99) GTEST_SKIP() << "cannot mount a tmpfs here: " << r.err;
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_NE(r.err.find("disk full (no space left on device)"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  const std::string out = dir + "/copy/full.flrec";
  auto rec = capture::RecordingReader::open(out);
  ASSERT_TRUE(rec.ok()) << rec.error();
  const auto& info = (*rec)->info();
  EXPECT_TRUE(info.complete) << test::readFile(out + "/recording.json");
  EXPECT_EQ(info.stopReason, "disk_full");
  EXPECT_NE(info.stopDetail.find("no space left on device"), std::string::npos) << info.stopDetail;
  const size_t n = (*rec)->size();
  EXPECT_GT(n, 5u);
  EXPECT_LT(n, 100u);
  EXPECT_EQ(info.framesWritten, n);
  EXPECT_GE(info.framesReceived, n);
  EXPECT_FALSE(fs::exists(out + "/frames.reserve")) << "the space set aside is freed on close";
  capture::Frame f;
  for (size_t i = 0; i < n; ++i) {
    ASSERT_TRUE((*rec)->read(i, f).ok()) << i;
    ASSERT_EQ(cv::norm(f.image, test::syntheticFrame(256, 256, i).image, cv::NORM_INF), 0.0) << i;
  }
  std::cout << "file system full after " << n << " whole frames; closed with stop_reason disk_full\n";
}
