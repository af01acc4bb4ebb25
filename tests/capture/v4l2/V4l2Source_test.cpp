// V4l2Source against the in-process fake driver: negotiation, streaming, drops, error flags, short buffers, controls.
#include "capture/v4l2/V4l2Source.h"

#include <gtest/gtest.h>

#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <thread>

#include "FakeV4l2Device.h"
#include "capture/v4l2/V4l2Controls.h"

namespace flame::capture {
namespace {

using test::FakeCameraConfig;
using test::FakeFrame;
using test::FakeV4l2Device;

const std::string kNode = "/dev/video0";
constexpr uint32_t kYuyv = fourcc::make('Y', 'U', 'Y', 'V');

/// Collects what the source delivers on its thread.
struct Sink {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<FrameRef> frames;
  std::vector<Status> ends;

  FrameHandler onFrame() {
    return [this](FrameRef f) {
      std::lock_guard lock(mutex);
      frames.push_back(std::move(f));
      cv.notify_all();
    };
  }
  EndHandler onEnd() {
    return [this](Status s) {
      std::lock_guard lock(mutex);
      ends.push_back(std::move(s));
      cv.notify_all();
    };
  }
  bool waitFrames(std::size_t n) {
    std::unique_lock lock(mutex);
    return cv.wait_for(lock, std::chrono::seconds(5), [&] { return frames.size() >= n; });
  }
  bool waitEnd() {
    std::unique_lock lock(mutex);
    return cv.wait_for(lock, std::chrono::seconds(5), [&] { return !ends.empty(); });
  }
};

std::vector<uint16_t> pattern(uint32_t w, uint32_t h, int frame) {
  std::vector<uint16_t> v(static_cast<std::size_t>(w) * h);
  for (std::size_t i = 0; i < v.size(); ++i)
    v[i] = static_cast<uint16_t>((i * 37 + static_cast<std::size_t>(frame) * 101) & 0xFFF);
  return v;
}

class V4l2SourceTest : public ::testing::Test {
 protected:
  void SetUp() override { device = std::make_shared<FakeV4l2Device>(); }

  /// The source is owned by the fixture and outlives `sink`, whose FrameRefs point into its pool.
  V4l2Source* openCamera(FakeCameraConfig config = {}, SourceOptions options = {}) {
    if (config.formats.empty()) config.formats = {kYuyv, fourcc::Y12P, fourcc::Y12};
    device->addCamera(kNode, config);
    auto s = V4l2Source::open(kNode, options, device);
    EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error());
    source = s.ok() ? std::move(s).value() : nullptr;
    return source.get();
  }

  /// Produces one frame once the source has a buffer queued.
  void produce(const FakeFrame& f) {
    ASSERT_TRUE(device->waitQueued(kNode, 1));
    ASSERT_TRUE(device->produce(kNode, f));
  }

  FakeFrame frameOf(int n, uint32_t code = fourcc::Y12) {
    const v4l2_pix_format f = device->format(kNode);
    return {test::encodeFrame(code, pattern(f.width, f.height, n), f.width, f.height, f.bytesperline), 0, 0};
  }

  std::shared_ptr<FakeV4l2Device> device;
  std::unique_ptr<V4l2Source> source;
  Sink sink;
};

void expectPattern(const Frame& frame, int n) {
  const auto want = pattern(static_cast<uint32_t>(frame.width()), static_cast<uint32_t>(frame.height()), n);
  ASSERT_TRUE(frame.image.isContinuous());
  EXPECT_TRUE(std::equal(want.begin(), want.end(), frame.image.ptr<uint16_t>(0))) << "frame " << n;
}

TEST_F(V4l2SourceTest, PicksTheDeepestSupportedFormatAndReadsControls) {
  auto s = openCamera();
  ASSERT_TRUE(s);
  const SourceInfo i = s->info();
  EXPECT_EQ(i.uri, "v4l2:/dev/video0");
  EXPECT_EQ(i.backend, "v4l2");
  EXPECT_EQ(i.model, "Fake Sensor");
  EXPECT_EQ(i.pixelFormat, "Y12");  // the driver's YUYV is not ours: Y12 first, no unpacking
  EXPECT_EQ(i.bitDepth, 12);
  EXPECT_EQ(i.width, 64);
  EXPECT_EQ(i.height, 48);
  EXPECT_EQ(i.exposureUs, 10000.0);
  EXPECT_DOUBLE_EQ(i.fps, 30.0);
  EXPECT_EQ(device->format(kNode).pixelformat, fourcc::Y12);
  const SourceCapabilities c = s->capabilities();
  EXPECT_EQ(c.pixelFormats, (std::vector<std::string>{"Y12P", "Y12"}));
  EXPECT_EQ(c.bitDepths, (std::vector<int>{12}));
  EXPECT_EQ(c.exposureUs.min, 100.0);
  EXPECT_EQ(c.exposureUs.max, 1000000.0);
  EXPECT_EQ(c.gainDb.max, 100.0);
  EXPECT_EQ(c.frameRate.min, 10.0);
  EXPECT_EQ(c.frameRate.max, 60.0);
  EXPECT_EQ(c.maxWidth, 64);
}

TEST_F(V4l2SourceTest, OpenErrorsNameTheDevice) {
  auto missing = V4l2Source::open("/dev/video9", {}, device);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error(), "v4l2:/dev/video9: cannot open: No such file or directory");
  FakeCameraConfig meta;
  meta.formats = {fourcc::Y12};
  meta.capture = false;
  device->addCamera("/dev/video1", meta);
  auto m = V4l2Source::open("1", {}, device);  // a bare number is /dev/videoN
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error(), "v4l2:/dev/video1: not a video capture device");
  FakeCameraConfig yuyv;
  yuyv.formats = {kYuyv};
  device->addCamera("/dev/video2", yuyv);
  auto y = V4l2Source::open("/dev/video2", {}, device);
  ASSERT_FALSE(y.ok());
  EXPECT_NE(y.error().find("v4l2:/dev/video2: the device offers no supported pixel format"), std::string::npos)
      << y.error();
  SourceOptions tiny;
  tiny.poolSize = 1;
  device->addCamera(kNode, {{fourcc::Y12}});
  auto p = V4l2Source::open(kNode, tiny, device);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.error().find("frame pool"), std::string::npos);
  EXPECT_EQ(device->openCount(), 0) << "failed opens must close their descriptor";
}

TEST_F(V4l2SourceTest, StreamsFramesThroughMmapBuffers) {
  auto s = openCamera();
  ASSERT_TRUE(s);
  ASSERT_TRUE(s->start(sink.onFrame(), sink.onEnd()).ok());
  EXPECT_TRUE(s->running());
  EXPECT_TRUE(device->streaming(kNode));
  EXPECT_EQ(device->mappedBuffers(kNode), V4l2Source::kDriverBuffers);
  for (int n = 0; n < 20; ++n) produce(frameOf(n));
  ASSERT_TRUE(sink.waitFrames(20));
  s->stop();
  for (int n = 0; n < 20; ++n) {
    const Frame& f = *sink.frames[static_cast<std::size_t>(n)];
    EXPECT_EQ(f.info.frameId, static_cast<uint64_t>(n));
    EXPECT_EQ(f.info.status, FrameStatus::Complete);
    EXPECT_EQ(f.info.bitDepth, 12);
    EXPECT_EQ(f.info.exposureUs, 10000.0);
    EXPECT_GT(f.info.hostTimestampNs, 0);
    EXPECT_GT(f.info.deviceTimestampNs, 0);
    expectPattern(f, n);
  }
  const SourceStats st = s->stats();
  EXPECT_EQ(st.received, 20u);
  EXPECT_EQ(st.dropped(), 0u);
  EXPECT_EQ(st.incomplete, 0u);
  // stop() returned every driver resource.
  EXPECT_FALSE(device->streaming(kNode));
  EXPECT_EQ(device->mappedBuffers(kNode), 0u);
  EXPECT_EQ(device->allocatedBuffers(kNode), 0u);
  EXPECT_FALSE(s->running());
}

TEST_F(V4l2SourceTest, PackedFormatWithPaddedRows) {
  FakeCameraConfig c;
  c.formats = {fourcc::Y12P};
  c.width = 30;
  c.height = 8;
  c.rowPadding = 6;
  auto s = openCamera(c);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->info().pixelFormat, "Y12P");
  EXPECT_EQ(device->format(kNode).bytesperline, 51u);
  ASSERT_TRUE(s->start(sink.onFrame(), sink.onEnd()).ok());
  produce(frameOf(3, fourcc::Y12P));
  ASSERT_TRUE(sink.waitFrames(1));
  s->stop();
  EXPECT_EQ(sink.frames[0]->info.status, FrameStatus::Complete);
  expectPattern(*sink.frames[0], 3);
}

TEST_F(V4l2SourceTest, SequenceGapsCountAsTransportDrops) {
  auto s = openCamera();
  ASSERT_TRUE(s);
  ASSERT_TRUE(s->start(sink.onFrame(), sink.onEnd()).ok());
  produce(frameOf(0));
  FakeFrame late = frameOf(1);
  late.skip = 3;
  produce(late);
  produce(frameOf(2));
  ASSERT_TRUE(sink.waitFrames(3));
  s->stop();
  EXPECT_EQ(sink.frames[0]->info.frameId, 0u);
  EXPECT_EQ(sink.frames[1]->info.frameId, 4u);
  EXPECT_EQ(sink.frames[2]->info.frameId, 5u);
  EXPECT_EQ(s->stats().droppedTransport, 3u);
  EXPECT_EQ(s->stats().received, 3u);
}

TEST_F(V4l2SourceTest, ErrorFlagAndShortBuffersAreIncomplete) {
  auto s = openCamera();
  ASSERT_TRUE(s);
  ASSERT_TRUE(s->start(sink.onFrame(), sink.onEnd()).ok());
  FakeFrame flagged = frameOf(0);
  flagged.flags = V4L2_BUF_FLAG_ERROR;
  produce(flagged);
  FakeFrame cut = frameOf(1);
  cut.bytes.resize(cut.bytes.size() / 2 + 5);  // 24 whole rows and a few bytes of the 25th
  produce(cut);
  produce(frameOf(2));
  ASSERT_TRUE(sink.waitFrames(3));
  s->stop();
  EXPECT_EQ(sink.frames[0]->info.status, FrameStatus::Incomplete);
  EXPECT_EQ(sink.frames[1]->info.status, FrameStatus::Incomplete);
  EXPECT_EQ(sink.frames[2]->info.status, FrameStatus::Complete);
  const Frame& f = *sink.frames[1];
  const auto want = pattern(64, 48, 1);
  EXPECT_EQ(f.image.at<uint16_t>(23, 63), want[23 * 64 + 63]);
  EXPECT_EQ(cv::countNonZero(f.image.rowRange(24, 48)), 0) << "rows that never arrived are zero";
  EXPECT_EQ(s->stats().incomplete, 2u);
  EXPECT_EQ(s->stats().received, 3u);
}

TEST_F(V4l2SourceTest, WakeupsWithoutABufferAreHarmless) {
  auto s = openCamera();
  ASSERT_TRUE(s);
  ASSERT_TRUE(s->start(sink.onFrame(), sink.onEnd()).ok());
  device->spuriousWakeups(kNode, 5);
  for (int i = 0; i < 500 && device->eagainCount() < 5; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(device->eagainCount(), 5);
  EXPECT_TRUE(s->running());
  produce(frameOf(0));
  ASSERT_TRUE(sink.waitFrames(1));
  s->stop();
  EXPECT_TRUE(sink.ends.empty());
  EXPECT_EQ(s->stats().received, 1u);
}

TEST_F(V4l2SourceTest, ABusyDeviceIsReported) {
  auto s = openCamera();
  ASSERT_TRUE(s);
  ASSERT_TRUE(s->start(sink.onFrame(), sink.onEnd()).ok());
  EXPECT_EQ(s->setPixelFormat("Y12P").error(), "v4l2:/dev/video0: the pixel format cannot be changed while streaming");
  // A second program on the same node: the driver answers EBUSY.
  auto other = V4l2Source::open(kNode, {}, device);
  ASSERT_TRUE(other.ok());
  Status st = (*other)->setPixelFormat("Y12P");
  EXPECT_EQ(st.error(), "v4l2:/dev/video0: cannot set pixel format Y12P: the device is busy (streaming elsewhere?)");
  Sink otherSink;
  Status started = (*other)->start(otherSink.onFrame(), otherSink.onEnd());
  ASSERT_FALSE(started.ok());
  EXPECT_EQ(started.error(),
            "v4l2:/dev/video0: cannot allocate buffers: the device is busy (in use by another program?)");
  s->stop();
  EXPECT_TRUE((*other)->setPixelFormat("Y12P").ok());
  EXPECT_EQ((*other)->info().pixelFormat, "Y12P");
  EXPECT_EQ(device->format(kNode).pixelformat, fourcc::Y12P);
  EXPECT_EQ((*other)->setPixelFormat("Mono12p").error(),
            "v4l2:/dev/video0: pixel format 'Mono12p' is not offered (the device has: Y12P, Y12)");
}

TEST_F(V4l2SourceTest, ExposureAndGainAreRangeCheckedAndReadBack) {
  auto s = openCamera();
  ASSERT_TRUE(s);
  ASSERT_TRUE(s->setExposureUs(5000).ok());
  EXPECT_EQ(device->control(kNode, V4L2_CID_EXPOSURE_ABSOLUTE), 50);
  EXPECT_EQ(device->control(kNode, V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_MANUAL);
  EXPECT_EQ(s->info().exposureUs, 5000.0);
  ASSERT_TRUE(s->setExposureUs(1234).ok());  // 12.34 units: the driver applies 12
  EXPECT_EQ(s->info().exposureUs, 1200.0);
  EXPECT_EQ(s->setExposureUs(50).error(), "v4l2:/dev/video0: exposure 50 µs is out of range [100, 1000000] µs");
  EXPECT_EQ(s->setExposureUs(2e6).error(), "v4l2:/dev/video0: exposure 2000000 µs is out of range [100, 1000000] µs");
  EXPECT_EQ(s->info().exposureUs, 1200.0);
  ASSERT_TRUE(s->setGainDb(20).ok());
  EXPECT_EQ(device->control(kNode, V4L2_CID_GAIN), 20);
  EXPECT_EQ(s->info().gainDb, 20.0);
  EXPECT_EQ(s->setGainDb(101).error(), "v4l2:/dev/video0: gain 101 is out of range [0, 100] (the driver's units)");
  // Exposure applies while streaming too, and frames carry the new value.
  ASSERT_TRUE(s->start(sink.onFrame(), sink.onEnd()).ok());
  ASSERT_TRUE(s->setExposureUs(300).ok());
  produce(frameOf(0));
  ASSERT_TRUE(sink.waitFrames(1));
  s->stop();
  EXPECT_EQ(sink.frames[0]->info.exposureUs, 300.0);
  EXPECT_EQ(sink.frames[0]->info.gainDb, 20.0);
}

// The controls as the feature tree flamectl features shows: one category per control class, menus
// as enumerations of their items, writes checked against the control's range and read back.
TEST_F(V4l2SourceTest, ControlsAreFeaturesInTheirClassesAndWritesAreCheckedAndReadBack) {
  auto s = openCamera();
  ASSERT_TRUE(s);
  auto tree = s->features();
  ASSERT_TRUE(tree.ok()) << tree.error();
  std::vector<std::string> names;
  for (const auto& f : *tree) names.push_back(f.name);
  EXPECT_EQ(names, (std::vector<std::string>{"user_controls", "gain", "camera_controls", "auto_exposure",
                                             "exposure_absolute"}));
  const Feature* gain = findFeature(*tree, "gain");
  ASSERT_NE(gain, nullptr);
  EXPECT_EQ(gain->type, FeatureType::Integer);
  EXPECT_EQ(gain->category, "user_controls");
  EXPECT_EQ(gain->depth, 1);
  EXPECT_EQ(*gain->min, 0.0);
  EXPECT_EQ(*gain->max, 100.0);
  EXPECT_EQ(gain->value, "0");
  const Feature* mode = findFeature(*tree, "auto_exposure");
  ASSERT_NE(mode, nullptr);
  EXPECT_EQ(mode->type, FeatureType::Enumeration);
  EXPECT_EQ(mode->displayName, "Auto Exposure");
  EXPECT_EQ(mode->value, "Aperture Priority Mode");
  EXPECT_EQ(mode->entries.size(), 4u);

  auto set = s->setFeature("gain", "20");
  ASSERT_TRUE(set.ok()) << set.error();
  EXPECT_EQ(set->value, "20");
  EXPECT_EQ(device->control(kNode, V4L2_CID_GAIN), 20);
  EXPECT_EQ(s->info().gainDb, 20.0);  // info() follows a write through the tree
  set = s->setFeature("auto_exposure", "Manual Mode");
  ASSERT_TRUE(set.ok()) << set.error();
  EXPECT_EQ(device->control(kNode, V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_MANUAL);
  EXPECT_EQ(set->value, "Manual Mode");

  EXPECT_EQ(s->setFeature("gain", "101").error(), "v4l2:/dev/video0: gain: 101 is out of range [0, 100]");
  EXPECT_EQ(device->control(kNode, V4L2_CID_GAIN), 20);
  EXPECT_NE(s->setFeature("auto_exposure", "Sport Mode").error().find("is not one of its entries (Auto Mode, "),
            std::string::npos);
  EXPECT_EQ(s->setFeature("zoom", "2").error(),
            "v4l2:/dev/video0: the device has no control 'zoom' (flamectl features v4l2:/dev/video0 lists them)");
}

// What VIDIOC_QUERYCTRL says of a control, mapped without a device.
TEST(V4l2Controls, FlagsTypesAndNamesMapAsV4l2CtlShowsThem) {
  EXPECT_EQ(v4l2ControlName("Exposure, Absolute"), "exposure_absolute");
  EXPECT_EQ(v4l2ControlName("  White Balance Temperature (K) "), "white_balance_temperature_k");
  v4l2_queryctrl q{};
  q.id = V4L2_CID_BRIGHTNESS;
  q.type = V4L2_CTRL_TYPE_BOOLEAN;
  std::snprintf(reinterpret_cast<char*>(q.name), sizeof q.name, "Backlight Compensation");
  Feature f = v4l2Feature(q, 1, {}, "user_controls");
  EXPECT_EQ(f.type, FeatureType::Boolean);
  EXPECT_EQ(f.value, "true");
  EXPECT_EQ(f.access, FeatureAccess::ReadWrite);
  q.flags = V4L2_CTRL_FLAG_READ_ONLY | V4L2_CTRL_FLAG_INACTIVE;
  f = v4l2Feature(q, 0, {}, "user_controls");
  EXPECT_EQ(f.access, FeatureAccess::ReadOnly);
  EXPECT_FALSE(f.available);
  q.flags = 0;
  q.type = V4L2_CTRL_TYPE_BUTTON;
  f = v4l2Feature(q, 0, {}, "user_controls");
  EXPECT_EQ(f.type, FeatureType::Command);
  EXPECT_EQ(f.access, FeatureAccess::WriteOnly);
  EXPECT_EQ(f.value, "");
  q.type = V4L2_CTRL_TYPE_INTEGER_MENU;
  q.minimum = 1;
  q.maximum = 2;
  f = v4l2Feature(q, 2, {"100", "200"}, "user_controls");
  EXPECT_EQ(f.type, FeatureType::Enumeration);
  EXPECT_EQ(f.value, "200");
  q.id = V4L2_CID_CAMERA_CLASS;
  q.type = V4L2_CTRL_TYPE_CTRL_CLASS;
  f = v4l2Feature(q, 0, {}, "");
  EXPECT_EQ(f.type, FeatureType::Category);
  EXPECT_EQ(f.name, "camera_controls");
}

TEST_F(V4l2SourceTest, MissingControlsAreSaidSo) {
  FakeCameraConfig c;
  c.formats = {fourcc::Y12};
  c.hasExposure = false;
  c.hasGain = false;
  auto s = openCamera(c);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->capabilities().exposureUs.max, 0.0);
  EXPECT_EQ(s->setExposureUs(1000).error(),
            "v4l2:/dev/video0: exposure cannot be set (the device has no absolute exposure control)");
  EXPECT_EQ(s->setGainDb(1).error(), "v4l2:/dev/video0: gain cannot be set (the device has no gain control)");
}

TEST_F(V4l2SourceTest, FrameRateIsWhatTheDriverApplied) {
  auto s = openCamera();
  ASSERT_TRUE(s);
  ASSERT_TRUE(s->setFrameRate(24).ok());
  EXPECT_DOUBLE_EQ(s->info().fps, 25.0);  // the nearest rate the driver has
  ASSERT_TRUE(s->setFrameRate(60).ok());
  EXPECT_DOUBLE_EQ(s->info().fps, 60.0);
  EXPECT_EQ(s->setFrameRate(100).error(), "v4l2:/dev/video0: frame rate 100 fps is out of range [10, 60] fps");
  EXPECT_EQ(s->setFrameRate(0).error(), "v4l2:/dev/video0: frame rate 0 fps is out of range [10, 60] fps");
  ASSERT_TRUE(s->start(sink.onFrame(), sink.onEnd()).ok());
  EXPECT_EQ(s->setFrameRate(30).error(), "v4l2:/dev/video0: the frame rate cannot be changed while streaming");
  s->stop();
}

TEST_F(V4l2SourceTest, RoiCropsTheSensorAndReadsBackWhatTheDriverApplied) {
  auto s = openCamera();
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->capabilities().roiSupported);
  ASSERT_TRUE(s->setRoi(Roi{8, 4, 32, 20}).ok());
  EXPECT_EQ(s->info().roi, (Roi{8, 4, 32, 20}));
  EXPECT_EQ(s->info().width, 32);
  EXPECT_EQ(s->info().height, 20);
  EXPECT_EQ(device->format(kNode).width, 32u);
  // The driver aligns to 2 pixels: what it applied is what info() says.
  ASSERT_TRUE(s->setRoi(Roi{9, 5, 31, 21}).ok());
  EXPECT_EQ(s->info().roi, (Roi{8, 4, 30, 20}));
  const v4l2_rect c = device->crop(kNode);
  EXPECT_EQ(c.left, 8);
  EXPECT_EQ(c.width, 30u);
  // Frames come at the window's size.
  ASSERT_TRUE(s->start(sink.onFrame(), sink.onEnd()).ok());
  for (int n = 0; n < 3; ++n) produce(frameOf(n));
  ASSERT_TRUE(sink.waitFrames(3));
  auto busy = s->setRoi(Roi{0, 0, 16, 16});
  EXPECT_FALSE(busy.ok());
  EXPECT_NE(busy.error().find("while streaming"), std::string::npos) << busy.error();
  s->stop();
  for (int n = 0; n < 3; ++n) {
    const Frame& f = *sink.frames[static_cast<std::size_t>(n)];
    EXPECT_EQ(f.width(), 30);
    EXPECT_EQ(f.height(), 20);
    expectPattern(f, n);
  }
  auto outside = s->setRoi(Roi{60, 0, 10, 10});
  ASSERT_FALSE(outside.ok());
  EXPECT_NE(outside.error().find("outside the sensor (0,0,64,48)"), std::string::npos) << outside.error();
  // An empty ROI is the whole sensor again.
  ASSERT_TRUE(s->setRoi(Roi{}).ok());
  EXPECT_TRUE(s->info().roi.empty());
  EXPECT_EQ(s->info().width, 64);
}

TEST_F(V4l2SourceTest, ADriverWithoutCroppingRefusesAnRoiAndSaysWhy) {
  FakeCameraConfig config;
  config.canCrop = false;
  auto s = openCamera(config);
  ASSERT_TRUE(s);
  EXPECT_FALSE(s->capabilities().roiSupported);
  auto r = s->setRoi(Roi{0, 0, 16, 16});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find(kNode), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("no cropping"), std::string::npos) << r.error();
}

TEST_F(V4l2SourceTest, AFullPoolCountsPipelineDrops) {
  SourceOptions o;
  o.poolSize = 2;
  auto s = openCamera({}, o);
  ASSERT_TRUE(s);
  ASSERT_TRUE(s->start(sink.onFrame(), sink.onEnd()).ok());
  for (int n = 0; n < 2; ++n) produce(frameOf(n));
  ASSERT_TRUE(sink.waitFrames(2));  // the sink holds both pool buffers
  for (int n = 2; n < 5; ++n) produce(frameOf(n));
  // Every driver buffer comes back even though no frame could be delivered.
  ASSERT_TRUE(device->waitQueued(kNode, V4l2Source::kDriverBuffers));
  s->stop();
  EXPECT_EQ(s->stats().received, 2u);
  EXPECT_EQ(s->stats().droppedPipeline, 3u);
  EXPECT_EQ(s->stats().droppedTransport, 0u);
  sink.frames.clear();
}

TEST_F(V4l2SourceTest, AnUnpluggedCameraEndsTheStreamWithAnError) {
  auto s = openCamera();
  ASSERT_TRUE(s);
  ASSERT_TRUE(s->start(sink.onFrame(), sink.onEnd()).ok());
  produce(frameOf(0));
  ASSERT_TRUE(sink.waitFrames(1));
  device->disconnect(kNode);
  ASSERT_TRUE(sink.waitEnd());
  EXPECT_FALSE(sink.ends[0].ok());
  EXPECT_NE(sink.ends[0].error().find("v4l2:/dev/video0: "), std::string::npos) << sink.ends[0].error();
  for (int i = 0; i < 100 && s->running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_FALSE(s->running());
  s->stop();
  EXPECT_EQ(sink.ends.size(), 1u);
  EXPECT_EQ(device->mappedBuffers(kNode), 0u);
}

TEST_F(V4l2SourceTest, RestartsAfterStop) {
  auto s = openCamera();
  ASSERT_TRUE(s);
  for (int run = 0; run < 2; ++run) {
    ASSERT_TRUE(s->start(sink.onFrame(), sink.onEnd()).ok()) << run;
    produce(frameOf(run));
    ASSERT_TRUE(sink.waitFrames(static_cast<std::size_t>(run) + 1));
    s->stop();
    EXPECT_EQ(s->stats().received, 1u);
  }
  expectPattern(*sink.frames[1], 1);
}

TEST_F(V4l2SourceTest, ListsCaptureNodesWithSupportedFormats) {
  FakeCameraConfig good;
  good.formats = {kYuyv, fourcc::Y10P, fourcc::GREY};
  good.card = "Mono Cam";
  device->addCamera("/dev/video0", good);
  FakeCameraConfig meta = good;
  meta.capture = false;
  device->addCamera("/dev/video1", meta);
  FakeCameraConfig colour;
  colour.formats = {kYuyv, fourcc::make('M', 'J', 'P', 'G')};
  colour.card = "Webcam";
  device->addCamera("/dev/video2", colour);
  std::vector<std::string> notes;
  const auto found = V4l2Source::list(&notes, device);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].uri, "v4l2:/dev/video0");
  EXPECT_EQ(found[0].backend, "v4l2");
  EXPECT_EQ(found[0].model, "Mono Cam");
  EXPECT_EQ(found[0].description, "fakev4l2 Mono Cam (Y10P, GREY)");
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_EQ(notes[0], "v4l2: /dev/video2 (Webcam) offers no supported pixel format (YUYV, MJPG)");
  EXPECT_EQ(device->openCount(), 0);

  auto none = std::make_shared<FakeV4l2Device>();
  notes.clear();
  EXPECT_TRUE(V4l2Source::list(&notes, none).empty());
  EXPECT_EQ(notes, (std::vector<std::string>{"v4l2: no /dev/video* devices found"}));
}

TEST(V4l2Factory, OpenSourceKnowsTheScheme) {
  auto s = openSource("v4l2:/dev/flame-no-such-video");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error(), "v4l2:/dev/flame-no-such-video: cannot open: No such file or directory");
}

}  // namespace
}  // namespace flame::capture
