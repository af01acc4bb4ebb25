// Ingest: the CPU a 1000x1000 12-bit frame costs from the page cache to its verdict (read, unpack,
// dark correction with hot-pixel repair, plume analysis), as `flamectl curate --in REC --dark D`
// spends it, against reading the same bytes. Goal (issue #18): <= 4 ms a frame on one core.
//
// Three figures, medians of 5, each CPU time (user + system, every thread):
//  - the whole command, start-up included, less `flamectl info REC` (start-up and opening the same
//    recording), divided by the frames;
//  - Curator::analyze in this process (what the command runs), divided by the frames;
//  - the limit beside them: a plain read() of the recording's frames.tif from the page cache.
#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "ProcessRun.h"
#include "bench/BenchSupport.h"
#include "core/curation/Curator.h"

namespace fs = std::filesystem;

namespace {

constexpr int kFrames = 300;

double processCpuMs() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return (u.ru_utime.tv_sec + u.ru_stime.tv_sec) * 1e3 + (u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e3;
}

/// flamectl with `args`; its run, or nothing (and a line saying which) when it failed.
bool flamectl(const std::vector<std::string>& args, flame::bench::ProcessRun* run = nullptr) {
  std::vector<std::string> all = {FLAMECTL_PATH, "--quiet"};
  all.insert(all.end(), args.begin(), args.end());
  const flame::bench::ProcessRun r = flame::bench::runProcess(all, "/tmp/flame-ingest-bench.log");
  if (r.exitCode != 0) {
    std::fprintf(stderr, "ingest_bench: flamectl %s failed (exit %d, see /tmp/flame-ingest-bench.log)\n",
                 args[0].c_str(), r.exitCode);
    return false;
  }
  if (run != nullptr) *run = r;
  return true;
}

/// CPU ms of reading `path` whole with 4 MiB read() calls (from the page cache once warm); -1 on error.
double plainReadCpuMs(const std::string& path) {
  std::vector<char> block(4 << 20);
  const double t0 = processCpuMs();
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return -1;
  ssize_t n = 0;
  while ((n = ::read(fd, block.data(), block.size())) > 0) {
  }
  ::close(fd);
  return n < 0 ? -1 : processCpuMs() - t0;
}

using flame::bench::median;

}  // namespace

int main() {
  const std::string work = fs::temp_directory_path() / "flame-ingest-bench";
  fs::create_directories(work);
  const std::string rec = work + "/flame.flrec", darkRec = work + "/dark.flrec", dark = work + "/master.fldark";
  const std::string sel = work + "/selection.json";
  if (!fs::exists(dark)) {
    std::printf("making the input: %d frames of 1000x1000 12-bit, and a master dark of the same sensor ...\n", kFrames);
    if (!flamectl({"fixtures", "generate", "--kind", "steady", "--bit-depth", "12", "--size", "1000x1000", "--frames",
                   std::to_string(kFrames), "--sensor-seed", "7", "--out", rec, "--overwrite"}) ||
        !flamectl({"fixtures", "generate", "--kind", "dark", "--bit-depth", "12", "--size", "1000x1000", "--frames",
                   "32", "--sensor-seed", "7", "--out", darkRec, "--overwrite"}) ||
        !flamectl({"dark", "--source", darkRec, "--out", dark, "--overwrite"}))
      return 1;
  }
  const std::string pages = rec + "/frames.tif";
  if (plainReadCpuMs(pages) < 0) {  // and warms the page cache
    std::fprintf(stderr, "ingest_bench: cannot read %s\n", pages.c_str());
    return 1;
  }

  flame::curation::CurateRequest request;
  request.recording = rec;
  request.dark = dark;
  std::vector<double> command, startup, inProcess, plain, wall;
  std::size_t judged = 0;
  for (int run = 0; run < 5; ++run) {
    flame::bench::ProcessRun c, s;
    if (!flamectl({"curate", "--in", rec, "--dark", dark, "--out", sel, "--overwrite"}, &c) ||
        !flamectl({"info", rec}, &s))
      return 1;
    command.push_back(c.cpuMs);
    wall.push_back(c.wallS);
    startup.push_back(s.cpuMs);
    const double t0 = processCpuMs();
    auto analysed = flame::curation::Curator::analyze(request);
    inProcess.push_back(processCpuMs() - t0);
    if (!analysed) {
      std::fprintf(stderr, "ingest_bench: %s\n", analysed.error().c_str());
      return 1;
    }
    judged = analysed->frames.size();
    plain.push_back(plainReadCpuMs(pages));
  }
  if (judged != static_cast<std::size_t>(kFrames)) {
    std::fprintf(stderr, "ingest_bench: %zu frames judged, %d expected\n", judged, kFrames);
    return 1;
  }
  const double perFrameCommand = (median(command) - median(startup)) / kFrames;
  const double perFrameLibrary = median(inProcess) / kFrames;
  const double perFrameRead = median(plain) / kFrames;
  std::printf("ingest of 1000x1000 12-bit frames from the page cache (%d frames, CPU time, medians of 5)\n", kFrames);
  std::printf("  flamectl curate --dark, whole process      %8.0f ms CPU, %.2f s wall\n", median(command),
              median(wall));
  std::printf("  flamectl info (start-up, same recording)   %8.0f ms CPU\n", median(startup));
  std::printf("  curate a frame, start-up taken out         %8.2f ms   goal <= 4 ms: %s\n", perFrameCommand,
              perFrameCommand <= 4.0 ? "met" : "NOT met");
  std::printf("  Curator::analyze a frame, in process       %8.2f ms   goal <= 4 ms: %s\n", perFrameLibrary,
              perFrameLibrary <= 4.0 ? "met" : "NOT met");
  std::printf("  limit: read() of the same page's bytes     %8.3f ms (%.1f MB from the page cache)\n", perFrameRead,
              static_cast<double>(fs::file_size(pages)) / 1e6 / kFrames);
  return 0;
}
