// Whole commands that write recordings, timed as a user runs them (process start to exit, files on
// disk, fsync'd), each against a plain sequential write of the same number of bytes to the same
// folder in the same run: `record --source replay:… --fast`, `convert` of a TIFF stack and `synth` to
// .flrec, at 1000x1000 16-bit. Each timed run writes a new file from a flushed disk (syncfs). Goal
// (issue #18): each >= 0.8x the plain write. Medians of 3, with the load beside them.
// $FLAME_BENCH_FLAMECTL runs another flamectl (another build) in its place.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "ProcessRun.h"
#include "bench/BenchSupport.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

/// Runs flamectl with `args` (stdout, stderr to /dev/null); wall seconds, or -1 when it failed.
double flamectl(const std::vector<std::string>& args) {
  // $FLAME_BENCH_FLAMECTL times another build (main's, for a before and after in the same minutes).
  const char* other = std::getenv("FLAME_BENCH_FLAMECTL");
  std::vector<std::string> all = {other && *other ? other : FLAMECTL_PATH, "--quiet"};
  all.insert(all.end(), args.begin(), args.end());
  const flame::bench::ProcessRun r = flame::bench::runProcess(all);
  if (r.exitCode != 0) {
    std::fprintf(stderr, "commands_bench: flamectl %s failed (%d)\n", args[0].c_str(), r.exitCode);
    return -1;
  }
  return r.wallS;
}

/// A plain sequential write of `bytes` in 4 MiB writes, then fsync: the disk's limit for a writer.
double plainWrite(const std::string& path, std::uintmax_t bytes) {
  std::vector<char> block(4 << 20, 7);
  const auto t0 = Clock::now();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) return -1;
  for (std::uintmax_t done = 0; done < bytes;) {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uintmax_t>(block.size(), bytes - done));
    if (::write(fd, block.data(), n) != static_cast<ssize_t>(n)) {
      ::close(fd);
      return -1;
    }
    done += n;
  }
  ::fsync(fd);
  ::close(fd);
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  fs::remove(path);
  return s;
}

std::uintmax_t folderBytes(const std::string& dir) {
  std::uintmax_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) n += e.file_size();
  return n;
}

using flame::bench::median;

/// Flushes what earlier runs left dirty (a removed recording, the last write) on the folder's file
/// system, so that each timed run starts from a clean disk and pays for its own writes only.
void settle(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;
  ::syncfs(fd);
  ::close(fd);
}

std::string loadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string one, five, fifteen;
  in >> one >> five >> fifteen;
  return one + " " + five + " " + fifteen;
}

}  // namespace

int main() {
  const std::string work = fs::temp_directory_path() / "flame-commands-bench";
  fs::create_directories(work);
  const std::string in = work + "/in.flrec", model = work + "/in.flmodel", stack = work + "/in.tif";
  constexpr int kFrames = 200;
  if (!fs::exists(model + "/model.json")) {
    std::printf("making the input: %d frames of 1000x1000, a model fitted and learned on them ...\n", kFrames);
    if (flamectl({"fixtures", "generate", "--frames", std::to_string(kFrames), "--size", "1000x1000", "--out", in,
                  "--overwrite"}) < 0 ||
        flamectl({"fit", "--in", in, "--out", model, "--overwrite"}) < 0 || flamectl({"learn", "--model", model}) < 0)
      return 1;
  }
  // A TIFF stack of the same frames: the recording's own frames.tif, as a camera program would leave it.
  if (!fs::exists(stack)) fs::copy_file(in + "/frames.tif", stack);

  struct Row {
    const char* name;
    std::vector<std::string> args;
    std::string out;
    std::vector<double> command, plain;
    std::uintmax_t bytes = 0;
  };
  std::vector<Row> rows = {
      {"record --source replay:IN --fast",
       {"record", "--source", "replay:" + in, "--fast", "--frames", std::to_string(kFrames), "--out",
        work + "/rec.flrec"},
       work + "/rec.flrec"},
      {"convert IN.tif", {"convert", stack, "--out", work + "/conv.flrec"}, work + "/conv.flrec"},
      {"synth --out S.flrec",
       {"synth", "--model", model, "--frames", std::to_string(kFrames), "--out", work + "/synth.flrec"},
       work + "/synth.flrec"},
  };
  const std::string loadBefore = loadAverage();
  for (int run = 0; run < 3; ++run) {
    for (Row& r : rows) {
      // A new recording, as the plain write makes a new file: the previous run's goes first,
      // untimed (with --overwrite the command would remove it itself, which costs ext4 0.15-0.2 s
      // for 400 MB, a cost the plain write does not have).
      fs::remove_all(r.out);
      settle(work);
      const double s = flamectl(r.args);
      if (s < 0) return 1;
      r.bytes = folderBytes(r.out);
      settle(work);
      const double p = plainWrite(work + "/plain.bin", r.bytes);
      if (p < 0) {
        std::fprintf(stderr, "commands_bench: the plain write to %s failed\n", work.c_str());
        return 1;
      }
      r.command.push_back(s);
      r.plain.push_back(p);
    }
  }
  std::printf("whole commands writing 1000x1000x16 recordings (%d frames), medians of 3, in %s\n", kFrames,
              work.c_str());
  std::printf("load average (1, 5, 15 min): %s before, %s after\n", loadBefore.c_str(), loadAverage().c_str());
  std::printf("  %-34s %8s %9s %10s %7s   goal\n", "command", "MB", "command s", "plain s", "ratio");
  for (const Row& r : rows) {
    const double c = median(r.command), p = median(r.plain);
    std::printf("  %-34s %8.0f %9.2f %10.2f %6.2fx   >= 0.80x: %s\n", r.name, static_cast<double>(r.bytes) / 1e6, c, p,
                p / c, p / c >= 0.8 ? "met" : "NOT met");
  }
  return 0;
}
