// ConvertSession: FrameSequence → RecordingWriter, frame ids and timestamps renumbered at the chosen rate.
#include "capture/ConvertSession.h"

#include <cstdio>
#include <filesystem>

#include "capture/FramePool.h"
#include "capture/FrameSequence.h"
#include "capture/Limits.h"
#include "capture/OutputPolicy.h"
#include "capture/RecordingWriter.h"

namespace flame::capture {

namespace fs = std::filesystem;

Status ConvertSettings::check() const {
  if (bitDepth != 8 && bitDepth != 10 && bitDepth != 12)
    return fail("bit_depth: " + std::to_string(bitDepth) + " is not supported (8, 10 or 12)");
  if (!(fps >= 0 && fps <= kMaxFps)) {
    char got[32];
    std::snprintf(got, sizeof got, "%g", fps);
    return fail("fps: must lie in (0, " + std::to_string(static_cast<long>(kMaxFps)) + "], got " + got);
  }
  if (input.empty()) return fail("input: none given");
  if (out.empty()) return fail("out: no recording given to write");
  return {};
}

Result<ConvertSummary> convert(const ConvertSettings& s, const std::function<void(uint64_t, uint64_t)>& progress,
                               const std::atomic<bool>* cancel) {
  FLAME_TRY(s.check());
  std::error_code ec;
  if (!outputIsFresh(s.out) && !s.overwrite) return fail(s.out + ": already exists");
  // The output policy: never over (or inside) the input, and with overwrite only over a recording.
  FLAME_TRY(checkReplaceable(s.out, OutputKind::Recording, {s.input}));
  SequenceOptions so;
  so.bitDepth = s.bitDepth;
  auto seq = FrameSequence::open(s.input, so);
  if (!seq) return std::move(seq).takeError();
  FrameSequence& frames = **seq;
  if (frames.size() == 0) return fail(s.input + ": holds no frames");

  RecordingInfo info;
  info.backend = "file";
  info.deviceId = fs::absolute(s.input, ec).string();
  info.model = "converted";
  info.pixelFormat = "Mono16";
  info.bitDepth = frames.bitDepth();
  info.width = frames.width();
  info.height = frames.height();
  info.fps = s.fps > 0 ? s.fps : (frames.fps() > 0 ? frames.fps() : 40.0);
  const std::string partial = s.out + ".partial";
  fs::remove_all(partial, ec);
  RecordingWriter writer;
  RecordingOptions ro;
  ro.deflate = s.deflate;
  // The input stays on disk: a conversion cut short by a power cut is made again, so its files are
  // flushed once, at close (and only then renamed into place).
  ro.syncEveryFrames = 0;
  ro.syncEverySeconds = 0;
  // The next frames are read while the writer's thread writes the previous ones: enqueue() keeps
  // at most kQueued queued and the writer holds one more, so with the one being read a pool of
  // kQueued + 2 always has a free buffer.
  constexpr std::size_t kQueued = 4;
  ro.queueDepth = kQueued;
  FLAME_TRY(writer.open(partial, info, ro));
  FramePool pool(kQueued + 2, frames.width(), frames.height());
  Status st;
  for (std::size_t i = 0; i < frames.size() && st; ++i) {
    if (cancel != nullptr && cancel->load()) st = fail(s.input + ": conversion cancelled");
    FrameRef frame;
    if (st) {
      frame = pool.acquire();
      if (!frame) st = fail(s.out + ": no free frame buffer for the writer");
    }
    if (st) st = frames.read(i, *frame);
    if (st) {
      frame->info.frameId = i;
      frame->info.deviceTimestampNs = static_cast<int64_t>(static_cast<double>(i) * 1e9 / info.fps);
      st = writer.enqueue(frame);
    }
    if (progress) progress(i + 1, frames.size());
  }
  Status closed = writer.close(frames.size(), 0);
  if (!st || !closed) {
    fs::remove_all(partial, ec);
    return Error{!st ? st.error() : closed.error()};
  }
  if (s.overwrite) fs::remove_all(s.out, ec);
  fs::rename(partial, s.out, ec);
  if (ec) return fail(s.out + ": cannot rename the finished recording into place: " + ec.message());
  return ConvertSummary{frames.size(), frames.width(), frames.height(), frames.bitDepth(), info.fps};
}

}  // namespace flame::capture
