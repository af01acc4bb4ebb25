// FakeV4l2Device: models the videobuf2 queue rules (EBUSY, EAGAIN, EINVAL) closely enough to test V4l2Source.
#include "FakeV4l2Device.h"

#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "capture/formats/PixelFormat.h"

namespace flame::capture::test {

namespace {
constexpr uint32_t kOffsetUnit = 1u << 20;  // mmap cookie spacing, as drivers space theirs
}

void FakeV4l2Device::addCamera(const std::string& path, FakeCameraConfig config) {
  std::lock_guard lock(mutex_);
  Camera c;
  c.config = std::move(config);
  c.fmt.width = c.config.width;
  c.fmt.height = c.config.height;
  c.fmt.pixelformat = c.config.current ? c.config.current : c.config.formats.at(0);
  c.crop = {0, 0, c.config.width, c.config.height};
  computeFormat(c, c.fmt);
  if (c.config.hasExposure) {
    c.controls[V4L2_CID_EXPOSURE_ABSOLUTE] = 100;
    c.controls[V4L2_CID_EXPOSURE_AUTO] = V4L2_EXPOSURE_APERTURE_PRIORITY;
  }
  if (c.config.hasGain) c.controls[V4L2_CID_GAIN] = 0;
  cameras_[path] = std::move(c);
}

void FakeV4l2Device::computeFormat(Camera& c, v4l2_pix_format& f) const {
  if (std::find(c.config.formats.begin(), c.config.formats.end(), f.pixelformat) == c.config.formats.end())
    f.pixelformat = c.config.formats.at(0);  // drivers substitute, they do not refuse
  f.width = c.crop.width;                    // the sensor window, read out unscaled
  f.height = c.crop.height;
  f.field = V4L2_FIELD_NONE;
  const PixelFormat* pf = findPixelFormatByFourcc(f.pixelformat);
  const uint32_t row = pf ? static_cast<uint32_t>(pf->minRowBytes(static_cast<int>(f.width))) : f.width * 2;
  f.bytesperline = row + c.config.rowPadding;
  f.sizeimage = f.bytesperline * f.height;
}

int FakeV4l2Device::fail(int e) {
  errno = e;
  return -1;
}

FakeV4l2Device::Camera* FakeV4l2Device::cameraOf(int fd) {
  auto it = fds_.find(fd);
  if (it == fds_.end()) return nullptr;
  return &cameras_.at(it->second);
}

int FakeV4l2Device::open(const std::string& path, int) {
  std::lock_guard lock(mutex_);
  auto it = cameras_.find(path);
  if (it == cameras_.end()) return fail(ENOENT);
  if (it->second.gone) return fail(ENODEV);
  const int fd = nextFd_++;
  fds_[fd] = path;
  return fd;
}

int FakeV4l2Device::close(int fd) {
  std::lock_guard lock(mutex_);
  if (!fds_.erase(fd)) return fail(EBADF);
  return 0;
}

int FakeV4l2Device::ioctl(int fd, unsigned long request, void* arg) {
  std::lock_guard lock(mutex_);
  Camera* c = cameraOf(fd);
  if (!c) return fail(EBADF);
  const int r = handle(*c, request, arg);
  if (r == -1 && errno == EAGAIN) ++eagain_;
  return r;
}

int FakeV4l2Device::handle(Camera& c, unsigned long request, void* arg) {
  if (c.gone && request != VIDIOC_STREAMOFF && request != VIDIOC_REQBUFS) return fail(ENODEV);
  switch (request) {
    case VIDIOC_QUERYCAP: {
      auto* cap = static_cast<v4l2_capability*>(arg);
      *cap = {};
      std::strncpy(reinterpret_cast<char*>(cap->driver), "fakev4l2", sizeof cap->driver - 1);
      std::strncpy(reinterpret_cast<char*>(cap->card), c.config.card.c_str(), sizeof cap->card - 1);
      std::strncpy(reinterpret_cast<char*>(cap->bus_info), "platform:fake", sizeof cap->bus_info - 1);
      cap->device_caps = (c.config.capture ? V4L2_CAP_VIDEO_CAPTURE : V4L2_CAP_META_CAPTURE) | V4L2_CAP_STREAMING;
      cap->capabilities = cap->device_caps | V4L2_CAP_DEVICE_CAPS;
      return 0;
    }
    case VIDIOC_ENUM_FMT: {
      auto* d = static_cast<v4l2_fmtdesc*>(arg);
      if (d->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || d->index >= c.config.formats.size()) return fail(EINVAL);
      d->pixelformat = c.config.formats[d->index];
      return 0;
    }
    case VIDIOC_G_FMT: {
      auto* f = static_cast<v4l2_format*>(arg);
      if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return fail(EINVAL);
      f->fmt.pix = c.fmt;
      return 0;
    }
    case VIDIOC_S_FMT: {
      auto* f = static_cast<v4l2_format*>(arg);
      if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return fail(EINVAL);
      // videobuf2: the format is locked while buffers exist (vb2_is_busy).
      if (c.streaming || !c.buffers.empty()) return fail(EBUSY);
      computeFormat(c, f->fmt.pix);
      c.fmt = f->fmt.pix;
      return 0;
    }
    case VIDIOC_G_SELECTION:
    case VIDIOC_S_SELECTION: {
      auto* sel = static_cast<v4l2_selection*>(arg);
      if (!c.config.canCrop) return fail(ENOTTY);
      if (sel->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return fail(EINVAL);
      const v4l2_rect bounds{0, 0, c.config.width, c.config.height};
      if (request == VIDIOC_G_SELECTION) {
        if (sel->target == V4L2_SEL_TGT_CROP)
          sel->r = c.crop;
        else if (sel->target == V4L2_SEL_TGT_CROP_BOUNDS || sel->target == V4L2_SEL_TGT_CROP_DEFAULT)
          sel->r = bounds;
        else
          return fail(EINVAL);
        return 0;
      }
      if (sel->target != V4L2_SEL_TGT_CROP) return fail(EINVAL);
      if (c.streaming || !c.buffers.empty()) return fail(EBUSY);
      // Drivers adjust rather than refuse: align to 2 pixels and clamp into the sensor.
      v4l2_rect r = sel->r;
      r.width = std::clamp<uint32_t>(r.width & ~1u, 2, bounds.width);
      r.height = std::clamp<uint32_t>(r.height & ~1u, 2, bounds.height);
      r.left = std::clamp<int32_t>(r.left & ~1, 0, static_cast<int32_t>(bounds.width - r.width));
      r.top = std::clamp<int32_t>(r.top & ~1, 0, static_cast<int32_t>(bounds.height - r.height));
      c.crop = sel->r = r;
      computeFormat(c, c.fmt);
      return 0;
    }
    case VIDIOC_ENUM_FRAMESIZES: {
      auto* s = static_cast<v4l2_frmsizeenum*>(arg);
      if (s->index != 0) return fail(EINVAL);
      s->type = V4L2_FRMSIZE_TYPE_DISCRETE;
      s->discrete = {c.config.width, c.config.height};
      return 0;
    }
    case VIDIOC_ENUM_FRAMEINTERVALS: {
      auto* iv = static_cast<v4l2_frmivalenum*>(arg);
      if (iv->index >= c.config.rates.size() || iv->width != c.fmt.width || iv->height != c.fmt.height)
        return fail(EINVAL);
      iv->type = V4L2_FRMIVAL_TYPE_DISCRETE;
      iv->discrete = {1, c.config.rates[iv->index]};
      return 0;
    }
    case VIDIOC_G_PARM:
    case VIDIOC_S_PARM: {
      auto* p = static_cast<v4l2_streamparm*>(arg);
      if (p->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return fail(EINVAL);
      if (request == VIDIOC_S_PARM) {
        if (c.streaming) return fail(EBUSY);
        const v4l2_fract want = p->parm.capture.timeperframe;
        if (want.numerator == 0 || want.denominator == 0) return fail(EINVAL);
        // Like UVC: the nearest rate the camera has.
        const double fps = static_cast<double>(want.denominator) / want.numerator;
        uint32_t best = c.config.rates.at(0);
        for (uint32_t r : c.config.rates)
          if (std::abs(r - fps) < std::abs(best - fps)) best = r;
        c.interval = {1, best};
      }
      p->parm.capture = {};
      p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
      p->parm.capture.timeperframe = c.interval;
      return 0;
    }
    case VIDIOC_QUERYCTRL: {
      auto* q = static_cast<v4l2_queryctrl*>(arg);
      if (q->id & V4L2_CTRL_FLAG_NEXT_CTRL) {
        // As the kernel: the control with the next larger id (ids are in class order).
        auto next = c.controls.upper_bound(q->id & ~(V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND));
        if (next == c.controls.end()) return fail(EINVAL);
        q->id = next->first;
      }
      if (!c.controls.count(q->id)) return fail(EINVAL);
      const uint32_t id = q->id;
      *q = {};
      q->id = id;
      if (id == V4L2_CID_EXPOSURE_ABSOLUTE)
        *q = {id, V4L2_CTRL_TYPE_INTEGER, "Exposure, Absolute", 1, 10000, 1, 100, 0, {}};
      if (id == V4L2_CID_EXPOSURE_AUTO) *q = {id, V4L2_CTRL_TYPE_MENU, "Auto Exposure", 0, 3, 1, 3, 0, {}};
      if (id == V4L2_CID_GAIN) *q = {id, V4L2_CTRL_TYPE_INTEGER, "Gain", 0, 100, 1, 0, 0, {}};
      return 0;
    }
    case VIDIOC_QUERYMENU: {
      auto* m = static_cast<v4l2_querymenu*>(arg);
      static const char* const kExposureAuto[] = {"Auto Mode", "Manual Mode", "Shutter Priority Mode",
                                                  "Aperture Priority Mode"};
      if (m->id != V4L2_CID_EXPOSURE_AUTO || !c.controls.count(m->id) || m->index > 3) return fail(EINVAL);
      std::snprintf(reinterpret_cast<char*>(m->name), sizeof m->name, "%s", kExposureAuto[m->index]);
      return 0;
    }
    case VIDIOC_G_CTRL:
    case VIDIOC_S_CTRL: {
      auto* v = static_cast<v4l2_control*>(arg);
      auto it = c.controls.find(v->id);
      if (it == c.controls.end()) return fail(EINVAL);
      if (request == VIDIOC_G_CTRL) {
        v->value = it->second;
        return 0;
      }
      const int32_t max = v->id == V4L2_CID_EXPOSURE_ABSOLUTE ? 10000 : v->id == V4L2_CID_GAIN ? 100 : 3;
      const int32_t min = v->id == V4L2_CID_EXPOSURE_ABSOLUTE ? 1 : 0;
      if (v->value < min || v->value > max) return fail(ERANGE);
      it->second = v->value;
      return 0;
    }
    case VIDIOC_REQBUFS: {
      auto* r = static_cast<v4l2_requestbuffers*>(arg);
      if (r->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || r->memory != V4L2_MEMORY_MMAP) return fail(EINVAL);
      if (c.streaming) return fail(EBUSY);
      for (const Buffer& b : c.buffers)
        if (b.mapped) return fail(EBUSY);  // buffers still mapped cannot be freed
      c.buffers.clear();
      c.queued.clear();
      c.done.clear();
      const uint32_t n = std::min<uint32_t>(r->count, 32);
      c.buffers.resize(n);
      for (uint32_t i = 0; i < n; ++i) {
        c.buffers[i].memory.assign(c.fmt.sizeimage, 0);
        c.buffers[i].meta.index = i;
        c.buffers[i].meta.length = c.fmt.sizeimage;
        c.buffers[i].meta.m.offset = i * kOffsetUnit;
      }
      r->count = n;
      return 0;
    }
    case VIDIOC_QUERYBUF: {
      auto* b = static_cast<v4l2_buffer*>(arg);
      if (b->index >= c.buffers.size()) return fail(EINVAL);
      *b = c.buffers[b->index].meta;
      b->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      b->memory = V4L2_MEMORY_MMAP;
      return 0;
    }
    case VIDIOC_QBUF: {
      auto* b = static_cast<v4l2_buffer*>(arg);
      if (b->index >= c.buffers.size() || b->memory != V4L2_MEMORY_MMAP) return fail(EINVAL);
      Buffer& buf = c.buffers[b->index];
      if (buf.state != Buffer::Dequeued) return fail(EINVAL);
      buf.state = Buffer::Queued;
      c.queued.push_back(b->index);
      cv_.notify_all();
      return 0;
    }
    case VIDIOC_DQBUF: {
      auto* b = static_cast<v4l2_buffer*>(arg);
      if (!c.streaming) return fail(EINVAL);
      if (c.done.empty()) return fail(EAGAIN);  // every fd here is O_NONBLOCK
      const uint32_t i = c.done.front();
      c.done.pop_front();
      c.buffers[i].state = Buffer::Dequeued;
      *b = c.buffers[i].meta;
      b->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      b->memory = V4L2_MEMORY_MMAP;
      return 0;
    }
    case VIDIOC_STREAMON:
      if (c.buffers.empty()) return fail(EINVAL);
      c.streaming = true;
      return 0;
    case VIDIOC_STREAMOFF:
      c.streaming = false;
      for (Buffer& b : c.buffers) b.state = Buffer::Dequeued;
      c.queued.clear();
      c.done.clear();
      return 0;
    default:
      return fail(ENOTTY);
  }
}

void* FakeV4l2Device::mmap(std::size_t length, int, int, int fd, off_t offset) {
  std::lock_guard lock(mutex_);
  Camera* c = cameraOf(fd);
  if (!c) return fail(EBADF), MAP_FAILED;
  const auto i = static_cast<std::size_t>(offset / kOffsetUnit);
  if (offset % kOffsetUnit != 0 || i >= c->buffers.size() || length > c->buffers[i].memory.size())
    return fail(EINVAL), MAP_FAILED;
  ++c->buffers[i].mapped;
  return c->buffers[i].memory.data();
}

int FakeV4l2Device::munmap(void* addr, std::size_t) {
  std::lock_guard lock(mutex_);
  for (auto& [path, c] : cameras_)
    for (Buffer& b : c.buffers)
      if (b.memory.data() == addr && b.mapped > 0) {
        --b.mapped;
        return 0;
      }
  return fail(EINVAL);
}

int FakeV4l2Device::poll(struct pollfd* fds, nfds_t count, int timeoutMs) {
  std::unique_lock lock(mutex_);
  if (count != 1) return fail(EINVAL);
  Camera* c = cameraOf(fds[0].fd);
  if (!c) {
    fds[0].revents = POLLNVAL;
    return 1;
  }
  auto ready = [&] { return c->gone || !c->streaming || !c->done.empty() || c->spurious > 0; };
  cv_.wait_for(lock, std::chrono::milliseconds(timeoutMs), ready);
  fds[0].revents = 0;
  if (c->gone || !c->streaming)
    fds[0].revents = POLLERR;  // as vb2 does without streaming
  else if (!c->done.empty())
    fds[0].revents = POLLIN | POLLRDNORM;
  else if (c->spurious > 0) {
    --c->spurious;
    fds[0].revents = POLLIN | POLLRDNORM;
  }
  return fds[0].revents ? 1 : 0;
}

std::vector<std::string> FakeV4l2Device::deviceNodes() {
  std::lock_guard lock(mutex_);
  std::vector<std::string> nodes;
  for (const auto& [path, c] : cameras_) nodes.push_back(path);
  return nodes;
}

bool FakeV4l2Device::produce(const std::string& path, const FakeFrame& frame) {
  std::lock_guard lock(mutex_);
  Camera& c = cameras_.at(path);
  c.sequence += frame.skip;
  const uint32_t seq = c.sequence++;
  if (!c.streaming || c.queued.empty()) return false;
  const uint32_t i = c.queued.front();
  c.queued.pop_front();
  Buffer& b = c.buffers[i];
  const std::size_t n = std::min(frame.bytes.size(), b.memory.size());
  std::copy_n(frame.bytes.begin(), n, b.memory.begin());
  b.meta.bytesused = static_cast<uint32_t>(n);
  b.meta.flags = frame.flags | V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
  b.meta.sequence = seq;
  b.meta.field = V4L2_FIELD_NONE;
  b.meta.timestamp = {static_cast<time_t>(1000 + seq / 30), static_cast<suseconds_t>(seq % 30 * 33333)};
  b.state = Buffer::Done;
  c.done.push_back(i);
  cv_.notify_all();
  return true;
}

bool FakeV4l2Device::waitQueued(const std::string& path, std::size_t n, int timeoutMs) {
  std::unique_lock lock(mutex_);
  Camera& c = cameras_.at(path);
  return cv_.wait_for(lock, std::chrono::milliseconds(timeoutMs), [&] { return c.queued.size() >= n; });
}

void FakeV4l2Device::disconnect(const std::string& path) {
  std::lock_guard lock(mutex_);
  cameras_.at(path).gone = true;
  cv_.notify_all();
}

void FakeV4l2Device::spuriousWakeups(const std::string& path, int n) {
  std::lock_guard lock(mutex_);
  cameras_.at(path).spurious += n;
  cv_.notify_all();
}

int32_t FakeV4l2Device::control(const std::string& path, uint32_t id) {
  std::lock_guard lock(mutex_);
  return cameras_.at(path).controls.at(id);
}

v4l2_pix_format FakeV4l2Device::format(const std::string& path) {
  std::lock_guard lock(mutex_);
  return cameras_.at(path).fmt;
}

v4l2_rect FakeV4l2Device::crop(const std::string& path) {
  std::lock_guard lock(mutex_);
  return cameras_.at(path).crop;
}

bool FakeV4l2Device::streaming(const std::string& path) {
  std::lock_guard lock(mutex_);
  return cameras_.at(path).streaming;
}

std::size_t FakeV4l2Device::mappedBuffers(const std::string& path) {
  std::lock_guard lock(mutex_);
  std::size_t n = 0;
  for (const Buffer& b : cameras_.at(path).buffers) n += b.mapped > 0;
  return n;
}

std::size_t FakeV4l2Device::allocatedBuffers(const std::string& path) {
  std::lock_guard lock(mutex_);
  return cameras_.at(path).buffers.size();
}

int FakeV4l2Device::eagainCount() const {
  std::lock_guard lock(mutex_);
  return eagain_;
}

int FakeV4l2Device::openCount() const {
  std::lock_guard lock(mutex_);
  return static_cast<int>(fds_.size());
}

std::vector<uint8_t> encodeFrame(uint32_t code, const std::vector<uint16_t>& pixels, uint32_t width, uint32_t height,
                                 uint32_t bytesPerLine) {
  std::vector<uint8_t> out(static_cast<std::size_t>(bytesPerLine) * height, 0);
  for (uint32_t y = 0; y < height; ++y) {
    uint8_t* row = out.data() + static_cast<std::size_t>(y) * bytesPerLine;
    for (uint32_t x = 0; x < width; ++x) {
      const uint16_t v = pixels[static_cast<std::size_t>(y) * width + x];
      if (code == fourcc::Y12) {
        row[2 * x] = static_cast<uint8_t>(v & 0xFF);
        row[2 * x + 1] = static_cast<uint8_t>(v >> 8);
      } else {  // Y12P: high bytes of the pair, then both low nibbles
        uint8_t* g = row + x / 2 * 3;
        g[x % 2] = static_cast<uint8_t>(v >> 4);
        g[2] = static_cast<uint8_t>(x % 2 ? (g[2] & 0x0F) | (v & 0x0F) << 4 : (g[2] & 0xF0) | (v & 0x0F));
      }
    }
  }
  return out;
}

}  // namespace flame::capture::test
