// DemoCamera: an ArvGvFakeCamera whose fill pattern streams recording frames (or a generated plume) over loopback.
#include "capture/aravis/DemoCamera.h"

#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include <arv.h>

#include "capture/aravis/AravisSource.h"

namespace flame::capture {

namespace fs = std::filesystem;

struct DemoFill {
  static void callback(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat format) {
    static_cast<DemoCamera*>(data)->fillBuffer(buffer, static_cast<uint32_t>(format));
  }
};

namespace {

bool validName(std::string_view name) {
  if (name.empty() || name.size() > 15) return false;
  return std::all_of(name.begin(), name.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_'; });
}

std::string executableDir() {
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.parent_path().string();
}

}  // namespace

Status DemoOptions::check() const {
  if (!validName(name)) return fail("fake:" + name + ": the name must be 1-15 letters, digits, '-' or '_'");
  if (!(fps > 0.0 && fps <= 1000.0)) return fail("fake:" + name + ": fps must be in (0, 1000], got " + std::to_string(fps));
  if (!isSupportedBitDepth(bitDepth) || bitDepth == 8)
    return fail("fake:" + name + ": bit depth must be 10, 12 or 16, got " + std::to_string(bitDepth));
  if (width < 16 || height < 16 || width > ARV_FAKE_CAMERA_SENSOR_WIDTH || height > ARV_FAKE_CAMERA_SENSOR_HEIGHT)
    return fail("fake:" + name + ": size must be within 16x16 .. 2048x2048, got " + std::to_string(width) + "x" +
                std::to_string(height));
  if (!(lostPacketRatio >= 0.0 && lostPacketRatio < 1.0))
    return fail("fake:" + name + ": lost packet ratio must be in [0, 1)");
  return {};
}

Result<std::string> DemoCamera::findRecording() {
  if (const char* env = std::getenv("FLAME_DEMO_RECORDING"); env != nullptr && *env != '\0') {
    std::error_code ec;
    if (!fs::exists(env, ec)) return fail(std::string("FLAME_DEMO_RECORDING: no recording at ") + env);
    return std::string(env);
  }
  std::vector<fs::path> roots;
  std::error_code ec;
  roots.push_back(fs::current_path(ec));
  if (std::string exe = executableDir(); !exe.empty()) roots.emplace_back(exe);
  for (fs::path dir : roots) {
    for (int up = 0; up < 8 && !dir.empty(); ++up) {
      for (const char* rel : {"fixtures/data/steady.flrec", "share/flamestudio/steady.flrec"}) {
        fs::path candidate = dir / rel;
        if (fs::exists(candidate / "recording.json", ec)) return candidate.string();
      }
      if (dir == dir.parent_path()) break;
      dir = dir.parent_path();
    }
  }
  return std::string();
}

Result<std::unique_ptr<DemoCamera>> DemoCamera::start(const DemoOptions& options) {
  FLAME_TRY(options.check());
  std::unique_ptr<DemoCamera> demo(new DemoCamera());
  demo->options_ = options;
  const std::string uri = "fake:" + options.name;
  std::string path = options.recording;
  if (path.empty() && !options.generate) {
    auto found = findRecording();
    if (!found) return std::move(found).takeError();
    path = *found;
  }
  if (!path.empty()) {
    auto sequence = FrameSequence::open(path, SequenceOptions{options.bitDepth});
    if (!sequence) return fail(uri + ": cannot read the demo recording: " + sequence.error());
    if ((*sequence)->size() == 0) return fail(uri + ": the demo recording " + path + " holds no frames");
    demo->width_ = (*sequence)->width();
    demo->height_ = (*sequence)->height();
    if (demo->width_ > ARV_FAKE_CAMERA_SENSOR_WIDTH || demo->height_ > ARV_FAKE_CAMERA_SENSOR_HEIGHT)
      return fail(uri + ": the demo recording " + path + " is larger than the fake sensor (2048x2048)");
    demo->sequence_ = std::move(sequence).value();
    demo->recordingPath_ = path;
  } else {
    demo->width_ = options.width;
    demo->height_ = options.height;
    // A plume: bright narrow core rising from the bottom, widening and fading with height.
    demo->plume_.create(demo->height_ * 2, demo->width_, CV_32F);
    double maxValue = std::ldexp(1.0, options.bitDepth) - 1.0;
    for (int y = 0; y < demo->plume_.rows; ++y) {
      double rise = 1.0 - std::fmod(static_cast<double>(y) / demo->height_, 1.0);  // 0 bottom .. 1 top
      double sigma = demo->width_ * (0.03 + 0.08 * rise);
      double peak = maxValue * (0.9 - 0.6 * rise) * (0.75 + 0.25 * std::sin(y * 0.05));
      auto* row = demo->plume_.ptr<float>(y);
      for (int x = 0; x < demo->width_; ++x) {
        double dx = x - demo->width_ * 0.5;
        row[x] = static_cast<float>(std::max(0.0, 40.0 + peak * std::exp(-dx * dx / (2 * sigma * sigma))));
      }
    }
  }
  demo->idToIndex_.assign(65536, -1);

  ArvGvFakeCamera* gv = arv_gv_fake_camera_new_full("127.0.0.1", options.name.c_str(), nullptr);
  if (gv == nullptr || !arv_gv_fake_camera_is_running(gv)) {
    if (gv != nullptr) g_object_unref(gv);
    return fail(uri + ": cannot start the demo camera on 127.0.0.1:3956 (is another GigE Vision fake camera "
                "running on this host?)");
  }
  demo->gv_ = gv;
  if (options.lostPacketRatio > 0.0) g_object_set(gv, "gvsp-lost-packet-ratio", options.lostPacketRatio, nullptr);
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(gv);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, static_cast<guint32>(demo->width_));
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, static_cast<guint32>(demo->height_));
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_PIXEL_FORMAT, ARV_PIXEL_FORMAT_MONO_16);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_ACQUISITION_FRAME_PERIOD_US,
                                 static_cast<guint32>(std::lround(1e6 / options.fps)));
  {
    std::lock_guard lock(demo->fillMutex_);
    demo->attached_ = true;
  }
  arv_fake_camera_set_fill_pattern(fake, DemoFill::callback, demo.get());
  return demo;
}

DemoCamera::~DemoCamera() {
  if (gv_ != nullptr) {
    auto* gv = static_cast<ArvGvFakeCamera*>(gv_);
    // Detach the pattern first: the fake camera's thread may be filling a frame right now.
    {
      std::lock_guard lock(fillMutex_);
      attached_ = false;
    }
    arv_fake_camera_set_fill_pattern(arv_gv_fake_camera_get_fake_camera(gv), nullptr, nullptr);
    g_object_unref(gv);
  }
}

std::size_t DemoCamera::sourceFrames() const { return sequence_ ? sequence_->size() : 64; }

void DemoCamera::generate(std::size_t index, cv::Mat& out) const {
  // Flicker: the plume slides up through its doubled height and breathes in brightness.
  double t = static_cast<double>(index);
  int shift = static_cast<int>(std::lround((0.5 + 0.5 * std::sin(t * 2 * M_PI / 64.0)) * (height_ - 1)));
  float gain = static_cast<float>(0.85 + 0.15 * std::sin(t * 2 * M_PI / 9.0));
  out.create(height_, width_, CV_16UC1);
  plume_.rowRange(shift, shift + height_).convertTo(out, CV_16U, gain);
}

Status DemoCamera::sourceFrame(std::size_t index, Frame& out) const {
  std::lock_guard lock(sourceMutex_);
  if (sequence_) return sequence_->read(index % sequence_->size(), out);
  generate(index % sourceFrames(), out.image);
  out.info = FrameInfo{};
  out.info.bitDepth = options_.bitDepth;
  return {};
}

std::optional<std::size_t> DemoCamera::sourceIndexOfId(uint16_t rawId) const {
  std::lock_guard lock(logMutex_);
  int64_t index = idToIndex_[rawId];
  if (index < 0) return std::nullopt;
  return static_cast<std::size_t>(index);
}

void DemoCamera::fillBuffer(void* arvBuffer, uint32_t pixelFormat) {
  // This runs on the fake camera's own thread, which stands in for a camera's hardware clock:
  // give it real-time priority where allowed, so that a busy host does not make the "camera"
  // miss its frame slots (the fake aligns frames to multiples of its period and skips late ones).
  thread_local bool prioritySet = false;
  if (!prioritySet) {
    prioritySet = true;
    sched_param param{};
    param.sched_priority = 5;
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  }
  std::lock_guard fill(fillMutex_);
  if (!attached_) return;
  auto* buffer = static_cast<ArvBuffer*>(arvBuffer);
  auto* gv = static_cast<ArvGvFakeCamera*>(gv_);
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(gv);
  // With a custom pattern the buffer reports a data size of 0; the fake camera sends
  // get_payload() bytes (what it allocated), so that is the space to fill.
  size_t ignored = 0;
  auto* data = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &ignored)));
  size_t capacity = arv_fake_camera_get_payload(fake);
  guint32 w = 0, h = 0, x0 = 0, y0 = 0;
  arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, &w);
  arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, &h);
  arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_X_OFFSET, &x0);
  arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_Y_OFFSET, &y0);
  if (data == nullptr) return;

  uint64_t n = sent_.load();
  std::size_t index = static_cast<std::size_t>(n % sourceFrames());
  {
    std::lock_guard lock(sourceMutex_);
    if (sequence_) {
      if (!sequence_->read(index, scratch_).ok()) scratch_.image = cv::Mat::zeros(height_, width_, CV_16UC1);
    } else {
      generate(index, scratch_.image);
    }
  }
  const cv::Mat& src = scratch_.image;
  bool mono8 = pixelFormat == ARV_PIXEL_FORMAT_MONO_8;
  std::size_t bpp = mono8 ? 1 : 2;
  int shift = std::max(0, options_.bitDepth - 8);
  for (guint32 y = 0; y < h; ++y) {
    std::size_t rowStart = static_cast<std::size_t>(y) * w * bpp;
    if (rowStart + w * bpp > capacity) break;
    uint8_t* row = data + rowStart;
    int sy = static_cast<int>(y + y0);
    for (guint32 x = 0; x < w; ++x) {
      int sx = static_cast<int>(x + x0);
      uint16_t v = (sy < src.rows && sx < src.cols) ? src.at<uint16_t>(sy, sx) : 0;
      if (mono8) {
        row[x] = static_cast<uint8_t>(std::min(255, v >> shift));
      } else {
        row[2 * x] = static_cast<uint8_t>(v & 0xFF);  // GigE Vision Mono16 is little-endian
        row[2 * x + 1] = static_cast<uint8_t>(v >> 8);
      }
    }
  }
  {
    std::lock_guard lock(logMutex_);
    idToIndex_[arv_buffer_get_frame_id(buffer) & 0xFFFF] = static_cast<int64_t>(index);
  }
  sent_.fetch_add(1);
}

Result<std::unique_ptr<CaptureSource>> DemoCamera::open(std::string_view name, const SourceOptions& options) {
  DemoOptions demoOptions;
  if (!name.empty()) demoOptions.name = std::string(name);
  if (options.fps > 0.0) demoOptions.fps = options.fps;
  auto demo = DemoCamera::start(demoOptions);
  if (!demo) return std::move(demo).takeError();
  std::shared_ptr<DemoCamera> camera = std::move(demo).value();
  AravisOptions aravis;
  aravis.uri = "fake:" + demoOptions.name;
  aravis.backend = "fake";
  aravis.dataBitDepth = demoOptions.bitDepth;
  auto source = AravisSource::open(camera->address(), options, aravis);
  if (!source) return std::move(source).takeError();
  (*source)->attachDemo(camera);
  return std::unique_ptr<CaptureSource>(std::move(source).value());
}

std::vector<DeviceDescription> DemoCamera::list(std::vector<std::string>* notes) {
  DeviceDescription d;
  d.uri = "fake:demo";
  d.backend = "fake";
  d.model = "Aravis GigE Vision fake camera (in-process, 127.0.0.1)";
  d.serial = "demo";
  auto recording = findRecording();
  if (!recording) {
    if (notes != nullptr) notes->push_back("fake: " + recording.error());
    d.description = "demo camera: 40 fps Mono16, 12-bit";
  } else if (recording->empty()) {
    d.description = "demo camera: 40 fps Mono16, 12-bit generated flame (no fixtures/data/steady.flrec found)";
  } else {
    d.description = "demo camera: 40 fps Mono16, 12-bit frames of " + *recording;
  }
  return {d};
}

}  // namespace flame::capture
