// Aravis pipeline throughput: frames/s our AravisSource + Acquisition sustain from the GigE fake camera at its highest
// rate, next to arv-camera-test-0.8.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "bench/BenchSupport.h"
#include "capture/Acquisition.h"
#include "capture/aravis/AravisSource.h"
#include "capture/aravis/DemoCamera.h"

using namespace flame::capture;

namespace {

// A consumer on its own thread that counts whole frames — what arv-camera-test does with them —
// and, with `touch`, also does what analysis does first: read every pixel once.
class CountingConsumer : public QueuedConsumer {
 public:
  explicit CountingConsumer(bool touch) : QueuedConsumer(32), touch_(touch) {}
  ~CountingConsumer() override { finish(); }
  std::string name() const override { return touch_ ? "analysis" : "counter"; }
  std::atomic<uint64_t> complete{0};
  std::atomic<uint64_t> badValues{0};
  std::atomic<int> maxValue{0};

 protected:
  void process(const Frame& f) override {
    if (f.info.status != FrameStatus::Complete) return;
    if (touch_) {
      double mx = 0;
      cv::minMaxLoc(f.image, nullptr, &mx);
      if (mx > f.maxValue()) badValues += 1;
      if (static_cast<int>(mx) > maxValue.load()) maxValue = static_cast<int>(mx);
    }
    complete += 1;
  }

 private:
  bool touch_;
};

struct Measured {
  double fps = 0;
  SourceStats stats;
  AravisTransportStats transport;
  std::string priority;
  bool ok = false;
};

// Ours: open the fake through AravisSource, warm up one second, then count the frames that reach
// the consumer whole for `seconds`.
Measured measureOurs(const DemoCamera& camera, double rate, double seconds, bool touch) {
  Measured m;
  AravisOptions aravis;
  aravis.uri = "fake:bench";
  aravis.dataBitDepth = 12;
  aravis.keepIncomplete = true;
  SourceOptions options;
  options.poolSize = 32;
  auto opened = AravisSource::open(camera.address(), options, aravis);
  if (!opened) {
    std::cerr << "aravis_pipeline_bench: " << opened.error() << "\n";
    return m;
  }
  AravisSource& source = **opened;
  if (rate > 0) (void)source.setFrameRate(rate);
  CountingConsumer consumer(touch);
  consumer.startWorker();
  {
    Acquisition acquisition(source);
    acquisition.addConsumer(consumer);
    if (flame::Status st = acquisition.start(); !st) {
      std::cerr << "aravis_pipeline_bench: " << st.error() << "\n";
      return m;
    }
    std::this_thread::sleep_for(std::chrono::seconds(1));
    const uint64_t c0 = consumer.complete.load();
    const auto t0 = std::chrono::steady_clock::now();
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    const uint64_t c1 = consumer.complete.load();
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    acquisition.stop();
    consumer.finish();
    m.fps = static_cast<double>(c1 - c0) / elapsed;
    m.ok = c1 > c0 && consumer.badValues.load() == 0 && (!touch || consumer.maxValue.load() > 0);
  }
  m.stats = source.stats();
  m.transport = source.transportStats();
  m.priority = source.priorityNote();
  return m;  // the source closes here, releasing the camera's control channel
}

std::string runCapture(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return out;
  std::array<char, 512> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe) != nullptr) out += buf.data();
  pclose(pipe);
  return out;
}

// Theirs: arv-camera-test on the same in-process fake, same frame rate, packet size negotiated,
// socket receiver and a real-time stream thread, as ours.
std::string runTheirs(double rate, double seconds) {
  const int secondsInt = static_cast<int>(seconds + 1.0);
  return runCapture("arv-camera-test-0.8 -n 127.0.0.1 --duration " + std::to_string(secondsInt) + " -f " +
                    std::to_string(rate) + " -j always --no-packet-socket --realtime 2>&1");
}

// Mean of the per-second rates arv-camera-test prints, without the first (start-up) second.
double parseTheirs(const std::string& out) {
  std::regex perSecond(R"(^\s*(\d+) frames/s)");
  std::vector<double> rates;
  std::size_t pos = 0;
  while (pos < out.size()) {
    std::size_t end = out.find('\n', pos);
    std::string line = out.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    std::smatch m;
    if (std::regex_search(line, m, perSecond)) rates.push_back(std::atof(m[1].str().c_str()));
    if (end == std::string::npos) break;
    pos = end + 1;
  }
  if (rates.size() < 2) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 1; i < rates.size(); ++i) sum += rates[i];
  return sum / static_cast<double>(rates.size() - 1);
}

using flame::bench::median;

}  // namespace

int main(int argc, char** argv) {
  double seconds = 4.0;
  int size = 1000;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--seconds") == 0 && i + 1 < argc)
      seconds = std::atof(argv[++i]);
    else if (std::strcmp(argv[i], "--size") == 0 && i + 1 < argc)
      size = std::atoi(argv[++i]);
  }
  DemoOptions demoOptions;
  demoOptions.name = "bench";
  demoOptions.generate = true;
  demoOptions.width = demoOptions.height = size;
  demoOptions.fps = 1000.0;
  auto demo = DemoCamera::start(demoOptions);
  if (!demo) {
    std::cerr << "aravis_pipeline_bench: " << demo.error() << "\n";
    return 1;
  }
  std::shared_ptr<DemoCamera> camera = std::move(demo).value();
  // The highest rate the fake camera accepts, as our source reads it back.
  double rate = 0.0;
  {
    AravisOptions probeOptions;
    probeOptions.uri = "fake:bench";
    auto probe = AravisSource::open(camera->address(), SourceOptions{}, probeOptions);
    if (!probe) {
      std::cerr << "aravis_pipeline_bench: " << probe.error() << "\n";
      return 1;
    }
    SourceCapabilities caps = (*probe)->capabilities();
    if (caps.frameRate.max > 0) (void)(*probe)->setFrameRate(std::min(caps.frameRate.max, 1000.0));
    rate = (*probe)->info().fps;
  }
  // Rounds alternate ours (counting), ours (reading every pixel) and theirs, so that a slow
  // moment of the shared machine does not favour one side; the medians are reported.
  constexpr int kRounds = 3;
  std::vector<double> oursCounted, oursTouched, theirsRates, ratios;
  Measured counted, touched;
  bool theirsPrinted = true;
  std::string theirsOutput;
  for (int round = 0; round < kRounds; ++round) {
    counted = measureOurs(*camera, rate, seconds, false);
    touched = measureOurs(*camera, rate, seconds, true);
    theirsOutput = runTheirs(rate, seconds);
    const double theirsFps = parseTheirs(theirsOutput);
    theirsPrinted = theirsPrinted && theirsFps > 0;
    oursCounted.push_back(counted.fps);
    oursTouched.push_back(touched.fps);
    theirsRates.push_back(theirsFps);
    ratios.push_back(theirsFps > 0 ? counted.fps / theirsFps : 0.0);
    if (!counted.ok || !touched.ok) break;
  }
  const double theirs = median(theirsRates);
  const double ratio = median(ratios);
  std::printf(
      "aravis pipeline %dx%d Mono16 (12-bit) from the GigE fake at its highest rate (%.0f fps set), same receiver "
      "(socket) and stream-thread priority for both: ours %.1f frames/s, arv-camera-test-0.8 %.1f frames/s, "
      "median ratio %.3f over %d rounds (goal >= 0.95)\n",
      size, size, rate, median(oursCounted), theirs, ratio, kRounds);
  std::printf("  with a consumer reading every pixel (analysis): %.1f frames/s, ratio %.3f\n", median(oursTouched),
              theirs > 0 ? median(oursTouched) / theirs : 0.0);
  for (const Measured* m : {&counted, &touched})
    std::printf(
        "  ours: received %llu, incomplete %llu, dropped transport %llu, pipeline %llu; Aravis completed %llu, "
        "failures %llu, underruns %llu; %s\n",
        static_cast<unsigned long long>(m->stats.received), static_cast<unsigned long long>(m->stats.incomplete),
        static_cast<unsigned long long>(m->stats.droppedTransport),
        static_cast<unsigned long long>(m->stats.droppedPipeline),
        static_cast<unsigned long long>(m->transport.completed), static_cast<unsigned long long>(m->transport.failures),
        static_cast<unsigned long long>(m->transport.underruns), m->priority.c_str());
  if (!theirsPrinted) std::printf("  arv-camera-test-0.8 printed no rate:\n%s\n", theirsOutput.c_str());
  if (!counted.ok || !touched.ok) {
    std::printf("FAILED: no whole frames, or values above 12 bits\n");
    return 1;
  }
  return 0;
}
