// Recording throughput: frames/s writing 1000×1000 16-bit frames through RecordingWriter, next to a plain sequential
// write of the same bytes.
//
// usage: recording_bench [--frames N] [--runs R] [--dir DIR]
// Each run writes N frames with the recorder (pushed from a pool as on the capture path, with the
// default sync policy: a flush every second, and fsync at close) and N×2 MB with
// write()+fsync into one plain file, in the same folder; runs alternate which goes first, since a
// virtual disk's write cache favours whichever writes second. Prints the median frames/s of each
// and their ratio (goal ≥ 0.8), and checks every recording reads back. Then the price of the sync
// policy: the recorder flushing only at close, and flushing after every page, beside the default.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "bench/BenchSupport.h"
#include "capture/FramePool.h"
#include "capture/RecordingReader.h"
#include "capture/RecordingWriter.h"

using namespace flame;
using namespace flame::capture;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

using flame::bench::median;

int main(int argc, char** argv) {
  int frames = 150, runs = 6;
  std::string dir = "build/bench-tmp";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames"))
      frames = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--runs"))
      runs = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--dir"))
      dir = argv[i + 1];
  }
  const int w = 1000, h = 1000;
  fs::create_directories(dir);
  FramePool pool(64, w, h);
  std::vector<double> recFps, plainFps, neverFps, fortyFps, alwaysFps;
  std::vector<char> block(static_cast<size_t>(w) * h * 2);
  for (size_t i = 0; i < block.size(); ++i) block[i] = static_cast<char>((i * 2654435761u) >> 20);

  {
    // The camera's DMA fills buffers for free; here every pool buffer is filled once, up front,
    // so the timed loop measures the recorder, not a memcpy standing in for the camera.
    std::vector<FrameRef> all;
    while (FrameRef f = pool.acquire()) all.push_back(std::move(f));
    for (FrameRef& f : all) std::memcpy(f->image.data, block.data(), block.size());
  }
  for (int run = 0; run < runs; ++run) {
    auto recorder = [&](uint64_t syncFrames = 0, double syncSeconds = 1.0) -> double {
      const std::string rec = dir + "/bench.flrec";
      RecordingInfo info;
      info.backend = "bench";
      info.width = w;
      info.height = h;
      info.fps = 40;
      RecordingWriter writer;
      RecordingOptions ro;
      ro.overwrite = true;
      ro.queueDepth = 64;
      ro.syncEveryFrames = syncFrames;
      ro.syncEverySeconds = syncSeconds;
      if (Status st = writer.open(rec, info, ro); !st) {
        std::fprintf(stderr, "%s\n", st.error().c_str());
        return -1.0;
      }
      auto t0 = Clock::now();
      for (int i = 0; i < frames; ++i) {
        FrameRef f;
        while (!(f = pool.acquire())) std::this_thread::yield();  // the disk sets the pace
        f->info.frameId = static_cast<uint64_t>(i);
        if (!writer.push(f)) {
          // The queue is as deep as the pool, so a push can only fail on a write error.
          std::fprintf(stderr, "recorder dropped a frame: %s\n", writer.error().c_str());
          return -1.0;
        }
      }
      if (Status st = writer.close(static_cast<uint64_t>(frames), 0); !st) {
        std::fprintf(stderr, "%s\n", st.error().c_str());
        return -1.0;
      }
      double recS = std::chrono::duration<double>(Clock::now() - t0).count();
      auto check = RecordingReader::open(rec);
      if (!check || (*check)->size() != static_cast<size_t>(frames)) {
        std::fprintf(stderr, "recording did not read back whole\n");
        return -1.0;
      }
      check.value().reset();
      fs::remove_all(rec);

      return recS;
    };
    auto plainWrite = [&]() -> double {
      const std::string plain = dir + "/plain.bin";
      auto t0 = Clock::now();
      int fd = ::open(plain.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      for (int i = 0; i < frames; ++i) {
        size_t done = 0;
        while (done < block.size()) {
          ssize_t n = ::write(fd, block.data() + done, block.size() - done);
          if (n <= 0) return -1.0;
          done += static_cast<size_t>(n);
        }
      }
      fsync(fd);
      ::close(fd);
      double plainS = std::chrono::duration<double>(Clock::now() - t0).count();
      fs::remove(plain);
      return plainS;
    };
    double recS, plainS;
    if (run % 2 == 0) {
      recS = recorder();
      plainS = plainWrite();
    } else {
      plainS = plainWrite();
      recS = recorder();
    }
    if (recS < 0 || plainS < 0) return 1;
    recFps.push_back(frames / recS);
    plainFps.push_back(frames / plainS);
    std::printf("run %d: recorder %.1f frames/s, plain write %.1f frames/s\n", run + 1, frames / recS, frames / plainS);
    if (run < 3) {
      const double never = recorder(0, 0.0), forty = recorder(40, 0.0), always = recorder(1, 0.0);
      if (never < 0 || forty < 0 || always < 0) return 1;
      neverFps.push_back(frames / never);
      fortyFps.push_back(frames / forty);
      alwaysFps.push_back(frames / always);
      std::printf("run %d: recorder flushing only at close %.1f frames/s, every 40 pages %.1f, after every page %.1f\n",
                  run + 1, frames / never, frames / forty, frames / always);
    }
  }
  const double r = median(recFps), p = median(plainFps);
  std::printf(
      "recording 1000x1000 16-bit: median %.1f frames/s (%.0f MB/s); plain sequential write %.1f frames/s; ratio %.2f "
      "(goal >= 0.80)\n",
      r, r * 2.0, p, r / p);
  std::printf(
      "sync policy (power-loss durability): every second (the default) %.1f frames/s; only at close %.1f; every 40 "
      "pages %.1f; after every page %.1f (%.2fx the default)\n",
      r, median(neverFps), median(fortyFps), median(alwaysFps), median(alwaysFps) / r);
  return r / p >= 0.8 ? 0 : 2;
}
