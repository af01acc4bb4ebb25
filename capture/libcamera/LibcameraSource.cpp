// LibcameraSource: camera manager sharing, stream configuration, and the request loop of the libcamera backend.
#include "capture/libcamera/LibcameraSource.h"

#include <sys/mman.h>

#include <cstdlib>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include <libcamera/camera.h>
#include <libcamera/camera_manager.h>
#include <libcamera/control_ids.h>
#include <libcamera/controls.h>
#include <libcamera/formats.h>
#include <libcamera/framebuffer.h>
#include <libcamera/framebuffer_allocator.h>
#include <libcamera/logging.h>
#include <libcamera/property_ids.h>
#include <libcamera/request.h>
#include <libcamera/stream.h>

#include "capture/BackendSupport.h"
#include "capture/SequenceCounter.h"
#include "capture/libcamera/LibcameraControls.h"
#include "capture/libcamera/LibcameraFormats.h"

namespace flame::capture {

namespace lc = libcamera;

namespace {

// libcamera allows one CameraManager per process: listing and every open source share it.
std::mutex gManagerMutex;
std::weak_ptr<lc::CameraManager> gManager;

Result<std::shared_ptr<lc::CameraManager>> cameraManager() {
  std::lock_guard lock(gManagerMutex);
  if (auto m = gManager.lock()) return m;
  // Its INFO and WARN lines (version banner, "No IPA found") are kept off stderr by
  // LIBCAMERA_LOG_LEVELS, set at program start (capture/QuietLibraries.h), not here: setenv on
  // first use could race a getenv on another thread.
  auto m = std::make_shared<lc::CameraManager>();
  if (int r = m->start(); r != 0)
    return fail(std::string("libcamera: cannot start the camera manager: ") + std::strerror(-r));
  gManager = m;
  return m;
}

// Sets in `to` each control of `from` that `to` does not hold (ControlList::merge, without its
// "not overwritten" warnings and its check that both lists share one id map).
void addMissing(lc::ControlList& to, const lc::ControlList& from) {
  for (const auto& [id, value] : from)
    if (!to.contains(id)) to.set(id, value);
}

std::string modelOf(const lc::Camera& camera) {
  auto model = camera.properties().get(lc::properties::Model);
  return model ? *model : camera.id();
}

}  // namespace

struct LibcameraSource::Impl {
  struct Mapping {
    void* base = nullptr;
    std::size_t length = 0;
    const uint8_t* data = nullptr;
    std::size_t size = 0;
  };

  std::shared_ptr<lc::CameraManager> manager;
  std::shared_ptr<lc::Camera> camera;
  bool acquired = false;
  std::unique_ptr<lc::CameraConfiguration> config;
  lc::Stream* stream = nullptr;
  const PixelFormat* layout = nullptr;
  std::size_t stride = 0;
  std::vector<std::string> offered;
  SourceOptions options;
  SourceCapabilities caps;

  mutable std::mutex infoMutex;
  SourceInfo info;
  std::optional<int64_t> frameDurationUs;

  std::unique_ptr<lc::FrameBufferAllocator> allocator;
  std::vector<std::unique_ptr<lc::Request>> requests;
  std::map<const lc::FrameBuffer*, Mapping> mappings;
  std::unique_ptr<FramePool> pool;
  FrameHandler onFrame;
  EndHandler onEnd;
  std::thread thread;
  std::atomic<bool> running{false};
  std::atomic<bool> stopRequested{false};

  std::mutex queueMutex;
  std::condition_variable queueCv;
  std::deque<lc::Request*> completed;
  bool disconnected = false;

  std::mutex controlsMutex;
  std::optional<int32_t> pendingExposure;
  std::optional<float> pendingGain;
  // Feature writes (setFeature) for the next request, and every value queued so far; the
  // generation of the newest write, and the newest whose request came back (its metadata read).
  lc::ControlList pendingFeatures;
  lc::ControlList queuedFeatures;
  uint64_t writeGeneration = 0;
  std::map<const lc::Request*, uint64_t> carrying;
  std::condition_variable metadataCv;
  uint64_t completedGeneration = 0;
  lc::ControlList lastMetadata;  // of the newest completed request

  mutable std::mutex statsMutex;
  SourceStats stats;
  SequenceCounter sequence;

  // Called on libcamera's thread: queue and wake, nothing else (see CaptureSource.h).
  void requestComplete(lc::Request* request) {
    std::lock_guard lock(queueMutex);
    completed.push_back(request);
    queueCv.notify_one();
  }
  void cameraDisconnected() {
    std::lock_guard lock(queueMutex);
    disconnected = true;
    queueCv.notify_one();
  }

  Status configure(const std::string& want);
  void readControls();
  void unmapAll();
  void run();
  void process(lc::Request* request);
};

LibcameraSource::LibcameraSource() : impl_(std::make_unique<Impl>()) {}

std::vector<DeviceDescription> LibcameraSource::list(std::vector<std::string>* notes) {
  std::vector<DeviceDescription> found;
  auto manager = cameraManager();
  if (!manager) {
    if (notes) notes->push_back(manager.error());
    return found;
  }
  for (const auto& camera : (*manager)->cameras())
    found.push_back(
        {"libcamera:" + camera->id(), "libcamera", modelOf(*camera), camera->id(), "libcamera " + modelOf(*camera)});
  if (found.empty() && notes) notes->push_back("libcamera: no cameras found");
  return found;
}

Result<std::unique_ptr<LibcameraSource>> LibcameraSource::open(const std::string& id, const SourceOptions& options) {
  const std::string uri = "libcamera:" + id;
  if (options.poolSize < 2) return fail(uri + ": the frame pool needs at least 2 buffers");
  auto manager = cameraManager();
  if (!manager) return fail(uri + ": " + manager.error());
  std::unique_ptr<LibcameraSource> s(new LibcameraSource());
  Impl& d = *s->impl_;
  d.manager = *manager;
  d.options = options;
  d.camera = d.manager->get(id);
  if (!d.camera) {
    std::string known;
    for (const auto& c : d.manager->cameras()) known += (known.empty() ? "" : ", ") + c->id();
    return fail(uri + ": no such camera (" + (known.empty() ? "libcamera found none" : "found: " + known) + ")");
  }
  if (int r = d.camera->acquire(); r != 0)
    return fail(uri + ": cannot acquire the camera: " + std::strerror(-r) +
                (r == -EBUSY ? " (in use by another program?)" : ""));
  d.acquired = true;
  d.info.uri = uri;
  d.info.backend = "libcamera";
  d.info.deviceId = id;
  d.info.model = modelOf(*d.camera);
  d.info.serial = id;
  FLAME_TRY(d.configure(""));
  d.readControls();
  d.camera->requestCompleted.connect(&d, &Impl::requestComplete);
  d.camera->disconnected.connect(&d, &Impl::cameraDisconnected);
  return s;
}

Status LibcameraSource::Impl::configure(const std::string& want) {
  for (lc::StreamRole role : {lc::StreamRole::Raw, lc::StreamRole::VideoRecording}) {
    config = camera->generateConfiguration({role});
    if (config && !config->empty()) break;
  }
  if (!config || config->empty()) return fail(info.uri + ": the camera offers no raw or video stream");
  lc::StreamConfiguration& cfg = config->at(0);
  offered.clear();
  for (const lc::PixelFormat& f : cfg.formats().pixelformats())
    if (libcameraLayout(f.toString())) offered.push_back(f.toString());
  if (offered.empty()) return fail(info.uri + ": the camera offers no raw format Flame Studio can unpack");
  const std::string name = want.empty() ? preferredLibcameraFormat(offered) : want;
  cfg.pixelFormat = lc::PixelFormat::fromString(name);
  if (config->validate() == lc::CameraConfiguration::Invalid)
    return fail(info.uri + ": the camera refused the configuration " + cfg.toString());
  const std::string chosen = cfg.pixelFormat.toString();
  layout = libcameraLayout(chosen);
  if (!layout) return fail(info.uri + ": the camera substituted format " + chosen + ", which cannot be unpacked");
  if (!want.empty() && chosen != want)
    return fail(info.uri + ": asked for pixel format " + want + ", the camera chose " + chosen);
  if (int r = camera->configure(config.get()); r != 0)
    return fail(info.uri + ": cannot configure the camera: " + std::strerror(-r));
  stream = cfg.stream();
  stride = cfg.stride;
  {
    std::lock_guard lock(infoMutex);
    info.pixelFormat = chosen;
    info.width = static_cast<int>(cfg.size.width);
    info.height = static_cast<int>(cfg.size.height);
    info.bitDepth = layout->bitDepth;
  }
  caps.pixelFormats = offered;
  caps.bitDepths.clear();
  for (const std::string& f : offered) {
    const int bits = libcameraLayout(f)->bitDepth;
    if (std::find(caps.bitDepths.begin(), caps.bitDepths.end(), bits) == caps.bitDepths.end())
      caps.bitDepths.push_back(bits);
  }
  std::sort(caps.bitDepths.begin(), caps.bitDepths.end());
  const lc::SizeRange sizes = cfg.formats().range(cfg.pixelFormat);
  caps.maxWidth = static_cast<int>(std::max(sizes.max.width, cfg.size.width));
  caps.maxHeight = static_cast<int>(std::max(sizes.max.height, cfg.size.height));
  caps.triggerModes = {TriggerMode::FreeRun};
  return {};
}

void LibcameraSource::Impl::readControls() {
  const lc::ControlInfoMap& controls = camera->controls();
  if (auto it = controls.find(&lc::controls::ExposureTime); it != controls.end())
    caps.exposureUs = {static_cast<double>(it->second.min().get<int32_t>()),
                       static_cast<double>(it->second.max().get<int32_t>())};
  if (auto it = controls.find(&lc::controls::AnalogueGain); it != controls.end())
    caps.gainDb = {linearGainToDb(it->second.min().get<float>()), linearGainToDb(it->second.max().get<float>())};
  if (auto it = controls.find(&lc::controls::FrameDurationLimits); it != controls.end()) {
    const int64_t minUs = it->second.min().get<int64_t>();
    const int64_t maxUs = it->second.max().get<int64_t>();
    if (minUs > 0 && maxUs > 0) caps.frameRate = {1e6 / static_cast<double>(maxUs), 1e6 / static_cast<double>(minUs)};
  }
}

LibcameraSource::~LibcameraSource() {
  stop();
  if (impl_->camera) {
    impl_->camera->requestCompleted.disconnect(impl_.get());
    impl_->camera->disconnected.disconnect(impl_.get());
    if (impl_->acquired) impl_->camera->release();
  }
}

SourceInfo LibcameraSource::info() const {
  std::lock_guard lock(impl_->infoMutex);
  return impl_->info;
}

SourceCapabilities LibcameraSource::capabilities() const { return impl_->caps; }
bool LibcameraSource::running() const { return impl_->running.load(); }

SourceStats LibcameraSource::stats() const {
  std::lock_guard lock(impl_->statsMutex);
  return impl_->stats;
}

Status LibcameraSource::setExposureUs(double us) {
  Impl& d = *impl_;
  const Range r = d.caps.exposureUs;
  if (r.max <= 0.0) return fail(d.info.uri + ": exposure cannot be set (the camera has no ExposureTime control)");
  FLAME_TRY(checkInRange(d.info.uri, "exposure", us, r, "µs"));
  std::lock_guard lock(d.controlsMutex);
  d.pendingExposure = static_cast<int32_t>(std::lround(us));
  return {};
}

Status LibcameraSource::setGainDb(double db) {
  Impl& d = *impl_;
  const Range r = d.caps.gainDb;
  if (r.max <= r.min) return fail(d.info.uri + ": gain cannot be set (the camera has no AnalogueGain control)");
  FLAME_TRY(checkInRange(d.info.uri, "gain", db, r, "dB"));
  std::lock_guard lock(d.controlsMutex);
  d.pendingGain = static_cast<float>(dbToLinearGain(db));
  return {};
}

Status LibcameraSource::setFrameRate(double fps) {
  Impl& d = *impl_;
  if (running()) return fail(d.info.uri + ": the frame rate cannot be changed while streaming");
  const Range r = d.caps.frameRate;
  if (r.max <= 0.0)
    return fail(d.info.uri + ": the frame rate cannot be set (the camera has no FrameDurationLimits control)");
  FLAME_TRY(checkInRange(d.info.uri, "frame rate", fps, r, "fps"));
  d.frameDurationUs = std::llround(1e6 / fps);
  std::lock_guard lock(d.infoMutex);
  d.info.fps = 1e6 / static_cast<double>(*d.frameDurationUs);
  return {};
}

Status LibcameraSource::setPixelFormat(std::string_view name) {
  Impl& d = *impl_;
  if (std::find(d.offered.begin(), d.offered.end(), name) == d.offered.end()) {
    std::string all;
    for (const auto& f : d.offered) all += (all.empty() ? "" : ", ") + f;
    return fail(d.info.uri + ": pixel format '" + std::string(name) + "' is not offered (the camera has: " + all + ")");
  }
  if (running()) return fail(d.info.uri + ": the pixel format cannot be changed while streaming");
  return d.configure(std::string(name));
}

Result<std::vector<Feature>> LibcameraSource::features() const {
  Impl& d = *impl_;
  std::lock_guard lock(d.controlsMutex);
  lc::ControlList current = d.lastMetadata;  // what the camera reports, else what was queued
  addMissing(current, d.queuedFeatures);
  return libcameraFeatures(d.camera->controls(), current);
}

Result<Feature> LibcameraSource::setFeature(std::string_view name, std::string_view value) {
  Impl& d = *impl_;
  std::unique_lock lock(d.controlsMutex);
  lc::ControlList current = d.lastMetadata;
  addMissing(current, d.queuedFeatures);
  lc::ControlList write(d.camera->controls());
  auto f = libcameraControlWrite(d.camera->controls(), current, name, value, d.info.uri, write);
  if (!f) return f;
  for (const auto& [id, v] : write) d.pendingFeatures.set(id, v);
  for (const auto& [id, v] : write) d.queuedFeatures.set(id, v);
  const uint64_t generation = ++d.writeGeneration;
  if (!d.running) return f;  // start() queues it with the first requests
  // Read back: the value the metadata of the first request that carried it reports (up to 1 s).
  if (!d.metadataCv.wait_for(lock, std::chrono::seconds(1), [&] { return d.completedGeneration >= generation; }))
    return f;  // not back yet: the value queued
  lc::ControlList reported = d.lastMetadata;
  addMissing(reported, d.queuedFeatures);
  for (const Feature& g : libcameraFeatures(d.camera->controls(), reported))
    if (g.name == f->name) return g;
  return f;
}

void LibcameraSource::Impl::unmapAll() {
  for (auto& [buffer, m] : mappings)
    if (m.base) ::munmap(m.base, m.length);
  mappings.clear();
  requests.clear();
  if (allocator && stream) allocator->free(stream);
  allocator.reset();
}

Status LibcameraSource::start(FrameHandler onFrame, EndHandler onEnd) {
  Impl& d = *impl_;
  if (d.running) return fail(d.info.uri + ": already streaming");
  if (d.thread.joinable()) d.thread.join();
  const SourceInfo now = info();
  if (!d.pool || d.pool->width() != now.width || d.pool->height() != now.height) {
    if (d.pool && d.pool->available() != d.pool->capacity())
      return fail(d.info.uri +
                  ": frames of the previous stream are still held; release them before changing the format");
    d.pool = std::make_unique<FramePool>(d.options.poolSize, now.width, now.height);
  }
  d.allocator = std::make_unique<lc::FrameBufferAllocator>(d.camera);
  if (d.allocator->allocate(d.stream) < 0) {
    d.allocator.reset();
    return fail(d.info.uri + ": cannot allocate frame buffers");
  }
  for (const auto& buffer : d.allocator->buffers(d.stream)) {
    const lc::FrameBuffer::Plane& plane = buffer->planes().at(0);
    // Offsets into a dmabuf need not be page aligned: map from 0 and step in.
    const std::size_t length = static_cast<std::size_t>(plane.offset) + plane.length;
    void* base = ::mmap(nullptr, length, PROT_READ, MAP_SHARED, plane.fd.get(), 0);
    if (base == MAP_FAILED) {
      const int e = errno;
      d.unmapAll();
      return fail(d.info.uri + ": cannot map a frame buffer: " + std::strerror(e));
    }
    d.mappings[buffer.get()] = {base, length, static_cast<const uint8_t*>(base) + plane.offset, plane.length};
    std::unique_ptr<lc::Request> request = d.camera->createRequest();
    if (!request || request->addBuffer(d.stream, buffer.get()) != 0) {
      d.unmapAll();
      return fail(d.info.uri + ": cannot create a capture request");
    }
    d.requests.push_back(std::move(request));
  }
  lc::ControlList startControls(d.camera->controls());
  {
    std::lock_guard lock(d.controlsMutex);
    if (d.pendingExposure) startControls.set(lc::controls::ExposureTime, *d.pendingExposure);
    if (d.pendingGain) startControls.set(lc::controls::AnalogueGain, *d.pendingGain);
    d.pendingExposure.reset();
    d.pendingGain.reset();
    addMissing(startControls, d.pendingFeatures);
    d.pendingFeatures.clear();
    d.completedGeneration = d.writeGeneration;  // what start() carries is in force from the first frame
    d.carrying.clear();
  }
  if (d.frameDurationUs) startControls.set(lc::controls::FrameDurationLimits, {*d.frameDurationUs, *d.frameDurationUs});
  {
    std::lock_guard lock(d.statsMutex);
    d.stats = {};
  }
  {
    std::lock_guard lock(d.queueMutex);
    d.completed.clear();
    d.disconnected = false;
  }
  d.sequence.reset();
  d.onFrame = std::move(onFrame);
  d.onEnd = std::move(onEnd);
  if (int r = d.camera->start(&startControls); r != 0) {
    d.unmapAll();
    return fail(d.info.uri + ": cannot start the camera: " + std::strerror(-r));
  }
  for (auto& request : d.requests) {
    if (int r = d.camera->queueRequest(request.get()); r != 0) {
      d.camera->stop();
      d.unmapAll();
      return fail(d.info.uri + ": cannot queue a request: " + std::strerror(-r));
    }
  }
  d.stopRequested = false;
  d.running = true;
  d.thread = std::thread([&d] { d.run(); });
  return {};
}

void LibcameraSource::stop() {
  Impl& d = *impl_;
  if (!d.thread.joinable() && d.requests.empty()) return;
  d.stopRequested = true;
  {
    std::lock_guard lock(d.queueMutex);
    d.queueCv.notify_one();
  }
  if (d.thread.joinable()) d.thread.join();
  // Completes every queued request as cancelled, on this thread, before returning.
  d.camera->stop();
  {
    std::lock_guard lock(d.queueMutex);
    d.completed.clear();
  }
  d.running = false;
  d.unmapAll();
}

void LibcameraSource::Impl::run() {
  while (true) {
    lc::Request* request = nullptr;
    {
      std::unique_lock lock(queueMutex);
      queueCv.wait(lock, [&] { return stopRequested || disconnected || !completed.empty(); });
      if (stopRequested) break;
      if (disconnected) {
        lock.unlock();
        running = false;
        if (onEnd) onEnd(fail(info.uri + ": the camera was disconnected"));
        return;
      }
      request = completed.front();
      completed.pop_front();
    }
    if (request->status() == lc::Request::RequestCancelled) continue;
    process(request);
    request->reuse(lc::Request::ReuseBuffers);
    {
      std::lock_guard lock(controlsMutex);
      if (pendingExposure) request->controls().set(lc::controls::ExposureTime, *pendingExposure);
      if (pendingGain) request->controls().set(lc::controls::AnalogueGain, *pendingGain);
      pendingExposure.reset();
      pendingGain.reset();
      if (!pendingFeatures.empty()) {
        addMissing(request->controls(), pendingFeatures);
        pendingFeatures.clear();
        carrying[request] = writeGeneration;
      }
    }
    if (int r = camera->queueRequest(request); r != 0 && !stopRequested) {
      running = false;
      if (onEnd) onEnd(fail(info.uri + ": cannot requeue a request: " + std::strerror(-r)));
      return;
    }
  }
  running = false;
}

void LibcameraSource::Impl::process(lc::Request* request) {
  lc::FrameBuffer* buffer = request->findBuffer(stream);
  if (!buffer) return;
  const lc::FrameMetadata& meta = buffer->metadata();
  const SequenceCounter::Step step = sequence.next(meta.sequence);
  const uint64_t gap = step.gap;

  FrameRef frame = pool->acquire();
  if (!frame) {
    std::lock_guard lock(statsMutex);
    stats.droppedTransport += gap;
    ++stats.droppedPipeline;
    return;
  }
  const Mapping& m = mappings.at(buffer);
  const std::size_t used = meta.planes().empty() ? 0 : std::min<std::size_t>(meta.planes()[0].bytesused, m.size);
  auto r = unpackFrame(*layout, m.data, used, frame->width(), frame->height(), stride, frame->image);
  FrameInfo& fi = frame->info;
  fi.frameId = step.id;
  const lc::ControlList& md = request->metadata();
  {
    std::lock_guard lock(controlsMutex);
    lastMetadata = md;
    if (auto it = carrying.find(request); it != carrying.end()) {
      completedGeneration = std::max(completedGeneration, it->second);
      carrying.erase(it);
      metadataCv.notify_all();
    }
  }
  fi.deviceTimestampNs =
      static_cast<int64_t>(md.get(lc::controls::SensorTimestamp).value_or(static_cast<int64_t>(meta.timestamp)));
  fi.hostTimestampNs = hostTimeNs();
  fi.exposureUs = md.get(lc::controls::ExposureTime).value_or(0);
  fi.gainDb = linearGainToDb(md.get(lc::controls::AnalogueGain).value_or(1.0f));
  fi.bitDepth = layout->bitDepth;
  fi.status = !r.ok()                                                          ? FrameStatus::Corrupt
              : meta.status != lc::FrameMetadata::FrameSuccess || !r->complete ? FrameStatus::Incomplete
                                                                               : FrameStatus::Complete;
  {
    std::lock_guard lock(infoMutex);
    info.exposureUs = fi.exposureUs;
    info.gainDb = fi.gainDb;
  }
  {
    std::lock_guard lock(statsMutex);
    stats.droppedTransport += gap;
    ++stats.received;
    if (fi.status != FrameStatus::Complete) ++stats.incomplete;
  }
  if (onFrame) onFrame(std::move(frame));
}

}  // namespace flame::capture
