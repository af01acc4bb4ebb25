// flamectl convert: turn a video, TIFF stack or image folder into a .flrec recording.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "capture/FrameSequence.h"
#include "capture/RecordingWriter.h"
#include "cli/Command.h"
#include "cli/Output.h"

namespace flame::cli {
namespace {

namespace fs = std::filesystem;

struct ConvertArgs {
  std::string input, out;
  int bitDepth = 12;
  double fps = 0;
  bool deflate = false, overwrite = false;
};

int runConvert(const ConvertArgs& a, const GlobalOptions& g) {
  if (a.bitDepth != 8 && a.bitDepth != 10 && a.bitDepth != 12)
    return reportError("--bit-depth: " + std::to_string(a.bitDepth) + " is not supported (8, 10 or 12)", kUsageError);
  if (a.fps < 0) return reportError("--fps: must not be negative", kUsageError);
  std::error_code ec;
  if (fs::exists(a.out, ec) && !a.overwrite) return reportError(a.out + ": already exists (use --overwrite)");
  capture::SequenceOptions so;
  so.bitDepth = a.bitDepth;
  auto seq = capture::FrameSequence::open(a.input, so);
  if (!seq) return reportError(seq.error());
  capture::FrameSequence& s = **seq;
  if (s.size() == 0) return reportError(a.input + ": holds no frames");

  capture::RecordingInfo info;
  info.backend = "file";
  info.deviceId = fs::absolute(a.input, ec).string();
  info.model = "converted";
  info.pixelFormat = "Mono16";
  info.bitDepth = s.bitDepth();
  info.width = s.width();
  info.height = s.height();
  info.fps = a.fps > 0 ? a.fps : (s.fps() > 0 ? s.fps() : 40.0);
  // Written under a temporary name and renamed when whole: a failed conversion leaves nothing
  // that could pass for a finished recording.
  const std::string partial = a.out + ".partial";
  fs::remove_all(partial, ec);
  capture::RecordingWriter writer;
  capture::RecordingOptions ro;
  ro.deflate = a.deflate;
  if (Status st = writer.open(partial, info, ro); !st) return reportError(st.error());
  Progress progress("converting", s.size(), g.quiet);
  capture::Frame frame;
  Status st;
  for (std::size_t i = 0; i < s.size() && st; ++i) {
    st = s.read(i, frame);
    if (st) {
      frame.info.frameId = i;
      frame.info.deviceTimestampNs = static_cast<int64_t>(static_cast<double>(i) * 1e9 / info.fps);
      st = writer.write(frame);
    }
    progress.update(i + 1);
  }
  progress.finish();
  Status closed = writer.close(s.size(), 0);
  if (!st || !closed) {
    fs::remove_all(partial, ec);
    return reportError(!st ? st.error() : closed.error());
  }
  if (a.overwrite) fs::remove_all(a.out, ec);
  fs::rename(partial, a.out, ec);
  if (ec) return reportError(a.out + ": cannot rename the finished recording into place: " + ec.message());
  if (!g.quiet)
    std::printf("converted %zu frames of %dx%d %d-bit from %s into %s\n", s.size(), s.width(), s.height(), s.bitDepth(),
                a.input.c_str(), a.out.c_str());
  return kOk;
}

const bool registered = registerCommand(
    {"convert", "Convert a video, TIFF stack or image folder into NAME.flrec", 25,
     [](CLI::App& app, const GlobalOptions& g) -> std::function<int()> {
       auto a = std::make_shared<ConvertArgs>();
       app.add_option("input", a->input, "Video (MP4, AVI, …), multi-page TIFF, or folder of 16-bit PNG/TIFF images")->required();
       app.add_option("--out", a->out, "Output recording NAME.flrec")->required();
       app.add_option("--bit-depth", a->bitDepth, "Depth 8-bit data is scaled into (8, 10, 12)")->capture_default_str();
       app.add_option("--fps", a->fps, "Frame rate to record (default: the input's, else 40)");
       app.add_flag("--deflate", a->deflate, "Compress pages with deflate");
       app.add_flag("--overwrite", a->overwrite, "Replace OUT if it exists");
       return [a, &g] { return runConvert(*a, g); };
     }});

}  // namespace
}  // namespace flame::cli
