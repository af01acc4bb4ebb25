// MP4 export at 1000x1000: `flamectl synth --out S.mp4` in frames a second, as a user runs it
// (process start to the video renamed into place), for x264's three fastest presets, beside its
// limits measured in the same run: ffmpeg alone encoding the same frames from a raw file, in the
// YUV 4:2:0 the command hands it (the encoder's own rate on this machine) and in RGB (what it was
// handed before, which ffmpeg converts), and `synth --out S.flrec` (rendering with no encoder).
// Then ffmpeg alone with x264's thread settings, to choose them. The machine's load is printed
// beside. Goal (issue #18): >= 100 frames/s with the fastest sensible preset. Medians of 3.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "ProcessRun.h"
#include "bench/BenchSupport.h"

namespace fs = std::filesystem;
using flame::bench::median;

namespace {

constexpr int kFrames = 200;

std::string logPath;

/// The run of `args` (a path first); exitCode != 0 (and a line saying which) when it failed.
flame::bench::ProcessRun runTimed(const std::vector<std::string>& args) {
  const flame::bench::ProcessRun r = flame::bench::runProcess(args, logPath);
  if (r.exitCode != 0)
    std::fprintf(stderr, "export_bench: %s %s failed (exit %d, see %s)\n", args[0].c_str(),
                 args.size() > 2 ? args[2].c_str() : "", r.exitCode, logPath.c_str());
  return r;
}

/// Wall seconds of `args`, or -1 when it failed.
double run(const std::vector<std::string>& args) {
  const flame::bench::ProcessRun r = runTimed(args);
  return r.exitCode == 0 ? r.wallS : -1;
}

double flamectl(std::vector<std::string> args) {
  args.insert(args.begin(), {FLAMECTL_PATH, "--quiet"});
  return run(args);
}

/// ffmpeg encoding `raw` (frames of 1000x1000 in `pixFmt`) with x264 `preset` and `extra` options.
std::vector<std::string> encodeArgs(const std::string& raw, const std::string& pixFmt, const std::string& preset,
                                    const std::vector<std::string>& extra, const std::string& out) {
  std::vector<std::string> a = {"/usr/bin/ffmpeg",
                                "-loglevel",
                                "error",
                                "-y",
                                "-f",
                                "rawvideo",
                                "-pix_fmt",
                                pixFmt,
                                "-s",
                                "1000x1000",
                                "-r",
                                "40",
                                "-i",
                                raw,
                                "-an",
                                "-c:v",
                                "libx264",
                                "-preset",
                                preset};
  a.insert(a.end(), extra.begin(), extra.end());
  for (const std::string& x : {std::string("-pix_fmt"), std::string("yuv420p"), out}) a.push_back(x);
  return a;
}

std::string loadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string one, five, fifteen;
  in >> one >> five >> fifteen;
  return one + " " + five + " " + fifteen;
}

}  // namespace

int main() {
  const std::string ffmpeg = "/usr/bin/ffmpeg";
  if (!fs::exists(ffmpeg)) {
    std::fprintf(stderr, "export_bench: %s is not installed\n", ffmpeg.c_str());
    return 1;
  }
  const std::string work = fs::temp_directory_path() / "flame-export-bench";
  fs::create_directories(work);
  logPath = work + "/last.log";
  const std::string in = work + "/in.flrec", model = work + "/in.flmodel", raw = work + "/frames.rgb",
                    yuv = work + "/frames.yuv";
  if (!fs::exists(model + "/model.json")) {
    std::printf("making the input: %d frames of 1000x1000, a model fitted and learned on them ...\n", kFrames);
    if (flamectl({"fixtures", "generate", "--frames", std::to_string(kFrames), "--size", "1000x1000", "--out", in,
                  "--overwrite"}) < 0 ||
        flamectl({"fit", "--in", in, "--out", model, "--overwrite"}) < 0 || flamectl({"learn", "--model", model}) < 0)
      return 1;
  }
  // The frames the encoder is given, raw: those of a synthesized video, decoded once, in RGB and in YUV 4:2:0.
  if (!fs::exists(raw) || !fs::exists(yuv)) {
    const std::string seed = work + "/seed.mp4";
    if (flamectl({"synth", "--model", model, "--frames", std::to_string(kFrames), "--preset", "ultrafast", "--out",
                  seed, "--overwrite"}) < 0 ||
        run({ffmpeg, "-loglevel", "error", "-y", "-i", seed, "-f", "rawvideo", "-pix_fmt", "rgb24", raw}) < 0 ||
        run({ffmpeg, "-loglevel", "error", "-y", "-i", seed, "-f", "rawvideo", "-pix_fmt", "yuv420p", yuv}) < 0)
      return 1;
  }
  const std::string loadBefore = loadAverage();

  const std::vector<std::string> presets = {"ultrafast", "superfast", "veryfast"};
  std::vector<std::vector<double>> synthS(presets.size()), yuvS(presets.size()), rgbS(presets.size()),
      synthCpu(presets.size());
  std::vector<double> flrecS;
  // x264's threads on this machine: its default (frame threads, 1.5 a core), fewer, and
  // zerolatency (slice threads, no frame delay), ffmpeg alone from YUV with ultrafast.
  const std::vector<std::pair<std::string, std::vector<std::string>>> threadings = {
      {"default (auto)", {}},
      {"-threads 1", {"-threads", "1"}},
      {"-threads 2", {"-threads", "2"}},
      {"-tune zerolatency", {"-tune", "zerolatency"}}};
  std::vector<std::vector<double>> threadS(threadings.size()), threadCpu(threadings.size());
  for (int repeat = 0; repeat < 3; ++repeat) {
    for (std::size_t p = 0; p < presets.size(); ++p) {
      const flame::bench::ProcessRun sr =
          runTimed({FLAMECTL_PATH, "--quiet", "synth", "--model", model, "--frames", std::to_string(kFrames),
                    "--preset", presets[p], "--out", work + "/synth.mp4", "--overwrite"});
      const double s = sr.exitCode == 0 ? sr.wallS : -1;
      synthCpu[p].push_back(sr.cpuMs);
      const double y = run(encodeArgs(yuv, "yuv420p", presets[p], {}, work + "/encode.mp4"));
      const double r = run(encodeArgs(raw, "rgb24", presets[p], {}, work + "/encode.mp4"));
      if (s < 0 || y < 0 || r < 0) return 1;
      synthS[p].push_back(s);
      yuvS[p].push_back(y);
      rgbS[p].push_back(r);
    }
    const double f = flamectl({"synth", "--model", model, "--frames", std::to_string(kFrames), "--out",
                               work + "/synth.flrec", "--overwrite"});
    if (f < 0) return 1;
    flrecS.push_back(f);
    for (std::size_t t = 0; t < threadings.size(); ++t) {
      const flame::bench::ProcessRun r =
          runTimed(encodeArgs(yuv, "yuv420p", "ultrafast", threadings[t].second, work + "/encode.mp4"));
      if (r.exitCode != 0) return 1;
      threadS[t].push_back(r.wallS);
      threadCpu[t].push_back(r.cpuMs);
    }
  }
  const auto fps = [](double s) { return s > 0 ? kFrames / s : 0.0; };
  std::printf("MP4 export of %d frames of 1000x1000 (frames/s, whole processes, medians of 3, in %s)\n", kFrames,
              work.c_str());
  std::printf("load average (1, 5, 15 min): %s before, %s after, on %u cores\n", loadBefore.c_str(),
              loadAverage().c_str(), std::thread::hardware_concurrency());
  std::printf("  %-10s %16s %18s %26s %25s   goal\n", "preset", "synth --out mp4", "its CPU a frame",
              "limit: ffmpeg alone, YUV", "ffmpeg alone, RGB input");
  for (std::size_t p = 0; p < presets.size(); ++p) {
    const double got = fps(median(synthS[p]));
    std::printf("  %-10s %16.1f %15.2f ms %26.1f %25.1f   >= 100: %s\n", presets[p].c_str(), got,
                median(synthCpu[p]) / kFrames, fps(median(yuvS[p])), fps(median(rgbS[p])),
                got >= 100 ? "met" : "NOT met");
  }
  std::printf("  limit: synth --out S.flrec (rendering, no encoder) %.1f frames/s\n", fps(median(flrecS)));
  std::printf("x264 threads, ffmpeg alone from YUV, ultrafast (frames/s; CPU ms a frame, every thread):\n");
  for (std::size_t t = 0; t < threadings.size(); ++t)
    std::printf("  %-18s %8.1f frames/s %8.2f ms CPU a frame\n", threadings[t].first.c_str(), fps(median(threadS[t])),
                median(threadCpu[t]) / kFrames);
  return 0;
}
