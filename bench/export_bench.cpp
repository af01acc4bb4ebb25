// MP4 export at 1000x1000: `flamectl synth --out S.mp4` in frames a second, as a user runs it
// (process start to the video renamed into place), for x264's three fastest presets, beside its two
// limits measured in the same run: ffmpeg alone encoding the same frames from a raw file (the
// encoder's own rate on this machine) and `synth --out S.flrec` (rendering with no encoder).
// Goal (issue #18): >= 100 frames/s with the fastest sensible preset. Medians of 3.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "ProcessRun.h"
#include "bench/BenchSupport.h"

namespace fs = std::filesystem;
using flame::bench::median;

namespace {

constexpr int kFrames = 200;

/// Wall seconds of `args` (a path first), or -1 (and a line saying which) when it failed.
double run(const std::vector<std::string>& args) {
  const flame::bench::ProcessRun r = flame::bench::runProcess(args, "/tmp/flame-export-bench.log");
  if (r.exitCode != 0) {
    std::fprintf(stderr, "export_bench: %s %s failed (exit %d, see /tmp/flame-export-bench.log)\n", args[0].c_str(),
                 args.size() > 2 ? args[2].c_str() : "", r.exitCode);
    return -1;
  }
  return r.wallS;
}

double flamectl(std::vector<std::string> args) {
  args.insert(args.begin(), {FLAMECTL_PATH, "--quiet"});
  return run(args);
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
  const std::string in = work + "/in.flrec", model = work + "/in.flmodel", raw = work + "/frames.rgb";
  if (!fs::exists(model + "/model.json")) {
    std::printf("making the input: %d frames of 1000x1000, a model fitted and learned on them ...\n", kFrames);
    if (flamectl({"fixtures", "generate", "--frames", std::to_string(kFrames), "--size", "1000x1000", "--out", in,
                  "--overwrite"}) < 0 ||
        flamectl({"fit", "--in", in, "--out", model, "--overwrite"}) < 0 || flamectl({"learn", "--model", model}) < 0)
      return 1;
  }
  // The frames the encoder is given, as raw RGB: those of a synthesized video, decoded once.
  if (!fs::exists(raw)) {
    const std::string seed = work + "/seed.mp4";
    if (flamectl({"synth", "--model", model, "--frames", std::to_string(kFrames), "--preset", "ultrafast", "--out",
                  seed, "--overwrite"}) < 0 ||
        run({ffmpeg, "-loglevel", "error", "-y", "-i", seed, "-f", "rawvideo", "-pix_fmt", "rgb24", raw}) < 0)
      return 1;
  }

  const std::vector<std::string> presets = {"ultrafast", "superfast", "veryfast"};
  std::vector<std::vector<double>> synthS(presets.size()), encodeS(presets.size());
  std::vector<double> flrecS;
  for (int repeat = 0; repeat < 3; ++repeat) {
    for (std::size_t p = 0; p < presets.size(); ++p) {
      const double s = flamectl({"synth", "--model", model, "--frames", std::to_string(kFrames), "--preset", presets[p],
                                 "--out", work + "/synth.mp4", "--overwrite"});
      const double e = run({ffmpeg,     "-loglevel",
                            "error",    "-y",
                            "-f",       "rawvideo",
                            "-pix_fmt", "rgb24",
                            "-s",       "1000x1000",
                            "-r",       "40",
                            "-i",       raw,
                            "-an",      "-c:v",
                            "libx264",  "-preset",
                            presets[p], "-pix_fmt",
                            "yuv420p",  work + "/encode.mp4"});
      if (s < 0 || e < 0) return 1;
      synthS[p].push_back(s);
      encodeS[p].push_back(e);
    }
    const double f = flamectl({"synth", "--model", model, "--frames", std::to_string(kFrames), "--out",
                               work + "/synth.flrec", "--overwrite"});
    if (f < 0) return 1;
    flrecS.push_back(f);
  }
  const auto fps = [](double s) { return s > 0 ? kFrames / s : 0.0; };
  std::printf("MP4 export of %d frames of 1000x1000 (frames/s, whole processes, medians of 3, in %s)\n", kFrames,
              work.c_str());
  std::printf("  %-10s %14s %22s   goal\n", "preset", "synth --out mp4", "limit: ffmpeg alone");
  for (std::size_t p = 0; p < presets.size(); ++p) {
    const double got = fps(median(synthS[p]));
    std::printf("  %-10s %14.1f %22.1f   >= 100: %s\n", presets[p].c_str(), got, fps(median(encodeS[p])),
                got >= 100 ? "met" : "NOT met");
  }
  std::printf("  limit: synth --out S.flrec (rendering, no encoder) %.1f frames/s\n", fps(median(flrecS)));
  return 0;
}
