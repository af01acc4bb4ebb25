// A write error while recording (the file-size limit, as a full disk would): flamectl says so in one line, exits 1, and
// the recording holds every frame written before.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <map>
#include <vector>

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

namespace {

/// A model of the steady fixture with least-squares dynamics, made once a run (read only).
std::string exportModel() {
  static const std::string dir = test::sharedOnce("disk-full-model", [](const std::string& d) {
    const std::string data = test::sourceDir() + "/fixtures/data/";
    auto dark = test::runFlamectl(
        {"--quiet", "dark", "--source", data + "dark.flrec", "--frames", "32", "--out", d + "/dark.fldark"});
    auto fit = test::runFlamectl({"--quiet", "fit", "--in", data + "steady.flrec", "--dark", d + "/dark.fldark",
                                  "--refine", "0", "--out", d + "/m.flmodel"});
    auto learn = test::runFlamectl({"--quiet", "learn", "--model", d + "/m.flmodel", "--method", "least-squares"});
    EXPECT_EQ(learn.exitCode, 0) << dark.err << fit.err << learn.err;
    return dark.exitCode == 0 && fit.exitCode == 0 && learn.exitCode == 0;
  });
  return dir + "/m.flmodel";
}

/// Every regular file under `path` (or `path` itself) with its bytes: what a failed export must leave as it was.
std::map<std::string, std::string> snapshot(const std::string& path) {
  std::map<std::string, std::string> files;
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) files[path] = test::readFile(path);
  if (fs::is_directory(path, ec))
    for (const auto& e : fs::recursive_directory_iterator(path, ec))
      if (e.is_regular_file()) files[e.path().string()] = test::readFile(e.path().string());
  return files;
}

/// The smallest frame file (frame_*.png, or the file itself) of an export; its display.json is not one.
std::uintmax_t smallestFile(const std::string& path) {
  std::uintmax_t n = UINTMAX_MAX;
  for (const auto& [name, bytes] : snapshot(path))
    if (fs::path(name).filename() != "display.json") n = std::min<std::uintmax_t>(n, bytes.size());
  return n;
}

std::uintmax_t largestFile(const std::string& path) {
  std::uintmax_t n = 0;
  for (const auto& [name, bytes] : snapshot(path)) n = std::max<std::uintmax_t>(n, bytes.size());
  return n;
}

/// flamectl with `args` under RLIMIT_FSIZE = `limit` bytes (a full disk, per file): exit code and stderr.
test::RunResult flamectlUnderSizeLimit(const std::vector<std::string>& args, rlim_t limit, const std::string& dir) {
  const std::string errFile = dir + "/stderr.txt";
  pid_t pid = fork();
  if (pid == 0) {
    rlimit lim{limit, limit};
    setrlimit(RLIMIT_FSIZE, &lim);
    int fd = open(errFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 2);
    std::vector<std::string> copy = args;
    std::string prog = test::flamectl();
    std::vector<char*> argv = {prog.data()};
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(prog.c_str(), argv.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  test::RunResult r;
  r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.err = test::readFile(errFile);
  return r;
}

}  // namespace

// #17 item 6: an export that cannot write a frame whole (here the file-size limit, as a full disk)
// fails in one line naming the file, whatever it writes (a PNG folder, a .flrec, an MP4 through
// ffmpeg's pipe, the parameters CSV): nothing is left under a new name, and an export it was to
// replace (--overwrite) is byte for byte as before. (A PNG export on a full disk reported success
// with 35 of 60 PNGs 0 bytes long and renamed the folder into place.)
TEST(DiskFull, AnExportThatCannotWriteAFrameFailsAndKeepsThePreviousOne) {
  const std::string m = exportModel();
  ASSERT_FALSE(m.empty());
  const std::string dir = test::scratchDir();
  struct Case {
    std::string out;
    std::vector<std::string> extra;  // more options
    std::string inError;             // what the error line must name
  };
  std::vector<Case> cases = {{dir + "/pngs", {}, "/pngs.partial/frame_"},
                             {dir + "/s.flrec", {}, "s.flrec.partial/frames.tif: write failed: file too large"},
                             {dir + "/p.csv", {}, "p.csv: write failed: file too large"}};
  if (test::haveProgram("ffmpeg")) cases.push_back({dir + "/s.mp4", {}, "s.mp4: ffmpeg failed"});
  for (const auto& c : cases) {
    SCOPED_TRACE(c.out);
    const bool csv = c.out.ends_with(".csv");
    // synth into `out` (for the CSV case: frames into the folder `folder`, parameters into `out`).
    const auto synth = [&](const std::string& out, const std::string& folder, int n, bool overwrite) {
      std::vector<std::string> a = {"--quiet", "synth", "--model", m, "--frames", std::to_string(n), "--seed", "1"};
      if (csv)
        a.insert(a.end(), {"--out", folder, "--params-out", out});
      else
        a.insert(a.end(), {"--out", out});
      if (overwrite) a.push_back("--overwrite");
      return a;
    };
    // The previous export: 8 frames, written without a limit.
    auto made = test::runFlamectl(synth(c.out, dir + "/csv-frames", 8, false));
    ASSERT_EQ(made.exitCode, 0) << made.err;
    const auto before = snapshot(c.out);
    ASSERT_FALSE(before.empty());
    // Below the smallest file of the previous export (its frames.tif for a recording), so the new
    // one cannot be whole. For the CSV: twice the largest PNG, and enough rows to pass it.
    rlim_t limit = static_cast<rlim_t>(smallestFile(c.out) / 2);
    int frames = 60;
    if (c.out.ends_with(".flrec")) limit = static_cast<rlim_t>(fs::file_size(c.out + "/frames.tif") / 2);
    if (csv) {
      limit = static_cast<rlim_t>(largestFile(dir + "/csv-frames") * 2);
      frames = static_cast<int>(2 * limit / (fs::file_size(c.out) / 9)) + 10;
    }
    auto r = flamectlUnderSizeLimit(synth(c.out, dir + "/csv-frames2", frames, true), limit, dir);
    EXPECT_EQ(r.exitCode, 1) << r.err;
    EXPECT_NE(r.err.find(c.inError), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(snapshot(c.out) == before) << "the previous export must be untouched";
    for (const std::string& left : {c.out + ".partial", c.out + ".partial.mp4", dir + "/csv-frames2"})
      EXPECT_FALSE(fs::exists(left)) << left << ": nothing is left of the failed export";
    // Into a new name: nothing appears under it.
    const std::string fresh = dir + "/new-" + fs::path(c.out).filename().string();
    auto r2 = flamectlUnderSizeLimit(synth(fresh, dir + "/csv-frames3", frames, false), limit, dir);
    EXPECT_EQ(r2.exitCode, 1) << r2.err;
    for (const std::string& left : {fresh, fresh + ".partial", fresh + ".partial.mp4", dir + "/csv-frames3"})
      EXPECT_FALSE(fs::exists(left)) << left;
    std::cout << fs::path(c.out).filename().string() << " under a " << limit << "-byte file limit: " << r.err;
  }
}

// convert reads the next frames while its writer's thread writes the previous ones (#18): a page
// that cannot be written (the file-size limit, as a full disk) still stops it with one line naming
// the file and exit 1, and leaves nothing, neither the recording nor its .partial.
TEST(DiskFull, AConvertThatCannotWriteAPageFailsInOneLineAndLeavesNothing) {
  const std::string dir = test::scratchDir();
  const std::string input = test::sourceDir() + "/fixtures/data/steady.flrec/frames.tif";
  const std::string out = dir + "/conv.flrec";
  const auto limit = static_cast<rlim_t>(fs::file_size(input) / 2);
  auto r = flamectlUnderSizeLimit({"--quiet", "convert", input, "--out", out}, limit, dir);
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_NE(r.err.find("conv.flrec.partial/frames.tif: write failed: file too large"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".partial"));
  // Without the limit the same conversion is whole: every page of the input.
  r = flamectlUnderSizeLimit({"--quiet", "convert", input, "--out", out}, RLIM_INFINITY, dir);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto rec = capture::RecordingReader::open(out);
  ASSERT_TRUE(rec.ok()) << rec.error();
  auto in = capture::RecordingReader::open(test::sourceDir() + "/fixtures/data/steady.flrec");
  ASSERT_TRUE(in.ok()) << in.error();
  EXPECT_EQ((*rec)->size(), (*in)->size());
}

// #17 item 6 on a really full file system (a private 1 MiB tmpfs, ENOSPC; root, as the
// recording's variant above): the PNG export that had reported success with 0-byte PNGs fails in
// one line and leaves nothing in the folder but the previous export, byte for byte.
TEST(DiskFull, APngExportOntoAFullFileSystemFailsAndKeepsThePreviousOne) {
  if (geteuid() != 0 || !test::haveProgram("unshare")) GTEST_SKIP() << "needs root and unshare for a private tmpfs";
  const std::string m = exportModel();
  ASSERT_FALSE(m.empty());
  const std::string dir = test::scratchDir();
  fs::create_directories(dir + "/mnt");
  fs::create_directories(dir + "/copy");
  // Inside its own mount namespace: a previous 5-frame export (five PNGs and its display.json), then
  // 2000 frames over it; what is left on the tmpfs is copied out (the tmpfs goes with the
  // namespace), with the old export first.
  const std::string script =
      "mount -t tmpfs -o size=1m tmpfs \"$1\" || exit 99; "
      "\"$2\" --quiet synth --model \"$3\" --frames 5 --seed 1 --out \"$1/pngs\" || exit 98; "
      "cp -r \"$1/pngs\" \"$4/before\"; "
      "\"$2\" --quiet synth --model \"$3\" --frames 2000 --seed 2 --overwrite --out \"$1/pngs\"; rc=$?; "
      "ls -A \"$1\" > \"$4/left.txt\"; cp -r \"$1/pngs\" \"$4/after\"; exit $rc";
  auto r = test::run({"unshare", "-m", "sh", "-c", script, "sh", dir + "/mnt", test::flamectl(), m, dir + "/copy"});
  if (r.exitCode == 99) GTEST_SKIP() << "cannot mount a tmpfs here: " << r.err;
  ASSERT_NE(r.exitCode, 98) << r.err;
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_NE(r.err.find("/pngs.partial/frame_"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(": write failed: disk full (no space left on device)"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(test::readFile(dir + "/copy/left.txt"), "pngs\n") << "no partial export left beside it";
  auto before = snapshot(dir + "/copy/before"), after = snapshot(dir + "/copy/after");
  ASSERT_EQ(before.size(), 6u);  // frame_000000.png … frame_000004.png and display.json
  ASSERT_EQ(after.size(), 6u);
  for (auto b = before.begin(), a = after.begin(); b != before.end(); ++b, ++a) {
    EXPECT_EQ(fs::path(a->first).filename(), fs::path(b->first).filename());
    EXPECT_EQ(a->second, b->second) << a->first;
  }
  std::cout << "PNG export onto a full 1 MiB file system: " << r.err;
}
