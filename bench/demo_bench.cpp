// The whole `flamectl demo` as a new user runs it (process start to exit, files on disk), at the
// default 512x512: once making the scene, once streaming the scene already made; and the demo
// camera at 1000x1000, recorded for 10 s, against the 40 fps it is asked for. The limit beside each
// figure: the camera's own time (frames / fps), which no demo can beat.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ProcessRun.h"

namespace fs = std::filesystem;

namespace {

/// Runs flamectl with `args`, its output to `log`; returns the exit code and the wall time.
int run(const std::vector<std::string>& args, const std::string& log, double& seconds) {
  std::vector<std::string> all = {FLAMECTL_PATH};
  all.insert(all.end(), args.begin(), args.end());
  const flame::bench::ProcessRun r = flame::bench::runProcess(all, log);
  seconds = r.wallS;
  return r.exitCode;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The lines of the demo's closing summary.
std::string summaryOf(const std::string& log) {
  const auto p = log.find("demo: summary, goal by goal");
  return p == std::string::npos ? "(no summary)\n" : log.substr(p);
}

}  // namespace

int main() {
  int failures = 0;
  const std::string dir = (fs::temp_directory_path() / ("flame-demo-bench-" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  fs::create_directories(dir);
  const double cameraFloor = 300 / 40.0;  // the demo records 300 frames at 40 fps
  for (int pass = 0; pass < 2; ++pass) {
    double s = 0;
    const std::string log = dir + "/demo" + std::to_string(pass) + ".log";
    const int rc = run({"demo", "--out", dir + "/demo"}, log, s);
    const std::string text = slurp(log);
    std::printf(
        "flamectl demo 512x512 (%s): %.1f s process start to exit (goal < 60 s; the camera's own time "
        "300 frames / 40 fps = %.1f s), exit %d\n%s",
        pass == 0 ? "making its scene" : "its scene already made", s, cameraFloor, rc, summaryOf(text).c_str());
    if (rc != 0 || s >= 60.0) {
      std::printf("FAILED: the demo %s\n", rc != 0 ? "failed (its log above)" : "took 60 s or more");
      if (rc != 0) std::printf("%s\n", text.c_str());
      ++failures;
    }
  }
  // 1000x1000: does the demo camera keep 40 fps through the real Aravis receive path here?
  {
    double s = 0;
    const std::string log = dir + "/demo1000.log";
    const int rc =
        run({"demo", "--out", dir + "/demo1000", "--size", "1000x1000", "--record-only", "--frames", "400"}, log, s);
    double measured = 0;
    uint64_t dropped = 0, written = 0;
    try {
      auto j = nlohmann::json::parse(slurp(dir + "/demo1000/capture.flrec/recording.json"));
      measured = j["fps_measured"].is_number() ? j["fps_measured"].get<double>() : 0.0;
      dropped = j.value("frames_dropped", uint64_t{0});
      written = j.value("frames_written", uint64_t{0});
    } catch (const std::exception&) {
    }
    std::printf(
        "demo camera 1000x1000 Mono12p, 400 frames: %.2f frames/s measured, requested 40 (goal within 5 %%), "
        "%llu written, %llu dropped; %.1f s with its scene made (the camera's own time %.1f s)\n",
        measured, static_cast<unsigned long long>(written), static_cast<unsigned long long>(dropped), s, 400 / 40.0);
    if (rc != 0) {
      std::printf("FAILED: the 1000x1000 demo recording failed:\n%s\n", slurp(log).c_str());
      ++failures;
    }
  }
  fs::remove_all(dir);
  return failures == 0 ? 0 : 1;
}
