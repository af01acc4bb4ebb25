// flamectl fixtures generate: writes a simulated flame (or dark) recording with per-frame ground truth.
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "capture/Roi.h"
#include "cli/Command.h"
#include "cli/Output.h"
#include "fixtures/generator/FixtureOptions.h"
#include "fixtures/generator/FixtureWriter.h"

namespace {

struct FixtureArgs {
  std::string kind = "steady";
  std::string size = "128x128";
  std::string out;
  int frames = 120;
  uint64_t seed = 1;
  uint64_t sensorSeed = 0;
  double fps = 40.0;
  double flickerHz = 12.0;
  double dropRate = 0.0;
  double exposureUs = 10000.0;
  double gainDb = 0.0;
  int bitDepth = 0;          // 0: the kind's
  double clipFraction = -1;  // < 0: the kind's
  double zoom = 1.0;
  std::string video;
  bool deflate = false;
  bool overwrite = false;
};

int generate(const FixtureArgs& a, const flame::cli::GlobalOptions& global) {
  using namespace flame;
  using flame::cli::reportError;
  const auto kind = fixtures::parseKind(a.kind);
  if (!kind)
    return reportError("--kind: unknown kind '" + a.kind + "' (expected " + fixtures::kindList() + ")",
                       cli::kUsageError);
  fixtures::FixtureOptions o = fixtures::FixtureOptions::forKind(*kind);
  if (a.bitDepth == 8 && o.camera.bitDepth != 8)
    o.camera = fixtures::eightBitCamera();
  else if (a.bitDepth == 12 && o.camera.bitDepth != 12)
    o.camera = fixtures::CameraParams{};
  else if (a.bitDepth != 0 && a.bitDepth != 8 && a.bitDepth != 12)
    return reportError("--bit-depth: must be 8 or 12, got " + std::to_string(a.bitDepth), cli::kUsageError);
  if (a.clipFraction >= 0)
    o.clipFraction = a.clipFraction;
  else if (a.clipFraction != -1)
    return reportError("--clip-fraction: must lie in [0, 0.6]", cli::kUsageError);
  o.video = a.video;
  o.zoom = a.zoom;
  auto size = capture::parseSize(a.size, "--size");
  if (!size) return reportError(size.error(), cli::kUsageError);
  if (a.out.empty()) return reportError("--out: the output recording (OUT.flrec) is required", cli::kUsageError);
  o.width = size->first;
  o.height = size->second;
  o.frames = a.frames;
  o.seed = a.seed;
  o.sensorSeed = a.sensorSeed;
  o.fps = a.fps;
  o.flickerHz = a.flickerHz;
  o.dropRate = a.dropRate;
  o.exposureUs = a.exposureUs;
  o.gainDb = a.gainDb;
  o.deflate = a.deflate;
  o.overwrite = a.overwrite;
  if (Status s = o.check(); !s) return reportError(s.error(), cli::kUsageError);
  if (int rc = cli::checkOutput("--out", a.out, capture::OutputKind::Recording, a.overwrite)) return rc;

  const auto start = std::chrono::steady_clock::now();
  cli::Progress progress("fixtures", static_cast<uint64_t>(o.frames), global.quiet);
  Status s = fixtures::writeFixture(o, a.out, [&](uint64_t done) { progress.update(done); });
  progress.finish();
  if (!s) return reportError(s.error(), cli::kRuntimeError);
  if (!global.quiet) {
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("wrote %s: %d frames %dx%d %d-bit, kind %s, seed %llu, %.1f s\n", a.out.c_str(), o.frames, o.width,
                o.height, o.camera.bitDepth, std::string(fixtures::toString(o.kind)).c_str(),
                static_cast<unsigned long long>(o.seed), secs);
    if (!o.video.empty()) std::printf("wrote %s: 8-bit colour video of the same frames\n", o.video.c_str());
  }
  return cli::kOk;
}

const bool registered = flame::cli::registerCommand(
    {"fixtures", "Generate simulated flame test recordings with ground truth", 30,
     [](CLI::App& app, const flame::cli::GlobalOptions& global) -> std::function<int()> {
       auto args = std::make_shared<FixtureArgs>();
       app.require_subcommand(1);
       CLI::App* gen =
           app.add_subcommand("generate", "Simulate a flame (or a covered lens) and record it as OUT.flrec");
       gen->add_option("--kind", args->kind,
                       "steady, gusty, dark; real-footage conditions: clipped (8-bit, clipped core), jar (8-bit, lit "
                       "glass background), smoke (streaks, flamelets, dim bridges), bending (8-bit, draft)")
           ->capture_default_str();
       gen->add_option("--bit-depth", args->bitDepth,
                       "8 or 12 (default: the kind's; clipped, jar and bending are 8-bit)");
       gen->add_option("--clip-fraction", args->clipFraction,
                       "Share of the flame clipped at full scale (default: 0.27 for clipped and bending, else 0)");
       gen->add_option("--zoom", args->zoom,
                       "The camera's zoom about the frame's bottom centre (1: the simulation fills the height)")
           ->capture_default_str();
       gen->add_option("--video", args->video,
                       "Also write the frames as 8-bit colour video OUT.avi (lossless) or OUT.mp4");
       gen->add_option("--frames", args->frames, "Pages to write")->capture_default_str();
       gen->add_option("--size", args->size, "Output size WxH")->capture_default_str();
       gen->add_option("--seed", args->seed, "Seed of the scene and the noise")->capture_default_str();
       gen->add_option("--sensor-seed", args->sensorSeed, "Seed of the sensor's fixed pattern (0: same as --seed)");
       gen->add_option("--out", args->out, "Output recording folder (OUT.flrec)");
       gen->add_option("--fps", args->fps, "Frame rate")->capture_default_str();
       gen->add_option("--flicker-hz", args->flickerHz, "Puffing frequency of the flame")->capture_default_str();
       gen->add_option("--drop-rate", args->dropRate, "Probability of a dropped frame id before each page")
           ->capture_default_str();
       gen->add_option("--exposure-us", args->exposureUs, "Exposure time")->capture_default_str();
       gen->add_option("--gain-db", args->gainDb, "Analogue gain")->capture_default_str();
       gen->add_flag("--deflate", args->deflate, "Compress the pages with deflate");
       gen->add_flag("--overwrite", args->overwrite, "Replace an existing recording (anything else is refused)");
       return [args, gen, &global] {
         if (!gen->parsed())
           return flame::cli::reportError("fixtures: expected a subcommand (generate)", flame::cli::kUsageError);
         return generate(*args, global);
       };
     }});

}  // namespace
