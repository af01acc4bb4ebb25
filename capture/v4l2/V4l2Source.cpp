// V4l2Source: format negotiation, controls, and the mmap streaming loop of the V4L2 backend.
#include "capture/v4l2/V4l2Source.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <sstream>

#include "capture/BackendSupport.h"
#include "capture/v4l2/V4l2Controls.h"

namespace flame::capture {

namespace {

// The order in which open() picks a format when the driver's current one is not supported: the
// studio wants 12 bits; 16-bit containers before packed ones since they cost nothing to unpack.
constexpr uint32_t kPreference[] = {fourcc::Y12, fourcc::Y12P, fourcc::Y16, fourcc::Y10, fourcc::Y10P, fourcc::GREY};

std::string errnoText(int e) { return std::strerror(e); }

std::string cString(const uint8_t* text, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(text), strnlen(reinterpret_cast<const char*>(text), size));
}

}  // namespace

Result<std::unique_ptr<V4l2Source>> V4l2Source::open(const std::string& pathIn, const SourceOptions& options,
                                                     std::shared_ptr<V4l2Device> device) {
  std::string path = pathIn;
  if (!path.empty() && std::all_of(path.begin(), path.end(), [](char c) { return c >= '0' && c <= '9'; }))
    path = "/dev/video" + path;
  const std::string uri = "v4l2:" + path;
  if (path.empty()) return fail("v4l2: no device given (expected v4l2:/dev/videoN)");
  if (options.poolSize < 2) return fail(uri + ": the frame pool needs at least 2 buffers");

  std::unique_ptr<V4l2Source> s(new V4l2Source());
  s->device_ = std::move(device);
  s->options_ = options;
  s->path_ = path;
  s->info_.uri = uri;
  s->info_.backend = "v4l2";
  s->info_.deviceId = path;
  s->fd_ = s->device_->open(path, O_RDWR | O_NONBLOCK);
  if (s->fd_ < 0) return fail(uri + ": cannot open: " + errnoText(errno));

  v4l2_capability cap{};
  FLAME_TRY(s->ioctlStatus(VIDIOC_QUERYCAP, &cap, "VIDIOC_QUERYCAP"));
  const uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) return fail(uri + ": not a video capture device");
  if (!(caps & V4L2_CAP_STREAMING)) return fail(uri + ": the driver does not support mmap streaming");
  s->info_.model = cString(cap.card, sizeof cap.card);
  s->info_.serial = cString(cap.bus_info, sizeof cap.bus_info);

  FLAME_TRY(s->negotiateFormat());
  s->readControls();
  s->readFrameRate();
  return s;
}

std::vector<DeviceDescription> V4l2Source::list(std::vector<std::string>* notes,
                                                const std::shared_ptr<V4l2Device>& device) {
  std::vector<DeviceDescription> found;
  const auto nodes = device->deviceNodes();
  for (const std::string& node : nodes) {
    const int fd = device->open(node, O_RDWR | O_NONBLOCK);
    if (fd < 0) {
      if (notes) notes->push_back("v4l2: " + node + ": cannot open: " + errnoText(errno));
      continue;
    }
    v4l2_capability cap{};
    if (device->ioctl(fd, VIDIOC_QUERYCAP, &cap) == 0) {
      const uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
      // Metadata and output nodes of the same camera are skipped silently: they are not cameras.
      if ((caps & V4L2_CAP_VIDEO_CAPTURE) && (caps & V4L2_CAP_STREAMING)) {
        std::string supported, other;
        for (uint32_t i = 0;; ++i) {
          v4l2_fmtdesc d{};
          d.index = i;
          d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
          if (device->ioctl(fd, VIDIOC_ENUM_FMT, &d) != 0) break;
          std::string& into = findPixelFormatByFourcc(d.pixelformat) ? supported : other;
          into += (into.empty() ? "" : ", ") + fourccToString(d.pixelformat);
        }
        const std::string card = cString(cap.card, sizeof cap.card);
        if (supported.empty()) {
          if (notes)
            notes->push_back("v4l2: " + node + " (" + card + ") offers no supported pixel format (" + other + ")");
        } else {
          found.push_back({"v4l2:" + node, "v4l2", card, cString(cap.bus_info, sizeof cap.bus_info),
                           cString(cap.driver, sizeof cap.driver) + " " + card + " (" + supported + ")"});
        }
      }
    }
    device->close(fd);
  }
  if (found.empty() && notes)
    notes->push_back(nodes.empty() ? "v4l2: no /dev/video* devices found" : "v4l2: no usable capture devices found");
  return found;
}

V4l2Source::~V4l2Source() {
  stop();
  if (fd_ >= 0) device_->close(fd_);
  // The pool must outlive every FrameRef; a consumer holding one past the source is a bug upstream.
}

Status V4l2Source::ioctlStatus(unsigned long request, void* arg, const char* name) const {
  if (device_->ioctl(fd_, request, arg) == 0) return {};
  return fail(info_.uri + ": " + name + " failed: " + errnoText(errno));
}

Status V4l2Source::negotiateFormat() {
  for (uint32_t i = 0;; ++i) {
    v4l2_fmtdesc d{};
    d.index = i;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (device_->ioctl(fd_, VIDIOC_ENUM_FMT, &d) != 0) break;
    if (findPixelFormatByFourcc(d.pixelformat)) offered_.push_back(d.pixelformat);
  }
  if (offered_.empty())
    return fail(info_.uri + ": the device offers no supported pixel format (GREY, Y10, Y12, Y16, Y10P, Y12P)");
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  FLAME_TRY(ioctlStatus(VIDIOC_G_FMT, &fmt, "VIDIOC_G_FMT"));
  if (!findPixelFormatByFourcc(fmt.fmt.pix.pixelformat) ||
      std::find(offered_.begin(), offered_.end(), fmt.fmt.pix.pixelformat) == offered_.end()) {
    for (uint32_t want : kPreference) {
      if (std::find(offered_.begin(), offered_.end(), want) == offered_.end()) continue;
      FLAME_TRY(setPixelFormat(findPixelFormatByFourcc(want)->name));
      break;
    }
  } else {
    FLAME_TRY(readFormat());
  }
  // The largest frame size of the chosen format bounds the ROI.
  for (uint32_t i = 0;; ++i) {
    v4l2_frmsizeenum fs{};
    fs.index = i;
    fs.pixel_format = format_->fourcc;
    if (device_->ioctl(fd_, VIDIOC_ENUM_FRAMESIZES, &fs) != 0) break;
    if (fs.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
      caps_.maxWidth = std::max<int>(caps_.maxWidth, static_cast<int>(fs.discrete.width));
      caps_.maxHeight = std::max<int>(caps_.maxHeight, static_cast<int>(fs.discrete.height));
    } else {
      caps_.maxWidth = static_cast<int>(fs.stepwise.max_width);
      caps_.maxHeight = static_cast<int>(fs.stepwise.max_height);
      caps_.roiStepX = static_cast<int>(std::max(1u, fs.stepwise.step_width));
      caps_.roiStepY = static_cast<int>(std::max(1u, fs.stepwise.step_height));
      break;
    }
  }
  if (caps_.maxWidth == 0) {
    caps_.maxWidth = info_.width;
    caps_.maxHeight = info_.height;
  }
  for (uint32_t code : offered_) {
    const PixelFormat* f = findPixelFormatByFourcc(code);
    caps_.pixelFormats.emplace_back(f->name);
    if (std::find(caps_.bitDepths.begin(), caps_.bitDepths.end(), f->bitDepth) == caps_.bitDepths.end())
      caps_.bitDepths.push_back(f->bitDepth);
  }
  std::sort(caps_.bitDepths.begin(), caps_.bitDepths.end());
  // V4L2 has no trigger control of its own: a V4L2 camera free-runs.
  caps_.triggerModes = {TriggerMode::FreeRun};
  // Cropping, where the driver offers it, is the ROI; its bounds are the sensor's.
  v4l2_selection bounds{};
  bounds.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  bounds.target = V4L2_SEL_TGT_CROP_BOUNDS;
  canCrop_ = device_->ioctl(fd_, VIDIOC_G_SELECTION, &bounds) == 0 && bounds.r.width > 0 && bounds.r.height > 0;
  if (canCrop_) {
    cropBounds_ = Roi{bounds.r.left, bounds.r.top, static_cast<int>(bounds.r.width), static_cast<int>(bounds.r.height)};
    caps_.maxWidth = std::max(caps_.maxWidth, cropBounds_.width);
    caps_.maxHeight = std::max(caps_.maxHeight, cropBounds_.height);
  }
  caps_.roiSupported = canCrop_;
  return {};
}

Status V4l2Source::setRoi(const Roi& roi) {
  if (!canCrop_)
    return fail(info_.uri +
                ": the driver offers no cropping (VIDIOC_G_SELECTION), so no ROI; use --roi when fitting instead");
  if (running()) return fail(info_.uri + ": the ROI cannot be changed while streaming");
  const Roi& b = cropBounds_;
  const Roi want = roi.empty() ? b : roi;
  if (want.x < b.x || want.y < b.y || want.width <= 0 || want.height <= 0 || want.x + want.width > b.x + b.width ||
      want.y + want.height > b.y + b.height)
    return fail(info_.uri + ": ROI " + want.toString() + " lies outside the sensor (" + b.toString() + ")");
  v4l2_selection sel{};
  sel.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  sel.target = V4L2_SEL_TGT_CROP;
  sel.r = {want.x, want.y, static_cast<uint32_t>(want.width), static_cast<uint32_t>(want.height)};
  if (device_->ioctl(fd_, VIDIOC_S_SELECTION, &sel) != 0) {
    const int e = errno;
    return fail(info_.uri + ": cannot set ROI " + want.toString() + ": " +
                (e == EBUSY ? std::string("the device is busy (streaming elsewhere?)") : errnoText(e)));
  }
  // Read out unscaled: the format takes the size of the crop the driver applied.
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  FLAME_TRY(ioctlStatus(VIDIOC_G_FMT, &fmt, "VIDIOC_G_FMT"));
  fmt.fmt.pix.width = sel.r.width;
  fmt.fmt.pix.height = sel.r.height;
  fmt.fmt.pix.bytesperline = 0;
  if (device_->ioctl(fd_, VIDIOC_S_FMT, &fmt) != 0) {
    const int e = errno;
    return fail(info_.uri + ": cannot set the frame size of ROI " + want.toString() + ": " + errnoText(e));
  }
  FLAME_TRY(readFormat());
  if (info_.width != static_cast<int>(sel.r.width) || info_.height != static_cast<int>(sel.r.height))
    return fail(info_.uri + ": the driver cropped to " + std::to_string(sel.r.width) + "x" +
                std::to_string(sel.r.height) + " but scales it to " + std::to_string(info_.width) + "x" +
                std::to_string(info_.height));
  {
    std::lock_guard lock(infoMutex_);
    const Roi applied{sel.r.left, sel.r.top, static_cast<int>(sel.r.width), static_cast<int>(sel.r.height)};
    info_.roi = applied == b ? Roi{} : applied;
  }
  readFrameRate();  // intervals depend on the frame size
  return {};
}

Status V4l2Source::readFormat() {
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  FLAME_TRY(ioctlStatus(VIDIOC_G_FMT, &fmt, "VIDIOC_G_FMT"));
  const PixelFormat* f = findPixelFormatByFourcc(fmt.fmt.pix.pixelformat);
  if (!f)
    return fail(info_.uri + ": the driver reports unsupported pixel format " + fourccToString(fmt.fmt.pix.pixelformat));
  if (fmt.fmt.pix.width == 0 || fmt.fmt.pix.height == 0 || fmt.fmt.pix.width > 65535 || fmt.fmt.pix.height > 65535)
    return fail(info_.uri + ": the driver reports a bad frame size " + std::to_string(fmt.fmt.pix.width) + "x" +
                std::to_string(fmt.fmt.pix.height));
  format_ = f;
  bytesPerLine_ = fmt.fmt.pix.bytesperline;
  sizeImage_ = fmt.fmt.pix.sizeimage;
  if (bytesPerLine_ != 0 && bytesPerLine_ < f->minRowBytes(static_cast<int>(fmt.fmt.pix.width)))
    return fail(info_.uri + ": the driver reports bytesperline " + std::to_string(bytesPerLine_) +
                ", shorter than a row of " + std::string(f->name));
  std::lock_guard lock(infoMutex_);
  info_.pixelFormat = std::string(f->name);
  info_.width = static_cast<int>(fmt.fmt.pix.width);
  info_.height = static_cast<int>(fmt.fmt.pix.height);
  info_.bitDepth = f->bitDepth;
  return {};
}

void V4l2Source::readControls() {
  auto query = [&](uint32_t id, Control& c) {
    v4l2_queryctrl q{};
    q.id = id;
    if (device_->ioctl(fd_, VIDIOC_QUERYCTRL, &q) != 0 || (q.flags & V4L2_CTRL_FLAG_DISABLED)) return false;
    c = {id, q.minimum, q.maximum, std::max(1, q.step)};
    return true;
  };
  auto current = [&](const Control& c, double scale) {
    v4l2_control v{};
    v.id = c.id;
    return device_->ioctl(fd_, VIDIOC_G_CTRL, &v) == 0 ? v.value * scale : 0.0;
  };
  std::lock_guard lock(infoMutex_);
  if (query(V4L2_CID_EXPOSURE_ABSOLUTE, exposure_)) {
    caps_.exposureUs = {exposure_.min * 100.0, exposure_.max * 100.0};
    info_.exposureUs = current(exposure_, 100.0);
  }
  query(V4L2_CID_EXPOSURE_AUTO, exposureAuto_);
  if (query(V4L2_CID_GAIN, gain_) || query(V4L2_CID_ANALOGUE_GAIN, gain_)) {
    caps_.gainDb = {static_cast<double>(gain_.min), static_cast<double>(gain_.max)};
    info_.gainDb = current(gain_, 1.0);
  }
}

void V4l2Source::readFrameRate() {
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (device_->ioctl(fd_, VIDIOC_G_PARM, &parm) != 0) return;
  canSetFrameRate_ = (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME) != 0;
  const v4l2_fract& t = parm.parm.capture.timeperframe;
  {
    std::lock_guard lock(infoMutex_);
    info_.fps = t.numerator != 0 ? static_cast<double>(t.denominator) / t.numerator : 0.0;
  }
  // The allowed rates of the current format and size.
  Range r{1e30, 0.0};
  for (uint32_t i = 0;; ++i) {
    v4l2_frmivalenum iv{};
    iv.index = i;
    iv.pixel_format = format_->fourcc;
    iv.width = static_cast<uint32_t>(info_.width);
    iv.height = static_cast<uint32_t>(info_.height);
    if (device_->ioctl(fd_, VIDIOC_ENUM_FRAMEINTERVALS, &iv) != 0) break;
    auto fps = [](const v4l2_fract& f) { return f.numerator ? static_cast<double>(f.denominator) / f.numerator : 0.0; };
    if (iv.type == V4L2_FRMIVAL_TYPE_DISCRETE) {
      r.min = std::min(r.min, fps(iv.discrete));
      r.max = std::max(r.max, fps(iv.discrete));
    } else {
      r = {fps(iv.stepwise.max), fps(iv.stepwise.min)};
      break;
    }
  }
  caps_.frameRate = r.max > 0.0 ? r : Range{};
}

SourceInfo V4l2Source::info() const {
  std::lock_guard lock(infoMutex_);
  return info_;
}

SourceCapabilities V4l2Source::capabilities() const { return caps_; }

Status V4l2Source::setControl(const Control& c, int32_t value, const char* what) {
  v4l2_control v{};
  v.id = c.id;
  v.value = value;
  if (device_->ioctl(fd_, VIDIOC_S_CTRL, &v) != 0)
    return fail(info_.uri + ": cannot set " + what + ": " + errnoText(errno));
  return {};
}

Status V4l2Source::setExposureUs(double us) {
  if (exposure_.id == 0)
    return fail(info_.uri + ": exposure cannot be set (the device has no absolute exposure control)");
  const Range range = caps_.exposureUs;
  FLAME_TRY(checkInRange(info_.uri, "exposure", us, range, "µs"));
  // The control counts 100 µs units in steps of `step`.
  const long units = std::lround(us / 100.0);
  int32_t value = static_cast<int32_t>(exposure_.min + (units - exposure_.min) / exposure_.step * exposure_.step);
  value = std::clamp(value, exposure_.min, exposure_.max);
  if (exposureAuto_.id != 0) FLAME_TRY(setControl(exposureAuto_, V4L2_EXPOSURE_MANUAL, "manual exposure"));
  FLAME_TRY(setControl(exposure_, value, "the exposure"));
  v4l2_control back{};
  back.id = exposure_.id;
  FLAME_TRY(ioctlStatus(VIDIOC_G_CTRL, &back, "VIDIOC_G_CTRL"));
  std::lock_guard lock(infoMutex_);
  info_.exposureUs = back.value * 100.0;
  return {};
}

Status V4l2Source::setGainDb(double gain) {
  if (gain_.id == 0) return fail(info_.uri + ": gain cannot be set (the device has no gain control)");
  const Range range = caps_.gainDb;
  FLAME_TRY(checkInRange(info_.uri, "gain", gain, range, "", "(the driver's units)"));
  FLAME_TRY(setControl(gain_, static_cast<int32_t>(std::lround(gain)), "the gain"));
  v4l2_control back{};
  back.id = gain_.id;
  FLAME_TRY(ioctlStatus(VIDIOC_G_CTRL, &back, "VIDIOC_G_CTRL"));
  std::lock_guard lock(infoMutex_);
  info_.gainDb = back.value;
  return {};
}

Status V4l2Source::setFrameRate(double fps) {
  if (running()) return fail(info_.uri + ": the frame rate cannot be changed while streaming");
  if (!canSetFrameRate_) return fail(info_.uri + ": the driver does not support setting the frame rate");
  const Range range = caps_.frameRate;
  // A driver that reports no range takes any positive rate.
  if (!std::isfinite(fps) || fps <= 0.0 || (range.max > 0.0 && !range.contains(fps)))
    return rangeError(info_.uri, "frame rate", fps, range, "fps");
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  parm.parm.capture.timeperframe = {1000, static_cast<uint32_t>(std::lround(fps * 1000.0))};
  FLAME_TRY(ioctlStatus(VIDIOC_S_PARM, &parm, "VIDIOC_S_PARM"));
  // The driver writes back the interval it chose, which may be the nearest one it has.
  const v4l2_fract& t = parm.parm.capture.timeperframe;
  std::lock_guard lock(infoMutex_);
  info_.fps = t.numerator ? static_cast<double>(t.denominator) / t.numerator : 0.0;
  return {};
}

Status V4l2Source::setPixelFormat(std::string_view name) {
  const PixelFormat* f = findPixelFormat(name);
  std::string offered;
  for (uint32_t code : offered_) offered += (offered.empty() ? "" : ", ") + fourccToString(code);
  if (!f || f->fourcc == 0 || std::find(offered_.begin(), offered_.end(), f->fourcc) == offered_.end())
    return fail(info_.uri + ": pixel format '" + std::string(name) + "' is not offered (the device has: " + offered +
                ")");
  if (running()) return fail(info_.uri + ": the pixel format cannot be changed while streaming");
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  FLAME_TRY(ioctlStatus(VIDIOC_G_FMT, &fmt, "VIDIOC_G_FMT"));
  fmt.fmt.pix.pixelformat = f->fourcc;
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  fmt.fmt.pix.bytesperline = 0;  // let the driver choose its stride
  if (device_->ioctl(fd_, VIDIOC_S_FMT, &fmt) != 0) {
    const int e = errno;
    if (e == EBUSY)
      return fail(info_.uri + ": cannot set pixel format " + std::string(name) +
                  ": the device is busy (streaming elsewhere?)");
    return fail(info_.uri + ": cannot set pixel format " + std::string(name) + ": " + errnoText(e));
  }
  if (fmt.fmt.pix.pixelformat != f->fourcc)
    return fail(info_.uri + ": asked for pixel format " + std::string(name) + ", the driver chose " +
                fourccToString(fmt.fmt.pix.pixelformat));
  FLAME_TRY(readFormat());
  if (!caps_.pixelFormats.empty()) readFrameRate();  // intervals depend on the format
  return {};
}

SourceStats V4l2Source::stats() const {
  std::lock_guard lock(statsMutex_);
  return stats_;
}

void V4l2Source::releaseBuffers() {
  if (streaming_.exchange(false)) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    device_->ioctl(fd_, VIDIOC_STREAMOFF, &type);
  }
  for (const Mapping& m : buffers_)
    if (m.addr) device_->munmap(m.addr, m.length);
  if (!buffers_.empty()) {
    v4l2_requestbuffers req{};
    req.count = 0;
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    device_->ioctl(fd_, VIDIOC_REQBUFS, &req);
  }
  buffers_.clear();
}

Status V4l2Source::start(FrameHandler onFrame, EndHandler onEnd) {
  if (running_) return fail(info_.uri + ": already streaming");
  if (thread_.joinable()) thread_.join();  // a stream that ended by itself
  releaseBuffers();
  const SourceInfo now = info();
  if (!pool_ || pool_->width() != now.width || pool_->height() != now.height) {
    if (pool_ && pool_->available() != pool_->capacity())
      return fail(info_.uri +
                  ": frames of the previous stream are still held; release them before changing the format");
    pool_ = std::make_unique<FramePool>(options_.poolSize, now.width, now.height);
  }

  v4l2_requestbuffers req{};
  req.count = kDriverBuffers;
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (device_->ioctl(fd_, VIDIOC_REQBUFS, &req) != 0) {
    const int e = errno;
    return fail(info_.uri + ": cannot allocate buffers: " +
                (e == EBUSY ? "the device is busy (in use by another program?)" : errnoText(e)));
  }
  buffers_.resize(req.count);
  if (req.count < 2) {
    releaseBuffers();
    return fail(info_.uri + ": the driver granted " + std::to_string(req.count) + " buffers, at least 2 are needed");
  }
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.index = i;
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    Status st = ioctlStatus(VIDIOC_QUERYBUF, &b, "VIDIOC_QUERYBUF");
    if (st.ok()) {
      void* addr = device_->mmap(b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, static_cast<off_t>(b.m.offset));
      if (addr == MAP_FAILED)
        st = fail(info_.uri + ": cannot map buffer " + std::to_string(i) + ": " + errnoText(errno));
      else
        buffers_[i] = {addr, b.length};
    }
    if (st.ok()) st = ioctlStatus(VIDIOC_QBUF, &b, "VIDIOC_QBUF");
    if (!st.ok()) {
      releaseBuffers();
      return st;
    }
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (Status st = ioctlStatus(VIDIOC_STREAMON, &type, "VIDIOC_STREAMON"); !st.ok()) {
    releaseBuffers();
    return st;
  }
  streaming_ = true;
  {
    std::lock_guard lock(statsMutex_);
    stats_ = {};
  }
  sequence_.reset();
  onFrame_ = std::move(onFrame);
  onEnd_ = std::move(onEnd);
  stopRequested_ = false;
  running_ = true;
  thread_ = std::thread([this] { run(); });
  return {};
}

void V4l2Source::stop() {
  stopRequested_ = true;
  if (thread_.joinable()) thread_.join();
  running_ = false;
  releaseBuffers();
}

void V4l2Source::finish(Status why) {
  running_ = false;
  if (onEnd_ && !stopRequested_) onEnd_(std::move(why));
}

void V4l2Source::run() {
  const SourceInfo start = info();
  while (!stopRequested_) {
    pollfd p{fd_, POLLIN, 0};
    // A short timeout keeps stop() prompt without a wake-up descriptor.
    const int n = device_->poll(&p, 1, 100);
    if (n < 0) {
      if (errno == EINTR) continue;
      return finish(fail(info_.uri + ": poll failed: " + errnoText(errno)));
    }
    if (n == 0) continue;
    if (p.revents & (POLLERR | POLLHUP | POLLNVAL))
      return finish(fail(info_.uri + ": the device stopped streaming (unplugged or driver error)"));
    if (!(p.revents & POLLIN)) continue;

    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (device_->ioctl(fd_, VIDIOC_DQBUF, &b) != 0) {
      if (errno == EAGAIN || errno == EINTR) continue;  // woken without a filled buffer
      return finish(fail(info_.uri + ": the device was lost: VIDIOC_DQBUF: " + errnoText(errno)));
    }
    if (b.index >= buffers_.size())
      return finish(fail(info_.uri + ": the driver returned unknown buffer " + std::to_string(b.index)));

    const SequenceCounter::Step step = sequence_.next(b.sequence);
    const uint64_t gap = step.gap;

    FrameRef frame = pool_->acquire();
    bool delivered = false;
    if (frame) {
      const Mapping& m = buffers_[b.index];
      const std::size_t used = std::min<std::size_t>(b.bytesused, m.length);
      auto r = unpackFrame(*format_, static_cast<const uint8_t*>(m.addr), used, start.width, start.height,
                           bytesPerLine_, frame->image);
      FrameInfo& fi = frame->info;
      fi.frameId = step.id;
      fi.deviceTimestampNs =
          static_cast<int64_t>(b.timestamp.tv_sec) * 1000000000 + static_cast<int64_t>(b.timestamp.tv_usec) * 1000;
      fi.hostTimestampNs = hostTimeNs();
      {
        std::lock_guard lock(infoMutex_);
        fi.exposureUs = info_.exposureUs;
        fi.gainDb = info_.gainDb;
      }
      fi.bitDepth = format_->bitDepth;
      fi.status = !r.ok()                                           ? FrameStatus::Corrupt
                  : (b.flags & V4L2_BUF_FLAG_ERROR) || !r->complete ? FrameStatus::Incomplete
                                                                    : FrameStatus::Complete;
      delivered = true;
    }
    // Back to the driver before the hand-off, so that it never runs short while a consumer works.
    if (device_->ioctl(fd_, VIDIOC_QBUF, &b) != 0)
      return finish(fail(info_.uri + ": the device was lost: VIDIOC_QBUF: " + errnoText(errno)));
    {
      std::lock_guard lock(statsMutex_);
      stats_.droppedTransport += gap;
      if (delivered) {
        ++stats_.received;
        if (frame->info.status != FrameStatus::Complete) ++stats_.incomplete;
      } else {
        ++stats_.droppedPipeline;
      }
    }
    if (delivered && onFrame_) onFrame_(std::move(frame));
  }
  running_ = false;
}

Result<std::vector<Feature>> V4l2Source::features() const { return readV4l2Features(*device_, fd_, info().uri); }

Result<Feature> V4l2Source::setFeature(std::string_view name, std::string_view value) {
  auto f = writeV4l2Feature(*device_, fd_, name, value, info().uri);
  if (f) readControls();
  return f;
}

}  // namespace flame::capture
