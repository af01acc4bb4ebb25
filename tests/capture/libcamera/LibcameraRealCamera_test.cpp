// Opt-in test on a real libcamera camera: set FLAME_TEST_LIBCAMERA_CAMERA=ID (as `flamectl devices` lists it) to run.
#include <gtest/gtest.h>

#ifdef FLAME_HAVE_LIBCAMERA
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <iostream>
#include <mutex>

#include "capture/libcamera/LibcameraSource.h"

namespace flame::capture {
namespace {

// Lists the camera's controls, sets ExposureTime while streaming and reads it back from the metadata
// of the requests that follow, and refuses a value out of range.
TEST(LibcameraRealCamera, ListsItsControlsAndSetsExposureReadBackFromTheMetadata) {
  const char* id = std::getenv("FLAME_TEST_LIBCAMERA_CAMERA");
  if (!id || !*id) GTEST_SKIP() << "set FLAME_TEST_LIBCAMERA_CAMERA=ID to test a real libcamera camera";
  auto s = LibcameraSource::open(id);
  ASSERT_TRUE(s.ok()) << s.error();
  auto tree = (*s)->features();
  ASSERT_TRUE(tree.ok()) << tree.error();
  for (const Feature& f : *tree)
    std::cout << std::string(2 * static_cast<std::size_t>(f.depth), ' ') << f.name << " " << featureTypeName(f.type)
              << " " << featureAccessName(f.access) << " " << f.value << "\n";
  const Feature* exposure = findFeature(*tree, "ExposureTime");
  if (!exposure) GTEST_SKIP() << "the camera has no ExposureTime control";
  ASSERT_TRUE(exposure->min && exposure->max);

  std::mutex m;
  std::condition_variable cv;
  int frames = 0;
  ASSERT_TRUE((*s)->start(
                      [&](FrameRef) {
                        std::lock_guard lock(m);
                        ++frames;
                        cv.notify_all();
                      },
                      [&](Status) { cv.notify_all(); })
                  .ok());
  {
    std::unique_lock lock(m);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(10), [&] { return frames >= 3; })) << "frames: " << frames;
  }
  (void)(*s)->setFeature("AeEnable", "false");  // where the camera has its own auto exposure
  const double want = std::round((*exposure->min + std::min(*exposure->max, 20000.0)) / 2.0);
  auto set = (*s)->setFeature("ExposureTime", std::to_string(static_cast<long long>(want)));
  ASSERT_TRUE(set.ok()) << set.error();
  std::cout << "ExposureTime asked " << want << ", read back " << set->value << "\n";
  EXPECT_NEAR(std::stod(set->value), want, 0.05 * want) << "the metadata reports another exposure";
  auto bad = (*s)->setFeature("ExposureTime", std::to_string(static_cast<long long>(*exposure->max + 1)));
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("ExposureTime"), std::string::npos) << bad.error();
  EXPECT_NE(bad.error().find("out of range"), std::string::npos) << bad.error();
  (*s)->stop();
}

}  // namespace
}  // namespace flame::capture
#endif
