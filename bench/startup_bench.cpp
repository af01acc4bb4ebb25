// Start-up of whole flamectl commands as a user runs them (process start to exit): `--help`, `info`
// on a 1 GB recording and `devices --json`, CPU time (user + system, from wait4) and wall time,
// medians of 15 runs. The limit beside them, from the same run: /bin/true, a process that loads
// nothing beyond libc. Goals (issue #18): --help <= 50 ms CPU, info on 1 GB <= 100 ms.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "ProcessRun.h"
#include "bench/BenchSupport.h"

namespace fs = std::filesystem;

namespace flame {
namespace {

using bench::runProcess;

using flame::bench::median;

struct Figure {
  double cpuMs, wallMs;
};

bool measure(const std::vector<std::string>& args, Figure& f, int runs = 15) {
  std::vector<double> cpu, wall;
  runProcess(args);  // the first run pays for the page cache
  for (int i = 0; i < runs; ++i) {
    const bench::ProcessRun t = runProcess(args);
    if (t.exitCode != 0) {
      std::fprintf(stderr, "startup_bench: %s exited %d\n", args[0].c_str(), t.exitCode);
      return false;
    }
    cpu.push_back(t.cpuMs);
    wall.push_back(t.wallS * 1e3);
  }
  f = {median(cpu), median(wall)};
  return true;
}

}  // namespace
}  // namespace flame

int main() {
  using namespace flame;
  const std::string work = fs::temp_directory_path() / "flame-startup-bench";
  fs::create_directories(work);
  const std::string rec = work + "/big.flrec";
  if (!fs::exists(rec + "/recording.json")) {
    std::printf("making a 1 GB recording (500 frames of 1000x1000, 16-bit) in %s ...\n", rec.c_str());
    const bench::ProcessRun made = runProcess({FLAMECTL_PATH, "--quiet", "fixtures", "generate", "--frames", "500",
                                               "--size", "1000x1000", "--out", rec, "--overwrite"});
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
