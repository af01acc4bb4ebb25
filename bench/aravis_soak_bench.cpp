// Aravis soak: N minutes (default 10) of 1000x1000 at 40 fps from the demo camera recorded to disk with analysis
// running; 0 drops and flat RSS.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "capture/Acquisition.h"
#include "capture/RecordingReader.h"
#include "capture/RecordingWriter.h"
#include "capture/aravis/AravisSource.h"
#include "capture/aravis/DemoCamera.h"

using namespace flame::capture;
namespace fs = std::filesystem;

namespace {

double rssMiB() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

class Recorder : public FrameConsumer {
 public:
  explicit Recorder(RecordingWriter& w) : writer_(w) {}
  std::string name() const override { return "recorder"; }
  bool offer(const FrameRef& frame) override { return writer_.push(frame); }

 private:
  RecordingWriter& writer_;
};

// Analysis: the flame's total intensity and centroid height, every frame.
class Analysis : public QueuedConsumer {
 public:
  Analysis() : QueuedConsumer(32) {}
  ~Analysis() override { finish(); }
  std::string name() const override { return "analysis"; }
  double lastCentroid = 0.0;

 protected:
  void process(const Frame& f) override {
    cv::Moments m = cv::moments(f.image, false);
    if (m.m00 > 0) lastCentroid = m.m01 / m.m00;
  }
};

}  // namespace

int main(int argc, char** argv) {
  double minutes = 10.0;
  std::string out;
  bool keep = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--minutes") == 0 && i + 1 < argc)
      minutes = std::atof(argv[++i]);
    else if (std::strcmp(argv[i], "--out") == 0 && i + 1 < argc)
      out = argv[++i];
    else if (std::strcmp(argv[i], "--keep") == 0)
      keep = true;
    else {
      std::fprintf(stderr, "usage: aravis_soak_bench [--minutes M (default 10)] [--out DIR.flrec] [--keep]\n");
      return 2;
    }
  }
  if (!(minutes > 0)) {
    std::fprintf(stderr, "aravis_soak_bench: --minutes must be positive\n");
    return 2;
  }
  if (out.empty()) out = (fs::temp_directory_path() / ("flame-soak-" + std::to_string(getpid()) + ".flrec")).string();

  DemoOptions demoOptions;
  demoOptions.name = "soak";
  demoOptions.generate = true;  // exactly 1000x1000 whatever fixture is around
  demoOptions.width = demoOptions.height = 1000;
  demoOptions.fps = 40.0;
  auto demo = DemoCamera::start(demoOptions);
  if (!demo) {
    std::fprintf(stderr, "aravis_soak_bench: %s\n", demo.error().c_str());
    return 1;
  }
  std::shared_ptr<DemoCamera> camera = std::move(demo).value();
  AravisOptions aravis;
  aravis.uri = "fake:soak";
  aravis.backend = "fake";
  aravis.dataBitDepth = 12;
  auto opened = AravisSource::open(camera->address(), {}, aravis);
  if (!opened) {
    std::fprintf(stderr, "aravis_soak_bench: %s\n", opened.error().c_str());
    return 1;
  }
  AravisSource& source = **opened;
  source.attachDemo(camera);
  SourceInfo si = source.info();

  RecordingWriter writer;
  RecordingInfo info;
  info.backend = si.backend;
  info.deviceId = si.deviceId;
  info.model = si.model;
  info.width = si.width;
  info.height = si.height;
  info.bitDepth = si.bitDepth;
  info.pixelFormat = si.pixelFormat;
  info.fps = si.fps;
  info.startTime = isoTimeNow();
  if (flame::Status st = writer.open(out, info); !st) {
    std::fprintf(stderr, "aravis_soak_bench: %s\n", st.error().c_str());
    return 1;
  }
  Recorder recorder(writer);
  Analysis analysis;
  analysis.startWorker();
  Acquisition acquisition(source);
  acquisition.addConsumer(recorder);
  acquisition.addConsumer(analysis);
  if (flame::Status st = acquisition.start(); !st) {
    std::fprintf(stderr, "aravis_soak_bench: %s\n", st.error().c_str());
    return 1;
  }
  const double total = minutes * 60.0;
  const double warmup = std::min(20.0, total / 5);
  auto t0 = std::chrono::steady_clock::now();
  double rssStart = 0, rssMin = 1e12, rssMax = 0;
  flame::Status ended;
  while (true) {
    ended = acquisition.wait(0, 1.0);
    double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!ended || t >= total) break;
    double rss = rssMiB();
    if (t >= warmup) {
      if (rssStart == 0) rssStart = rss;
      rssMin = std::min(rssMin, rss);
      rssMax = std::max(rssMax, rss);
    }
    if (static_cast<int>(t) % 60 == 0)
      std::fprintf(stderr, "  %4.0f s: %llu frames, rss %.1f MiB\n", t,
                   static_cast<unsigned long long>(acquisition.delivered()), rss);
  }
  acquisition.stop();
  analysis.finish();
  SourceStats stats = source.stats();
  flame::Status closed = writer.close(stats.received, stats.dropped());
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  uint64_t written = writer.written();
  uint64_t bytes = writer.bytesWritten();
  uint64_t recorderDrops = writer.dropped();
  uint64_t analysisDrops = analysis.drops();

  auto reader = RecordingReader::open(out);
  uint64_t gaps = reader ? (*reader)->frameIdGaps() : 0;
  std::size_t pages = reader ? (*reader)->size() : 0;
  double spread = rssStart > 0 ? (rssMax - rssMin) / rssStart : 0.0;
  std::printf(
      "aravis soak %.1f min, 1000x1000 Mono16 (12-bit) at 40 fps from fake:soak to disk with analysis: "
      "%llu frames (%.2f fps), dropped %llu (transport %llu, pipeline %llu, recorder %llu, analysis %llu), "
      "id gaps %llu, %.0f MB/s to disk; RSS %.1f MiB after warm-up, range %.1f..%.1f MiB (spread %.1f%%, "
      "goal <= 10%%)\n",
      seconds / 60.0, static_cast<unsigned long long>(written), written / seconds,
      static_cast<unsigned long long>(stats.dropped() + recorderDrops + analysisDrops),
      static_cast<unsigned long long>(stats.droppedTransport), static_cast<unsigned long long>(stats.droppedPipeline),
      static_cast<unsigned long long>(recorderDrops), static_cast<unsigned long long>(analysisDrops),
      static_cast<unsigned long long>(gaps), bytes / seconds / 1e6, rssStart, rssMin, rssMax, spread * 100.0);
  bool ok = ended.ok() && closed.ok() && reader.ok() && pages == written && written > 0;
  bool goals = stats.dropped() + recorderDrops + analysisDrops == 0 && gaps == 0 && spread <= 0.10;
  if (!ended.ok()) std::printf("  stream ended: %s\n", ended.error().c_str());
  if (!closed.ok()) std::printf("  close: %s\n", closed.error().c_str());
  if (!reader.ok()) std::printf("  reopen: %s\n", reader.error().c_str());
  std::printf("  %s\n", goals ? "goals met: 0 drops, RSS flat within 10%" : "GOALS NOT MET");
  if (!keep) {
    std::error_code ec;
    fs::remove_all(out, ec);
  } else {
    std::printf("  recording kept at %s\n", out.c_str());
  }
  return ok ? 0 : 1;
}
