// Opt-in test on a real V4L2 camera: set FLAMESTUDIO_V4L2_DEVICE=/dev/videoN to run it, skipped otherwise.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <iostream>
#include <mutex>

#include "capture/v4l2/V4l2Source.h"

namespace flame::capture {
namespace {

TEST(V4l2RealDevice, StreamsTenFrames) {
  const char* node = std::getenv("FLAMESTUDIO_V4L2_DEVICE");
  if (!node || !*node) GTEST_SKIP() << "set FLAMESTUDIO_V4L2_DEVICE=/dev/videoN to test a real camera";
  auto s = V4l2Source::open(node);
  ASSERT_TRUE(s.ok()) << s.error();
  const SourceInfo info = (*s)->info();
  std::cout << info.uri << ": " << info.model << " " << info.pixelFormat << " " << info.width << "x" << info.height
            << " @ " << info.fps << " fps\n";
  std::mutex m;
  std::condition_variable cv;
  int count = 0;
  uint64_t lastId = 0;
  ASSERT_TRUE((*s)->start(
                      [&](FrameRef f) {
                        std::lock_guard lock(m);
                        EXPECT_EQ(f->width(), info.width);
                        EXPECT_LE(cv::norm(f->image, cv::NORM_INF), f->maxValue());
                        lastId = f->info.frameId;
                        ++count;
                        cv.notify_all();
                      },
                      [&](Status) { cv.notify_all(); })
                  .ok());
  {
    std::unique_lock lock(m);
    EXPECT_TRUE(cv.wait_for(lock, std::chrono::seconds(10), [&] { return count >= 10; })) << "frames: " << count;
  }
  (*s)->stop();
  const SourceStats st = (*s)->stats();
  std::cout << "received " << st.received << ", incomplete " << st.incomplete << ", dropped " << st.dropped()
            << ", last frame id " << lastId << "\n";
  EXPECT_GE(st.received, 10u);
}

}  // namespace
}  // namespace flame::capture
