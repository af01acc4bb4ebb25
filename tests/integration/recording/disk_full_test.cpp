// A write error while recording (the file-size limit, as a full disk would): flamectl says so in one line, exits 1, and the recording holds every frame written before.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <nlohmann/json.hpp>

#include "capture/RecordingReader.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

using namespace flame;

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
    execl(test::flamectl().c_str(), "flamectl", "--quiet", "record", "--source", src.c_str(), "--frames", "100", "--fast", "--out",
          out.c_str(), static_cast<char*>(nullptr));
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
  EXPECT_NE(info.out.find("received " + std::to_string((*rec)->info().framesReceived) + ", written " + std::to_string(n)),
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
