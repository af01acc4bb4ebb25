// flamectl demo: the out-of-the-box run — replay the bundled flame as a camera, record it, and say what happened.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "capture/RecordingReader.h"
#include "capture/RecordingSession.h"
#include "cli/Command.h"
#include "cli/DataPath.h"
#include "cli/Output.h"

namespace flame::cli {
namespace {

namespace fs = std::filesystem;

struct DemoArgs {
  std::string out = "flame-demo";
  std::string source;
  uint64_t frames = 200;
  bool fast = false;
};

int runDemo(const DemoArgs& a, const GlobalOptions& g) {
  if (a.frames == 0) return reportError("--frames: must be greater than 0", kUsageError);
  std::string source = a.source;
  if (source.empty()) {
    const std::string fixture = bundledFixture("steady.flrec");
    if (!fs::exists(fixture)) return reportError(fixture + ": the bundled demo flame is missing (set FLAME_DATA_DIR)");
    source = "replay:" + fixture;
  }
  std::error_code ec;
  fs::create_directories(a.out, ec);
  if (ec) return reportError(a.out + ": cannot create folder: " + ec.message());

  capture::RecordSettings s;
  s.source = source;
  s.out = a.out + "/capture.flrec";
  s.frames = a.frames;
  s.overwrite = true;
  s.realtime = !a.fast;
  if (!g.quiet) std::printf("demo: recording %llu frames from %s\n", static_cast<unsigned long long>(a.frames), source.c_str());
  auto r = capture::record(s);
  if (!r) return reportError(r.error());
  if (!r->ended) return reportError(r->ended.error());
  auto rec = capture::RecordingReader::open(s.out);
  if (!rec) return reportError(rec.error());
  const auto& info = (*rec)->info();
  if (!g.quiet) {
    std::printf("demo: %s holds %zu frames of %dx%d %d-bit at %g fps\n", s.out.c_str(), (*rec)->size(), info.width, info.height,
                info.bitDepth, info.fps);
    std::printf("demo: received %llu, written %llu, dropped %llu, incomplete %llu in %.2f s\n",
                static_cast<unsigned long long>(r->sourceStats.received), static_cast<unsigned long long>(r->written),
                static_cast<unsigned long long>(r->sourceStats.dropped() + r->recorderDrops),
                static_cast<unsigned long long>(r->sourceStats.incomplete), r->seconds);
  }
  return kOk;
}

const bool registered = registerCommand(
    {"demo", "Run the demo: the bundled flame as a camera, recorded and summarised", 5,
     [](CLI::App& app, const GlobalOptions& g) -> std::function<int()> {
       auto a = std::make_shared<DemoArgs>();
       app.add_option("--out", a->out, "Folder for the demo's outputs")->capture_default_str();
       app.add_option("--source", a->source, "Source instead of the bundled flame (any --source URI)");
       app.add_option("--frames", a->frames, "Frames to record")->capture_default_str();
       app.add_flag("--fast", a->fast, "Do not pace the replay at its recorded rate");
       return [a, &g] { return runDemo(*a, g); };
     }});

}  // namespace
}  // namespace flame::cli
