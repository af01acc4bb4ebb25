// flamectl convert: turn a video, TIFF stack or image folder into a .flrec recording.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "capture/ConvertSession.h"
#include "cli/Command.h"
#include "cli/Output.h"

namespace flame::cli {
namespace {

struct ConvertArgs {
  std::string input, out;
  int bitDepth = 12;
  double fps = 0;
  bool deflate = false, overwrite = false;
};

/// Whether `path` is named like a video or an image, which a recording (a folder) must not be.
bool namedLikeMedia(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* e : {".mp4", ".avi", ".mkv", ".mov", ".webm", ".png", ".tif", ".tiff"})
    if (ext == e) return true;
  return false;
}

int runConvert(const ConvertArgs& a, const GlobalOptions& g) {
  // A recording is a folder: one named OUT.mp4 would pass for a video that is not there.
  if (namedLikeMedia(a.out))
    return reportError("--out: " + a.out +
                           ": convert writes a .flrec recording (a folder), not a video or image; name it NAME.flrec "
                           "(an MP4 comes from synth or sidebyside)",
                       kUsageError);
  capture::ConvertSettings settings{a.input, a.out, a.bitDepth, a.fps, a.deflate, a.overwrite};
  auto flagged = [](const std::string& e) {
    return asFlag(e, {{"bit_depth", "bit-depth"}, {"fps", "fps"}, {"out", "out"}});
  };
  if (Status st = settings.check(); !st) return reportError(flagged(st.error()), kUsageError);
  if (int rc = checkOutput("--out", a.out, capture::OutputKind::Recording, a.overwrite, {a.input})) return rc;
  std::unique_ptr<Progress> progress;
  auto done = capture::convert(settings, [&](uint64_t d, uint64_t total) {
    if (!progress) progress = std::make_unique<Progress>("converting", total, g.quiet);
    progress->update(d);
  });
  if (progress) progress->finish();
  if (!done) {
    const std::string e = flagged(done.error());
    return reportError(e.ends_with(": already exists") ? e + " (use --overwrite)" : e);
  }
  if (!g.quiet)
    std::printf("converted %llu frames of %dx%d %d-bit from %s into %s\n",
                static_cast<unsigned long long>(done->frames), done->width, done->height, done->bitDepth,
                a.input.c_str(), a.out.c_str());
  return kOk;
}

const bool registered = registerCommand(
    {"convert", "Convert a video, TIFF stack or image folder into NAME.flrec", 25,
     [](CLI::App& app, const GlobalOptions& g) -> std::function<int()> {
       auto a = std::make_shared<ConvertArgs>();
       app.add_option("input", a->input, "Video (MP4, AVI, …), multi-page TIFF, or folder of 16-bit PNG/TIFF images")
           ->required();
       app.add_option("--out", a->out, "Output recording NAME.flrec (a folder; a video or image name is refused)")
           ->required();
       app.add_option("--bit-depth", a->bitDepth, "Depth 8-bit data is scaled into (8, 10, 12)")->capture_default_str();
       app.add_option("--fps", a->fps, "Frame rate to record (default: the input's, else 40)");
       app.add_flag("--deflate", a->deflate, "Compress pages with deflate");
       app.add_flag("--overwrite", a->overwrite, "Replace OUT if it is a recording (anything else is refused)");
       return [a, &g] { return runConvert(*a, g); };
     }});

}  // namespace
}  // namespace flame::cli
