// Repeated takes from cameras over GigE Vision on loopback: the demo camera stays open from take to take, and a
// camera that goes away between takes stops the run naming the take, the takes before it whole.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>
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

TEST(AravisTakes, TakesFromTheDemoCameraComeFromOneOpenCameraWhoseFrameIdsRunOnAcrossTakes) {
  LoopbackLock lock;
  const std::string dir = flame::test::scratchDir();
  const std::string source = dir + "/demo-source.flrec";
  flame::test::writeSyntheticRecording(source, 64, 48, 20, 40.0);
  auto r = runFlamectl({"record", "--source", "fake:takes?recording=" + source, "--binning", "2x2", "--frames", "6",
                        "--takes", "3", "--interval", "0.5", "--out", dir + "/t.flrec", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.size(), 3u) << r.out;
  uint64_t lastId = 0;
  for (int k = 1; k <= 3; ++k) {
    const std::string out = dir + "/t-00" + std::to_string(k) + ".flrec";
    EXPECT_EQ(j[k - 1]["written"], 6);
    EXPECT_EQ(j[k - 1]["width"], 32) << "every take is binned";
    const std::vector<uint64_t> ids = flame::test::recordedIds(out);
    ASSERT_EQ(ids.size(), 6u) << out;
    // A camera opened again for each take would start its block ids again; one kept open goes on.
    if (k > 1) EXPECT_GT(ids.front(), lastId) << "take " << k << " came from a camera opened afresh";
    lastId = ids.back();
    auto rec = RecordingReader::open(out);
    ASSERT_TRUE(rec.ok()) << rec.error();
    EXPECT_EQ((*rec)->info().binning, (PixelFactor{2, 2}));
  }
}

TEST(AravisTakes, AnExternalCameraLostBetweenTakesStopsTheRunNamingTheTakeAndTheTakesBeforeStayWhole) {
  if (!flame::test::haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  LoopbackLock lock;
  ExternalFake fake(0);
  ASSERT_EQ(fake.waitUntilUp(), "");
  const std::string dir = flame::test::scratchDir();
  const std::string errFile = dir + "/err.txt";
  const std::string out = dir + "/ext.flrec";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    int fd = open(errFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 2);
    execl(flame::test::flamectl().c_str(), "flamectl", "--quiet", "record", "--source", "aravis:127.0.0.1", "--roi",
          "0,0,128,64", "--frames", "3", "--takes", "3", "--interval", "4", "--out", out.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  const std::string first = dir + "/ext-001.flrec";
  int status = 0;
  bool exited = false;
  auto closed = [&] {
    auto j = nlohmann::json::parse(flame::test::readFile(first + "/recording.json"), nullptr, false);
    return j.is_object() && j.value("complete", false);
  };
  ASSERT_TRUE(flame::test::waitUntil(
      [&] {
        if (waitpid(pid, &status, WNOHANG) == pid) exited = true;
        return exited || closed();
      },
      120));
  ASSERT_FALSE(exited) << "flamectl ended after one take: " << flame::test::readFile(errFile);
  fake.kill();  // the camera goes away during the 4 s before take 2
  ASSERT_TRUE(flame::test::waitUntil([&] { return waitpid(pid, &status, WNOHANG) == pid; }, 120));
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  // One error line, naming the take (a take's rate that fell short is a warning line of its own).
  const std::string err = flame::test::readFile(errFile);
  std::vector<std::string> errors;
  for (std::size_t at = 0; at < err.size();) {
    const std::size_t end = std::min(err.find('\n', at), err.size());
    if (err.compare(at, 19, "flamectl: warning: ") != 0) errors.push_back(err.substr(at, end - at));
    at = end + 1;
  }
  ASSERT_EQ(errors.size(), 1u) << err;
  EXPECT_EQ(errors[0].rfind("flamectl: take 2 of 3: ", 0), 0u) << err;
  auto rec = RecordingReader::open(first);
  ASSERT_TRUE(rec.ok()) << rec.error();
  EXPECT_TRUE((*rec)->info().complete);
  EXPECT_EQ((*rec)->size(), 3u);
  if (fs::exists(dir + "/ext-002.flrec")) {  // what take 2 wrote before the camera failed it is readable
    auto second = RecordingReader::open(dir + "/ext-002.flrec");
    EXPECT_TRUE(second.ok()) << second.error();
  }
  EXPECT_FALSE(fs::exists(dir + "/ext-003.flrec")) << "a take after the failure";
}
