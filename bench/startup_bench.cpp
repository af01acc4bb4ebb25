// Start-up of whole flamectl commands as a user runs them (process start to exit): `--help`, `info`
// on a 1 GB recording and `devices --json`, CPU time (user + system, from wait4) and wall time,
// medians of 15 runs. The limit beside them, from the same run: /bin/true, a process that loads
// nothing beyond libc. Goals (issue #18): --help <= 50 ms CPU, info on 1 GB <= 100 ms.
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

extern char** environ;

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

struct Timing {
  double cpuMs = 0, wallMs = 0;
  int exitCode = 0;
};

/// Runs argv with stdout and stderr to /dev/null.
Timing runOnce(const std::vector<std::string>& args) {
  std::vector<std::string> all = args;
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  Timing t;
  const auto t0 = Clock::now();
  pid_t pid = 0;
  const bool started = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) == 0;
  posix_spawn_file_actions_destroy(&actions);
  int status = 0;
  rusage usage{};
  if (!started || wait4(pid, &status, 0, &usage) < 0) {
    t.exitCode = 127;
    return t;
  }
  t.wallMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  t.cpuMs =
      (usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) * 1e3 + (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) / 1e3;
  t.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return t;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

struct Figure {
  double cpuMs, wallMs;
};

bool measure(const std::vector<std::string>& args, Figure& f, int runs = 15) {
  std::vector<double> cpu, wall;
  runOnce(args);  // the first run pays for the page cache
  for (int i = 0; i < runs; ++i) {
    const Timing t = runOnce(args);
    if (t.exitCode != 0) {
      std::fprintf(stderr, "startup_bench: %s exited %d\n", args[0].c_str(), t.exitCode);
      return false;
    }
    cpu.push_back(t.cpuMs);
    wall.push_back(t.wallMs);
  }
  f = {median(cpu), median(wall)};
  return true;
}

}  // namespace

int main() {
  const std::string work = fs::temp_directory_path() / "flame-startup-bench";
  fs::create_directories(work);
  const std::string rec = work + "/big.flrec";
  if (!fs::exists(rec + "/recording.json")) {
    std::printf("making a 1 GB recording (500 frames of 1000x1000, 16-bit) in %s ...\n", rec.c_str());
    const Timing made = runOnce({FLAMECTL_PATH, "--quiet", "fixtures", "generate", "--frames", "500", "--size",
                                 "1000x1000", "--out", rec, "--overwrite"});
    if (made.exitCode != 0) {
      std::fprintf(stderr, "startup_bench: fixtures generate failed (%d)\n", made.exitCode);
      return 1;
    }
  }
  std::uintmax_t bytes = 0;
  for (const auto& e : fs::recursive_directory_iterator(rec))
    if (e.is_regular_file()) bytes += e.file_size();

  Figure floor{}, help{}, info{}, devices{};
  if (!measure({"/bin/true"}, floor) || !measure({FLAMECTL_PATH, "--help"}, help) ||
      !measure({FLAMECTL_PATH, "info", rec}, info) || !measure({FLAMECTL_PATH, "devices", "--json"}, devices, 5))
    return 1;
  std::printf("whole-process start-up, medians (CPU = user + system of the process)\n");
  std::printf("  %-34s %8s %8s   %s\n", "command", "CPU ms", "wall ms", "goal");
  std::printf("  %-34s %8.1f %8.1f   (the limit: a process that loads only libc)\n", "/bin/true", floor.cpuMs,
              floor.wallMs);
  std::printf("  %-34s %8.1f %8.1f   <= 50 ms CPU: %s\n", "flamectl --help", help.cpuMs, help.wallMs,
              help.cpuMs <= 50 ? "met" : "NOT met");
  char what[64];
  std::snprintf(what, sizeof what, "flamectl info (%.2f GB recording)", static_cast<double>(bytes) / 1e9);
  std::printf("  %-34s %8.1f %8.1f   <= 100 ms: %s\n", what, info.cpuMs, info.wallMs,
              info.wallMs <= 100 ? "met" : "NOT met");
  std::printf("  %-34s %8.1f %8.1f   (loads the camera modules and looks for cameras)\n", "flamectl devices --json",
              devices.cpuMs, devices.wallMs);
  return 0;
}
