// Aravis pipeline throughput: frames/s our AravisSource + Acquisition sustain from the GigE fake camera at its highest rate, next to arv-camera-test-0.8.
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

#include "capture/Acquisition.h"
#include "capture/aravis/AravisSource.h"
#include "capture/aravis/DemoCamera.h"

using namespace flame::capture;

namespace {

// A consumer doing what analysis does first: read every pixel once.
class TouchConsumer : public QueuedConsumer {
 public:
  TouchConsumer() : QueuedConsumer(32) {}
  ~TouchConsumer() override { finish(); }
  std::string name() const override { return "analysis"; }
  std::atomic<uint64_t> complete{0};
  std::atomic<uint64_t> badValues{0};
  std::atomic<int> maxValue{0};

 protected:
  void process(const Frame& f) override {
    if (f.info.status != FrameStatus::Complete) return;
    double mx = 0;
    cv::minMaxLoc(f.image, nullptr, &mx);
    if (mx > f.maxValue()) badValues += 1;
    if (static_cast<int>(mx) > maxValue.load()) maxValue = static_cast<int>(mx);
    complete += 1;
  }
};

std::string runCapture(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return out;
  std::array<char, 512> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe) != nullptr) out += buf.data();
  pclose(pipe);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 6.0;
  int size = 1000;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--seconds") == 0 && i + 1 < argc) seconds = std::atof(argv[++i]);
    else if (std::strcmp(argv[i], "--size") == 0 && i + 1 < argc) size = std::atoi(argv[++i]);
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
  AravisOptions aravis;
  aravis.uri = "fake:bench";
  aravis.dataBitDepth = 12;
  aravis.keepIncomplete = true;
  SourceOptions options;
  options.poolSize = 32;
  auto opened = AravisSource::open(camera->address(), options, aravis);
  if (!opened) {
    std::cerr << "aravis_pipeline_bench: " << opened.error() << "\n";
    return 1;
  }
  AravisSource& source = **opened;
  SourceCapabilities caps = source.capabilities();
  double rate = caps.frameRate.max > 0 ? std::min(caps.frameRate.max, 1000.0) : 0.0;
  if (rate > 0 && !source.setFrameRate(rate).ok()) rate = source.info().fps;
  rate = source.info().fps;

  // Ours: warm up one second, then count the frames that reach the consumer whole.
  TouchConsumer consumer;
  consumer.startWorker();
  auto acquisition = std::make_unique<Acquisition>(source);
  acquisition->addConsumer(consumer);
  if (flame::Status st = acquisition->start(); !st) {
    std::cerr << "aravis_pipeline_bench: " << st.error() << "\n";
    return 1;
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));
  uint64_t c0 = consumer.complete.load();
  auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  uint64_t c1 = consumer.complete.load();
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  acquisition->stop();
  consumer.finish();
  SourceStats stats = source.stats();
  AravisTransportStats t = source.transportStats();
  double ours = static_cast<double>(c1 - c0) / elapsed;
  std::string priority = source.priorityNote();
  acquisition.reset();     // it refers to the source
  opened.value().reset();  // release the camera's control channel for arv-camera-test

  // Theirs: the same in-process fake, same frame rate and packet size, in the same run.
  int secondsInt = static_cast<int>(seconds + 1.0);
  std::string cmd = "arv-camera-test-0.8 -n 127.0.0.1 --duration " + std::to_string(secondsInt) + " -f " +
                    std::to_string(rate) + " -j always 2>&1";  // packet size negotiated, as ours is
  std::string out = runCapture(cmd);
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
  double theirs = 0.0;
  if (rates.size() > 1) {
    for (std::size_t i = 1; i < rates.size(); ++i) theirs += rates[i];  // the first second is start-up
    theirs /= static_cast<double>(rates.size() - 1);
  }
  bool ok = c1 > c0 && consumer.badValues.load() == 0 && consumer.maxValue.load() > 0;
  std::printf("aravis pipeline %dx%d Mono16 (12-bit) from the GigE fake at its highest rate (%.0f fps set): "
              "ours %.1f frames/s, arv-camera-test-0.8 %.1f frames/s, ratio %.3f (goal >= 0.95)\n",
              size, size, rate, ours, theirs, theirs > 0 ? ours / theirs : 0.0);
  std::printf("  ours: received %llu, incomplete %llu, dropped transport %llu, pipeline %llu; Aravis completed %llu, "
              "failures %llu, underruns %llu; %s\n",
              static_cast<unsigned long long>(stats.received), static_cast<unsigned long long>(stats.incomplete),
              static_cast<unsigned long long>(stats.droppedTransport),
              static_cast<unsigned long long>(stats.droppedPipeline), static_cast<unsigned long long>(t.completed),
              static_cast<unsigned long long>(t.failures), static_cast<unsigned long long>(t.underruns),
              priority.c_str());
  if (rates.empty()) std::printf("  arv-camera-test-0.8 printed no rate:\n%s\n", out.c_str());
  if (!ok) {
    std::printf("FAILED: no whole frames, or values above 12 bits\n");
    return 1;
  }
  return 0;
}
