// live_rate_bench: live capture at 1000x1000 Mono16, 40 fps, from an external arv-fake-gv-camera-0.8 on loopback,
// with a CPU hog on one core: flamectl record, and the studio's record path with live analysis and a preview, each
// next to arv-camera-test-0.8 on the same camera in the same run.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "ProcessRun.h"
#include "capture/Acquisition.h"
#include "capture/RecordingSession.h"
#include "capture/aravis/AravisSource.h"
#include "capture/aravis/GvcpClient.h"
#include "core/curation/AnalysisConsumer.h"
#include "core/curation/AnalysisRegion.h"
#include "core/curation/FrameAnalyzer.h"
#include "tests/support/GigeFakes.h"

namespace fs = std::filesystem;
using namespace flame;

namespace {

constexpr double kFps = 40.0;
constexpr int kFrames = 200;
constexpr int kRounds = 3;
constexpr const char* kRoi = "0,0,1000,1000";

// Every child this bench starts (the fake camera, the hog): killed on every way out, a signal
// included, and by the kernel if the bench itself is killed (PR_SET_PDEATHSIG).
std::vector<pid_t> gChildren;

void killChild(pid_t& pid) {
  if (pid <= 0) return;
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  gChildren.erase(std::remove(gChildren.begin(), gChildren.end(), pid), gChildren.end());
  pid = -1;
}

extern "C" void onSignal(int sig) {
  for (pid_t p : gChildren) ::kill(p, SIGKILL);
  ::_exit(128 + sig);
}

// A child process: `args` run with execvp, or `spin` (a CPU hog) when args is empty. It dies with the
// bench, and a hog after 150 s in any case.
class Child {
 public:
  explicit Child(std::vector<std::string> args) {
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(1);
      if (argv.size() == 1) {
        ::alarm(150);
        volatile unsigned long spin = 0;
        for (;;) spin = spin + 1;
      }
      const int null = ::open("/dev/null", O_RDWR);
      ::dup2(null, 1);
      ::dup2(null, 2);
      ::execvp(argv[0], argv.data());
      ::_exit(127);
    }
    if (pid_ > 0) gChildren.push_back(pid_);
  }
  ~Child() { killChild(pid_); }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  bool started() const { return pid_ > 0; }
  bool alive() const { return pid_ > 0 && ::waitpid(pid_, nullptr, WNOHANG) == 0; }

 private:
  pid_t pid_ = -1;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// arv-camera-test-0.8 as the issue ran it (40 fps, auto socket buffer, 1000x1000 Mono16; as root
// its packet-socket receiver), in the packet size ours streams in (the camera keeps the last one
// set, so it is given); the mean of the per-second rates it prints, without the first (start-up)
// second; 0 when it printed none.
double runTheirs(const std::string& log, unsigned packet) {
  const flame::bench::ProcessRun r = flame::bench::runProcess(
      {"/usr/bin/arv-camera-test-0.8", "-n", "127.0.0.1", "-f", "40", "-a", "-w", "1000", "-h", "1000", "--features",
       "PixelFormat=Mono16", "-i", std::to_string(packet), "--duration", "6"},
      log);
  (void)r;
  std::istringstream lines(readFile(log));
  std::regex perSecond(R"(^\s*(\d+) frames/s)");
  std::vector<double> rates;
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (std::regex_search(line, m, perSecond)) rates.push_back(std::atof(m[1].str().c_str()));
  }
  if (rates.size() < 2) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 1; i < rates.size(); ++i) sum += rates[i];
  return sum / static_cast<double>(rates.size() - 1);
}

struct Ours {
  bool ok = false;
  double fps = 0.0;  // the rate the frames arrived at, by the camera's clock (recording.json fps_measured)
  uint64_t received = 0, dropped = 0;
  bool warned = false;  // flamectl: the below-95 % warning on stderr
  double asked = 0.0;   // recording.json: fps, the rate asked for
  // The studio's path: the live analysis and the preview.
  uint64_t analysed = 0, analysisDrops = 0, previewShown = 0;
  bool rateShort = false;  // RecordSummary::rateShort(): what flamectl's warning says
  unsigned packet = 0;
  std::string error;
};

void readRecordingJson(const std::string& dir, Ours& o) {
  try {
    const nlohmann::json j = nlohmann::json::parse(readFile(dir + "/recording.json"));
    o.fps = j.value("fps_measured", nlohmann::json()).is_number() ? j["fps_measured"].get<double>() : 0.0;
    o.received = j.value("frames_received", uint64_t{0});
    o.dropped = j.value("frames_dropped", uint64_t{0});
    o.asked = j.value("fps", 0.0);
    o.ok = o.fps > 0 && o.received >= static_cast<uint64_t>(kFrames);
    if (!o.ok)
      o.error =
          dir + "/recording.json: " + std::to_string(o.received) + " frames, fps_measured " + std::to_string(o.fps);
  } catch (const std::exception& e) {
    o.error = dir + "/recording.json: " + e.what();
  }
}

// flamectl record, as a user runs it.
Ours runFlamectl(const std::string& out, const std::string& log) {
  Ours o;
  const flame::bench::ProcessRun r = flame::bench::runProcess(
      {FLAMECTL_PATH, "record", "--source", "aravis:127.0.0.1", "--roi", kRoi, "--pixel-format", "Mono16", "--fps",
       "40", "--frames", std::to_string(kFrames), "--out", out, "--overwrite"},
      log);
  const std::string text = readFile(log);
  o.warned = text.find("below 95% of the 40 fps requested") != std::string::npos;
  if (r.exitCode != 0) {
    o.error = "flamectl record exited " + std::to_string(r.exitCode) + ": " + text;
    return o;
  }
  readRecordingJson(out, o);
  return o;
}

// The studio's record path (capture::record on an open source, as gui/SourceController does) with
// the live analysis (curation's AnalysisConsumer, every frame) and a preview that renders the newest
// frame to 8 bits about 30 times a second, as the Camera page's view does.
// `packet` > 0: that packet size instead of the one the source chose (1400: the fake's own, which
// the source used before #18), to show the slowdown it caused and that it is reported.
Ours runStudioPath(const std::string& out, unsigned packet = 0) {
  Ours o;
  capture::AravisOptions aravis;
  aravis.uri = "aravis:127.0.0.1";
  capture::SourceOptions options;
  options.poolSize = 32;
  auto opened = capture::AravisSource::open("127.0.0.1", options, aravis);
  if (!opened) {
    o.error = opened.error();
    return o;
  }
  capture::AravisSource& source = **opened;
  if (Status st = source.setPixelFormat("Mono16"); !st) {
    o.error = st.error();
    return o;
  }
  if (Status st = source.setRoi(capture::Roi{0, 0, 1000, 1000}); !st) {
    o.error = st.error();
    return o;
  }
  if (packet > 0) {
    auto set = source.setFeature("GevSCPSPacketSize", std::to_string(packet));
    if (!set) {
      o.error = set.error();
      return o;
    }
  }
  o.packet = source.packetSize();
  curation::CurationOptions curationOptions;
  auto analyzer = curation::FrameAnalyzer::create(curationOptions, curation::AnalysisRegion::whole(1000, 1000));
  if (!analyzer) {
    o.error = analyzer.error();
    return o;
  }
  curation::AnalysisConsumer analysis(std::move(*analyzer), 16);
  analysis.startWorker();
  capture::LatestFrameConsumer preview;
  std::atomic<bool> rendering{true};
  std::atomic<uint64_t> shown{0};
  std::thread view([&] {
    cv::Mat display;
    while (rendering.load()) {
      if (capture::FrameRef f = preview.take()) {
        f->image.convertTo(display, CV_8U, 255.0 / 65535.0);
        shown += 1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(33));  // the view's repaint pace, not a wait
    }
  });
  capture::RecordSettings settings;
  settings.source = aravis.uri;
  settings.out = out;
  settings.overwrite = true;
  settings.frames = kFrames;
  settings.fps = kFps;
  capture::RecordHooks hooks;
  hooks.consumers = {&analysis, &preview};
  auto summary = capture::record(source, nullptr, settings, hooks);
  rendering = false;
  view.join();
  analysis.finish();
  if (!summary) {
    o.error = summary.error();
    return o;
  }
  o.analysed = analysis.processed();
  o.analysisDrops = analysis.drops();
  o.previewShown = shown.load();
  o.rateShort = summary->rateShort();
  readRecordingJson(out, o);
  if (o.ok && analysis.failures() > 0) {
    o.ok = false;
    o.error = "the live analysis failed: " + analysis.firstError();
  }
  return o;
}

// Waits (up to 5 s) until a camera answers GVCP on 127.0.0.1.
bool fakeAnswers() {
  for (int i = 0; i < 50; ++i) {
    auto client = capture::GvcpClient::open("127.0.0.1", 100);
    if (client && client->read(0x0A00)) return true;
  }
  return false;
}

const char* verdict(double ratio) { return ratio >= 0.95 ? "met" : "NOT met"; }

}  // namespace

int main() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::signal(sig, onSignal);
  const std::string work = fs::temp_directory_path() / "flame-live-rate-bench";
  fs::create_directories(work);
  // Every GigE fake on this host binds 127.0.0.1:3956; tests and benches take turns.
  test::LoopbackLock lock;
  Child fake({flame::test::kFakeTool, "-i", "127.0.0.1"});
  if (!fake.started() || !fakeAnswers()) {
    std::printf("FAILED: %s did not answer on 127.0.0.1\n", flame::test::kFakeTool);
    return 1;
  }
  // The packet size our source streams in (it sets it at open): arv-camera-test gets the same.
  unsigned packet = 0;
  {
    capture::AravisOptions aravis;
    aravis.uri = "aravis:127.0.0.1";
    auto probe = capture::AravisSource::open("127.0.0.1", {}, aravis);
    if (!probe) {
      std::printf("FAILED: %s\n", probe.error().c_str());
      return 1;
    }
    packet = (*probe)->packetSize();
  }
  struct Condition {
    const char* name;
    bool hog;
    int rounds;
    std::vector<double> theirs, flamectl, studio, flamectlRatio, studioRatio, small, smallRatio;
    Ours lastFlamectl, lastStudio, lastSmall;
    bool smallRun = false;
    bool warningMissing = false, askedMissing = false;
  };
  std::vector<Condition> conditions = {{"quiet", false, 1}, {"one core busy (a CPU hog)", true, kRounds}};
  bool failed = false;
  std::string failure;
  for (Condition& c : conditions) {
    std::optional<Child> hog;
    if (c.hog) hog.emplace(std::vector<std::string>{});
    // Rounds alternate theirs, flamectl and the studio's path, so that a slow moment of the shared
    // machine does not favour one; medians are reported.
    for (int round = 0; round < c.rounds && !failed; ++round) {
      const double theirs = runTheirs(work + "/theirs.log", packet);
      Ours fl = runFlamectl(work + "/flamectl.flrec", work + "/flamectl.log");
      Ours st = runStudioPath(work + "/studio.flrec");
      if (!fake.alive()) {
        failed = true;
        failure = std::string(flame::test::kFakeTool) + " died";
      } else if (theirs <= 0) {
        failed = true;
        failure = "arv-camera-test-0.8 printed no rate: " + readFile(work + "/theirs.log");
      } else if (!fl.ok || !st.ok) {
        failed = true;
        failure = !fl.ok ? fl.error : st.error;
      }
      if (failed) break;
      c.theirs.push_back(theirs);
      c.flamectl.push_back(fl.fps);
      c.studio.push_back(st.fps);
      c.flamectlRatio.push_back(fl.fps / theirs);
      c.studioRatio.push_back(st.fps / theirs);
      // A rate under 95 % of the one asked for must be said: flamectl warns on stderr, and
      // recording.json holds the rate asked for (fps) beside the one measured (fps_measured).
      if (fl.fps < 0.95 * kFps && !fl.warned) c.warningMissing = true;
      if (fl.asked != kFps || st.asked != kFps) c.askedMissing = true;
      c.lastFlamectl = fl;
      c.lastStudio = st;
      if (c.hog) {
        // The same at the fake's own 1400-byte packets: the slowdown of #18, and whether it is said.
        Ours sm = runStudioPath(work + "/small.flrec", 1400);
        if (sm.ok) {
          c.smallRun = true;
          c.small.push_back(sm.fps);
          c.smallRatio.push_back(sm.fps / theirs);
          c.lastSmall = sm;
          if (sm.fps < 0.95 * kFps && !sm.rateShort) c.warningMissing = true;
        } else {
          std::printf("  (the 1400-byte run failed: %s)\n", sm.error.c_str());
        }
      }
    }
  }
  std::printf(
      "live rate, 1000x1000 Mono16 at 40 fps requested, from %s on 127.0.0.1 (%d frames a run; packets of %u "
      "bytes for all but the last row):\n",
      flame::test::kFakeTool, kFrames, packet);
  for (const Condition& c : conditions) {
    if (c.theirs.empty()) continue;
    const double theirs = median(c.theirs);
    std::printf("  %s, median of %zu:\n", c.name, c.theirs.size());
    std::printf("    arv-camera-test-0.8 -f 40 -a             %5.1f frames/s (requested 40)\n", theirs);
    const double fr = median(c.flamectlRatio), sr = median(c.studioRatio);
    std::printf(
        "    flamectl record --fps 40                %5.1f frames/s (requested 40), %.2fx arv-camera-test (goal >= "
        "0.95x: %s); dropped %llu; below-95%% warning %s\n",
        median(c.flamectl), fr, verdict(fr), static_cast<unsigned long long>(c.lastFlamectl.dropped),
        c.lastFlamectl.warned ? "printed" : "not printed");
    std::printf(
        "    record() + live analysis + preview      %5.1f frames/s (requested 40), %.2fx arv-camera-test (goal >= "
        "0.95x: %s); dropped %llu; analysis judged %llu (dropped %llu), preview drew %llu\n",
        median(c.studio), sr, verdict(sr), static_cast<unsigned long long>(c.lastStudio.dropped),
        static_cast<unsigned long long>(c.lastStudio.analysed),
        static_cast<unsigned long long>(c.lastStudio.analysisDrops),
        static_cast<unsigned long long>(c.lastStudio.previewShown));
    if (c.smallRun)
      std::printf(
          "    the same at 1400-byte packets (before)   %5.1f frames/s (requested 40), %.2fx arv-camera-test; dropped "
          "%llu; below 95%% of 40 reported (flamectl's warning): %s\n",
          median(c.small), median(c.smallRatio), static_cast<unsigned long long>(c.lastSmall.dropped),
          c.lastSmall.rateShort ? "yes" : "no");
    if (c.warningMissing) {
      failed = true;
      failure = "a rate under 95 % of 40 fps went without its warning";
    }
    if (c.askedMissing) {
      failed = true;
      failure = "recording.json does not hold the 40 fps asked for beside fps_measured";
    }
  }
  if (failed) {
    std::printf("FAILED: %s\n", failure.c_str());
    return 1;
  }
  return 0;
}
