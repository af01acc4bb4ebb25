// kill -9 of flamectl while it writes a model folder and while it exports a video, a recording or
// PNGs: the output name then holds nothing or a whole, readable output — never a partial one.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>

#include "capture/RecordingReader.h"
#include "core/model/ModelFile.h"
#include "support/TestSupport.h"

using namespace flame;
namespace fs = std::filesystem;

namespace {

pid_t spawnFlamectl(const std::vector<std::string>& args) {
  pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    std::string prog = test::flamectl();
    argv.push_back(prog.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    // Quiet: no progress on a terminal that is not there.
    int null = open("/dev/null", O_WRONLY);
    dup2(null, 1);
    dup2(null, 2);
    execv(prog.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

/// How a process watched by killWhen ended.
struct Ending {
  bool killed = false;  ///< by our SIGKILL, at the moment asked for
  std::string how;      ///< otherwise: "exited N", "died of signal N" or "timed out"
};

/// Polls `ready` every millisecond until it holds (then kills -9 at once) or the process ends by
/// itself.
Ending killWhen(pid_t pid, const std::function<bool()>& ready, double timeoutS = 240) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeoutS);
  int status = 0;
  auto ended = [&](bool ours) {
    if (ours && WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) return Ending{true, "killed"};
    if (WIFEXITED(status)) return Ending{false, "exited " + std::to_string(WEXITSTATUS(status))};
    return Ending{false, "died of signal " + std::to_string(WTERMSIG(status))};
  };
  while (std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, &status, WNOHANG) == pid) return ended(false);  // ended before the moment came
    if (ready()) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return ended(true);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return Ending{false, "timed out"};
}

bool anyEntryStartingWith(const std::string& dir, const std::string& prefix) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename().string().rfind(prefix, 0) == 0) return true;
  return false;
}

std::string fixture() { return test::sourceDir() + "/fixtures/data/steady.flrec"; }

/// The fixture's master dark (the steady fixture is fitted dark-subtracted, as in the lab).
std::string darkIn(const std::string& dir) {
  const std::string d = dir + "/dark.fldark";
  auto r = test::runFlamectl(
      {"--quiet", "dark", "--source", test::sourceDir() + "/fixtures/data/dark.flrec", "--frames", "32", "--out", d});
  EXPECT_EQ(r.exitCode, 0) << r.err;
  return d;
}

/// A model of the steady fixture with least-squares dynamics, for the export tests.
std::string learnedModel(const std::string& dir) {
  const std::string m = dir + "/base.flmodel";
  auto fit = test::runFlamectl({"--quiet", "fit", "--in", fixture(), "--dark", darkIn(dir), "--out", m});
  EXPECT_EQ(fit.exitCode, 0) << fit.err;
  auto learn = test::runFlamectl({"--quiet", "learn", "--model", m, "--method", "least-squares"});
  EXPECT_EQ(learn.exitCode, 0) << learn.err;
  return m;
}

}  // namespace

TEST(KillWrites, ModelFolderIsWholeOrAbsent) {
  const std::string dir = test::scratchDir();
  const std::string dark = darkIn(dir);
  int killedDuringWrite = 0;
  // Kill the moment the temporary folder appears, then a little later each round, so that the
  // kill lands on each file of the folder in turn; the last rounds may finish before the kill.
  // The writing is what is tested, so the fit skips the refinement (--refine 0) to be quick.
  for (int round = 0; round < 6; ++round) {
    const std::string out = dir + "/m" + std::to_string(round) + ".flmodel";
    pid_t pid = spawnFlamectl({"fit", "--in", fixture(), "--dark", dark, "--refine", "0", "--out", out});
    ASSERT_GT(pid, 0);
    const std::string prefix = fs::path(out).filename().string() + ".tmp-";
    std::optional<std::chrono::steady_clock::time_point> seenAt;
    const auto delay = std::chrono::microseconds(round * 300);
    const Ending end = killWhen(pid, [&] {
      if (!seenAt && anyEntryStartingWith(dir, prefix)) seenAt = std::chrono::steady_clock::now();
      return seenAt && std::chrono::steady_clock::now() >= *seenAt + delay;
    });
    ASSERT_TRUE(end.killed || end.how == "exited 0") << out << ": flamectl fit " << end.how;
    killedDuringWrite += end.killed && !fs::exists(out);
    if (fs::exists(out)) {
      auto m = model::ModelFile::load(out);
      ASSERT_TRUE(m.ok()) << "round " << round << ": " << out << " exists but does not load: " << m.error();
      EXPECT_EQ(m->frameIds().size(), 200u) << out;
    }
  }
  std::cout << "kill -9 while writing the model folder: " << killedDuringWrite
            << " of 6 rounds killed mid-write, none left a partial model\n";
  EXPECT_GE(killedDuringWrite, 1);
  // A left-over temporary never blocks the next fit under the same name.
  auto again = test::runFlamectl({"--quiet", "fit", "--in", fixture(), "--dark", dark, "--refine", "0", "--overwrite",
                                  "--out", dir + "/m0.flmodel"});
  EXPECT_EQ(again.exitCode, 0) << again.err;
}

TEST(KillWrites, ExportsAreWholeOrAbsent) {
  const std::string dir = test::scratchDir();
  const std::string m = learnedModel(dir);
  struct Case {
    std::string out, partial;
  };
  std::vector<Case> cases = {{dir + "/s.mp4", dir + "/s.mp4.partial.mp4"},
                             {dir + "/s.flrec", dir + "/s.flrec.partial"},
                             {dir + "/pngs", dir + "/pngs.partial"}};
  for (const auto& c : cases) {
    pid_t pid = spawnFlamectl({"synth", "--model", m, "--frames", "2000", "--out", c.out});
    ASSERT_GT(pid, 0);
    // Kill once the export is well under way.
    const Ending end = killWhen(pid, [&] {
      std::error_code ec;
      if (fs::is_directory(c.partial, ec)) {
        std::size_t n = 0;
        for (auto it = fs::directory_iterator(c.partial, ec); it != fs::directory_iterator(); ++it) ++n;
        return n >= 3 &&
               (fs::exists(c.partial + "/frames.jsonl") ? fs::file_size(c.partial + "/frames.jsonl", ec) > 2000
                                                        : n > 50);
      }
      return fs::exists(c.partial, ec) && fs::file_size(c.partial, ec) > 20000;
    });
    ASSERT_TRUE(end.killed) << c.out << ": the export " << end.how << " before it could be killed";
    EXPECT_FALSE(fs::exists(c.out)) << c.out << ": a killed export must not appear under its final name";
    EXPECT_TRUE(fs::exists(c.partial)) << c.partial;
    // A new export under the same name replaces the left-over and is whole.
    auto r = test::runFlamectl({"--quiet", "synth", "--model", m, "--frames", "40", "--out", c.out});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_FALSE(fs::exists(c.partial)) << c.partial;
    if (c.out.ends_with(".flrec")) {
      auto rec = capture::RecordingReader::open(c.out);
      ASSERT_TRUE(rec.ok()) << rec.error();
      EXPECT_EQ((*rec)->size(), 40u);
    } else if (c.out.ends_with(".mp4") && test::haveProgram("ffprobe")) {
      auto p = test::run({"ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                          "stream=nb_read_frames", "-of", "csv=p=0", c.out});
      EXPECT_EQ(p.out, "40\n") << p.err;
    } else {
      // 40 frames beside the folder's display.json (the mapping the export used).
      std::size_t n = 0;
      for (auto it = fs::directory_iterator(c.out); it != fs::directory_iterator(); ++it)
        if (it->path().filename().string().rfind("frame_", 0) == 0) ++n;
      EXPECT_EQ(n, 40u);
      EXPECT_TRUE(fs::exists(c.out + "/display.json"));
    }
  }
}
